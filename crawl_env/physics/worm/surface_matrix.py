"""The Newton matrix of the worm's stage residual on a surface (see ``worm.surface``), in
compact band storage, exact.

``R_i = K_i(q)(q_i - b_i) - c Q_i(q)`` with ``Q_i = J_i^T F_i - dn_i^T g_i``. Its Jacobian:

* friction: ``K_i`` itself, and ``K_i``'s dependence on ``q_i`` (the field ``m``, the metric
  ``G = J^T J``, ``tau = J^T t``) and on the neighbours (through the chord ``t_i``);
* the 3-D forces: ``J_r^T (dF_r/dX_s) J_s`` for the springs and joints, ``J_r^T (dF_r/dn_i)
  dn_i`` for a joint's reference normal, and ``H_r . F_r`` (the chart's curvature);
* the normal gradient: ``-dn_i^T (dg_i/dX_s) J_s``, ``-dn_i^T (dg_i/dn_i) dn_i`` and
  ``-ddn_i . g_i``.

A joint ``i`` writes the derivatives of its forces on nodes ``i-1, i, i+1`` with respect to
``a = X_i - X_{i-1}``, ``b = X_{i+1} - X_i`` and ``n_i`` (``_joint_derivatives``: the bending
energy's Hessian and the moment forces' Jacobian, all ``3 x 3``), which ``_scatter_joint``
maps to the chart.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from crawl_env.physics.substrate import (
    CYLINDER,
    PLANE,
    SPHERE,
    _height_normal,
    normal_at,
    unpack,
)
from crawl_env.physics.worm.forces import LEVER_MIN, _add_block, _lever
from crawl_env.physics.worm.surface import (
    CHORD_,
    DDN_,
    DN_,
    F_,
    GN_,
    H_,
    J_,
    JOINT_,
    LEFT_,
    M_,
    MAT_,
    N_,
    SEG_,
    T_,
    VEC_,
    X_,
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
    D, L, vec, mat = gw[JOINT_], gw[LEFT_], gw[VEC_], gw[MAT_]
    l_min = LEVER_MIN * l0
    for i in range(1, n_nodes - 1):
        _bending_hessian3(seg, nrm, i, k_b, D, vec)
        if moments[i] != 0.0:
            _moment_jacobian3(seg, chord, nrm, i, moments[i], l_min, D, vec, mat)
        _scatter_joint(J, dn, i, -c, D, L, height, ab)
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
    field's from the third derivatives it kept)."""
    _, _, _, sk, sp, st = unpack(ground)
    if sk == CYLINDER or sk == SPHERE:
        round_normal_second(sp, sk == CYLINDER, H, ddn)
        return
    for i in range(q.shape[0]):
        if sk == PLANE:
            normal_at(sk, sp, st, q[i, 0], q[i, 1], X[i], J[i], H[i], 2, nrm[i], dn[i], ddn[i])
        else:
            t = (third[i, 0], third[i, 1], third[i, 2], third[i, 3])
            _height_normal(J[i], H[i], t, 2, nrm[i], dn[i], ddn[i])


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
    ld = np.empty((2, 3))
    for i in range(n_nodes):
        w, m = weights[i], fric[i, 0]
        wm = w * m
        u0, u1 = disp[i, 0], disp[i, 1]
        t0, t1, t2 = chord[i, 0], chord[i, 1], chord[i, 2]
        V0 = J[i, 0, 0] * u0 + J[i, 0, 1] * u1
        V1 = J[i, 1, 0] * u0 + J[i, 1, 1] * u1
        V2 = J[i, 2, 0] * u0 + J[i, 2, 1] * u1
        tau0 = _dot_column(J, i, 0, t0, t1, t2, height)
        tau1 = _dot_column(J, i, 1, t0, t1, t2, height)
        tu = t0 * V0 + t1 * V1 + t2 * V2
        for b in range(2):
            # K u / m times grad m, K itself, and the metric's change mu_n (H_g^T V + J^T H_g u)
            tau_b = tau0 if b == 0 else tau1
            ku = w * (mu_n * _dot_column(J, i, b, V0, V1, V2, height) - dmu * tau_b * tu)
            for g in range(2):
                tau_g = tau0 if g == 0 else tau1
                change = 0.0
                for a in range(3):
                    hu = H[i, a, 0, g] * u0 + H[i, a, 1, g] * u1
                    change += J[i, a, b] * (J[i, a, g] + hu)
                change += H[i, 0, b, g] * V0 + H[i, 1, b, g] * V1 + H[i, 2, b, g] * V2
                blk[b, g] = ku * fric[i, 1 + g] + wm * (mu_n * change - dmu * tau_b * tau_g)
        if dmu != 0.0:
            # tau = J^T t moves with J (H_g^T t) and with t: J^T dt = Ld (dd - d.n dn) with
            # Ld = (J^T - g s tau t^T) / s (as J^T n = 0), the chord d = X_hi - X_lo
            s, gs, along = chord[i, 3], chord[i, 4] * chord[i, 3], chord[i, 5]
            for b in range(2):
                tau_b = tau0 if b == 0 else tau1
                coef[b, 0] = -dmu * wm * ((tu if b == 0 else 0.0) + tau_b * u0)
                coef[b, 1] = -dmu * wm * ((tu if b == 1 else 0.0) + tau_b * u1)
            for a in range(3):
                ld[0, a] = (J[i, a, 0] - gs * tau0 * chord[i, a]) / s
                ld[1, a] = (J[i, a, 1] - gs * tau1 * chord[i, a]) / s
            for b in range(2):
                for g in range(2):
                    ht0 = H[i, 0, 0, g] * t0 + H[i, 1, 0, g] * t1 + H[i, 2, 0, g] * t2
                    ht1 = H[i, 0, 1, g] * t0 + H[i, 1, 1, g] * t1 + H[i, 2, 1, g] * t2
                    via_n = 0.0
                    for a in range(3):
                        via_n += (coef[b, 0] * ld[0, a] + coef[b, 1] * ld[1, a]) * dn[i, a, g]
                    blk[b, g] += coef[b, 0] * ht0 + coef[b, 1] * ht1 - along * via_n
            lo = 0 if i == 0 else i - 1
            hi = n_nodes - 1 if i == n_nodes - 1 else i + 1
            for col, sign in ((hi, 1.0), (lo, -1.0)):  # coef Ld J_hi, -coef Ld J_lo
                c00, c01, c10, c11 = 0.0, 0.0, 0.0, 0.0
                for a in range(3):
                    r0 = coef[0, 0] * ld[0, a] + coef[0, 1] * ld[1, a]
                    r1 = coef[1, 0] * ld[0, a] + coef[1, 1] * ld[1, a]
                    c00 += r0 * J[col, a, 0]
                    c01 += r0 * J[col, a, 1]
                    c10 += r1 * J[col, a, 0]
                    c11 += r1 * J[col, a, 1]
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
def _skew(v, row, col):
    """``[v]x[row, col]``: the matrix of ``x -> v x x``."""
    if row == col:
        return 0.0
    if row == 0:
        return -v[2] if col == 1 else v[1]
    if row == 1:
        return v[2] if col == 0 else -v[0]
    return -v[1] if col == 0 else v[0]


