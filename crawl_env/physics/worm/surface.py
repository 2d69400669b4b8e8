"""The worm on a surface: its forces in 3-D, friction in the tangent plane, the stage
residual and its Newton matrix in the surface's chart (numba kernels, one worm).

The state is the chart coordinates ``q: (n_nodes, 2)`` of the nodes; node ``i`` is at
``X_i = X(q_i)`` with ``J_i = dX/dq`` and the unit normal ``n_i`` (``substrate.surface_at``,
``substrate.normal_at``). The model, which is the flat one on the plane:

* **Stretching** uses the 3-D chords ``d_j = X_{j+1} - X_j`` (blended lengths as on the plane).
* **Bending is measured within the tangent plane**: ``sin(theta_i) = n_i . (a x b) / (s_a
  s_b)``, ``a = X_i - X_{i-1}``, ``b = X_{i+1} - X_i``, the turn of the chain about the
  surface normal at the joint (the chords' 3-D lengths normalise it). A discrete geodesic
  (``a``, ``b`` and ``n_i`` coplanar) is stress-free: the reset (``placement``).
* **Moments** are the paper's three forces with the normal at the joint as the reference
  normal: with ``t_i`` the chord ``x_{i+1} - x_{i-1}`` projected onto the tangent plane at
  ``X_i`` (unit, blended as on the plane) and ``nrm = n_i x t_i``, ``f- = -M/(2 l-) nrm`` at
  ``i-1``, ``f+ = -M/(2 l+) nrm`` at ``i+1``, ``-(f- + f+)`` at ``i``, ``l-, l+`` the chords'
  components along ``t_i``. They sum to zero; their torque is not zero on a curved surface:
  it is ``(M/2)(a.n_i / l- - b.n_i / l+) t_i`` (for long lever arms), a twist about the body
  axis of ``(M/2) kappa_n l0`` to leading order, ``kappa_n`` the surface's normal curvature
  along the body (the joint sits above its chord by ``kappa_n l0^2 / 2``).
  (No three forces normal to the chord in the tangent plane can avoid it: the joint sits
  off the chord along the normal.)
* **Friction** acts in the tangent plane: ``-w_i m(q_i) (mu_t t_i t_i^T + mu_n (P_i - t_i
  t_i^T)) V_i``, ``V_i = J_i dq_i/dt``, ``P_i`` the tangent projector; in the chart it is
  ``-K_i dq_i/dt``, ``K_i = w_i m_i (mu_n G_i - (mu_n - mu_t) tau_i tau_i^T)``, ``G_i = J_i^T
  J_i`` the metric, ``tau_i = J_i^T t_i``. The normal reaction holds the body on the surface.

The generalised internal force is ``Q_i = J_i^T F_i - dn_i^T g_i``: the 3-D forces ``F``
(springs, bending at fixed normals, moments) projected onto the chart, and the bending
energy's dependence on the normal, ``g_i = dPhi/dn_i``. Each stage of the step solves
``K(X)(X - b) = c Q(X)`` (see ``step``); its Newton matrix is exact: with ``H`` and ``ddn``
(the chart's and the normal's second derivatives) it is the Jacobian of the residual, which
the adjoint needs.

Where a translation of ``q`` is a symmetry of the surface with ``G e = e`` (ridges along
``y``: ``e = e_y``; the cylinder's axis), ``e . sum_i Q_i`` is the net 3-D force along it and
vanishes, and so do the column sums of the Newton matrix along it: ``sum_i w_i e . q_i`` is
kept to round-off under isotropic, uniform friction, as on the plane.
"""

from __future__ import annotations

import numpy as np
from numba import njit, types
from numba.extending import overload

from crawl_env.physics.kernels import max_abs
from crawl_env.physics.substrate import (
    CYLINDER,
    PLANE,
    SPHERE,
    TERRAIN,
    UNIFORM,
    _height,
    _height_normal,
    _round_chart,
    friction_many,
    normal_at,
    sum_of_modes_many,
    surface_at,
    unpack,
)
from crawl_env.physics.worm.forces import (
    CHORD_MIN,
    LEVER_MIN,
    SEGMENT_MIN,
    _lever,
    blended_length,
)

