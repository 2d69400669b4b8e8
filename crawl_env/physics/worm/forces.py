"""Forces of the overdamped worm and the analytic Newton matrix (numba kernels, one worm).

Conventions (see ``crawl_env.physics``): nodes ``x: (n_nodes, 2)``, node 0 is the head;
segment ``j`` joins nodes ``j`` and ``j + 1``; interior node ``i`` joins ``a = x_i - x_{i-1}``
and ``b = x_{i+1} - x_i``.

The *internal force* is the right-hand side of the nodal balance ``D_i v_i = G_i``::

    G = -dPhi/dx - f^M

with the elastic energy ``Phi = sum_j k_s (|x_{j+1} - x_j| - l0)^2 + sum_i k_b sin^2(theta_i)``
and ``f^M`` the three-force decomposition of the bending moments (the paper's sign).
``sum_i G_i == 0`` for every configuration, and the columns of ``dG/dx`` sum to zero too:
that is what keeps the friction-weighted centroid fixed, even inside one Newton iteration.

Friction at node ``i`` is ``m_i D_i v_i`` with ``D_i = mu_n I - (mu_n - mu_t) t_i t_i^T``,
``t_i`` the chord tangent (``x_{i+1} - x_{i-1}``; the end nodes use their own segment) and
``m_i`` a per-node friction multiplier (1 unless the body lifts that node).

Regularisation, which only acts on strongly folded shapes:

* The chord ``d`` is normalised by ``s(|d|) = |d|`` for ``|d| >= d_min = CHORD_MIN * l0`` and
  by ``(|d|^2 + d_min^2) / (2 d_min)`` below (C^1): a joint folded onto itself (``d -> 0``,
  joint angle near 180 degrees) gets a tangent that fades to zero instead of an undefined
  direction. Exact for joint angles below ~150 degrees.
* The moment forces ``f- = -M/(2 l-) nrm``, ``f+ = -M/(2 l+) nrm`` are scaled by
  ``phi(l-) phi(l+)``, with ``phi = 1`` for ``|l| >= l_min = LEVER_MIN * l0`` and the
  smoothstep ``u^2 (3 - 2u)``, ``u = |l| / l_min``, below: when a lever arm vanishes on a
  strongly bent joint, both forces fade out together instead of dividing by zero. The same
  factor on both keeps them torque-free (``|f-| l- = |f+| l+``) in every configuration.
  Exact while ``|l-|, |l+| >= l_min`` (joint angles below ~150 degrees).
* A segment's length ``|d|`` enters the energy as the blended length ``s(|d|)``: ``|d|``
  above ``SEGMENT_MIN * l0`` and the same C^1 blend as the chord below, both in the
  stretching term and in ``sin^2(theta) = (a x b)^2 / (s_a^2 s_b^2)``, so a segment crushed
  to a point has a smooth energy (its joints stop resisting bending). Exact while every
  segment is longer than ``SEGMENT_MIN * l0``.

Layout of the hot path: :func:`geometry` measures a configuration once (segment vectors,
blended lengths, chord tangents and their derivatives) into two small arrays; the residual
and the Newton matrix of one iterate both read them, so every square root and division is
taken once per iterate. The Newton matrix is written straight into compact band storage
(``banded.py``): row ``r`` of the matrix is row ``r`` of ``ab``, column ``c`` sits at
``ab[r, c - r + BAND]``. All kernels write into caller-owned arrays: the solver allocates
nothing per iteration. The allocating wrappers at the end serve tests and references.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from crawl_env.physics.worm.banded import BAND, band_width, from_band

CHORD_MIN = 0.5  # d_min / l0
LEVER_MIN = 0.25  # l_min / l0
SEGMENT_MIN = 0.1  # segment length / l0 below which the energy uses the blended length
SEG_COLS = 6  # geometry of a segment: dx, dy, s (blended length), g (ds/dd = g d), tau, 1/s^2
CHORD_COLS = 5  # chord tangent of a node: tx, ty and P = dt/dd as p00, p01, p11


@njit(cache=True, inline="always")
def _lever(arm, l_min):
    """``(psi, dpsi/dl, phi, dphi/dl)`` of a lever arm ``l``: ``phi`` the fade-out factor
    and ``psi = phi / l`` (finite at ``l = 0``)."""
    if abs(arm) >= l_min:
        return 1.0 / arm, -1.0 / (arm * arm), 1.0, 0.0
    u = abs(arm) / l_min
    sign = 1.0 if arm >= 0.0 else -1.0
    inv2 = 1.0 / (l_min * l_min)
    return (
        arm * (3.0 - 2.0 * u) * inv2,
        (3.0 - 4.0 * u) * inv2,
        u * u * (3.0 - 2.0 * u),
        (sign * 6.0 * u * (1.0 - u) / l_min),
    )


@njit(cache=True, inline="always")
def _tangent(dx, dy, d_min):
    """Regularised unit vector of ``d`` and ``P = dt/dd`` as ``(tx, ty, p00, p01, p11)``.

    ``t = d / s``, ``s = |d|`` above ``d_min`` and ``(|d|^2 + d_min^2)/(2 d_min)`` below;
    ``P = I/s - g d d^T / s^2`` with ``g = 1 / max(|d|, d_min)``.
    """
    norm = np.sqrt(dx * dx + dy * dy)
    if norm >= d_min:
        s = norm
        g = 1.0 / norm
    else:
        s = (norm * norm + d_min * d_min) / (2.0 * d_min)
        g = 1.0 / d_min
    inv = 1.0 / s
    gs = g * inv * inv
    return dx * inv, dy * inv, inv - gs * dx * dx, -gs * dx * dy, inv - gs * dy * dy


@njit(cache=True, inline="always")
def _segment(dx, dy, d_min):
    """Blended length ``s`` of a segment ``d``, ``g`` with ``ds/dd = g d``, and ``tau``
    (``g^2`` on the blended branch, else 0) with ``d(g d)/dd = g I - tau d d^T``... on the
    exact branch ``d(g d)/dd = (I - t t^T) / |d|``."""
    return blended_length(dx * dx + dy * dy, d_min)


@njit(cache=True, inline="always")
def blended_length(sq, d_min):
    """``_segment`` of a vector of squared length ``sq`` (in any dimension)."""
    if sq >= d_min * d_min:
        norm = np.sqrt(sq)
        return norm, 1.0 / norm, 0.0
    g = 1.0 / d_min
    return (sq + d_min * d_min) / (2.0 * d_min), g, g * g


@njit(cache=True)
def geometry(x, l0, seg, chord):
    """Measure one worm ``x: (n_nodes, 2)`` into ``seg: (n_nodes - 1, SEG_COLS)`` (segment
    vector, blended length ``s``, ``g`` and ``tau`` of ``_segment``, ``1 / s^2``) and
    ``chord: (n_nodes, CHORD_COLS)`` (chord tangent and ``P = dt/dd`` of every node)."""
    n_nodes = x.shape[0]
    seg_min = SEGMENT_MIN * l0
    d_min = CHORD_MIN * l0
    for j in range(n_nodes - 1):
        dx = x[j + 1, 0] - x[j, 0]
        dy = x[j + 1, 1] - x[j, 1]
        s, g, tau = _segment(dx, dy, seg_min)
        seg[j, 0] = dx
        seg[j, 1] = dy
        seg[j, 2] = s
        seg[j, 3] = g
        seg[j, 4] = tau
        seg[j, 5] = 1.0 / (s * s)
    for i in range(n_nodes):
        if i == 0:
            cx, cy = seg[0, 0], seg[0, 1]
        elif i == n_nodes - 1:
            cx, cy = seg[i - 1, 0], seg[i - 1, 1]
        else:
            cx = seg[i - 1, 0] + seg[i, 0]
            cy = seg[i - 1, 1] + seg[i, 1]
        tx, ty, p00, p01, p11 = _tangent(cx, cy, d_min)
        chord[i, 0] = tx
        chord[i, 1] = ty
        chord[i, 2] = p00
        chord[i, 3] = p01
        chord[i, 4] = p11


@njit(cache=True)
def add_internal_forces(seg, chord, moments, l0, k_s, k_b, scale, out):
    """Add ``scale * G`` to ``out: (n_nodes, 2)`` from a measured configuration.

    ``moments: (n_nodes,)`` holds ``M_i`` at every node; the end values are not used.
    """
    n_nodes = out.shape[0]
    l_min = LEVER_MIN * l0
    for j in range(n_nodes - 1):
        dx = seg[j, 0]
        dy = seg[j, 1]
        g = scale * 2.0 * k_s * (seg[j, 2] - l0) * seg[j, 3]
        out[j + 1, 0] -= g * dx
        out[j + 1, 1] -= g * dy
        out[j, 0] += g * dx
        out[j, 1] += g * dy
    for i in range(1, n_nodes - 1):
        ax = seg[i - 1, 0]
        ay = seg[i - 1, 1]
        bx = seg[i, 0]
        by = seg[i, 1]
        # bending: f_a = dPhi/da, f_b = dPhi/db, with p = s_a^2, sig_a = s_a g_a
        c = ax * by - ay * bx
        inv_p = seg[i - 1, 5]
        inv_q = seg[i, 5]
        ca = c * seg[i - 1, 2] * seg[i - 1, 3] * inv_p
        cb = c * seg[i, 2] * seg[i, 3] * inv_q
        cg = scale * 2.0 * k_b * c * inv_p * inv_q
        fax = cg * (by - ca * ax)
        fay = cg * (-bx - ca * ay)
        fbx = cg * (-ay - cb * bx)
        fby = cg * (ax - cb * by)
        out[i - 1, 0] += fax
        out[i - 1, 1] += fay
        out[i, 0] += fbx - fax
        out[i, 1] += fby - fay
        out[i + 1, 0] -= fbx
        out[i + 1, 1] -= fby
        # moments: f- at i-1, f+ at i+1, fo = -(f- + f+) at i; G gets -f^M
        m = moments[i]
        if m == 0.0:
            continue
        tx = chord[i, 0]
        ty = chord[i, 1]
        psi_m, _, phi_m, _ = _lever(ax * tx + ay * ty, l_min)
        psi_p, _, phi_p, _ = _lever(bx * tx + by * ty, l_min)
        # nrm = (-ty, tx); f- = -m/(2 l-) phi- phi+ nrm, f+ = -m/(2 l+) phi- phi+ nrm
        cm = -0.5 * scale * m * psi_m * phi_p
        cp = -0.5 * scale * m * psi_p * phi_m
        out[i - 1, 0] += cm * ty
        out[i - 1, 1] -= cm * tx
        out[i + 1, 0] += cp * ty
        out[i + 1, 1] -= cp * tx
        out[i, 0] -= (cm + cp) * ty
        out[i, 1] += (cm + cp) * tx


@njit(cache=True)
def moment_force_vjp(seg, chord, l0, v, out):
    """``out[i] = g_i . v`` for every interior node ``i``, ``g_i = dG/dM_i`` the internal
    force of a unit moment at node ``i`` (``G`` is linear in the moments), ``v: (n_nodes, 2)``;
    ``out: (n_nodes,)``, the ends are set to zero."""
    n_nodes = v.shape[0]
    l_min = LEVER_MIN * l0
    out[0] = 0.0
    out[n_nodes - 1] = 0.0
    for i in range(1, n_nodes - 1):
        tx = chord[i, 0]
        ty = chord[i, 1]
        psi_m, _, phi_m, _ = _lever(seg[i - 1, 0] * tx + seg[i - 1, 1] * ty, l_min)
        psi_p, _, phi_p, _ = _lever(seg[i, 0] * tx + seg[i, 1] * ty, l_min)
        cm = -0.5 * psi_m * phi_p
        cp = -0.5 * psi_p * phi_m
        # G gets (cm ty, -cm tx) at i-1, (cp ty, -cp tx) at i+1, -(cm + cp) of that at i
        out[i] = (
            cm * (ty * v[i - 1, 0] - tx * v[i - 1, 1])
            + cp * (ty * v[i + 1, 0] - tx * v[i + 1, 1])
            - (cm + cp) * (ty * v[i, 0] - tx * v[i, 1])
        )


@njit(cache=True)
def add_friction(chord, disp, weights, mu_t, mu_n, out):
    """Add the friction term ``m_i D_i disp_i`` to ``out: (n_nodes, 2)``."""
    dmu = mu_n - mu_t
    for i in range(out.shape[0]):
        tx = chord[i, 0]
        ty = chord[i, 1]
        w = weights[i]
        td = dmu * (tx * disp[i, 0] + ty * disp[i, 1])
        out[i, 0] += w * (mu_n * disp[i, 0] - tx * td)
        out[i, 1] += w * (mu_n * disp[i, 1] - ty * td)


@njit(cache=True, inline="always")
def _add_block(ab, r, s, scale, h00, h01, h10, h11):
    """``A[2r:2r+2, 2s:2s+2] += scale * [[h00, h01], [h10, h11]]`` in band storage."""
    k = 2 * (s - r) + BAND
    ab[2 * r, k] += scale * h00
    ab[2 * r, k + 1] += scale * h01
    ab[2 * r + 1, k - 1] += scale * h10
    ab[2 * r + 1, k] += scale * h11


@njit(cache=True)
def newton_matrix(seg, chord, disp, moments, weights, c, l0, k_s, k_b, mu_t, mu_n, ab, da, db):
    """Write ``d(W D(x) disp - c G(x))/dx`` at fixed ``disp`` plus ``W D`` into ``ab``.

    ``ab: (2 n_nodes, band_width(BAND, BAND))`` compact band storage (overwritten; see the
    module docstring); ``da, db: (3, 2, 2)`` scratch for one joint.
    """
    n_nodes = disp.shape[0]
    ab[:] = 0.0
    dmu = mu_n - mu_t
    # friction: D itself, and d(D disp)/dd = -dmu [(t.disp) P + t (P disp)^T] on the chord
    for i in range(n_nodes):
        tx = chord[i, 0]
        ty = chord[i, 1]
        w = weights[i]
        _add_block(ab, i, i, w, mu_n - dmu * tx * tx, -dmu * tx * ty, -dmu * tx * ty,
                   mu_n - dmu * ty * ty)  # fmt: skip
        if dmu == 0.0:
            continue
        p00 = chord[i, 2]
        p01 = chord[i, 3]
        p11 = chord[i, 4]
        ux = disp[i, 0]
        uy = disp[i, 1]
        td = tx * ux + ty * uy
        pux = p00 * ux + p01 * uy
        puy = p01 * ux + p11 * uy
        h00 = -dmu * (td * p00 + tx * pux)
        h01 = -dmu * (td * p01 + tx * puy)
        h10 = -dmu * (td * p01 + ty * pux)
        h11 = -dmu * (td * p11 + ty * puy)
        lo = i - 1 if i > 0 else 0
        hi = i + 1 if i < n_nodes - 1 else n_nodes - 1
        _add_block(ab, i, hi, w, h00, h01, h10, h11)
        _add_block(ab, i, lo, -w, h00, h01, h10, h11)
    _add_stretch_jacobian(seg, l0, k_s, -c, ab)
    l_min = LEVER_MIN * l0
    for i in range(1, n_nodes - 1):
        _bending_hessian(seg, i, k_b, da, db)
        m = moments[i]
        if m != 0.0:
            _moment_jacobian(seg, chord, i, m, l_min, da, db)
        _scatter_ab(ab, i, -c, da, db)


@njit(cache=True)
def _add_stretch_jacobian(seg, l0, k_s, scale, ab):
    """Add ``scale * d(G_stretch)/dx``: for ``Phi_j = k_s (s - l0)^2`` with ``ds/dd = g d``,
    ``H = 2 k_s [g^2 d d^T + (s - l0) d(g d)/dd]``, ``d(g d)/dd = (I - t t^T)/|d|`` on the
    exact branch and ``I / d_min`` on the blended one; ``dG_{j+1}/dx_{j+1} = -H``,
    ``dG_{j+1}/dx_j = H``, and symmetrically."""
    for j in range(seg.shape[0]):
        dx = seg[j, 0]
        dy = seg[j, 1]
        g = seg[j, 3]
        stretch = seg[j, 2] - l0
        g3 = g * g * g if seg[j, 4] == 0.0 else 0.0
        iso = 2.0 * k_s * stretch * g
        ani = 2.0 * k_s * (g * g - stretch * g3)
        h00 = iso + ani * dx * dx
        h01 = ani * dx * dy
        h11 = iso + ani * dy * dy
        _add_block(ab, j, j, -scale, h00, h01, h01, h11)
        _add_block(ab, j + 1, j + 1, -scale, h00, h01, h01, h11)
        _add_block(ab, j, j + 1, scale, h00, h01, h01, h11)
        _add_block(ab, j + 1, j, scale, h00, h01, h01, h11)


@njit(cache=True, inline="always")
def _scatter_ab(ab, i, scale, da, db):
    """Add ``scale *`` the Jacobian of the forces on nodes ``i-1, i, i+1`` to ``ab``.

    ``da[r], db[r]: (2, 2)`` are d(force on node i-1+r)/da and /db; ``a = x_i - x_{i-1}``
    and ``b = x_{i+1} - x_i``, so block ``(r, i-1)`` is ``-da[r]``, block ``(r, i)`` is
    ``da[r] - db[r]`` and block ``(r, i+1)`` is ``db[r]``.
    """
    for r in range(3):
        row = i - 1 + r
        _add_block(ab, row, i - 1, -scale, da[r, 0, 0], da[r, 0, 1], da[r, 1, 0], da[r, 1, 1])
        _add_block(
            ab,
            row,
            i,
            scale,
            da[r, 0, 0] - db[r, 0, 0],
            da[r, 0, 1] - db[r, 0, 1],
            da[r, 1, 0] - db[r, 1, 0],
            da[r, 1, 1] - db[r, 1, 1],
        )
        _add_block(ab, row, i + 1, scale, db[r, 0, 0], db[r, 0, 1], db[r, 1, 0], db[r, 1, 1])


@njit(cache=True, inline="always")
def _bending_hessian(seg, i, k_b, da, db):
    """Set d(-dPhi_b/dx_r)/da and /db for r = i-1, i, i+1 of joint ``i`` in ``da, db``.

    With ``f = c^2 / (p q)``, ``c = a x b``, ``u = dc/da = (b_y, -b_x)``,
    ``w = dc/db = (-a_y, a_x)``, ``R = d2c/da db = [[0, 1], [-1, 0]]``, and ``p = s_a^2``
    with ``dp/da = 2 sa a``, ``d2p/da2 = 2 sa I + 2 ta a a^T`` (``sa = s_a g_a``,
    ``ta = tau_a``; ``sa = 1, ta = 0`` for a segment longer than ``seg_min``), likewise
    ``q`` for ``b``::

        H_aa = 2g [u u^T - (2c sa/p)(u a^T + a u^T) - (c^2/p)(sa I + ta a a^T)
                   + (4 c^2 sa^2/p^2) a a^T]
        H_bb = (the same with w, b, q, sb, tb)
        H_ab = 2g [u w^T - (2c sb/q) u b^T + c R - (2c sa/p) a w^T
                   + (2 c^2 sa sb/(p q)) a b^T],   H_ba = H_ab^T

    with ``g = 1/(p q)``. The gradient is (f_a at -x_{i-1}, f_a - f_b at x_i, f_b at x_{i+1}).
    """
    ax = seg[i - 1, 0]
    ay = seg[i - 1, 1]
    bx = seg[i, 0]
    by = seg[i, 1]
    c = ax * by - ay * bx
    inv_p = seg[i - 1, 5]
    inv_q = seg[i, 5]
    sa = seg[i - 1, 2] * seg[i - 1, 3]
    sb = seg[i, 2] * seg[i, 3]
    g2 = 2.0 * k_b * inv_p * inv_q
    cc = c * c
    ka = 2.0 * c * sa * inv_p
    kb = 2.0 * c * sb * inv_q
    # H_aa = g2 [u u^T - ka (u a^T + a u^T) + al a a^T - la sa I], u = (by, -bx)
    la = cc * inv_p
    al = ka * ka - la * seg[i - 1, 4]
    ux, uy = by, -bx
    haa00 = g2 * (ux * ux - 2.0 * ka * ux * ax + al * ax * ax - la * sa)
    haa01 = g2 * (ux * uy - ka * (ux * ay + ax * uy) + al * ax * ay)
    haa11 = g2 * (uy * uy - 2.0 * ka * uy * ay + al * ay * ay - la * sa)
    # H_bb likewise with w = (-ay, ax), b, q
    lb = cc * inv_q
    be = kb * kb - lb * seg[i, 4]
    wx, wy = -ay, ax
    hbb00 = g2 * (wx * wx - 2.0 * kb * wx * bx + be * bx * bx - lb * sb)
    hbb01 = g2 * (wx * wy - kb * (wx * by + bx * wy) + be * bx * by)
    hbb11 = g2 * (wy * wy - 2.0 * kb * wy * by + be * by * by - lb * sb)
    # H_ab = g2 [u e^T + a f^T + c R], e = w - kb b, f = nab b - ka w
    nab = 0.5 * ka * kb
    ex, ey = wx - kb * bx, wy - kb * by
    fx, fy = nab * bx - ka * wx, nab * by - ka * wy
    hab00 = g2 * (ux * ex + ax * fx)
    hab01 = g2 * (ux * ey + ax * fy + c)
    hab10 = g2 * (uy * ex + ay * fx - c)
    hab11 = g2 * (uy * ey + ay * fy)
    # dPhi/dx_{i-1} = -f_a, dPhi/dx_i = f_a - f_b, dPhi/dx_{i+1} = f_b; G = -dPhi
    da[0, 0, 0] = haa00
    da[0, 0, 1] = haa01
    da[0, 1, 0] = haa01
    da[0, 1, 1] = haa11
    db[0, 0, 0] = hab00
    db[0, 0, 1] = hab01
    db[0, 1, 0] = hab10
    db[0, 1, 1] = hab11
    da[1, 0, 0] = hab00 - haa00
    da[1, 0, 1] = hab10 - haa01
    da[1, 1, 0] = hab01 - haa01
    da[1, 1, 1] = hab11 - haa11
    db[1, 0, 0] = hbb00 - hab00
    db[1, 0, 1] = hbb01 - hab01
    db[1, 1, 0] = hbb01 - hab10
    db[1, 1, 1] = hbb11 - hab11
    da[2, 0, 0] = -hab00
    da[2, 0, 1] = -hab10
    da[2, 1, 0] = -hab01
    da[2, 1, 1] = -hab11
    db[2, 0, 0] = -hbb00
    db[2, 0, 1] = -hbb01
    db[2, 1, 0] = -hbb01
    db[2, 1, 1] = -hbb11


@njit(cache=True, inline="always")
def _moment_jacobian(seg, chord, i, m, l_min, da, db):
    """Add d(-f^M_r)/da and /db for r = i-1, i, i+1 of joint ``i`` into ``da, db``.

    ``f- = cm nrm``, ``cm = -(m/2) psi(l-) phi(l+)``, with ``nrm = R' t``, ``t = d / s``,
    ``d = a + b``, ``P = dt/dd`` (see ``_tangent``), ``dl-/da = t + P a``, ``dl-/db = P a``,
    ``dl+/da = P b``, ``dl+/db = t + P b``; and ``f+`` likewise with ``l-, l+`` swapped.
    """
    ax = seg[i - 1, 0]
    ay = seg[i - 1, 1]
    bx = seg[i, 0]
    by = seg[i, 1]
    tx = chord[i, 0]
    ty = chord[i, 1]
    p00 = chord[i, 2]
    p01 = chord[i, 3]
    p11 = chord[i, 4]
    psi_m, dpsi_m, phi_m, dphi_m = _lever(ax * tx + ay * ty, l_min)
    psi_p, dpsi_p, phi_p, dphi_p = _lever(bx * tx + by * ty, l_min)
    half = 0.5 * m
    cm = -half * psi_m * phi_p  # f- = cm nrm
    cp = -half * psi_p * phi_m  # f+ = cp nrm
    # nrm = (-ty, tx); d nrm / dd = R' P with R' = [[0, -1], [1, 0]]
    nrm = (-ty, tx)
    dn = ((-p01, -p11), (p00, p01))
    pa = (p00 * ax + p01 * ay, p01 * ax + p11 * ay)
    pb = (p00 * bx + p01 * by, p01 * bx + p11 * by)
    t = (tx, ty)
    for k in range(2):
        # gradients of l- and l+ with respect to a_k and b_k
        lm_a, lm_b = t[k] + pa[k], pa[k]
        lp_a, lp_b = pb[k], t[k] + pb[k]
        cm_a = -half * (dpsi_m * phi_p * lm_a + psi_m * dphi_p * lp_a)
        cm_b = -half * (dpsi_m * phi_p * lm_b + psi_m * dphi_p * lp_b)
        cp_a = -half * (dpsi_p * phi_m * lp_a + psi_p * dphi_m * lm_a)
        cp_b = -half * (dpsi_p * phi_m * lp_b + psi_p * dphi_m * lm_b)
        for r in range(2):
            fm_a = cm * dn[r][k] + nrm[r] * cm_a
            fm_b = cm * dn[r][k] + nrm[r] * cm_b
            fp_a = cp * dn[r][k] + nrm[r] * cp_a
            fp_b = cp * dn[r][k] + nrm[r] * cp_b
            # G gets -f- at i-1, +(f- + f+) at i, -f+ at i+1
            da[0, r, k] -= fm_a
            db[0, r, k] -= fm_b
            da[1, r, k] += fm_a + fp_a
            db[1, r, k] += fm_b + fp_b
            da[2, r, k] -= fp_a
            db[2, r, k] -= fp_b


@njit(cache=True)
def elastic_energy(x, l0, k_s, k_b):
    """``Phi(x)`` for one worm ``x: (n_nodes, 2)``."""
    n_nodes = x.shape[0]
    seg_min = SEGMENT_MIN * l0
    phi = 0.0
    lengths = np.empty(n_nodes - 1)
    for j in range(n_nodes - 1):
        lengths[j], _, _ = _segment(x[j + 1, 0] - x[j, 0], x[j + 1, 1] - x[j, 1], seg_min)
        phi += k_s * (lengths[j] - l0) ** 2
    for i in range(1, n_nodes - 1):
        ax = x[i, 0] - x[i - 1, 0]
        ay = x[i, 1] - x[i - 1, 1]
        bx = x[i + 1, 0] - x[i, 0]
        by = x[i + 1, 1] - x[i, 1]
        c = ax * by - ay * bx
        phi += k_b * c * c / (lengths[i - 1] ** 2 * lengths[i] ** 2)
    return phi


# -- allocating wrappers: references for tests, the solve_ivp right-hand side, diagnostics --


def measure(x: np.ndarray, l0: float) -> tuple[np.ndarray, np.ndarray]:
    """``(seg, chord)`` of one worm ``x: (n_nodes, 2)`` (see :func:`geometry`)."""
    x = np.ascontiguousarray(x, dtype=np.float64)
    seg = np.empty((x.shape[0] - 1, SEG_COLS))
    chord = np.empty((x.shape[0], CHORD_COLS))
    geometry(x, l0, seg, chord)
    return seg, chord


def internal_forces(x, moments, l0, k_s, k_b) -> np.ndarray:
    """``G(x)``, ``(n_nodes, 2)``, for per-node ``moments: (n_nodes,)``."""
    seg, chord = measure(x, l0)
    out = np.zeros((seg.shape[0] + 1, 2))
    add_internal_forces(seg, chord, np.asarray(moments, dtype=np.float64), l0, k_s, k_b, 1.0, out)
    return out


def friction_force(x, disp, mu_t, mu_n, l0, weights=None) -> np.ndarray:
    """``m_i D_i(x) disp_i``, ``(n_nodes, 2)`` (``weights`` default 1 at every node)."""
    _, chord = measure(x, l0)
    weights = np.ones(chord.shape[0]) if weights is None else np.asarray(weights, dtype=float)
    out = np.zeros((chord.shape[0], 2))
    add_friction(chord, np.asarray(disp, dtype=np.float64), weights, mu_t, mu_n, out)
    return out


def dense_newton_matrix(x, disp, moments, c, l0, k_s, k_b, mu_t, mu_n, weights=None):
    """The Newton matrix of :func:`newton_matrix` as a dense ``(2 n_nodes, 2 n_nodes)`` array."""
    seg, chord = measure(x, l0)
    n = chord.shape[0]
    weights = np.ones(n) if weights is None else np.asarray(weights, dtype=float)
    ab = np.empty((2 * n, band_width(BAND, BAND)))
    da, db = np.empty((3, 2, 2)), np.empty((3, 2, 2))
    newton_matrix(
        seg, chord, np.asarray(disp, dtype=np.float64), np.asarray(moments, dtype=np.float64),
        weights, c, l0, k_s, k_b, mu_t, mu_n, ab, da, db,
    )  # fmt: skip
    return from_band(ab, BAND, BAND)
