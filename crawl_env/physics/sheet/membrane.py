"""The finite-strain sheet as a membrane on a surface: residual, tangent, weights (numba).

The kernels of ``sheet.surface``, beside the flat ones of ``sheet.hyper`` (same material,
contraction and friction; numpy/numba only). Notation, per node ``i`` and element ``e``:

- **Nodes on the surface, through its chart.** A node's unknown is its chart point
  ``q_i = rest_i + u_i - centre`` (``SheetParams.centre``: the substrate's origin lies
  under the sheet's centre); it sits at ``p_i = X(q_i)`` in 3-D, with ``J_i = dX/dq: (3,
  2)`` and ``H_i = d^2 X / dq^2: (3, 2, 2)`` (``substrate.surface_at``). Nodes cannot leave
  the surface, and the surface's reaction (normal to it) never enters: the balance is
  written in the chart, the tangent plane's components of the 3-D one.
- **Flat triangles in 3-D** through their nodes (a chordal mesh of the surface). Each one's
  rest shape is its shape on the surface at rest, in an orthonormal frame ``(e_1, e_2)`` of
  its plane with ``e_1`` along the chart's x direction (``sheet.surface.rest_geometry``):
  shape-function gradients ``G_k: (2,)`` in that frame and area ``A_e``. The deformation
  gradient is the ``3 x 2`` matrix ``F = sum_k p_k G_k^T``; the contraction acts in the rest
  frame as on the plane (``F_e = F F_c^-1``, ``F_c = diag(c_x, c_y)``; isochoric shortens
  along ``e_1``), and ``g_k = F_c^-1 G_k``.
- **Membrane energy** ``A' W(C)``, ``A' = det(F_c) A_e``, ``C = F_e^T F_e: (2, 2)``,
  ``W = mu/2 (tr C - 2) - mu ln J + lambda/2 (ln J)^2`` with ``J = sqrt(det C)``: the
  energy of ``sheet.hyper``, which it equals on the plane. First Piola stress ``P = mu F_e
  + s B``, ``s = lambda ln J - mu``, ``B = F_e C^-1: (3, 2)``; the 3-D force on node ``k``
  is ``-A' P g_k``. ``W`` depends on ``F_e`` through ``C`` only (frame-invariant), so the
  three forces have zero sum and zero torque in 3-D, in every configuration. In the chart:
  ``Q_k = J_k^T (-A' P g_k)``.
- **Friction** in the tangent plane: the velocity ``v_i = J_i (q_i - q_old_i) / dt`` at the
  new position meets ``-w_i v_i``; in the chart, ``w_i G_i (q_i - q_old_i) / dt`` with the
  metric ``G_i = J_i^T J_i`` at ``q_i``. The weight is ``w_i = m_i sum_e omega_e a_e``:
  ``m_i`` the substrate's friction field at the step's start (``sheet.fields``), ``omega_e
  = mu m_band / 3`` and ``a_e`` the element's current area ``A' J`` (``reference=False``)
  or its rest area ``A_e`` (``reference=True``: fixed weights).

The residual of a step is ``R(q) = W G (q - q_old) / dt + dPhi/dq``. Its tangent ``dR/dq``,
per node pair ``(k, m)`` of an element: the 3-D elastic block ``A' (mu (g_k . g_m) I + s (g_m
. C^-1 g_k)(I - Pi) - s h_m h_k^T + lambda h_k h_m^T)``, ``h_k = B g_k``, ``Pi = B F_e^T``
(the projector onto the triangle's plane: the ``I - Pi`` term is the out-of-plane stiffness
of a stretched membrane), mapped by ``J_k^T . J_m``; on the diagonal, the chart's curvature
``sum_a f_ia H_i[a]`` (``f_i`` the 3-D elastic force ``dPhi/dp_i``) and the friction's
``w_i (G_i + dG_i/dq (q_i - q_old_i)) / dt``; and, with current areas, ``d a_e / d q_m = a_e
J_m^T h_m`` times ``m_i omega_e G_i (q_i - q_old_i) / dt``.

Arguments come in tuples: ``mesh = (triangles, gradients, areas, element_band)`` (rest
frame), ``material = (mu, lambda)``, ``bands = (sx, sy, omega)`` as in ``sheet.hyper``,
``chart = (kind, params, table, rest, centre)`` (the surface as ``surface_at`` takes it,
rest positions ``(n_nodes, 2)`` and the centre ``(2,)``), ``contact = (field, reference)``
(``(n_nodes,)`` multipliers and the area flag) and the scratch ``geo = (X, J, H, force)``,
``(n_nodes, 3)``, ``(n_nodes, 3, 2)``, ``(n_nodes, 3, 2, 2)``, ``(n_nodes, 3)``.
"""

from __future__ import annotations