@njit(cache=True, inline="always")
def _bending_hessian3(seg, nrm, i, k_b, D, vec):
    """Set ``D[0, r], D[1, r], D[2, r]`` to the derivatives of joint ``i``'s bending forces on
    node ``i-1+r`` with respect to ``a``, ``b`` and ``n``, and ``D[3, 0..2]`` to those of its
    normal gradient ``g = dPhi/dn``. With ``f = c^2/(p q)``, ``c = n . (a x b)``, ``u = b x n``,
    ``w = n x a``, ``z = a x b`` and ``g2 = 2 k_b / (p q)`` (the flat formulas, ``R`` becoming
    ``-[n]x``)::

        H_aa = g2 [u u^T - ka (u a^T + a u^T) + (ka^2 - la ta) a a^T - la sa I]
        H_ab = g2 [u (w - kb b)^T + a (ka kb / 2 b - ka w)^T - c [n]x]
        H_an = g2 [(u - ka a) z^T + c [b]x],   H_bn = g2 [(w - kb b) z^T - c [a]x]
        H_nn = g2 z z^T

    with ``ka = 2 c sa / p``, ``la = c^2 / p`` (likewise ``kb, lb`` for ``b``)."""
    a, b, n = seg[i - 1], seg[i], nrm[i]
    u, w, z = vec[0], vec[1], vec[2]
    _cross_into(b, n, u)
    _cross_into(n, a, w)
    _cross_into(a, b, z)
    c = n[0] * z[0] + n[1] * z[1] + n[2] * z[2]
    inv_p, inv_q = a[6], b[6]
    sa, sb = a[3] * a[4], b[3] * b[4]
    g2 = 2.0 * k_b * inv_p * inv_q
    ka, kb = 2.0 * c * sa * inv_p, 2.0 * c * sb * inv_q
    la, lb = c * c * inv_p, c * c * inv_q
    al, be = ka * ka - la * a[5], kb * kb - lb * b[5]
    nab = 0.5 * ka * kb
    hab = vec[4:7]  # H_ab, read transposed for H_ba
    for k in range(3):
        for m in range(3):
            hab[k, m] = g2 * (u[k] * (w[m] - kb * b[m]) + a[k] * (nab * b[m] - ka * w[m])
                              - c * _skew(n, k, m))  # fmt: skip
    for k in range(3):
        for m in range(3):
            eye = 1.0 if k == m else 0.0
            haa = g2 * (u[k] * u[m] - ka * (u[k] * a[m] + a[k] * u[m]) + al * a[k] * a[m]
                        - la * sa * eye)  # fmt: skip
            hbb = g2 * (w[k] * w[m] - kb * (w[k] * b[m] + b[k] * w[m]) + be * b[k] * b[m]
                        - lb * sb * eye)  # fmt: skip
            han = g2 * ((u[k] - ka * a[k]) * z[m] + c * _skew(b, k, m))
            hbn = g2 * ((w[k] - kb * b[k]) * z[m] - c * _skew(a, k, m))
            hkm, hmk = hab[k, m], hab[m, k]
            D[0, 0, k, m], D[1, 0, k, m], D[2, 0, k, m] = haa, hkm, han
            D[0, 1, k, m], D[1, 1, k, m], D[2, 1, k, m] = hmk - haa, hbb - hkm, hbn - han
            D[0, 2, k, m], D[1, 2, k, m], D[2, 2, k, m] = -hmk, -hbb, -hbn
            # the normal gradient g = cg z: dg/da = H_na = H_an^T, dg/db = H_bn^T, dg/dn
            D[3, 0, m, k] = han
            D[3, 1, m, k] = hbn
            D[3, 2, k, m] = g2 * z[k] * z[m]