SEG3_COLS = 7  # a segment: dx, dy, dz, s (blended length), g (ds/dd = g d), tau, 1/s^2
CHORD3_COLS = 9  # a node: t (3, unit, tangent), s and g of the projected chord, d.n, d (3)
# the per-worm scratch of ``surface_scratch``, by position in its tuple
X_, J_, H_, N_, DN_, DDN_, M_, SEG_, CHORD_, F_, GN_ = range(11)
COL_, EXT_, W_, T_, MODES_, LAST_ = range(11, 17)
# floats per node of X, J, H, n, dn, ddn, the field, the chord, F, g, the weights, a height's
# third derivatives, a sum of modes, the point measured; a segment's
NODE_FLOATS = 3 + 6 + 12 + 3 + 6 + 12 + 3 + CHORD3_COLS + 3 + 3 + 1 + 4 + 10 + 2
SEG_FLOATS = SEG3_COLS
FIXED_FLOATS = 6 * 12 + 36  # the Newton matrix's joint scratch


@njit(cache=True)
def surface_scratch(n_nodes):
    """Everything a surface step measures, as the arrays that the constants above index
    (``X, J, H``, the normal and its two derivatives, the field's ``(m, dm/dx, dm/dy)``, the
    segments and chords, the 3-D forces ``F``, the normal gradient ``g``, the Newton
    matrix's joint scratch (``surface_matrix._joint_blocks``: per chart column, per pair of
    columns), the nodes' weights times the field (``ground.FIELD``), a height field's third
    derivatives, the sums of modes of a texture or a terrain at every node, and the point
    ``q`` all that was measured at, for the solver, NaN until then): views of one buffer,
    made once per control interval. ``n_nodes = 0`` gives empty ones (flat, uniform
    ground)."""
    n = n_nodes
    gw = np.empty(NODE_FLOATS * n + SEG_FLOATS * max(n - 1, 0) + FIXED_FLOATS)
    o = 0
    X = gw[o : o + 3 * n].reshape((n, 3))
    o += 3 * n
    J = gw[o : o + 6 * n].reshape((n, 3, 2))
    o += 6 * n
    H = gw[o : o + 12 * n].reshape((n, 3, 2, 2))
    o += 12 * n
    nrm = gw[o : o + 3 * n].reshape((n, 3))
    o += 3 * n
    dn = gw[o : o + 6 * n].reshape((n, 3, 2))
    o += 6 * n
    ddn = gw[o : o + 12 * n].reshape((n, 3, 2, 2))
    o += 12 * n
    fric = gw[o : o + 3 * n].reshape((n, 3))
    o += 3 * n
    ns = max(n - 1, 0)
    seg = gw[o : o + SEG3_COLS * ns].reshape((ns, SEG3_COLS))
    o += SEG3_COLS * ns
    chord = gw[o : o + CHORD3_COLS * n].reshape((n, CHORD3_COLS))
    o += CHORD3_COLS * n
    F = gw[o : o + 3 * n].reshape((n, 3))
    o += 3 * n
    gn = gw[o : o + 3 * n].reshape((n, 3))
    o += 3 * n
    col = gw[o : o + 72].reshape((6, 12))
    ext = gw[o + 72 : o + 108].reshape((3, 3, 2, 2))
    weights = gw[o + 108 : o + 108 + n]
    o += 108 + n
    third = gw[o : o + 4 * n].reshape((n, 4))
    o += 4 * n
    modes = gw[o : o + 10 * n].reshape((10, n))
    o += 10 * n
    last = gw[o : o + 2 * n].reshape((n, 2))
    last[:] = np.nan  # no point measured yet
    return X, J, H, nrm, dn, ddn, fric, seg, chord, F, gn, col, ext, weights, third, modes, last


def ground_scratch(ground, n_nodes):
    """The solver's surface scratch for ``ground`` (a ``Substrate.kernel_array()``):
    ``surface_scratch(n_nodes)``, or on flat, uniform ground (``ground`` None) an empty
    array, so that the flat kernels pass no tuple of views around. For numba kernels only
    (chosen by ``ground``'s type as they compile)."""
    raise NotImplementedError("ground_scratch is for numba kernels")


@overload(ground_scratch, jit_options={"cache": True})
def _ground_scratch(ground, n_nodes):
    if isinstance(ground, types.NoneType):
        return lambda ground, n_nodes: np.empty(0)
    return lambda ground, n_nodes: surface_scratch(n_nodes)