import numba
import numpy as np

from crawl_env.physics.sheet.hyper import FASTMATH
from crawl_env.physics.substrate import chart_at, surface_at


@numba.njit(cache=True, fastmath=FASTMATH)
def chart_points(chart, u, geo, second_order):
    """Fill ``X``, ``J`` (and ``H`` if ``second_order``) of ``geo`` at the nodes of ``u``
    ``(n_dofs,)``."""
    kind, params, table, rest, centre = chart
    X, J, H = geo[0], geo[1], geo[2]
    for i in range(rest.shape[0]):
        qx = rest[i, 0] + u[2 * i] - centre[0]
        qy = rest[i, 1] + u[2 * i + 1] - centre[1]
        if second_order:
            surface_at(kind, params, table, qx, qy, X[i], J[i], H[i])
        else:
            chart_at(kind, params, table, qx, qy, X[i], J[i])


@numba.njit(cache=True, fastmath=FASTMATH, inline="always")
def _deformation(mesh, e, X, J, s1, s2):
    """Columns ``f_1, f_2`` of ``F_e`` of element ``e`` as a ``(2, 3)`` tuple of tuples, and
    whether the triangle keeps the surface's orientation (not inverted nor degenerate)."""
    triangles, gradients = mesh[0], mesh[1]
    a, b, c = triangles[e, 0], triangles[e, 1], triangles[e, 2]
    g1x, g1y = gradients[e, 1, 0] * s1, gradients[e, 1, 1] * s2
    g2x, g2y = gradients[e, 2, 0] * s1, gradients[e, 2, 1] * s2
    d1 = (X[b, 0] - X[a, 0], X[b, 1] - X[a, 1], X[b, 2] - X[a, 2])
    d2 = (X[c, 0] - X[a, 0], X[c, 1] - X[a, 1], X[c, 2] - X[a, 2])
    f1 = (d1[0] * g1x + d2[0] * g2x, d1[1] * g1x + d2[1] * g2x, d1[2] * g1x + d2[2] * g2x)
    f2 = (d1[0] * g1y + d2[0] * g2y, d1[1] * g1y + d2[1] * g2y, d1[2] * g1y + d2[2] * g2y)
    # the triangle's normal f1 x f2 against the surface's, J[:, 0] x J[:, 1] at node a
    n = (
        J[a, 1, 0] * J[a, 2, 1] - J[a, 2, 0] * J[a, 1, 1],
        J[a, 2, 0] * J[a, 0, 1] - J[a, 0, 0] * J[a, 2, 1],
        J[a, 0, 0] * J[a, 1, 1] - J[a, 1, 0] * J[a, 0, 1],
    )
    orientation = (
        (f1[1] * f2[2] - f1[2] * f2[1]) * n[0]
        + (f1[2] * f2[0] - f1[0] * f2[2]) * n[1]
        + (f1[0] * f2[1] - f1[1] * f2[0]) * n[2]
    )
    return f1, f2, orientation > 0.0


@numba.njit(cache=True, fastmath=FASTMATH, inline="always")
def _strain(f1, f2, lame_lambda, lame_mu):
    """``(J, C^-1 as (i11, i12, i22), s = lambda ln J - mu)`` of ``C = F_e^T F_e``, ``F_e``
    of columns ``f1``, ``f2``; ``J = sqrt(det C)``."""
    C11 = f1[0] * f1[0] + f1[1] * f1[1] + f1[2] * f1[2]
    C12 = f1[0] * f2[0] + f1[1] * f2[1] + f1[2] * f2[2]
    C22 = f2[0] * f2[0] + f2[1] * f2[1] + f2[2] * f2[2]
    det = C11 * C22 - C12 * C12
    inv = 1.0 / det
    jac = np.sqrt(det)
    return jac, C22 * inv, -C12 * inv, C11 * inv, lame_lambda * np.log(jac) - lame_mu


@numba.njit(cache=True, fastmath=FASTMATH)
def _chart_residual(contact, u, u_old, inv_dt, r, w, J, force):
    """``r_i = J_i^T f_i + w_i G_i (q_i - q_old_i) / dt`` with ``G_i = J_i^T J_i``, the
    weights ``w`` multiplied by the friction field first."""
    field = contact[0]
    for i in range(w.shape[0]):
        r[2 * i] = J[i, 0, 0] * force[i, 0] + J[i, 1, 0] * force[i, 1] + J[i, 2, 0] * force[i, 2]
        r[2 * i + 1] = (
            J[i, 0, 1] * force[i, 0] + J[i, 1, 1] * force[i, 1] + J[i, 2, 1] * force[i, 2]
        )
        w[i] *= field[i]
        dx = (u[2 * i] - u_old[2 * i]) * inv_dt
        dy = (u[2 * i + 1] - u_old[2 * i + 1]) * inv_dt
        g00 = J[i, 0, 0] ** 2 + J[i, 1, 0] ** 2 + J[i, 2, 0] ** 2
        g01 = J[i, 0, 0] * J[i, 0, 1] + J[i, 1, 0] * J[i, 1, 1] + J[i, 2, 0] * J[i, 2, 1]
        g11 = J[i, 0, 1] ** 2 + J[i, 1, 1] ** 2 + J[i, 2, 1] ** 2
        r[2 * i] += w[i] * (g00 * dx + g01 * dy)
        r[2 * i + 1] += w[i] * (g01 * dx + g11 * dy)