@njit(cache=True, inline="always")
def _cross_into(a, b, out):
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


@njit(cache=True, inline="always")
def _moment_jacobian3(seg, chord, nrm, i, m, l_min, D, vec, mat):
    """Add the derivatives of joint ``i``'s moment forces (``-cm nrm`` at ``i-1``, ``-cp nrm``
    at ``i+1``, ``(cm + cp) nrm`` at ``i``) with respect to ``a, b, n`` into ``D[0..2]``.

    ``t = e / s``, ``e = P d`` (``d = a + b``, ``P = I - n n^T``) and ``nrm = n x t``:
    ``dt/dd = Td = (I - g s t t^T - n n^T) / s``, ``dt/dn = Tn = -(d.n (I - g s t t^T) + n
    d^T) / s``; so ``dnrm/dd = [n]x Td = ([n]x - g s nrm t^T) / s =: Nd`` and ``dnrm/dn =
    [n]x Tn - [t]x = -d.n Nd - [t]x``; ``dl-/da = t + Td a``, ``dl-/db = Td a``, ``dl-/dn =
    Tn^T a = -(d.n (a - g s l- t) + (n.a) d) / s``, and likewise ``l+`` with ``b``.
    """
    a, b, n, t = seg[i - 1], seg[i], nrm[i], chord[i]
    s, gs, along = chord[i, 3], chord[i, 4] * chord[i, 3], chord[i, 5]
    nv = vec[3]
    _cross_into(n, t, nv)
    lm = a[0] * t[0] + a[1] * t[1] + a[2] * t[2]
    lp = b[0] * t[0] + b[1] * t[1] + b[2] * t[2]
    na = a[0] * n[0] + a[1] * n[1] + a[2] * n[2]
    nb = b[0] * n[0] + b[1] * n[1] + b[2] * n[2]
    psi_m, dpsi_m, phi_m, dphi_m = _lever(lm, l_min)
    psi_p, dpsi_p, phi_p, dphi_p = _lever(lp, l_min)
    half = 0.5 * m
    cm = -half * psi_m * phi_p
    cp = -half * psi_p * phi_m
    nd, nn = mat[0], mat[1]  # d nrm / dd and d nrm / dn
    grad = mat[2:5]  # dl-/dv in row 0, dl+/dv in row 1, v = a, b, n
    for q in range(3):
        for k in range(3):
            nd[k, q] = (_skew(n, k, q) - gs * nv[k] * t[q]) / s
            nn[k, q] = -along * nd[k, q] - _skew(t, k, q)
        ta = (a[q] - gs * lm * t[q] - na * n[q]) / s
        tb = (b[q] - gs * lp * t[q] - nb * n[q]) / s
        grad[0, 0, q], grad[0, 1, q] = t[q] + ta, tb
        grad[1, 0, q], grad[1, 1, q] = ta, t[q] + tb
        grad[2, 0, q] = -(along * (a[q] - gs * lm * t[q]) + na * chord[i, 6 + q]) / s
        grad[2, 1, q] = -(along * (b[q] - gs * lp * t[q]) + nb * chord[i, 6 + q]) / s
    for v in range(3):
        dnv = nn if v == 2 else nd
        for q in range(3):
            dcm = -half * (dpsi_m * phi_p * grad[v, 0, q] + psi_m * dphi_p * grad[v, 1, q])
            dcp = -half * (dpsi_p * phi_m * grad[v, 1, q] + psi_p * dphi_m * grad[v, 0, q])
            for k in range(3):
                f0 = -(nv[k] * dcm + cm * dnv[k, q])
                f2 = -(nv[k] * dcp + cp * dnv[k, q])
                D[v, 0, k, q] += f0
                D[v, 2, k, q] += f2
                D[v, 1, k, q] -= f0 + f2


