"""Forces of the overdamped worm and their analytic Jacobian (numba kernels, one worm).

Conventions (see ``crawl_env.physics``): nodes ``x: (n_nodes, 2)``, node 0 is the head;
segment ``j`` joins nodes ``j`` and ``j + 1``; interior node ``i`` joins ``a = x_i - x_{i-1}``
and ``b = x_{i+1} - x_i``.

The *internal force* is the right-hand side of the nodal balance ``D_i v_i = G_i``::

    G = -dPhi/dx - f^M

with the elastic energy ``Phi = sum_j k_s (|x_{j+1} - x_j| - l0)^2 + sum_i k_b sin^2(theta_i)``
and ``f^M`` the three-force decomposition of the bending moments (the paper's sign).
``sum_i G_i == 0`` for every configuration, and the columns of ``dG/dx`` sum to zero too:
that is what keeps the friction-weighted centroid fixed, even inside one Newton iteration.

Regularisation, which only acts on strongly folded shapes:

* The chord ``d = x_{i+1} - x_{i-1}`` is normalised by ``s(|d|) = |d|`` for
  ``|d| >= d_min = CHORD_MIN * l0`` and by ``(|d|^2 + d_min^2) / (2 d_min)`` below (C^1):
  a joint folded onto itself (``d -> 0``, joint angle near 180 degrees) gets a tangent that
  fades to zero instead of an undefined direction. Exact for joint angles below ~150 degrees.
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

All kernels here add into caller-owned arrays, so the solver allocates nothing per call.
"""

from __future__ import annotations

import numpy as np
from numba import njit

CHORD_MIN = 0.5  # d_min / l0
LEVER_MIN = 0.25  # l_min / l0
SEGMENT_MIN = 0.1  # segment length / l0 below which the energy uses the blended length

# Each interior-node term depends on (a, b); d(a, b)/d(x_{i-1}, x_i, x_{i+1}) per node:
_CA = np.array([-1.0, 1.0, 0.0])
_CB = np.array([0.0, -1.0, 1.0])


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
    """Blended length ``s`` of a segment ``d`` and ``g`` with ``ds/dd = g d``."""
    norm = np.sqrt(dx * dx + dy * dy)
    if norm >= d_min:
        return norm, 1.0 / norm
    return (norm * norm + d_min * d_min) / (2.0 * d_min), 1.0 / d_min


@njit(cache=True, inline="always")
def _squared_length(dx, dy, d_min):
    """``p = s(|d|)^2`` with ``dp/dd = 2 sigma d`` and ``d2p/dd2 = 2 sigma I + 2 tau d d^T``."""
    s, g = _segment(dx, dy, d_min)
    tau = g * g if dx * dx + dy * dy < d_min * d_min else 0.0
    return s * s, s * g, tau


@njit(cache=True)
def _chord(x, i, n_nodes, d_min):
    """Chord tangent of node ``i`` (end nodes use their own segment), ``P``, and the
    indices ``lo, hi`` with ``d = x_hi - x_lo``."""
    lo = i - 1 if i > 0 else 0
    hi = i + 1 if i < n_nodes - 1 else n_nodes - 1
    tx, ty, p00, p01, p11 = _tangent(x[hi, 0] - x[lo, 0], x[hi, 1] - x[lo, 1], d_min)
    return tx, ty, p00, p01, p11, lo, hi


@njit(cache=True)
def elastic_energy(x, l0, k_s, k_b):
    """``Phi(x)`` for one worm ``x: (n_nodes, 2)``."""
    n_nodes = x.shape[0]
    seg_min = SEGMENT_MIN * l0
    phi = 0.0
    for j in range(n_nodes - 1):
        length, _ = _segment(x[j + 1, 0] - x[j, 0], x[j + 1, 1] - x[j, 1], seg_min)
        phi += k_s * (length - l0) ** 2
    for i in range(1, n_nodes - 1):
        ax = x[i, 0] - x[i - 1, 0]
        ay = x[i, 1] - x[i - 1, 1]
        bx = x[i + 1, 0] - x[i, 0]
        by = x[i + 1, 1] - x[i, 1]
        c = ax * by - ay * bx
        p, _, _ = _squared_length(ax, ay, seg_min)
        q, _, _ = _squared_length(bx, by, seg_min)
        phi += k_b * c * c / (p * q)
    return phi