@numba.njit(cache=True, fastmath=FASTMATH)
def residual(mesh, material, bands, chart, contact, u, u_old, inv_dt, r, w, geo):
    """Fill ``r`` ``(n_dofs,)`` with ``R(u)``, ``w`` ``(n_nodes,)`` with the weights and
    ``geo``'s forces with the 3-D elastic forces ``dPhi/dp``. False, leaving ``r`` unusable,
    if an element is inverted or degenerate."""
    triangles, gradients, areas, element_band = mesh
    lame_mu, lame_lambda = material
    sx, sy, omega = bands
    chart_points(chart, u, geo, False)
    X, J, force = geo[0], geo[1], geo[3]
    reference = contact[1]
    w[:] = 0.0
    force[:, :] = 0.0
    for e in range(triangles.shape[0]):
        b = element_band[e]
        s1, s2 = sx[b], sy[b]
        f1, f2, valid = _deformation(mesh, e, X, J, s1, s2)
        if not valid:
            return False
        jac, i11, i12, i22, s = _strain(f1, f2, lame_lambda, lame_mu)
        a_ref = areas[e] / (s1 * s2)
        # A' times column j of P, times 1 / c_j: the force on node k is -(P1 G_kx + P2 G_ky)
        p1 = (
            a_ref * s1 * (lame_mu * f1[0] + s * (f1[0] * i11 + f2[0] * i12)),
            a_ref * s1 * (lame_mu * f1[1] + s * (f1[1] * i11 + f2[1] * i12)),
            a_ref * s1 * (lame_mu * f1[2] + s * (f1[2] * i11 + f2[2] * i12)),
        )
        p2 = (
            a_ref * s2 * (lame_mu * f2[0] + s * (f1[0] * i12 + f2[0] * i22)),
            a_ref * s2 * (lame_mu * f2[1] + s * (f1[1] * i12 + f2[1] * i22)),
            a_ref * s2 * (lame_mu * f2[2] + s * (f1[2] * i12 + f2[2] * i22)),
        )
        weight = omega[b] * (areas[e] if reference else a_ref * jac)
        for k in range(3):
            node = triangles[e, k]
            gx, gy = gradients[e, k, 0], gradients[e, k, 1]
            for a in range(3):
                force[node, a] += p1[a] * gx + p2[a] * gy
            w[node] += weight
    _chart_residual(contact, u, u_old, inv_dt, r, w, J, force)
    return True


@numba.njit(cache=True, fastmath=FASTMATH)
def weights(mesh, bands, chart, contact, u, w, geo):
    """Fill ``w`` ``(n_nodes,)`` with the friction weights of ``u``; False if an element is
    inverted or degenerate."""
    triangles, _, areas, element_band = mesh
    sx, sy, omega = bands
    chart_points(chart, u, geo, False)
    X, J = geo[0], geo[1]
    field, reference = contact
    w[:] = 0.0
    for e in range(triangles.shape[0]):
        b = element_band[e]
        f1, f2, valid = _deformation(mesh, e, X, J, 1.0, 1.0)
        if not valid:
            return False
        area = areas[e] if reference else areas[e] * _strain(f1, f2, 0.0, 0.0)[0]
        for k in range(3):
            w[triangles[e, k]] += omega[b] * area
    for i in range(w.shape[0]):
        w[i] *= field[i]
    return True


@numba.njit(cache=True, fastmath=FASTMATH, inline="always")
def _add(out, p, row, column, value):
    """``dR_row / du_column += value`` in the banded LU layout of ``sheet.banded``."""
    out[column, 2 * p + row - column] += value


@numba.njit(cache=True, fastmath=FASTMATH)
def _friction_rates(J, u, u_old, inv_dt):
    """``G_i (q_i - q_old_i) / dt`` ``(n_nodes, 2)``."""
    rates = np.empty((J.shape[0], 2))
    for i in range(J.shape[0]):
        for a in range(2):
            acc = 0.0
            for b in range(2):
                g = J[i, 0, a] * J[i, 0, b] + J[i, 1, a] * J[i, 1, b] + J[i, 2, a] * J[i, 2, b]
                acc += g * (u[2 * i + b] - u_old[2 * i + b])
            rates[i, a] = acc * inv_dt
    return rates