@njit(cache=True, inline="always")
def _scatter_joint(J, dn, i, scale, D, L, height, ab):
    """Add ``scale *`` the chart Jacobian of joint ``i``'s generalised forces on nodes
    ``i-1, i, i+1`` to ``ab``: row ``r`` gets ``L_v = J_r^T D[v, r]`` (and, at ``r = i``,
    ``- dn_i^T D[3, v]``: the normal gradient's share), then block ``(r, i-1)`` is ``-L_a
    J_{i-1}``, ``(r, i)`` is ``(L_a - L_b) J_i + L_n dn_i`` and ``(r, i+1)`` is ``L_b
    J_{i+1}`` (``height``: ``J = [I; grad h]``, see ``_dot_column``)."""
    for r in range(3):
        row = i - 1 + r
        for v in range(3):
            for e in range(2):
                for q in range(3):
                    L[v, e, q] = _dot_column(J, row, e, D[v, r, 0, q], D[v, r, 1, q],
                                             D[v, r, 2, q], height)  # fmt: skip
        if r == 1:
            for v in range(3):
                for e in range(2):
                    for q in range(3):
                        L[v, e, q] -= (dn[i, 0, e] * D[3, v, 0, q] + dn[i, 1, e] * D[3, v, 1, q]
                                       + dn[i, 2, e] * D[3, v, 2, q])  # fmt: skip
        for col, v, sign in ((i - 1, 0, -scale), (i + 1, 1, scale)):
            b00 = _dot_column(J, col, 0, L[v, 0, 0], L[v, 0, 1], L[v, 0, 2], height)
            b01 = _dot_column(J, col, 1, L[v, 0, 0], L[v, 0, 1], L[v, 0, 2], height)
            b10 = _dot_column(J, col, 0, L[v, 1, 0], L[v, 1, 1], L[v, 1, 2], height)
            b11 = _dot_column(J, col, 1, L[v, 1, 0], L[v, 1, 1], L[v, 1, 2], height)
            _add_block(ab, row, col, sign, b00, b01, b10, b11)
        l00, l01, l02 = L[0, 0, 0] - L[1, 0, 0], L[0, 0, 1] - L[1, 0, 1], L[0, 0, 2] - L[1, 0, 2]
        l10, l11, l12 = L[0, 1, 0] - L[1, 1, 0], L[0, 1, 1] - L[1, 1, 1], L[0, 1, 2] - L[1, 1, 2]
        b00 = _dot_column(J, i, 0, l00, l01, l02, height)
        b01 = _dot_column(J, i, 1, l00, l01, l02, height)
        b10 = _dot_column(J, i, 0, l10, l11, l12, height)
        b11 = _dot_column(J, i, 1, l10, l11, l12, height)
        for k in range(3):
            b00 += L[2, 0, k] * dn[i, k, 0]
            b01 += L[2, 0, k] * dn[i, k, 1]
            b10 += L[2, 1, k] * dn[i, k, 0]
            b11 += L[2, 1, k] * dn[i, k, 1]
        _add_block(ab, row, i, scale, b00, b01, b10, b11)
