"""The Newton matrix of the worm's stage residual on a surface (see ``worm.surface``), in
compact band storage, exact.

``R_i = K_i(q)(q_i - b_i) - c Q_i(q)`` with ``Q_i = J_i^T F_i - dn_i^T g_i``. Its Jacobian:

* friction: ``K_i`` itself, and ``K_i``'s dependence on ``q_i`` (the field ``m``, the metric
  ``G = J^T J``, ``tau = J^T t``) and on the neighbours (through the chord ``t_i``);
* the 3-D forces: ``J_r^T (dF_r/dX_s) J_s`` for the springs and joints, ``J_r^T (dF_r/dn_i)
  dn_i`` for a joint's reference normal, and ``H_r . F_r`` (the chart's curvature);
* the normal gradient: ``-dn_i^T (dg_i/dX_s) J_s``, ``-dn_i^T (dg_i/dn_i) dn_i`` and
  ``-ddn_i . g_i``.

A joint ``i`` adds its blocks on nodes ``i-1, i, i+1`` directly in the chart
(``_joint_blocks``): its bending energy ``Phi(a, b, n)`` (``a = X_i - X_{i-1}``, ``b = X_{i+1}
- X_i``, ``n = n_i``) is a function of ``c = n . (a x b)`` and the two lengths, so its
Hessian along two chart columns is a few dot products of those columns (and of their cross
products) with ``a, b, n`` and ``b x n, n x a, a x b``; the moment forces are a scalar
``kappa_r`` times ``nrm = n x t`` at each node, so theirs is ``(J_r^T nrm) dkappa_r +
kappa_r J_r^T dnrm`` along each column. No ``3 x 3`` Hessian is formed.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from crawl_env.physics.substrate import (
    CYLINDER,
    PLANE,
    SPHERE,
    _height_normal_second,
    normal_at,
    unpack,
)
from crawl_env.physics.worm.forces import LEVER_MIN, _add_block, _lever
from crawl_env.physics.worm.surface import (
    CHORD_,
    COL_,
    DDN_,
    DN_,
    EXT_,
    F_,
    GN_,
    H_,
    J_,
    M_,
    N_,
    SEG_,
    T_,
    X_,
    _cross,
    round_normal_second,
)


@njit(cache=True)
def surface_newton_matrix(q, disp, moments, weights, c, l0, k_s, k_b, mu_t, mu_n, ground, gw,
                          ab):  # fmt: skip
    """Write ``d(K(q) disp - c Q(q))/dq`` at fixed ``disp`` plus ``K`` into ``ab`` (compact
    band storage, overwritten), at the ``q`` that ``surface_residual`` measured last into
    ``gw`` (its forces ``F, g`` are reused; the normals' second derivatives are added)."""
    n_nodes = q.shape[0]
    J, H, nrm, dn, ddn = gw[J_], gw[H_], gw[N_], gw[DN_], gw[DDN_]
    seg, chord = gw[SEG_], gw[CHORD_]
    _complete_normals(q, ground, gw[X_], J, H, gw[T_], nrm, dn, ddn)
    ab[:] = 0.0
    sk = unpack(ground)[3]
    height = not (sk == PLANE or sk == CYLINDER or sk == SPHERE)  # J = [I; grad h]
    _friction_blocks(J, H, dn, gw[M_], chord, disp, weights, mu_t, mu_n, height, ab)
    _stretch_blocks(J, seg, l0, k_s, -c, height, ab)
    col, ext = gw[COL_], gw[EXT_]
    l_min = LEVER_MIN * l0
    for i in range(1, n_nodes - 1):
        _joint_blocks(J, seg, chord, nrm, dn, i, k_b, moments[i], l_min, c, height, col, ext, ab)
    F, gn = gw[F_], gw[GN_]
    for i in range(n_nodes):  # the chart's curvature: H . F - ddn . g
        s00, s01, s11 = 0.0, 0.0, 0.0
        for a in range(3):
            s00 += H[i, a, 0, 0] * F[i, a] - ddn[i, a, 0, 0] * gn[i, a]
            s01 += H[i, a, 0, 1] * F[i, a] - ddn[i, a, 0, 1] * gn[i, a]
            s11 += H[i, a, 1, 1] * F[i, a] - ddn[i, a, 1, 1] * gn[i, a]
        _add_block(ab, i, i, -c, s00, s01, s01, s11)


@njit(cache=True)
def _complete_normals(q, ground, X, J, H, third, nrm, dn, ddn):
    """The normals' second derivatives at the nodes ``surface_residual`` measured (a height
    field's from the normals and third derivatives it kept)."""
    _, _, _, sk, sp, st = unpack(ground)
    if sk == CYLINDER or sk == SPHERE:
        round_normal_second(sp, sk == CYLINDER, H, ddn)
        return
    for i in range(q.shape[0]):
        if sk == PLANE:
            normal_at(sk, sp, st, q[i, 0], q[i, 1], X[i], J[i], H[i], 2, nrm[i], dn[i], ddn[i])
        else:
            t = (third[i, 0], third[i, 1], third[i, 2], third[i, 3])
            _height_normal_second(H[i], t, nrm[i], dn[i], ddn[i])


@njit(cache=True, inline="always")
def _dot_column(J, i, b, v0, v1, v2, height):
    """``J_i[:, b] . v``; on a height field (``height``) ``J_i = [I; grad h]``, whose fixed
    entries it skips (the same value)."""
    if height:
        return (v0 if b == 0 else v1) + J[i, 2, b] * v2
    return J[i, 0, b] * v0 + J[i, 1, b] * v1 + J[i, 2, b] * v2


@njit(cache=True)
def _friction_blocks(J, H, dn, fric, chord, disp, weights, mu_t, mu_n, height, ab):
    """``d(K_i disp_i)/dq`` at fixed ``disp`` plus ``K_i`` (blocks ``(i, i)`` and, through
    the chord, ``(i, i +- 1)``)."""
    n_nodes = disp.shape[0]
    dmu = mu_n - mu_t
    blk = np.empty((2, 2))
    coef = np.empty((2, 2))
    rows = np.empty((2, 3))
    for i in range(n_nodes):
        w, m = weights[i], fric[i, 0]
        wm = w * m
        u0, u1 = disp[i, 0], disp[i, 1]
        t0, t1, t2 = chord[i, 0], chord[i, 1], chord[i, 2]
        V2 = J[i, 2, 0] * u0 + J[i, 2, 1] * u1
        if height:
            V0, V1 = u0, u1
        else:
            V0 = J[i, 0, 0] * u0 + J[i, 0, 1] * u1
            V1 = J[i, 1, 0] * u0 + J[i, 1, 1] * u1
        tau0 = _dot_column(J, i, 0, t0, t1, t2, height)
        tau1 = _dot_column(J, i, 1, t0, t1, t2, height)
        tu = t0 * V0 + t1 * V1 + t2 * V2
        for b in range(2):
            # K u / m times grad m, K itself, and the metric's change mu_n (H_g^T V + J^T H_g u)
            tau_b = tau0 if b == 0 else tau1
            ku = w * (mu_n * _dot_column(J, i, b, V0, V1, V2, height) - dmu * tau_b * tu)
            for g in range(2):
                tau_g = tau0 if g == 0 else tau1
                hu = H[i, 2, 0, g] * u0 + H[i, 2, 1, g] * u1
                change = J[i, 2, b] * (J[i, 2, g] + hu) + H[i, 2, b, g] * V2
                if height:  # H_0 = H_1 = 0
                    change += 1.0 if b == g else 0.0
                else:
                    for a in range(2):
                        hu = H[i, a, 0, g] * u0 + H[i, a, 1, g] * u1
                        change += J[i, a, b] * (J[i, a, g] + hu)
                    change += H[i, 0, b, g] * V0 + H[i, 1, b, g] * V1
                blk[b, g] = ku * fric[i, 1 + g] + wm * (mu_n * change - dmu * tau_b * tau_g)
        if dmu != 0.0:
            # tau = J^T t moves with J (H_g^T t) and with t: J^T dt = Ld (dd - d.n dn) with
            # Ld = (J^T - g s tau t^T) / s (as J^T n = 0), the chord d = X_hi - X_lo
            s, gs, along = chord[i, 3], chord[i, 4] * chord[i, 3], chord[i, 5]
            for b in range(2):
                tau_b = tau0 if b == 0 else tau1
                coef[b, 0] = -dmu * wm * ((tu if b == 0 else 0.0) + tau_b * u0)
                coef[b, 1] = -dmu * wm * ((tu if b == 1 else 0.0) + tau_b * u1)
            for a in range(3):  # coef Ld
                ld0 = (J[i, a, 0] - gs * tau0 * chord[i, a]) / s
                ld1 = (J[i, a, 1] - gs * tau1 * chord[i, a]) / s
                rows[0, a] = coef[0, 0] * ld0 + coef[0, 1] * ld1
                rows[1, a] = coef[1, 0] * ld0 + coef[1, 1] * ld1
            for b in range(2):
                for g in range(2):
                    ht0, ht1 = H[i, 2, 0, g] * t2, H[i, 2, 1, g] * t2
                    if not height:
                        ht0 += H[i, 0, 0, g] * t0 + H[i, 1, 0, g] * t1
                        ht1 += H[i, 0, 1, g] * t0 + H[i, 1, 1, g] * t1
                    via_n = (rows[b, 0] * dn[i, 0, g] + rows[b, 1] * dn[i, 1, g]
                             + rows[b, 2] * dn[i, 2, g])  # fmt: skip
                    blk[b, g] += coef[b, 0] * ht0 + coef[b, 1] * ht1 - along * via_n
            lo = 0 if i == 0 else i - 1
            hi = n_nodes - 1 if i == n_nodes - 1 else i + 1
            for col, sign in ((hi, 1.0), (lo, -1.0)):  # coef Ld J_hi, -coef Ld J_lo
                c00 = _dot_column(J, col, 0, rows[0, 0], rows[0, 1], rows[0, 2], height)
                c01 = _dot_column(J, col, 1, rows[0, 0], rows[0, 1], rows[0, 2], height)
                c10 = _dot_column(J, col, 0, rows[1, 0], rows[1, 1], rows[1, 2], height)
                c11 = _dot_column(J, col, 1, rows[1, 0], rows[1, 1], rows[1, 2], height)
                _add_block(ab, i, col, sign, c00, c01, c10, c11)
        _add_block(ab, i, i, 1.0, blk[0, 0], blk[0, 1], blk[1, 0], blk[1, 1])


@njit(cache=True)
def _stretch_blocks(J, seg, l0, k_s, scale, height, ab):
    """``scale * J_r^T (dF_r/dX_s) J_s`` of every spring: ``dF/dd = Hs = iso I + ani d d^T``
    (as on the plane), so ``J_r^T Hs J_s = iso J_r^T J_s + ani (J_r^T d)(J_s^T d)^T``."""
    for j in range(seg.shape[0]):
        g = seg[j, 4]
        stretch = seg[j, 3] - l0
        g3 = g * g * g if seg[j, 5] == 0.0 else 0.0
        iso = 2.0 * k_s * stretch * g
        ani = 2.0 * k_s * (g * g - stretch * g3)
        d0, d1, d2 = seg[j, 0], seg[j, 1], seg[j, 2]
        for r in (j, j + 1):
            r0, r1 = (
                _dot_column(J, r, 0, d0, d1, d2, height),
                _dot_column(J, r, 1, d0, d1, d2, height),
            )
            for s in (j, j + 1):
                s0, s1 = (
                    _dot_column(J, s, 0, d0, d1, d2, height),
                    _dot_column(J, s, 1, d0, d1, d2, height),
                )
                m00 = _dot_column(J, r, 0, J[s, 0, 0], J[s, 1, 0], J[s, 2, 0], height)
                m01 = _dot_column(J, r, 0, J[s, 0, 1], J[s, 1, 1], J[s, 2, 1], height)
                m10 = _dot_column(J, r, 1, J[s, 0, 0], J[s, 1, 0], J[s, 2, 0], height)
                m11 = _dot_column(J, r, 1, J[s, 0, 1], J[s, 1, 1], J[s, 2, 1], height)
                sign = -scale if r == s else scale  # dF_j/dX_j = -Hs, dF_j/dX_{j+1} = Hs
                _add_block(ab, r, s, sign, iso * m00 + ani * r0 * s0, iso * m01 + ani * r0 * s1,
                           iso * m10 + ani * r1 * s0, iso * m11 + ani * r1 * s1)  # fmt: skip


@njit(cache=True, inline="always")
def _column(J, r, e, height):
    """``J_r[:, e]`` as three scalars (``height``: ``J = [I; grad h]``)."""
    if height:
        return (1.0 if e == 0 else 0.0), (0.0 if e == 0 else 1.0), J[r, 2, e]
    return J[r, 0, e], J[r, 1, e], J[r, 2, e]


@njit(cache=True, inline="always")
def _joint_blocks(J, seg, chord, nrm, dn, i, k_b, m, l_min, c, height, col, ext, ab):
    """Add joint ``i``'s share of the Newton matrix to the blocks of nodes ``i-1, i, i+1``:
    ``c`` times the chart Hessian of its bending energy ``Phi(a, b, n)`` and ``-c`` times
    the chart Jacobian of its moments' generalised forces (the chart's and the normal's
    curvature come with the total forces, in the caller).

    A node's chart column moves ``(a, b, n)`` by ``(-J_{i-1} e, 0, 0)`` (node ``i-1``),
    ``(J_i e, -J_i e, dn_i e)`` (node ``i``) or ``(0, J_{i+1} e, 0)`` (node ``i+1``). On two
    such variations ``(da, db, dn)`` and ``(da', db', dn')`` the Hessian of ``Phi = k_b c^2 /
    (p q)`` (``c = n . (a x b)``, ``p, q`` the squared blended lengths) is the bilinear form::

        g2 [C C' - ka (C A' + A C') - kb (C B' + B C') + al A A' + be B B'
            + ka kb / 2 (A B' + B A') - la sa da.da' - lb sb db.db' + c d2c]

    with ``C`` the variation of ``c``, ``A = a . da``, ``B = b . db``, ``d2c`` the second
    variation of ``c`` (triple products of the columns), ``g2 = 2 k_b / (p q)``, ``ka = 2 c
    sa / p``, ``la = c^2 / p``, ``al = ka^2 - la tau_a`` (likewise ``kb, lb, be``; ``sa,
    tau_a`` the blended length's factors of ``a``): ``col[k, 3:6] = (C, A, B)`` and ``col[k,
    0:3]`` their combinations per column ``k``; ``ext`` the rest per pair of columns."""
    a, b, n = seg[i - 1], seg[i], nrm[i]
    a0, a1, a2, b0, b1, b2, n0, n1, n2 = a[0], a[1], a[2], b[0], b[1], b[2], n[0], n[1], n[2]
    u0, u1, u2 = _cross(b0, b1, b2, n0, n1, n2)
    w0, w1, w2 = _cross(n0, n1, n2, a0, a1, a2)
    z0, z1, z2 = _cross(a0, a1, a2, b0, b1, b2)
    cz = n0 * z0 + n1 * z1 + n2 * z2
    inv_p, inv_q = a[6], b[6]
    sa, sb = a[3] * a[4], b[3] * b[4]
    g2 = 2.0 * k_b * inv_p * inv_q
    ka, kb = 2.0 * cz * sa * inv_p, 2.0 * cz * sb * inv_q
    la, lb = cz * cz * inv_p, cz * cz * inv_q
    al, be = ka * ka - la * a[5], kb * kb - lb * b[5]
    nab = 0.5 * ka * kb
    las, lbs = la * sa, lb * sb
    d0, d1, d2 = a0 + b0, a1 + b1, a2 + b2
    for e in range(2):  # C = u . da + w . db + z . dn, A = a . da, B = b . db
        col[e, 3] = -_dot_column(J, i - 1, e, u0, u1, u2, height)
        col[e, 4] = -_dot_column(J, i - 1, e, a0, a1, a2, height)
        col[e, 5] = 0.0
        col[2 + e, 3] = (_dot_column(J, i, e, u0 - w0, u1 - w1, u2 - w2, height)
                         + dn[i, 0, e] * z0 + dn[i, 1, e] * z1 + dn[i, 2, e] * z2)  # fmt: skip
        col[2 + e, 4] = _dot_column(J, i, e, a0, a1, a2, height)
        col[2 + e, 5] = -_dot_column(J, i, e, b0, b1, b2, height)
        col[4 + e, 3] = _dot_column(J, i + 1, e, w0, w1, w2, height)
        col[4 + e, 4] = 0.0
        col[4 + e, 5] = _dot_column(J, i + 1, e, b0, b1, b2, height)
    for k in range(6):
        C, A, B = col[k, 3], col[k, 4], col[k, 5]
        col[k, 0] = C - ka * A - kb * B
        col[k, 1] = -ka * C + al * A + nab * B
        col[k, 2] = -kb * C + nab * A + be * B
    # ext[r, s, e, f]: the terms in da.da', db.db' and d2c of node i-1+r's column e and node
    # i-1+s's column f (P, Cn, S: the columns of J_{i-1}, J_i, J_{i+1}; N: of dn_i)
    for f in range(2):
        p0, p1, p2 = _column(J, i - 1, f, height)
        c0, c1, c2 = _column(J, i, f, height)
        s0, s1, s2 = _column(J, i + 1, f, height)
        m0, m1, m2 = dn[i, 0, f], dn[i, 1, f], dn[i, 2, f]
        x0, x1, x2 = _cross(s0, s1, s2, n0, n1, n2)  # (i-1, i+1): -c P_e . (S_f x n)
        y0, y1, y2 = _cross(c0, c1, c2, n0, n1, n2)  # (i-1, i): la sa P.Cn + c P.(Cn x n - b x N)
        v0, v1, v2 = _cross(b0, b1, b2, m0, m1, m2)
        y0, y1, y2 = las * c0 + cz * (y0 - v0), las * c1 + cz * (y1 - v1), las * c2 + cz * (y2 - v2)
        v0, v1, v2 = _cross(m0, m1, m2, a0, a1, a2)  # (i, i+1): lb sb S.Cn + c S.(N x a + n x Cn)
        r0, r1, r2 = _cross(n0, n1, n2, c0, c1, c2)
        v0, v1, v2 = lbs * c0 + cz * (v0 + r0), lbs * c1 + cz * (v1 + r1), lbs * c2 + cz * (v2 + r2)
        r0, r1, r2 = _cross(d0, d1, d2, m0, m1, m2)  # (i, i): c Cn_e . (d x N_f), d = a + b
        for e in range(2):
            ext[0, 0, e, f] = -las * _dot_column(J, i - 1, e, p0, p1, p2, height)
            ext[2, 2, e, f] = -lbs * _dot_column(J, i + 1, e, s0, s1, s2, height)
            ext[0, 2, e, f] = -cz * _dot_column(J, i - 1, e, x0, x1, x2, height)
            ext[0, 1, e, f] = _dot_column(J, i - 1, e, y0, y1, y2, height)
            ext[1, 2, f, e] = _dot_column(J, i + 1, e, v0, v1, v2, height)
            ext[1, 1, e, f] = (-0.5 * (las + lbs) * _dot_column(J, i, e, c0, c1, c2, height)
                               + cz * _dot_column(J, i, e, r0, r1, r2, height))  # fmt: skip
    # (i, i) is the sum of the half above and its transpose
    ext[1, 1, 0, 0] *= 2.0
    ext[1, 1, 1, 1] *= 2.0
    ext[1, 1, 0, 1] = ext[1, 1, 1, 0] = ext[1, 1, 0, 1] + ext[1, 1, 1, 0]
    scale = c * g2
    for r in range(3):  # the upper triangle, mirrored (the Hessian is symmetric)
        for s in range(r, 3):
            for e in range(2):
                k = 2 * r + e
                for f in range(e if s == r else 0, 2):
                    h = 2 * s + f
                    v = scale * (col[k, 3] * col[h, 0] + col[k, 4] * col[h, 1]
                                 + col[k, 5] * col[h, 2] + ext[r, s, e, f])  # fmt: skip
                    ext[r, s, e, f] = v
                    ext[s, r, f, e] = v
    if m != 0.0:
        _moment_blocks(J, seg, chord, nrm, dn, i, m, l_min, c, height, col, ext)
    for r in range(3):
        for s in range(3):
            _add_block(ab, i - 1 + r, i - 1 + s, 1.0, ext[r, s, 0, 0], ext[r, s, 0, 1],
                       ext[r, s, 1, 0], ext[r, s, 1, 1])  # fmt: skip


@njit(cache=True, inline="always")
def _moment_blocks(J, seg, chord, nrm, dn, i, m, l_min, c, height, col, ext):
    """Subtract ``c`` times the chart Jacobian of joint ``i``'s moment forces ``kappa_r nrm``
    (``kappa = (-cm, cm + cp, -cp)`` at nodes ``i-1, i, i+1``) from the blocks ``ext`` of
    ``_joint_blocks``: ``(J_r^T nrm) dkappa_r + kappa_r J_r^T dnrm`` along each chart column
    ``k`` (as there), from ``col[k, 6:8]`` (the changes of ``cm, cp``), ``col[k, 8:11]``
    (that of ``nrm``) and ``col[k, 11] = J_r e . nrm``.

    ``t = e / s``, ``e = P d`` (``d = a + b``, ``P = I - n n^T``) and ``nrm = n x t``: ``dt
    = Td dd + Tn dn`` with ``Td = (I - g s t t^T - n n^T) / s``, ``Tn = -(d.n (I - g s t
    t^T) + n d^T) / s``; ``dnrm = n x dt - t x dn``; ``l- = a . t``, ``l+ = b . t``."""
    a, b, n, t = seg[i - 1], seg[i], nrm[i], chord[i]
    n0, n1, n2, t0, t1, t2 = n[0], n[1], n[2], t[0], t[1], t[2]
    s, gs, along = chord[i, 3], chord[i, 4] * chord[i, 3], chord[i, 5]
    inv_s = 1.0 / s
    nv0, nv1, nv2 = _cross(n0, n1, n2, t0, t1, t2)
    lm = a[0] * t0 + a[1] * t1 + a[2] * t2
    lp = b[0] * t0 + b[1] * t1 + b[2] * t2
    na = a[0] * n0 + a[1] * n1 + a[2] * n2
    nb = b[0] * n0 + b[1] * n1 + b[2] * n2
    psi_m, dpsi_m, phi_m, dphi_m = _lever(lm, l_min)
    psi_p, dpsi_p, phi_p, dphi_p = _lever(lp, l_min)
    half = 0.5 * m
    cm, cp = -half * psi_m * phi_p, -half * psi_p * phi_m
    # dcm = xm dl- + ym dl+, dcp = xp dl+ + yp dl-
    xm, ym = -half * dpsi_m * phi_p, -half * psi_m * dphi_p
    xp, yp = -half * dpsi_p * phi_m, -half * psi_p * dphi_m
    # dl- = dd . ta (+ da . t), dl+ = dd . tb (+ db . t), and dn . gm, dn . gp
    ta0 = (a[0] - gs * lm * t0 - na * n0) * inv_s
    ta1 = (a[1] - gs * lm * t1 - na * n1) * inv_s
    ta2 = (a[2] - gs * lm * t2 - na * n2) * inv_s
    tb0 = (b[0] - gs * lp * t0 - nb * n0) * inv_s
    tb1 = (b[1] - gs * lp * t1 - nb * n1) * inv_s
    tb2 = (b[2] - gs * lp * t2 - nb * n2) * inv_s
    gm0 = -(along * (a[0] - gs * lm * t0) + na * chord[i, 6]) * inv_s
    gm1 = -(along * (a[1] - gs * lm * t1) + na * chord[i, 7]) * inv_s
    gm2 = -(along * (a[2] - gs * lm * t2) + na * chord[i, 8]) * inv_s
    gp0 = -(along * (b[0] - gs * lp * t0) + nb * chord[i, 6]) * inv_s
    gp1 = -(along * (b[1] - gs * lp * t1) + nb * chord[i, 7]) * inv_s
    gp2 = -(along * (b[2] - gs * lp * t2) + nb * chord[i, 8]) * inv_s
    for e in range(2):
        for r in range(3):
            k = 2 * r + e
            row = i - 1 + r
            if r == 1:  # dd = 0, dn = N: dnrm = -d.n (n x N - g s nrm t.N) / s - t x N
                m0, m1, m2 = dn[i, 0, e], dn[i, 1, e], dn[i, 2, e]
                ct = _dot_column(J, i, e, t0, t1, t2, height)
                dlm = ct + m0 * gm0 + m1 * gm1 + m2 * gm2
                dlp = -ct + m0 * gp0 + m1 * gp1 + m2 * gp2
                x0, x1, x2 = _cross(n0, n1, n2, m0, m1, m2)
                y0, y1, y2 = _cross(t0, t1, t2, m0, m1, m2)
                tm = gs * (t0 * m0 + t1 * m1 + t2 * m2)
                f = -along * inv_s
                col[k, 8] = f * (x0 - tm * nv0) - y0
                col[k, 9] = f * (x1 - tm * nv1) - y1
                col[k, 10] = f * (x2 - tm * nv2) - y2
            else:  # dd = -P (node i-1) or S (node i+1): dnrm = (n x dd - g s nrm t.dd) / s
                sign = -1.0 if r == 0 else 1.0
                p0, p1, p2 = _column(J, row, e, height)
                lead = sign if r == 0 else 0.0  # da . t
                trail = sign if r == 2 else 0.0  # db . t
                pt = _dot_column(J, row, e, t0, t1, t2, height)
                dlm = sign * _dot_column(J, row, e, ta0, ta1, ta2, height) + lead * pt
                dlp = sign * _dot_column(J, row, e, tb0, tb1, tb2, height) + trail * pt
                x0, x1, x2 = _cross(n0, n1, n2, p0, p1, p2)
                f = sign * inv_s
                col[k, 8] = f * (x0 - gs * pt * nv0)
                col[k, 9] = f * (x1 - gs * pt * nv1)
                col[k, 10] = f * (x2 - gs * pt * nv2)
            col[k, 6] = xm * dlm + ym * dlp
            col[k, 7] = xp * dlp + yp * dlm
            col[k, 11] = _dot_column(J, row, e, nv0, nv1, nv2, height)
    for h in range(6):  # the columns' changes as scalars: the stores below cannot move them
        dcm, dcp = col[h, 6], col[h, 7]
        d8, d9, d10 = col[h, 8], col[h, 9], col[h, 10]
        s, f = h // 2, h % 2
        for r in range(3):
            dkappa = -dcm if r == 0 else (dcm + dcp if r == 1 else -dcp)
            kappa = -cm if r == 0 else (cm + cp if r == 1 else -cp)
            for e in range(2):
                dnrm = _dot_column(J, i - 1 + r, e, d8, d9, d10, height)
                ext[r, s, e, f] -= c * (col[2 * r + e, 11] * dkappa + kappa * dnrm)