@numba.njit(cache=True, fastmath=FASTMATH)
def _add_node_terms(geo, w, u, u_old, inv_dt, out, p):
    """The diagonal blocks: the chart's curvature ``sum_a f_ia H_i[a]`` and the friction's
    ``w_i (G_i + dG_i/dq (q_i - q_old_i)) / dt``."""
    J, H, force = geo[1], geo[2], geo[3]
    for i in range(w.shape[0]):
        for a in range(2):
            for c in range(2):
                value = 0.0
                for k in range(3):
                    value += force[i, k] * H[i, k, a, c]
                friction = 0.0
                for k in range(3):
                    friction += J[i, k, a] * J[i, k, c]
                    for b in range(2):
                        slope = H[i, k, a, c] * J[i, k, b] + J[i, k, a] * H[i, k, b, c]
                        friction += slope * (u[2 * i + b] - u_old[2 * i + b])
                _add(out, p, 2 * i + a, 2 * i + c, value + w[i] * inv_dt * friction)


@numba.njit(cache=True, fastmath=FASTMATH)
def tangent(mesh, material, bands, chart, contact, u, u_old, inv_dt, out, p, geo):
    """Add the consistent tangent ``dR/du`` to ``out`` ``(n_dofs, 3 p + 1)`` in banded
    column storage (``out[j, 2 p + i - j] = dR_i/du_j``, ``p`` the dof half-bandwidth).
    Arguments as for :func:`residual`, whose ``R`` this differentiates; no element may be
    inverted."""
    triangles, gradients, areas, element_band = mesh
    lame_mu, lame_lambda = material
    sx, sy, omega = bands
    field, reference = contact
    w = np.empty(field.shape[0])
    residual(mesh, material, bands, chart, contact, u, u_old, inv_dt, np.empty(u.shape[0]), w, geo)
    chart_points(chart, u, geo, True)
    X, J = geo[0], geo[1]
    rates = _friction_rates(J, u, u_old, inv_dt)
    g, h, jh, pi = np.empty((3, 2)), np.empty((3, 3)), np.empty((3, 2)), np.empty((3, 3))
    block = np.empty((3, 3))
    for e in range(triangles.shape[0]):
        b = element_band[e]
        s1, s2 = sx[b], sy[b]
        f1, f2, _ = _deformation(mesh, e, X, J, s1, s2)
        jac, i11, i12, i22, s = _strain(f1, f2, lame_lambda, lame_mu)
        a_ref = areas[e] / (s1 * s2)
        b1 = (f1[0] * i11 + f2[0] * i12, f1[1] * i11 + f2[1] * i12, f1[2] * i11 + f2[2] * i12)
        b2 = (f1[0] * i12 + f2[0] * i22, f1[1] * i12 + f2[1] * i22, f1[2] * i12 + f2[2] * i22)
        for x in range(3):
            for y in range(3):
                pi[x, y] = b1[x] * f1[y] + b2[x] * f2[y]
        for k in range(3):
            node = triangles[e, k]
            g[k, 0], g[k, 1] = gradients[e, k, 0] * s1, gradients[e, k, 1] * s2
            for x in range(3):
                h[k, x] = b1[x] * g[k, 0] + b2[x] * g[k, 1]
            for c in range(2):
                jh[k, c] = (
                    J[node, 0, c] * h[k, 0] + J[node, 1, c] * h[k, 1] + J[node, 2, c] * h[k, 2]
                )
        area_rate = 0.0 if reference else omega[b] * a_ref * jac
        for k in range(3):
            nk = triangles[e, k]
            for m in range(3):
                nm = triangles[e, m]
                gg = lame_mu * (g[k, 0] * g[m, 0] + g[k, 1] * g[m, 1])
                gcg = s * (
                    g[m, 0] * (i11 * g[k, 0] + i12 * g[k, 1])
                    + g[m, 1] * (i12 * g[k, 0] + i22 * g[k, 1])
                )
                for x in range(3):
                    for y in range(3):
                        v = gcg * ((1.0 if x == y else 0.0) - pi[x, y])
                        v += -s * h[m, x] * h[k, y] + lame_lambda * h[k, x] * h[m, y]
                        block[x, y] = a_ref * (v + (gg if x == y else 0.0))
                for a in range(2):
                    for c in range(2):
                        value = 0.0
                        for x in range(3):
                            for y in range(3):
                                value += J[nk, x, a] * block[x, y] * J[nm, y, c]
                        value += field[nk] * area_rate * rates[nk, a] * jh[m, c]
                        _add(out, p, 2 * nk + a, 2 * nm + c, value)
    _add_node_terms(geo, w, u, u_old, inv_dt, out, p)