@njit(cache=True)
def add_internal_forces(x, moments, l0, k_s, k_b, out):
    """Add ``G(x) = -dPhi/dx - f^M`` to ``out: (n_nodes, 2)``.

    ``moments: (n_nodes,)`` holds ``M_i`` at every node; the end values are not used.
    """
    n_nodes = x.shape[0]
    seg_min = SEGMENT_MIN * l0
    d_min = CHORD_MIN * l0
    l_min = LEVER_MIN * l0
    for j in range(n_nodes - 1):
        dx = x[j + 1, 0] - x[j, 0]
        dy = x[j + 1, 1] - x[j, 1]
        length, inv = _segment(dx, dy, SEGMENT_MIN * l0)
        g = 2.0 * k_s * (length - l0) * inv
        out[j + 1, 0] -= g * dx
        out[j + 1, 1] -= g * dy
        out[j, 0] += g * dx
        out[j, 1] += g * dy
    for i in range(1, n_nodes - 1):
        ax = x[i, 0] - x[i - 1, 0]
        ay = x[i, 1] - x[i - 1, 1]
        bx = x[i + 1, 0] - x[i, 0]
        by = x[i + 1, 1] - x[i, 1]
        # bending: f_a = dPhi/da, f_b = dPhi/db
        c = ax * by - ay * bx
        p, sig_a, _ = _squared_length(ax, ay, seg_min)
        q, sig_b, _ = _squared_length(bx, by, seg_min)
        cg = 2.0 * k_b * c / (p * q)
        fax = cg * (by - c * sig_a * ax / p)
        fay = cg * (-bx - c * sig_a * ay / p)
        fbx = cg * (-ay - c * sig_b * bx / q)
        fby = cg * (ax - c * sig_b * by / q)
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
        tx, ty, _, _, _ = _tangent(ax + bx, ay + by, d_min)
        psi_m, _, phi_m, _ = _lever(ax * tx + ay * ty, l_min)
        psi_p, _, phi_p, _ = _lever(bx * tx + by * ty, l_min)
        # nrm = (-ty, tx); f- = -m/(2 l-) phi- phi+ nrm, f+ = -m/(2 l+) phi- phi+ nrm
        cm = -0.5 * m * psi_m * phi_p
        cp = -0.5 * m * psi_p * phi_m
        out[i - 1, 0] -= cm * -ty
        out[i - 1, 1] -= cm * tx
        out[i + 1, 0] -= cp * -ty
        out[i + 1, 1] -= cp * tx
        out[i, 0] += (cm + cp) * -ty
        out[i, 1] += (cm + cp) * tx


@njit(cache=True)
def _add_block(jac, r, s, scale, h00, h01, h10, h11):
    """``jac[2r:2r+2, 2s:2s+2] += scale * [[h00, h01], [h10, h11]]``."""
    jac[2 * r, 2 * s] += scale * h00
    jac[2 * r, 2 * s + 1] += scale * h01
    jac[2 * r + 1, 2 * s] += scale * h10
    jac[2 * r + 1, 2 * s + 1] += scale * h11


@njit(cache=True)
def _scatter_ab(jac, i, scale, da, db):
    """Add ``scale *`` the Jacobian of the forces on nodes ``i-1, i, i+1`` to ``jac``.

    ``da[r], db[r]: (2, 2)`` are d(force on node i-1+r)/da and /db; since ``a`` and ``b``
    depend on node ``s`` with the coefficients ``_CA[s]``, ``_CB[s]``, block ``(r, s)`` is
    ``_CA[s] da[r] + _CB[s] db[r]``.
    """
    for r in range(3):
        for s in range(3):
            ca = _CA[s]
            cb = _CB[s]
            _add_block(
                jac,
                i - 1 + r,
                i - 1 + s,
                scale,
                ca * da[r, 0, 0] + cb * db[r, 0, 0],
                ca * da[r, 0, 1] + cb * db[r, 0, 1],
                ca * da[r, 1, 0] + cb * db[r, 1, 0],
                ca * da[r, 1, 1] + cb * db[r, 1, 1],
            )