@njit(cache=True)
def node_frames(q, ground, gw, order):
    """The chart and its normal at every node of ``q: (n_nodes, 2)`` into ``gw`` (``order =
    2``: with the normal's second derivatives); a height field's without the generic
    kernels' array writes (the solver's hottest loop), its third derivatives kept for the
    normal's second ones (``surface_matrix``)."""
    _, _, _, sk, sp, st = unpack(ground)
    X, J, H, nrm, dn, ddn = gw[X_], gw[J_], gw[H_], gw[N_], gw[DN_], gw[DDN_]
    third = gw[T_]
    if sk == CYLINDER or sk == SPHERE:
        for i in range(q.shape[0]):
            _round_chart(sk, sp, q[i, 0], q[i, 1], X[i], J[i], H[i])
            _round_normal(sp, sk == CYLINDER, X[i], J[i], nrm[i], dn[i])
        if order >= 2:
            round_normal_second(sp, sk == CYLINDER, H, ddn)
        return
    if sk == PLANE:
        for i in range(q.shape[0]):
            qx, qy = q[i, 0], q[i, 1]
            surface_at(sk, sp, st, qx, qy, X[i], J[i], H[i])
            normal_at(sk, sp, st, qx, qy, X[i], J[i], H[i], order, nrm[i], dn[i], ddn[i])
        return
    modes = gw[MODES_]
    if sk == TERRAIN:
        sum_of_modes_many(st, q, modes, 3)
    for i in range(q.shape[0]):
        qx, qy = q[i, 0], q[i, 1]
        if sk == TERRAIN:
            h, hx, hy, hxx, hxy, hyy = modes[0, i], modes[1, i], modes[2, i], modes[3, i], \
                modes[4, i], modes[5, i]  # fmt: skip
            hxxx, hxxy, hxyy, hyyy = modes[6, i], modes[7, i], modes[8, i], modes[9, i]
        else:
            h, hx, hy, hxx, hxy, hyy, hxxx, hxxy, hxyy, hyyy = _height(sk, sp, st, qx, qy)
        X[i, 0], X[i, 1], X[i, 2] = qx, qy, h
        J[i, 0, 0], J[i, 0, 1], J[i, 1, 0], J[i, 1, 1], J[i, 2, 0], J[i, 2, 1] = (
            1.0, 0.0, 0.0, 1.0, hx, hy,
        )  # fmt: skip
        for b in range(2):
            for g in range(2):
                H[i, 0, b, g] = 0.0
                H[i, 1, b, g] = 0.0
        H[i, 2, 0, 0], H[i, 2, 0, 1], H[i, 2, 1, 0], H[i, 2, 1, 1] = hxx, hxy, hxy, hyy
        third[i, 0], third[i, 1], third[i, 2], third[i, 3] = hxxx, hxxy, hxyy, hyyy
        _height_normal(J[i], H[i], (hxxx, hxxy, hxyy, hyyy), order, nrm[i], dn[i], ddn[i])


@njit(cache=True, inline="always")
def _round_normal(params, cylinder, X, J, n, dn):
    """``normal_at``'s ``n`` and ``dn`` on the cylinder (``cylinder``) or the sphere: ``n = (X
    - C) / R``, ``C`` the centre (the nearest point of the axis), ``dn = dX_perp / R``."""
    inv_r = 1.0 / params[0]
    ex, ey = (params[1], params[2]) if cylinder else (0.0, 0.0)
    along = ex * X[0] + ey * X[1]
    n[0], n[1], n[2] = (X[0] - along * ex) * inv_r, (X[1] - along * ey) * inv_r, X[2] * inv_r + 1.0
    for b in range(2):
        jb = ex * J[0, b] + ey * J[1, b]
        dn[0, b], dn[1, b] = (J[0, b] - jb * ex) * inv_r, (J[1, b] - jb * ey) * inv_r
        dn[2, b] = J[2, b] * inv_r


@njit(cache=True)
def round_normal_second(params, cylinder, H, ddn):
    """``ddn = d^2 n/dq^2 = H_perp / R`` at every node on the cylinder or the sphere."""
    inv_r = 1.0 / params[0]
    ex, ey = (params[1], params[2]) if cylinder else (0.0, 0.0)
    for i in range(H.shape[0]):
        for b in range(2):
            for g in range(2):
                hb = ex * H[i, 0, b, g] + ey * H[i, 1, b, g]
                ddn[i, 0, b, g] = (H[i, 0, b, g] - hb * ex) * inv_r
                ddn[i, 1, b, g] = (H[i, 1, b, g] - hb * ey) * inv_r
                ddn[i, 2, b, g] = H[i, 2, b, g] * inv_r