@njit(cache=True)
def add_internal_jacobian(x, moments, l0, k_s, k_b, scale, jac, da, db):
    """Add ``scale * dG/dx`` to ``jac: (2 n_nodes, 2 n_nodes)`` (dofs interleaved x, y).

    ``da, db: (3, 2, 2)`` are scratch: the derivatives of the forces on nodes
    ``i-1, i, i+1`` with respect to ``a`` and ``b``.
    """
    n_nodes = x.shape[0]
    seg_min = SEGMENT_MIN * l0
    d_min = CHORD_MIN * l0
    l_min = LEVER_MIN * l0
    # stretching, Phi_j = k_s (s - l0)^2 with ds/dd = g d:
    # H = 2 k_s [g^2 d d^T + (s - l0) d(g d)/dd], d(g d)/dd = (I - t t^T)/|d| or I/d_min;
    # dG_{j+1}/dx_{j+1} = -H, dG_{j+1}/dx_j = H, and symmetrically
    for j in range(n_nodes - 1):
        dx = x[j + 1, 0] - x[j, 0]
        dy = x[j + 1, 1] - x[j, 1]
        length, g = _segment(dx, dy, seg_min)
        stretch = length - l0
        g3 = g * g * g if dx * dx + dy * dy >= seg_min * seg_min else 0.0
        iso = 2.0 * k_s * stretch * g
        ani = 2.0 * k_s * (g * g - stretch * g3)
        h00 = iso + ani * dx * dx
        h01 = ani * dx * dy
        h11 = iso + ani * dy * dy
        _add_block(jac, j, j, -scale, h00, h01, h01, h11)
        _add_block(jac, j + 1, j + 1, -scale, h00, h01, h01, h11)
        _add_block(jac, j, j + 1, scale, h00, h01, h01, h11)
        _add_block(jac, j + 1, j, scale, h00, h01, h01, h11)
    for i in range(1, n_nodes - 1):
        ax = x[i, 0] - x[i - 1, 0]
        ay = x[i, 1] - x[i - 1, 1]
        bx = x[i + 1, 0] - x[i, 0]
        by = x[i + 1, 1] - x[i, 1]
        da[:] = 0.0
        db[:] = 0.0
        _bending_hessian(ax, ay, bx, by, seg_min, k_b, da, db)
        m = moments[i]
        if m != 0.0:
            _moment_jacobian(ax, ay, bx, by, m, d_min, l_min, da, db)
        _scatter_ab(jac, i, scale, da, db)


@njit(cache=True)
def _bending_hessian(ax, ay, bx, by, seg_min, k_b, da, db):
    """Add d(-dPhi_b/dx_r)/da and /db for r = i-1, i, i+1 into ``da, db``.

    With ``f = c^2 / (p q)``, ``c = a x b``, ``u = dc/da = (b_y, -b_x)``,
    ``w = dc/db = (-a_y, a_x)``, ``R = d2c/da db = [[0, 1], [-1, 0]]``, and ``p = s_a^2``
    with ``dp/da = 2 sa a``, ``d2p/da2 = 2 sa I + 2 ta a a^T`` (``_squared_length``;
    ``sa = 1, ta = 0`` for a segment longer than ``seg_min``), likewise ``q`` for ``b``::

        H_aa = 2g [u u^T - (2c sa/p)(u a^T + a u^T) - (c^2/p)(sa I + ta a a^T)
                   + (4 c^2 sa^2/p^2) a a^T]
        H_bb = (the same with w, b, q, sb, tb)
        H_ab = 2g [u w^T - (2c sb/q) u b^T + c R - (2c sa/p) a w^T
                   + (2 c^2 sa sb/(p q)) a b^T]

    with ``g = 1/(p q)``. The gradient is (f_a at -x_{i-1}, f_a - f_b at x_i, f_b at x_{i+1}).
    """
    c = ax * by - ay * bx
    p, sa, ta = _squared_length(ax, ay, seg_min)
    q, sb, tb = _squared_length(bx, by, seg_min)
    g2 = 2.0 * k_b / (p * q)
    a = (ax, ay)
    b = (bx, by)
    u = (by, -bx)
    w = (-ay, ax)
    rot = ((0.0, 1.0), (-1.0, 0.0))
    cc = c * c
    for m in range(2):
        for n in range(2):
            eye = 1.0 if m == n else 0.0
            haa = g2 * (
                u[m] * u[n]
                - (2.0 * c * sa / p) * (u[m] * a[n] + a[m] * u[n])
                - (cc / p) * (sa * eye + ta * a[m] * a[n])
                + (4.0 * cc * sa * sa / (p * p)) * a[m] * a[n]
            )
            hbb = g2 * (
                w[m] * w[n]
                - (2.0 * c * sb / q) * (w[m] * b[n] + b[m] * w[n])
                - (cc / q) * (sb * eye + tb * b[m] * b[n])
                + (4.0 * cc * sb * sb / (q * q)) * b[m] * b[n]
            )
            hab = g2 * (
                u[m] * w[n]
                - (2.0 * c * sb / q) * u[m] * b[n]
                + c * rot[m][n]
                - (2.0 * c * sa / p) * a[m] * w[n]
                + (2.0 * cc * sa * sb / (p * q)) * a[m] * b[n]
            )
            hba = g2 * (
                u[n] * w[m]
                - (2.0 * c * sb / q) * u[n] * b[m]
                + c * rot[n][m]
                - (2.0 * c * sa / p) * a[n] * w[m]
                + (2.0 * cc * sa * sb / (p * q)) * a[n] * b[m]
            )
            # dPhi/dx_{i-1} = -f_a, dPhi/dx_i = f_a - f_b, dPhi/dx_{i+1} = f_b; G = -dPhi
            da[0, m, n] += haa
            db[0, m, n] += hab
            da[1, m, n] += hba - haa
            db[1, m, n] += hbb - hab
            da[2, m, n] -= hba
            db[2, m, n] -= hbb