@njit(cache=True)
def measure_surface(q, l0, ground, gw):
    """The chart and normal at every node, the friction field, the 3-D segments and the
    tangent-plane chords of ``q: (n_nodes, 2)`` into ``gw``."""
    fk, fp, ft, _, _, _ = unpack(ground)
    n_nodes = q.shape[0]
    X, nrm, fric, seg, chord = gw[X_], gw[N_], gw[M_], gw[SEG_], gw[CHORD_]
    node_frames(q, ground, gw, 1)
    if fk == UNIFORM:
        for i in range(n_nodes):
            fric[i, 0], fric[i, 1], fric[i, 2] = 1.0, 0.0, 0.0
    else:
        friction_many(fk, fp, ft, q, fric, gw[MODES_])
    seg_min = SEGMENT_MIN * l0
    for j in range(n_nodes - 1):
        sq = 0.0
        for a in range(3):
            seg[j, a] = X[j + 1, a] - X[j, a]
            sq += seg[j, a] * seg[j, a]
        s, g, tau = blended_length(sq, seg_min)
        seg[j, 3], seg[j, 4], seg[j, 5], seg[j, 6] = s, g, tau, 1.0 / (s * s)
    d_min = CHORD_MIN * l0
    for i in range(n_nodes):
        lo = 0 if i == 0 else i - 1
        hi = n_nodes - 2 if i == n_nodes - 1 else i
        along = 0.0
        for a in range(3):
            chord[i, 6 + a] = seg[lo, a] + (seg[hi, a] if hi != lo else 0.0)
            along += chord[i, 6 + a] * nrm[i, a]
        sq = 0.0
        for a in range(3):
            e = chord[i, 6 + a] - along * nrm[i, a]
            chord[i, a] = e
            sq += e * e
        s, g, _ = blended_length(sq, d_min)
        for a in range(3):
            chord[i, a] /= s
        chord[i, 3], chord[i, 4], chord[i, 5] = s, g, along


@njit(cache=True, inline="always")
def _cross(a0, a1, a2, b0, b1, b2):
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@njit(cache=True)
def surface_forces(seg, chord, nrm, moments, l0, k_s, k_b, F, gn):
    """The 3-D internal forces ``F: (n_nodes, 3)`` (springs, bending at fixed normals,
    moments) and the bending energy's normal gradient ``gn: (n_nodes, 3)``, both set."""
    n_nodes = F.shape[0]
    F[:] = 0.0
    gn[:] = 0.0
    for j in range(n_nodes - 1):
        f = 2.0 * k_s * (seg[j, 3] - l0) * seg[j, 4]
        for a in range(3):
            F[j, a] += f * seg[j, a]
            F[j + 1, a] -= f * seg[j, a]
    l_min = LEVER_MIN * l0
    for i in range(1, n_nodes - 1):
        a, b, n = seg[i - 1], seg[i], nrm[i]
        u = _cross(b[0], b[1], b[2], n[0], n[1], n[2])
        w = _cross(n[0], n[1], n[2], a[0], a[1], a[2])
        z = _cross(a[0], a[1], a[2], b[0], b[1], b[2])
        c = n[0] * z[0] + n[1] * z[1] + n[2] * z[2]
        ca = c * a[3] * a[4] * a[6]
        cb = c * b[3] * b[4] * b[6]
        cg = 2.0 * k_b * c * a[6] * b[6]
        for k in range(3):
            fa = cg * (u[k] - ca * a[k])
            fb = cg * (w[k] - cb * b[k])
            F[i - 1, k] += fa
            F[i, k] += fb - fa
            F[i + 1, k] -= fb
            gn[i, k] += cg * z[k]
        m = moments[i]
        if m == 0.0:
            continue
        t = chord[i]
        nv = _cross(n[0], n[1], n[2], t[0], t[1], t[2])
        psi_m, _, phi_m, _ = _lever(a[0] * t[0] + a[1] * t[1] + a[2] * t[2], l_min)
        psi_p, _, phi_p, _ = _lever(b[0] * t[0] + b[1] * t[1] + b[2] * t[2], l_min)
        cm = -0.5 * m * psi_m * phi_p
        cp = -0.5 * m * psi_p * phi_m
        for k in range(3):
            F[i - 1, k] -= cm * nv[k]
            F[i + 1, k] -= cp * nv[k]
            F[i, k] += (cm + cp) * nv[k]