@njit(cache=True)
def _moment_jacobian(ax, ay, bx, by, m, d_min, l_min, da, db):
    """Add d(-f^M_r)/da and /db for r = i-1, i, i+1 into ``da, db``.

    ``f- = cm nrm``, ``cm = -(m/2) psi(l-) phi(l+)``, with ``nrm = R' t``, ``t = d / s``,
    ``d = a + b``,
    ``P = dt/dd`` (see ``_tangent``), ``dl-/da = t + P a``, ``dl-/db = P a``,
    ``dl+/da = P b``, ``dl+/db = t + P b``; and ``f+`` likewise with ``l-, l+`` swapped.
    """
    tx, ty, p00, p01, p11 = _tangent(ax + bx, ay + by, d_min)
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
    for c in range(2):
        # gradients of l- and l+ with respect to a_c and b_c
        lm_a, lm_b = t[c] + pa[c], pa[c]
        lp_a, lp_b = pb[c], t[c] + pb[c]
        cm_a = -half * (dpsi_m * phi_p * lm_a + psi_m * dphi_p * lp_a)
        cm_b = -half * (dpsi_m * phi_p * lm_b + psi_m * dphi_p * lp_b)
        cp_a = -half * (dpsi_p * phi_m * lp_a + psi_p * dphi_m * lm_a)
        cp_b = -half * (dpsi_p * phi_m * lp_b + psi_p * dphi_m * lm_b)
        for r in range(2):
            fm_a = cm * dn[r][c] + nrm[r] * cm_a
            fm_b = cm * dn[r][c] + nrm[r] * cm_b
            fp_a = cp * dn[r][c] + nrm[r] * cp_a
            fp_b = cp * dn[r][c] + nrm[r] * cp_b
            # G gets -f- at i-1, +(f- + f+) at i, -f+ at i+1
            da[0, r, c] -= fm_a
            db[0, r, c] -= fm_b
            da[1, r, c] += fm_a + fp_a
            db[1, r, c] += fm_b + fp_b
            da[2, r, c] -= fp_a
            db[2, r, c] -= fp_b


@njit(cache=True)
def add_friction(x, disp, mu_t, mu_n, l0, out):
    """Add the friction term ``D_i(x) disp_i`` to ``out: (n_nodes, 2)``.

    ``D_i = mu_n I - (mu_n - mu_t) t_i t_i^T``, ``t_i`` the chord tangent of node ``i``.
    """
    n_nodes = x.shape[0]
    d_min = CHORD_MIN * l0
    dmu = mu_n - mu_t
    for i in range(n_nodes):
        tx, ty, _, _, _, _, _ = _chord(x, i, n_nodes, d_min)
        td = tx * disp[i, 0] + ty * disp[i, 1]
        out[i, 0] += mu_n * disp[i, 0] - dmu * tx * td
        out[i, 1] += mu_n * disp[i, 1] - dmu * ty * td


@njit(cache=True)
def add_friction_jacobian(x, disp, mu_t, mu_n, l0, jac):
    """Add ``d(D(x) disp)/dx`` at fixed ``disp`` plus ``D`` itself (``d disp/dx = I``)."""
    n_nodes = x.shape[0]
    d_min = CHORD_MIN * l0
    dmu = mu_n - mu_t
    for i in range(n_nodes):
        tx, ty, p00, p01, p11, lo, hi = _chord(x, i, n_nodes, d_min)
        _add_block(
            jac,
            i,
            i,
            1.0,
            mu_n - dmu * tx * tx,
            -dmu * tx * ty,
            -dmu * tx * ty,
            mu_n - dmu * ty * ty,
        )
        if dmu == 0.0:
            continue
        ux = disp[i, 0]
        uy = disp[i, 1]
        td = tx * ux + ty * uy
        pux = p00 * ux + p01 * uy
        puy = p01 * ux + p11 * uy
        # d(D disp)/dd = -dmu [(t.disp) P + t (P disp)^T]
        h00 = -dmu * (td * p00 + tx * pux)
        h01 = -dmu * (td * p01 + tx * puy)
        h10 = -dmu * (td * p01 + ty * pux)
        h11 = -dmu * (td * p11 + ty * puy)
        _add_block(jac, i, hi, 1.0, h00, h01, h10, h11)
        _add_block(jac, i, lo, -1.0, h00, h01, h10, h11)