@njit(cache=True)
def add_surface_friction(J, chord, fric, weights, mu_t, mu_n, v, out):
    """Add ``K_i v_i`` to ``out: (n_nodes, 2)``, ``K_i = w_i m_i (mu_n J^T J - (mu_n - mu_t)
    tau tau^T)``, ``tau = J_i^T t_i``, for chart vectors ``v: (n_nodes, 2)``."""
    dmu = mu_n - mu_t
    for i in range(out.shape[0]):
        wm = weights[i] * fric[i, 0]
        V0 = J[i, 0, 0] * v[i, 0] + J[i, 0, 1] * v[i, 1]
        V1 = J[i, 1, 0] * v[i, 0] + J[i, 1, 1] * v[i, 1]
        V2 = J[i, 2, 0] * v[i, 0] + J[i, 2, 1] * v[i, 1]
        tv = dmu * (chord[i, 0] * V0 + chord[i, 1] * V1 + chord[i, 2] * V2)
        for b in range(2):
            jv = J[i, 0, b] * V0 + J[i, 1, b] * V1 + J[i, 2, b] * V2
            tau = J[i, 0, b] * chord[i, 0] + J[i, 1, b] * chord[i, 1] + J[i, 2, b] * chord[i, 2]
            out[i, b] += wm * (mu_n * jv - tau * tv)


@njit(cache=True)
def surface_residual(q, base, moments, weights, c, l0, k_s, k_b, mu_t, mu_n, ground, res, disp,
                     gw):  # fmt: skip
    """Measure ``q`` into ``gw`` and set ``res = K(q)(q - base) - c Q(q)``, ``disp = q -
    base``; returns ``max |res|``."""
    measure_surface(q, l0, ground, gw)
    surface_forces(gw[SEG_], gw[CHORD_], gw[N_], moments, l0, k_s, k_b, gw[F_], gw[GN_])
    return measured_residual(q, base, weights, c, mu_t, mu_n, res, disp, gw)


@njit(cache=True)
def measured_residual(q, base, weights, c, mu_t, mu_n, res, disp, gw):
    """``surface_residual`` at the ``q`` it measured last into ``gw``, from what it measured
    there (the frames, chords, field and internal forces depend on ``q`` and the moments
    only): the same values, without measuring ``q`` again."""
    J, dn, F, gn = gw[J_], gw[DN_], gw[F_], gw[GN_]
    for i in range(q.shape[0]):
        for b in range(2):
            disp[i, b] = q[i, b] - base[i, b]
            generalised = 0.0
            for a in range(3):
                generalised += J[i, a, b] * F[i, a] - dn[i, a, b] * gn[i, a]
            res[i, b] = -c * generalised
    add_surface_friction(J, gw[CHORD_], gw[M_], weights, mu_t, mu_n, disp, res)
    return max_abs(res.ravel())


@njit(cache=True)
def surface_moment_vjp(J, seg, chord, nrm, l0, v, out):
    """``out[i] = (dQ/dM_i) . v`` for every interior node ``i`` (``Q`` is linear in the
    moments), ``v: (n_nodes, 2)`` a chart vector field; ``out: (n_nodes,)``, ends zero."""
    n_nodes = v.shape[0]
    l_min = LEVER_MIN * l0
    out[0] = 0.0
    out[n_nodes - 1] = 0.0
    for i in range(1, n_nodes - 1):
        a, b, n, t = seg[i - 1], seg[i], nrm[i], chord[i]
        nv = _cross(n[0], n[1], n[2], t[0], t[1], t[2])
        psi_m, _, phi_m, _ = _lever(a[0] * t[0] + a[1] * t[1] + a[2] * t[2], l_min)
        psi_p, _, phi_p, _ = _lever(b[0] * t[0] + b[1] * t[1] + b[2] * t[2], l_min)
        cm = -0.5 * psi_m * phi_p
        cp = -0.5 * psi_p * phi_m
        total = 0.0
        for r, coef in ((i - 1, -cm), (i + 1, -cp), (i, cm + cp)):
            for k in range(3):
                total += coef * nv[k] * (J[r, k, 0] * v[r, 0] + J[r, k, 1] * v[r, 1])
        out[i] = total
