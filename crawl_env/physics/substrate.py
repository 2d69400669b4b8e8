"""Substrates: the ground a body lies on, as a friction field and a surface.

A body's state is a point ``q = (x, y)`` per node in a chart of its surface: the plane's
coordinates on flat ground, the planar coordinates under a height field ``z = h(x, y)``,
arc length on a cylinder, stereographic coordinates on a sphere. Both parts of a substrate
are functions of ``q``, evaluated inside the bodies' implicit steps, and smooth (``C^inf``
for every preset, ``C^1`` for a user grid) so that Newton's method converges on them:

* a **friction field** ``m(q) > 0`` multiplies both friction coefficients of a material
  point where it is, and composes with a body's own multipliers (lifting) by product;
  ``friction_at`` gives ``m`` and its gradient (the Newton matrix needs it);
* a **surface** is the chart ``X(q)`` into 3-D; ``surface_at`` gives ``X``, its Jacobian
  ``J = dX/dq: (3, 2)`` and its second derivatives ``H = d^2 X / dq dq: (3, 2, 2)``. Lengths,
  angles and velocities are those of ``X``; the metric is ``G = J^T J``.

Why these charts: under isotropic friction a friction force ``-w v`` with ``v = J dq/dt`` is,
in the chart, ``-w G dq/dt``. Where a translation or a rotation of ``q`` is a symmetry of
the surface, a backward-Euler step ``w G (q_new - q_old) / dt = Q(q_new)`` with the internal
forces' generalised ``Q = -dPhi/dq`` summing to zero along it keeps ``sum_i w_i q_i`` fixed
along it to round-off, exactly as on the plane, provided ``G`` is constant along it:

* plane: ``G = I``, both components;
* washboard and ratchet ``h(x)`` (ridges along ``y``): ``G_yy = 1`` and ``G_xy = 0``: ``y``;
* cylinder in arc-length coordinates (axial, around): ``G = I``, the axial centroid and the
  weighted mean angle about the axis (``around / radius``);
* sphere: no symmetry of ``q``; the constraint is on velocities only (see MODEL).

The numba kernels take a part as ``(kind, params, table)``: an integer code, a float64
vector of scalars and a float64 matrix (rows of modes, patches or grid values), built by
the classes below (``FrictionField.packed()``, ``Surface.packed()``). ``Substrate`` pairs
one of each; ``as_substrate`` reads the ``substrate=`` keyword of the envs (None, a preset
name, a dict, or a ``Substrate``). Flat, uniform ground is the default, and a body on it
must step exactly as without a substrate (the bodies keep their flat kernels for it).

Conventions: angles in radians from ``+x``; lengths in body lengths; ``mirrored()`` is the
same part under ``x -> -x`` (for symmetry tests: a mirrored body on a mirrored substrate
moves as the mirror image).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from crawl_env.physics.checks import check_int, check_real
from crawl_env.physics.kernels import REDUCTION_MAX, reduced_sin_cos, sin_cos

# kinds of friction fields and of surfaces (the kernels' integer codes)
UNIFORM, STRIPES, GRADIENT, PATCHES, TEXTURE, GRID = range(6)
PLANE, WASHBOARD, RATCHET, TERRAIN, CYLINDER, SPHERE = range(6)
SCALE = 1e6  # lengths and wave numbers lie in [1 / SCALE, SCALE], as every keyword
FRICTION_PARAMS, SURFACE_PARAMS = 4, 5  # the lengths of the packed parameter vectors
EMPTY = np.zeros((0, 4))


# ----------------------------------------------------------------------------- kernels


@njit(cache=True)
def friction_at(kind, params, table, qx, qy, out):
    """``out[:] = (m, dm/dx, dm/dy)`` of the friction field at ``q = (qx, qy)``.

    ``params``/``table`` as packed by the field's class (see each class).
    """
    out[0], out[1], out[2] = _friction_point(kind, params, table, qx, qy)


@njit(cache=True, inline="always")
def _friction_point(kind, params, table, qx, qy):
    """``(m, dm/dx, dm/dy)`` of ``friction_at``."""
    if kind == UNIFORM:
        return 1.0, 0.0, 0.0
    if kind == STRIPES:
        return _stripes(params, qx, qy)
    if kind == GRADIENT:
        return _gradient(params, qx, qy)
    if kind == PATCHES:  # exp(sum_k log m_k exp(-|q - c_k|^2 / (2 r_k^2)))
        return _exp_sum_of_bumps(table, qx, qy)
    if kind == TEXTURE:  # exp(sum_j a_j cos(k_j . q + phi_j))
        f, fx, fy = _sum_of_modes(table, qx, qy)[:3]
        m = math.exp(f)
        return m, m * fx, m * fy
    return _exp_grid(params, table, qx, qy)  # GRID: exp of a Catmull-Rom interpolant of log m


@njit(cache=True, inline="always")
def _stripes(params, qx, qy):
    """``1 + c sin(2 pi s / period)``, ``s`` along ``(cos a, sin a)``."""
    k, c, ex, ey = 2.0 * np.pi / params[0], params[1], params[2], params[3]
    sn, cs = sin_cos(k * (ex * qx + ey * qy))
    slope = c * k * cs
    return 1.0 + c * sn, slope * ex, slope * ey


@njit(cache=True, inline="always")
def _gradient(params, qx, qy):
    """``floor + eps softplus((1 + g s - floor) / eps)``: ``1 + g s`` above the floor."""
    g, ex, ey, floor = params[0], params[1], params[2], params[3]
    eps = 0.25 * floor
    u = 1.0 + g * (ex * qx + ey * qy)
    z = (u - floor) / eps
    if z > 40.0:  # eps exp(-z) is below half an ulp of u > 40 eps, and 1 + exp(-z) is 1
        m, sigmoid = u, 1.0
    elif z > 30.0:  # floor + eps z is u: written so that m is u to the last bit
        e = math.exp(-z)
        m, sigmoid = u + eps * math.log1p(e), 1.0 / (1.0 + e)
    else:
        e = math.exp(z)
        m, sigmoid = floor + eps * math.log1p(e), 1.0 - 1.0 / (1.0 + e)
    return m, sigmoid * g * ex, sigmoid * g * ey


@njit(cache=True, inline="always")
def _exp_sum_of_bumps(table, qx, qy):
    s, sx, sy = 0.0, 0.0, 0.0
    for k in range(table.shape[0]):
        dx, dy = qx - table[k, 0], qy - table[k, 1]
        inv = 1.0 / (table[k, 2] * table[k, 2])
        b = table[k, 3] * math.exp(-0.5 * (dx * dx + dy * dy) * inv)
        s += b
        sx -= b * dx * inv
        sy -= b * dy * inv
    m = math.exp(s)
    return m, m * sx, m * sy


@njit(cache=True, inline="always")
def _sum_of_modes(table, qx, qy):
    """``(f, f_x, f_y, f_xx, f_xy, f_yy, f_xxx, f_xxy, f_xyy, f_yyy)`` of ``sum_j a_j cos(k_j
    . q + phi_j)`` (table rows ``kx, ky, phi, a``): one cosine and one sine a mode."""
    f, fx, fy, fxx, fxy, fyy = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    fxxx, fxxy, fxyy, fyyy = 0.0, 0.0, 0.0, 0.0
    for j in range(table.shape[0]):
        kx, ky, a = table[j, 0], table[j, 1], table[j, 3]
        phase = kx * qx + ky * qy + table[j, 2]
        sn, cs = sin_cos(phase)
        c, s = a * cs, a * sn
        f += c
        fx -= s * kx
        fy -= s * ky
        fxx -= c * kx * kx
        fxy -= c * kx * ky
        fyy -= c * ky * ky
        fxxx += s * kx * kx * kx
        fxxy += s * kx * kx * ky
        fxyy += s * kx * ky * ky
        fyyy += s * ky * ky * ky
    return f, fx, fy, fxx, fxy, fyy, fxxx, fxxy, fxyy, fyyy


@njit(cache=True)
def sum_of_modes_many(table, q, out, order):
    """``out[:, i] = _sum_of_modes(table, q_i)`` for every row of ``q: (n, 2)``, ``out: (10,
    n)`` (``order = 1``: the first three rows only), the same values to the last bit: a
    point's phases in one loop, their sines and cosines in another, which vectorises (the
    solver's texture and terrain), then the sums, in the same order."""
    n, n_modes = q.shape[0], table.shape[0]
    columns = np.empty((7, n_modes))
    for j in range(n_modes):
        for d in range(4):
            columns[d, j] = table[j, d]
    kx, ky, phi, a, sn, cs, phase = columns
    for i in range(n):
        qx, qy = q[i, 0], q[i, 1]
        inside = True
        for j in range(n_modes):
            phase[j] = kx[j] * qx + ky[j] * qy + phi[j]
            inside &= abs(phase[j]) <= REDUCTION_MAX
        if inside:
            for j in range(n_modes):
                sn[j], cs[j] = reduced_sin_cos(phase[j])
        else:
            for j in range(n_modes):
                sn[j], cs[j] = sin_cos(phase[j])
        f, fx, fy, fxx, fxy, fyy = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
        fxxx, fxxy, fxyy, fyyy = 0.0, 0.0, 0.0, 0.0
        if order == 1:
            for j in range(n_modes):
                c, s = a[j] * cs[j], a[j] * sn[j]
                f += c
                fx -= s * kx[j]
                fy -= s * ky[j]
        else:
            for j in range(n_modes):
                c, s = a[j] * cs[j], a[j] * sn[j]
                f += c
                fx -= s * kx[j]
                fy -= s * ky[j]
                fxx -= c * kx[j] * kx[j]
                fxy -= c * kx[j] * ky[j]
                fyy -= c * ky[j] * ky[j]
                fxxx += s * kx[j] * kx[j] * kx[j]
                fxxy += s * kx[j] * kx[j] * ky[j]
                fxyy += s * kx[j] * ky[j] * ky[j]
                fyyy += s * ky[j] * ky[j] * ky[j]
        out[0, i], out[1, i], out[2, i], out[3, i], out[4, i] = f, fx, fy, fxx, fxy
        out[5, i], out[6, i], out[7, i], out[8, i], out[9, i] = fyy, fxxx, fxxy, fxyy, fyyy


@njit(cache=True)
def friction_many(kind, params, table, q, out, modes):
    """``friction_at`` at every row of ``q: (n, 2)`` into ``out: (n, 3)``, the same values:
    one loop per kind over the points (a call, or the test of the kind, per point would
    cost more than most fields), a texture's modes summed over all the points at once
    (``sum_of_modes_many``, scratch ``modes: (10, n)``)."""
    n = q.shape[0]
    if kind == UNIFORM:
        for i in range(n):
            out[i, 0], out[i, 1], out[i, 2] = 1.0, 0.0, 0.0
    elif kind == STRIPES:
        for i in range(n):
            out[i, 0], out[i, 1], out[i, 2] = _stripes(params, q[i, 0], q[i, 1])
    elif kind == GRADIENT:
        for i in range(n):
            out[i, 0], out[i, 1], out[i, 2] = _gradient(params, q[i, 0], q[i, 1])
    elif kind == PATCHES:
        for i in range(n):
            out[i, 0], out[i, 1], out[i, 2] = _exp_sum_of_bumps(table, q[i, 0], q[i, 1])
    elif kind == TEXTURE:
        sum_of_modes_many(table, q, modes, 1)
        for i in range(n):
            m = math.exp(modes[0, i])
            out[i, 0], out[i, 1], out[i, 2] = m, m * modes[1, i], m * modes[2, i]
    else:
        for i in range(n):
            out[i, 0], out[i, 1], out[i, 2] = _exp_grid(params, table, q[i, 0], q[i, 1])


@njit(cache=True, inline="always")
def _catmull_rom(t):
    """Weights of the four nodes ``i-1 .. i+2`` at ``t in [0, 1)`` and their derivatives."""
    t2, t3 = t * t, t * t * t
    w = (
        0.5 * (-t3 + 2.0 * t2 - t),
        0.5 * (3.0 * t3 - 5.0 * t2 + 2.0),
        0.5 * (-3.0 * t3 + 4.0 * t2 + t),
        0.5 * (t3 - t2),
    )
    d = (
        0.5 * (-3.0 * t2 + 4.0 * t - 1.0),
        0.5 * (9.0 * t2 - 10.0 * t),
        0.5 * (-9.0 * t2 + 8.0 * t + 1.0),
        0.5 * (3.0 * t2 - 2.0 * t),
    )
    return w, d


@njit(cache=True, inline="always")
def _exp_grid(params, table, qx, qy):
    """Bicubic Catmull-Rom interpolation of ``log m`` on the grid ``table[i, j]`` at
    ``(x0 + i dx, y0 + j dy)``, the lattice extended by its edge values (``C^1``)."""
    x0, y0, dx, dy = params[0], params[1], params[2], params[3]
    nx, ny = table.shape[0], table.shape[1]
    u, v = (qx - x0) / dx, (qy - y0) / dy
    i, j = int(math.floor(u)), int(math.floor(v))
    wu, du = _catmull_rom(u - i)
    wv, dv = _catmull_rom(v - j)
    f, fu, fv = 0.0, 0.0, 0.0
    for a in range(4):
        ia = min(max(i - 1 + a, 0), nx - 1)
        for b in range(4):
            value = table[ia, min(max(j - 1 + b, 0), ny - 1)]
            f += wu[a] * wv[b] * value
            fu += du[a] * wv[b] * value
            fv += wu[a] * dv[b] * value
    m = math.exp(f)
    return m, m * fu / dx, m * fv / dy


@njit(cache=True)
def surface_at(kind, params, table, qx, qy, X, J, H):
    """The chart at ``q``: ``X: (3,)``, ``J = dX/dq: (3, 2)``, ``H = d^2X/dq^2: (3, 2, 2)``."""
    X[:] = 0.0
    J[:, :] = 0.0
    H[:, :, :] = 0.0
    X[0], X[1] = qx, qy
    J[0, 0], J[1, 1] = 1.0, 1.0
    if kind == PLANE:
        return
    if kind == CYLINDER or kind == SPHERE:
        _round_chart(kind, params, qx, qy, X, J, H)
        return
    h, hx, hy, hxx, hxy, hyy = _height(kind, params, table, qx, qy)[:6]
    X[2] = h
    J[2, 0], J[2, 1] = hx, hy
    H[2, 0, 0], H[2, 0, 1], H[2, 1, 0], H[2, 1, 1] = hxx, hxy, hxy, hyy


@njit(cache=True, inline="always")
def _height(kind, params, table, qx, qy):
    """``(h, h_x, h_y, h_xx, h_xy, h_yy, h_xxx, h_xxy, h_xyy, h_yyy)`` of a height field (the
    normal's second derivatives need the third ones), in one pass of its trigonometry."""
    if kind == TERRAIN:
        return _sum_of_modes(table, qx, qy)
    a, k, ex, ey = params[0], params[1], params[2], params[3]
    theta = k * (ex * qx + ey * qy)
    s, c = sin_cos(theta)
    if kind == WASHBOARD:  # a sin(theta)
        f, f1, f2, f3 = a * s, a * c, -a * s, -a * c
    else:  # RATCHET: a atan2(r sin, 1 - r cos) / asin(r), the sum of r^n sin(n theta) / n
        r = params[4]
        den = 1.0 - 2.0 * r * c + r * r
        scale = a / math.asin(r)
        f = scale * math.atan2(r * s, 1.0 - r * c)
        f1 = scale * (r * c - r * r) / den
        f2 = scale * (-r * s * den - (r * c - r * r) * 2.0 * r * s) / (den * den)
        # f''' = scale r (r^2 - 1) ((1 + r^2) cos - 2 r (1 + sin^2)) / den^3
        f3 = scale * r * (r * r - 1.0) * ((1.0 + r * r) * c - 2.0 * r * (1.0 + s * s)) / den**3
    k3 = f3 * k * k * k
    return (
        f,
        f1 * k * ex,
        f1 * k * ey,
        f2 * k * k * ex * ex,
        f2 * k * k * ex * ey,
        f2 * k * k * ey * ey,
        k3 * ex * ex * ex,
        k3 * ex * ex * ey,
        k3 * ex * ey * ey,
        k3 * ey * ey * ey,
    )


@njit(cache=True, inline="always")
def chart_at(kind, params, table, qx, qy, X, J):
    """``X: (3,)`` and ``J = dX/dq: (3, 2)`` of the chart at ``q``, as ``surface_at`` gives
    them, without the second derivatives (a few times cheaper on the round charts: for
    residuals, which need no ``H``)."""
    if kind == CYLINDER or kind == SPHERE:
        _round_chart_first_order(kind, params, qx, qy, X, J)
        return
    X[0], X[1] = qx, qy
    J[0, 0], J[0, 1], J[1, 0], J[1, 1] = 1.0, 0.0, 0.0, 1.0
    if kind == PLANE:
        X[2], J[2, 0], J[2, 1] = 0.0, 0.0, 0.0
        return
    h, hx, hy = _height(kind, params, table, qx, qy)[:3]
    X[2], J[2, 0], J[2, 1] = h, hx, hy


@njit(cache=True, inline="always")
def _round_chart_first_order(kind, params, qx, qy, X, J):
    """``X`` and ``J`` of the cylinder and the sphere: the first-order part of
    ``_round_chart``, unrolled, for ``chart_at`` (the same values to round-off)."""
    R = params[0]
    if kind == CYLINDER:
        ex, ey = params[1], params[2]
        along, around = ex * qx + ey * qy, -ey * qx + ex * qy
        phi = around * (1.0 / R)
        s, c = sin_cos(phi)
        # X = along e + R sin(phi) e_perp + (R cos(phi) - R) z, e_perp = (-ey, ex)
        X[0], X[1], X[2] = along * ex - R * s * ey, along * ey + R * s * ex, R * (c - 1.0)
        # d/d(around) of (R s e_perp + R (c - 1) z) = c e_perp - s z; d(around)/dq = e_perp
        J[0, 0], J[0, 1] = ex * ex - c * ey * -ey, ex * ey - c * ey * ex
        J[1, 0], J[1, 1] = ey * ex + c * ex * -ey, ey * ey + c * ex * ex
        J[2, 0], J[2, 1] = -s * -ey, -s * ex
        return
    # SPHERE: sigma = 1 / (1 + |q|^2 / (4 R^2)); X = (sigma q, 2 R (sigma - 1))
    rho2 = qx * qx + qy * qy
    inv_r2 = 1.0 / (R * R)  # one division: the charts are in the solver's hottest loop
    sigma = 1.0 / (1.0 + 0.25 * rho2 * inv_r2)
    dsx, dsy = -0.5 * sigma * sigma * qx * inv_r2, -0.5 * sigma * sigma * qy * inv_r2
    X[0], X[1], X[2] = sigma * qx, sigma * qy, 2.0 * R * (sigma - 1.0)
    J[0, 0], J[0, 1] = dsx * qx + sigma, dsy * qx + 0.0
    J[1, 0], J[1, 1] = dsx * qy + 0.0, dsy * qy + sigma
    J[2, 0], J[2, 1] = 2.0 * R * dsx, 2.0 * R * dsy


@njit(cache=True)
def _round_chart(kind, params, qx, qy, X, J, H):
    """The cylinder (axis along ``(cos a, sin a)``, arc-length chart, top at ``q = 0``) and
    the sphere (stereographic chart from the bottom pole, top at ``q = 0``, centre at
    ``(0, 0, -R)``)."""
    R = params[0]
    if kind == CYLINDER:
        ex, ey = params[1], params[2]
        along, around = ex * qx + ey * qy, -ey * qx + ex * qy
        inv_r = 1.0 / R
        phi = around * inv_r
        s, c = sin_cos(phi)
        # X = along e + R sin(phi) e_perp + (R cos(phi) - R) z, e_perp = (-ey, ex)
        X[0], X[1], X[2] = along * ex - R * s * ey, along * ey + R * s * ex, R * (c - 1.0)
        # d/d(around) of (R s e_perp + R (c - 1) z) = c e_perp - s z; d2 = -(s e_perp + c z) / R
        d_along, d_around = (ex, ey), (-ey, ex)
        for b in range(2):
            J[0, b] = ex * d_along[b] - c * ey * d_around[b]
            J[1, b] = ey * d_along[b] + c * ex * d_around[b]
            J[2, b] = -s * d_around[b]
        for b in range(2):
            for g in range(2):
                w = d_around[b] * d_around[g] * inv_r
                H[0, b, g] = s * ey * w
                H[1, b, g] = -s * ex * w
                H[2, b, g] = -c * w
        return
    # SPHERE: sigma = 1 / (1 + |q|^2 / (4 R^2)); X = (sigma q, 2 R (sigma - 1))
    q = (qx, qy)
    rho2 = qx * qx + qy * qy
    inv_r2 = 1.0 / (R * R)
    sigma = 1.0 / (1.0 + 0.25 * rho2 * inv_r2)
    ds = (-0.5 * sigma * sigma * qx * inv_r2, -0.5 * sigma * sigma * qy * inv_r2)
    X[0], X[1], X[2] = sigma * qx, sigma * qy, 2.0 * R * (sigma - 1.0)
    for b in range(2):
        J[0, b] = ds[b] * qx + (sigma if b == 0 else 0.0)
        J[1, b] = ds[b] * qy + (sigma if b == 1 else 0.0)
        J[2, b] = 2.0 * R * ds[b]
    for b in range(2):
        for g in range(2):
            # d2 sigma / dq_b dq_g = (sigma^3 q_b q_g / R^2 - sigma^2 delta_bg) / (2 R^2)
            delta = 1.0 if b == g else 0.0
            dss = (sigma**3 * (q[b] * q[g]) * inv_r2 - sigma * sigma * delta) * (0.5 * inv_r2)
            for a in range(2):
                H[a, b, g] = (
                    dss * q[a] + ds[b] * (1.0 if a == g else 0.0) + ds[g] * (1.0 if a == b else 0.0)
                )
            H[2, b, g] = 2.0 * R * dss


@njit(cache=True)
def normal_at(kind, params, table, qx, qy, X, J, H, order, n, dn, ddn):
    """The unit normal ``n: (3,)`` at ``q``, oriented as ``J_x x J_y`` (up; away from a
    round surface's centre), ``dn = dn/dq: (3, 2)`` and, if ``order >= 2``, ``ddn =
    d^2 n/dq^2: (3, 2, 2)`` (else left alone), from ``surface_at``'s ``X, J, H`` at the same
    ``q``. An angle measured about the normal needs ``dn`` in its force and ``ddn`` in its
    Newton matrix."""
    if kind == PLANE:
        n[0], n[1], n[2] = 0.0, 0.0, 1.0
        dn[:, :] = 0.0
        if order >= 2:
            ddn[:, :, :] = 0.0
        return
    if kind == CYLINDER or kind == SPHERE:
        # n = (X - C) / R from the centre C (the nearest point of the axis on the cylinder,
        # whose axial component is removed): dn = J / R, ddn = H / R likewise
        R = params[0]
        ex, ey = (params[1], params[2]) if kind == CYLINDER else (0.0, 0.0)
        axis = (ex, ey, 0.0)
        along = ex * X[0] + ey * X[1]
        for a in range(3):
            n[a] = (X[a] - along * axis[a]) / R + (1.0 if a == 2 else 0.0)
            for b in range(2):
                dn[a, b] = (J[a, b] - (ex * J[0, b] + ey * J[1, b]) * axis[a]) / R
                if order >= 2:
                    for g in range(2):
                        ddn[a, b, g] = (H[a, b, g] - (ex * H[0, b, g] + ey * H[1, b, g])
                                        * axis[a]) / R  # fmt: skip
        return
    _height_normal(J, H, _height(kind, params, table, qx, qy)[6:], order, n, dn, ddn)


@njit(cache=True, inline="always")
def _height_normal(J, H, third, order, n, dn, ddn):
    """``normal_at`` of a height field: ``n = N / |N|``, ``N = (-h_x, -h_y, 1)``, from the
    height's derivatives in ``J``, ``H`` and ``third = (h_xxx, h_xxy, h_xyy, h_yyy)``."""
    hx, hy, hxx, hxy, hyy = J[2, 0], J[2, 1], H[2, 0, 0], H[2, 0, 1], H[2, 1, 1]
    inv = 1.0 / math.sqrt(hx * hx + hy * hy + 1.0)
    n[0], n[1], n[2] = -hx * inv, -hy * inv, inv
    # N_b = -(h_xb, h_yb, 0); dn_b = (N_b - n (n . N_b)) / |N|
    dN = ((-hxx, -hxy), (-hxy, -hyy), (0.0, 0.0))
    p0 = n[0] * dN[0][0] + n[1] * dN[1][0]
    p1 = n[0] * dN[0][1] + n[1] * dN[1][1]
    dn[0, 0], dn[1, 0], dn[2, 0] = (
        (dN[0][0] - n[0] * p0) * inv,
        (dN[1][0] - n[1] * p0) * inv,
        -n[2] * p0 * inv,
    )
    dn[0, 1], dn[1, 1], dn[2, 1] = (
        (dN[0][1] - n[0] * p1) * inv,
        (dN[1][1] - n[1] * p1) * inv,
        -n[2] * p1 * inv,
    )
    if order >= 2:
        _height_normal_second(H, third, n, dn, ddn)


@njit(cache=True, inline="always")
def _height_normal_second(H, third, n, dn, ddn):
    """``ddn`` of a height field from its ``n`` and ``dn`` (``_height_normal``), ``H`` and
    ``third = (h_xxx, h_xxy, h_xyy, h_yyy)`` (``1 / |N| = n_z``)."""
    hxx, hxy, hyy = H[2, 0, 0], H[2, 0, 1], H[2, 1, 1]
    inv = n[2]
    dN = ((-hxx, -hxy), (-hxy, -hyy), (0.0, 0.0))
    p0 = n[0] * dN[0][0] + n[1] * dN[1][0]
    p1 = n[0] * dN[0][1] + n[1] * dN[1][1]
    hxxx, hxxy, hxyy, hyyy = third
    for b in range(2):
        for g in range(2):
            # ddn_bg = [N_bg - n (n . N_bg + dn_g . N_b) - dn_g (n . N_b) - dn_b (n . N_g)]
            # / |N|, with N_bg = -(h_xbg, h_ybg, 0) (symmetric: it depends on b + g)
            ys = b + g
            tx = -(hxxx if ys == 0 else (hxxy if ys == 1 else hxyy))
            ty = -(hxxy if ys == 0 else (hxyy if ys == 1 else hyyy))
            pb, pg = (p0 if b == 0 else p1), (p0 if g == 0 else p1)
            across = n[0] * tx + n[1] * ty + dn[0, g] * dN[0][b] + dn[1, g] * dN[1][b]
            ddn[0, b, g] = (tx - n[0] * across - dn[0, g] * pb - dn[0, b] * pg) * inv
            ddn[1, b, g] = (ty - n[1] * across - dn[1, g] * pb - dn[1, b] * pg) * inv
            ddn[2, b, g] = (-n[2] * across - dn[2, g] * pb - dn[2, b] * pg) * inv


@njit(cache=True)
def _normals_many(kind, params, table, q, n, dn, ddn):
    X, J, H = np.empty(3), np.empty((3, 2)), np.empty((3, 2, 2))
    for i in range(q.shape[0]):
        surface_at(kind, params, table, q[i, 0], q[i, 1], X, J, H)
        normal_at(kind, params, table, q[i, 0], q[i, 1], X, J, H, 2, n[i], dn[i], ddn[i])


@njit(cache=True, inline="always")
def unpack(ground):
    """``(friction kind, params, table, surface kind, params, table)`` of a
    ``Substrate.kernel_array()`` (views into it)."""
    fk, sk = int(ground[0]), int(ground[1])
    fr, fc, sr, sc = int(ground[2]), int(ground[3]), int(ground[4]), int(ground[5])
    o = 6 + FRICTION_PARAMS + SURFACE_PARAMS
    ft = ground[o : o + fr * fc].reshape((fr, fc))
    st = ground[o + fr * fc : o + fr * fc + sr * sc].reshape((sr, sc))
    fp = ground[6 : 6 + FRICTION_PARAMS]
    sp = ground[6 + FRICTION_PARAMS : 6 + FRICTION_PARAMS + SURFACE_PARAMS]
    return fk, fp, ft, sk, sp, st


@njit(cache=True)
def _friction_many(kind, params, table, q, out):
    friction_many(kind, params, table, q, out, np.empty((10, q.shape[0])))


@njit(cache=True)
def _surface_many(kind, params, table, q, X, J, H):
    for i in range(q.shape[0]):
        surface_at(kind, params, table, q[i, 0], q[i, 1], X[i], J[i], H[i])


# ----------------------------------------------------------------------------- parts


def _direction(angle: float) -> tuple[float, float]:
    return math.cos(angle), math.sin(angle)


def _mirror_angle(angle: float) -> float:
    """The direction ``(cos a, sin a)`` under ``x -> -x``."""
    return math.pi - angle


def _random_modes(seed: int, n_modes: int, wavelength: float, std: float) -> np.ndarray:
    """Rows ``kx, ky, phi, a`` of ``n_modes`` plane waves of wave number ``2 pi /
    wavelength`` in random directions with random phases, ``a`` such that their sum has
    standard deviation ``std`` (a smooth isotropic random field)."""
    rng = np.random.default_rng(seed)
    angles = rng.uniform(0.0, 2.0 * np.pi, n_modes)
    k = 2.0 * np.pi / wavelength
    table = np.empty((n_modes, 4))
    table[:, 0], table[:, 1] = k * np.cos(angles), k * np.sin(angles)
    table[:, 2] = rng.uniform(0.0, 2.0 * np.pi, n_modes)
    table[:, 3] = std * math.sqrt(2.0 / n_modes)
    return table


def _mirror_modes(table: np.ndarray) -> np.ndarray:
    mirrored = table.copy()
    mirrored[:, 0] *= -1.0
    return mirrored


MAX_SLOPE = 1e3  # a surface's steepest slope: its metric's condition number <= 1 + 1e6


def _check_slope(surface, slope_per_amplitude: float, signed: bool = True) -> None:
    """``ValueError`` naming ``amplitude`` if ``surface``'s steepest slope, ``|amplitude|
    slope_per_amplitude``, exceeds ``MAX_SLOPE`` (steeper walls leave the chart's metric too
    ill-conditioned for the step's Newton iteration to resolve); ``signed``: the amplitude
    may be negative."""
    limit = MAX_SLOPE / slope_per_amplitude
    if abs(surface.amplitude) > limit:
        low = f"-{limit:.6g}" if signed else "0"
        raise ValueError(
            f"{surface.name} amplitude must be in [{low}, {limit:.6g}] at wavelength "
            f"{surface.wavelength:g} (a slope of at most {MAX_SLOPE:g}), got {surface.amplitude}"
        )


def _check_nyquist(part, spacing: float) -> None:
    """``part``'s shortest wavelength (its parameter ``part.wave``, if any) against the
    nodes' Nyquist limit, two spacings."""
    if part.wave is not None:
        why = f"twice the node spacing {spacing:g}: shorter waves fall between the nodes"
        _check_at_least(part, part.wave, getattr(part, part.wave), 2.0 * spacing, why)


def _check_round(surface, spacing: float) -> None:
    """A round surface's radius at least the node spacing."""
    why = f"the node spacing {spacing:g}: a segment spans at most a radian of it"
    _check_at_least(surface, "radius", surface.radius, spacing, why)


def _check_at_least(part, name: str, value: float, low: float, why: str) -> None:
    if value < low:
        raise ValueError(f"{part.name} {name} must be >= {low:.6g} ({why}), got {value:g}")


def _real_array(name: str, value, shape: str) -> np.ndarray:
    """``value`` as a float64 array (a copy only where numpy makes one), or a
    ``ValueError`` naming ``name`` if it is not real numbers of a regular shape."""
    try:
        raw = np.asarray(value)
    except ValueError:  # a ragged sequence
        raw = None
    if raw is None or raw.dtype.kind not in "iuf":
        raise ValueError(f"{name} must be {shape}, got {value!r}")
    return raw.astype(np.float64, copy=False)


def _check_modes(seed, wavelength, n_modes, mirror) -> None:
    check_int("seed", seed, 0)
    check_real("wavelength", wavelength, low=1.0 / SCALE, high=SCALE)
    check_int("n_modes", n_modes, 1, 256)
    if not isinstance(mirror, bool):
        raise ValueError(f"mirror must be True or False, got {mirror!r}")


class FrictionField:
    """A friction multiplier ``m(q) > 0``; subclasses are the presets."""

    kind: int
    name: str
    wave = None  # the parameter that is the field's shortest wavelength, if one is

    def packed(self) -> tuple[int, np.ndarray, np.ndarray]:
        """``(kind, params, table)`` for ``friction_at``."""
        return self.kind, np.zeros(4), EMPTY

    @property
    def is_uniform(self) -> bool:
        return False

    def mirrored(self) -> FrictionField:
        """The field under ``x -> -x``."""
        raise NotImplementedError

    def check_resolution(self, spacing: float, extent: float) -> None:
        """``ValueError`` naming the parameter if a chain of nodes ``spacing`` apart and
        ``extent`` long cannot resolve the field, for the friction acts at the nodes only:
        by default, no wavelength (the parameter ``wave`` names) below two spacings, the
        nodes' Nyquist limit (as for a wave's ``k_max``)."""
        _check_nyquist(self, spacing)

    def evaluate(self, q) -> tuple[np.ndarray, np.ndarray]:
        """``m: (...)`` and its gradient ``(..., 2)`` at points ``q: (..., 2)``."""
        q = np.asarray(q, dtype=np.float64)
        flat = np.ascontiguousarray(q.reshape(-1, 2))
        out = np.empty((flat.shape[0], 3))
        _friction_many(*self.packed(), flat, out)
        return out[:, 0].reshape(q.shape[:-1]), out[:, 1:].reshape(q.shape)


@dataclass(frozen=True)
class Uniform(FrictionField):
    """``m = 1`` everywhere (the default)."""

    kind = UNIFORM
    name = "uniform"

    @property
    def is_uniform(self) -> bool:
        return True

    def mirrored(self) -> Uniform:
        return self


@dataclass(frozen=True)
class Stripes(FrictionField):
    """``m = 1 + contrast sin(2 pi s / period)``, ``s`` along ``(cos angle, sin angle)``:
    stripes of high and low friction across that direction."""

    period: float = 0.25
    contrast: float = 0.5
    angle: float = 0.0
    kind = STRIPES
    name = "stripes"
    wave = "period"

    def __post_init__(self):
        check_real("period", self.period, low=1.0 / SCALE, high=SCALE)
        check_real("contrast", self.contrast, low=0.0, high=1.0, high_open=True)
        check_real("angle", self.angle, low=-SCALE, high=SCALE)

    def packed(self):
        return self.kind, np.array([self.period, self.contrast, *_direction(self.angle)]), EMPTY

    def mirrored(self) -> Stripes:
        return Stripes(self.period, self.contrast, _mirror_angle(self.angle))


@dataclass(frozen=True)
class Gradient(FrictionField):
    """``m = 1 + slope s`` (``s`` along ``(cos angle, sin angle)``), bent smoothly onto
    ``floor`` where that would fall below it (a softplus of width ``floor / 4``: within
    1e-30 of linear wherever ``1 + slope s >= 1``)."""

    slope: float = 0.5
    angle: float = 0.0
    floor: float = 0.05
    kind = GRADIENT
    name = "gradient"

    def __post_init__(self):
        check_real("slope", self.slope, low=-SCALE, high=SCALE)
        check_real("angle", self.angle, low=-SCALE, high=SCALE)
        check_real("floor", self.floor, low=1e-3, high=0.5)

    def packed(self):
        return self.kind, np.array([self.slope, *_direction(self.angle), self.floor]), EMPTY

    def mirrored(self) -> Gradient:
        return Gradient(self.slope, _mirror_angle(self.angle), self.floor)


@dataclass(frozen=True)
class Patches(FrictionField):
    """Smooth patches: ``m = exp(sum_k log(multiplier_k) exp(-|q - centre_k|^2 / (2
    radius_k^2)))``, so ``m = multiplier_k`` at an isolated patch's centre and 1 far away.
    ``centres: (K, 2)``, ``radii, multipliers: (K,)``."""

    centres: tuple = ((0.0, 0.0),)
    radii: tuple = (0.2,)
    multipliers: tuple = (0.2,)
    kind = PATCHES
    name = "patches"

    def __post_init__(self):
        for name in ("centres", "radii", "multipliers"):  # plain tuples: hashable, comparable
            nested = name == "centres"  # (K, 2): a tuple of pairs (one pair: one patch)
            shape = "(x, y) pairs of real numbers" if nested else "real numbers, one a patch"
            values = _real_array(f"patches {name}", getattr(self, name), shape)
            if nested and values.size % 2:
                raise ValueError(f"patches centres must be (x, y) pairs, got {self.centres!r}")
            values = values.reshape(-1, 2).tolist() if nested else values.ravel().tolist()
            object.__setattr__(self, name, tuple(map(tuple, values) if nested else values))
        for x, y in self.centres:
            check_real("centres", x, low=-SCALE, high=SCALE)
            check_real("centres", y, low=-SCALE, high=SCALE)
        for r in self.radii:
            check_real("radii", r, low=1.0 / SCALE, high=SCALE)
        for m in self.multipliers:
            check_real("multipliers", m, low=1e-3, high=1e3)
        count = self.table.shape[0]  # the three agree (``table`` checks it)
        if not 1 <= count <= 256:
            raise ValueError(f"patches: 1 to 256 patches, got {count}")

    @property
    def table(self) -> np.ndarray:
        centres = np.asarray(self.centres, dtype=np.float64).reshape(-1, 2)
        radii = np.asarray(self.radii, dtype=np.float64).ravel()
        multipliers = np.asarray(self.multipliers, dtype=np.float64).ravel()
        if not centres.shape[0] == radii.size == multipliers.size:
            raise ValueError(
                f"patches: centres (K, 2), radii (K,) and multipliers (K,) must agree, got "
                f"{centres.shape}, {radii.shape}, {multipliers.shape}"
            )
        if not np.all(multipliers > 0):
            raise ValueError(f"multipliers must be > 0, got {multipliers.tolist()}")
        return np.column_stack([centres, radii, np.log(multipliers)])

    def packed(self):
        return self.kind, np.zeros(4), np.ascontiguousarray(self.table)

    def mirrored(self) -> Patches:
        centres = np.asarray(self.centres, dtype=np.float64).reshape(-1, 2) * [-1.0, 1.0]
        return Patches(tuple(map(tuple, centres)), self.radii, self.multipliers)

    def check_resolution(self, spacing: float, extent: float) -> None:
        why = f"the node spacing {spacing:g} / pi: a narrower patch falls between the nodes"
        _check_at_least(self, "radii", min(self.radii), spacing / math.pi, why)


@dataclass(frozen=True)
class Texture(FrictionField):
    """A seeded smooth random texture: ``m = exp(f)``, ``f`` a sum of ``n_modes`` plane
    waves of wavelength ``wavelength`` in random directions and phases with standard
    deviation ``contrast`` (``m`` varies by a factor ``exp(+-contrast)`` about 1)."""

    seed: int = 0
    contrast: float = 0.3
    wavelength: float = 0.5
    n_modes: int = 16
    mirror: bool = False  # the texture under x -> -x
    kind = TEXTURE
    name = "texture"
    wave = "wavelength"

    def __post_init__(self):
        _check_modes(self.seed, self.wavelength, self.n_modes, self.mirror)
        check_real("contrast", self.contrast, low=0.0, high=3.0)

    def packed(self):
        table = _random_modes(self.seed, self.n_modes, self.wavelength, self.contrast)
        return self.kind, np.zeros(4), _mirror_modes(table) if self.mirror else table

    def mirrored(self) -> Texture:
        return dataclasses.replace(self, mirror=not self.mirror)


@dataclass(frozen=True, eq=False)
class Grid(FrictionField):
    """A user array of multipliers ``values[i, j] > 0`` at ``(x0 + i dx, y0 + j dy)``
    (``values: (nx, ny)``, at least 2 x 2), interpolated smoothly (``C^1``): bicubic
    Catmull-Rom on ``log m`` (so ``m`` stays positive), extended beyond the grid by its edge
    values."""

    values: np.ndarray = field(default_factory=lambda: np.ones((2, 2)))
    origin: tuple = (-1.0, -1.0)
    spacing: tuple = (1.0, 1.0)
    kind = GRID
    name = "grid"

    def __post_init__(self):
        for name, low in (("origin", -SCALE), ("spacing", 1.0 / SCALE)):
            pair = getattr(self, name)
            if not isinstance(pair, (tuple, list, np.ndarray)) or len(pair) != 2:
                raise ValueError(f"{name} must be a pair (x, y), got {pair!r}")
            object.__setattr__(
                self, name, tuple(check_real(name, v, low=low, high=SCALE) for v in pair)
            )
        values = _real_array("grid values", self.values, "an (nx, ny) array of reals").copy()
        if values.ndim != 2 or min(values.shape) < 2 or max(values.shape) > 4096:
            raise ValueError(
                f"values must be an (nx, ny) array, 2 to 4096 a side, got {values.shape}"
            )
        finite = bool(np.all(np.isfinite(values)))
        if not (finite and values.min() >= 1e-3 and values.max() <= 1e3):
            got = f"from {values.min():g} to {values.max():g}" if finite else "NaN or inf"
            # the range of a patch's multiplier
            raise ValueError(f"grid values must be finite and in [0.001, 1000], got {got}")
        values.flags.writeable = False
        object.__setattr__(self, "values", values)

    def packed(self):
        params = np.array([*self.origin, *self.spacing], dtype=np.float64)
        return self.kind, params, np.log(self.values)

    def mirrored(self) -> Grid:
        x_end = self.origin[0] + (self.values.shape[0] - 1) * self.spacing[0]
        return Grid(self.values[::-1], (-x_end, self.origin[1]), self.spacing)

    def check_resolution(self, spacing: float, extent: float) -> None:
        why = f"the node spacing {spacing:g}: finer cells fall between the nodes"
        _check_at_least(self, "spacing", min(self.spacing), spacing, why)


class Surface:
    """The chart ``q -> X(q)`` of a surface; subclasses are the presets."""

    kind: int
    name: str
    wave = None  # the parameter that is the surface's shortest wavelength, if one is

    def packed(self) -> tuple[int, np.ndarray, np.ndarray]:
        """``(kind, params, table)`` for ``surface_at``."""
        return self.kind, np.zeros(5), EMPTY

    @property
    def is_flat(self) -> bool:
        return False

    def mirrored(self) -> Surface:
        """The surface under ``x -> -x`` (``X'(q) = M X(M q)``, ``M`` the mirror)."""
        raise NotImplementedError

    def check_resolution(self, spacing: float, extent: float) -> None:
        """``ValueError`` naming the parameter if a chain of nodes ``spacing`` apart and
        ``extent`` long cannot resolve the surface: by default, as
        ``FrictionField.check_resolution``, no wavelength below two spacings."""
        _check_nyquist(self, spacing)

    def evaluate(self, q) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``X: (..., 3)``, ``J: (..., 3, 2)``, ``H: (..., 3, 2, 2)`` at ``q: (..., 2)``."""
        q = np.asarray(q, dtype=np.float64)
        flat = np.ascontiguousarray(q.reshape(-1, 2))
        n = flat.shape[0]
        X, J, H = np.empty((n, 3)), np.empty((n, 3, 2)), np.empty((n, 3, 2, 2))
        _surface_many(*self.packed(), flat, X, J, H)
        shape = q.shape[:-1]
        return X.reshape(*shape, 3), J.reshape(*shape, 3, 2), H.reshape(*shape, 3, 2, 2)

    def normals(self, q) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The unit normal ``n: (..., 3)`` at points ``q: (..., 2)`` (see ``normal_at``)
        and its derivatives ``dn: (..., 3, 2)``, ``ddn: (..., 3, 2, 2)``."""
        q = np.asarray(q, dtype=np.float64)
        flat = np.ascontiguousarray(q.reshape(-1, 2))
        n = flat.shape[0]
        nrm, dn, ddn = np.empty((n, 3)), np.empty((n, 3, 2)), np.empty((n, 3, 2, 2))
        _normals_many(*self.packed(), flat, nrm, dn, ddn)
        shape = q.shape[:-1]
        return nrm.reshape(*shape, 3), dn.reshape(*shape, 3, 2), ddn.reshape(*shape, 3, 2, 2)


@dataclass(frozen=True)
class Plane(Surface):
    """Flat ground, ``X = (x, y, 0)`` (the default)."""

    kind = PLANE
    name = "flat"

    @property
    def is_flat(self) -> bool:
        return True

    def mirrored(self) -> Plane:
        return self


def _check_wave(amplitude, wavelength, angle) -> None:
    check_real("amplitude", amplitude, low=-SCALE, high=SCALE)
    check_real("wavelength", wavelength, low=1.0 / SCALE, high=SCALE)
    check_real("angle", angle, low=-SCALE, high=SCALE)


@dataclass(frozen=True)
class Washboard(Surface):
    """``h = amplitude sin(2 pi s / wavelength)``, ``s`` along ``(cos angle, sin angle)``:
    ridges across that direction (along ``y`` at the default ``angle = 0``)."""

    amplitude: float = 0.02
    wavelength: float = 0.25
    angle: float = 0.0
    kind = WASHBOARD
    name = "washboard"
    wave = "wavelength"

    def __post_init__(self):
        _check_wave(self.amplitude, self.wavelength, self.angle)
        _check_slope(self, 2.0 * math.pi / self.wavelength)

    def packed(self):
        k = 2.0 * math.pi / self.wavelength
        return self.kind, np.array([self.amplitude, k, *_direction(self.angle), 0.0]), EMPTY

    def mirrored(self) -> Washboard:
        return Washboard(self.amplitude, self.wavelength, _mirror_angle(self.angle))


@dataclass(frozen=True)
class Ratchet(Surface):
    """A smoothed sawtooth: ``h = amplitude atan2(r sin th, 1 - r cos th) / asin(r)``, ``th
    = 2 pi s / wavelength`` (the sum of ``r^n sin(n th) / n``), peak height ``amplitude``;
    ``r = sharpness`` in ``(0, 1)``: its slopes are ``r / (1 - r)`` up and ``r / (1 + r)``
    down (times ``2 pi amplitude / (wavelength asin r)``), a sawtooth as ``r -> 1``."""

    amplitude: float = 0.02
    wavelength: float = 0.25
    angle: float = 0.0
    sharpness: float = 0.7
    kind = RATCHET
    name = "ratchet"
    wave = "wavelength"

    def __post_init__(self):
        _check_wave(self.amplitude, self.wavelength, self.angle)
        check_real("sharpness", self.sharpness, low=0.0, high=0.99, low_open=True)
        r = self.sharpness  # the steeper face's slope over the amplitude
        _check_slope(self, r / (1.0 - r) * 2.0 * math.pi / (self.wavelength * math.asin(r)))

    def packed(self):
        k = 2.0 * math.pi / self.wavelength
        params = np.array([self.amplitude, k, *_direction(self.angle), self.sharpness])
        return self.kind, params, EMPTY

    def mirrored(self) -> Ratchet:
        angle = _mirror_angle(self.angle)
        return Ratchet(self.amplitude, self.wavelength, angle, self.sharpness)


@dataclass(frozen=True)
class Terrain(Surface):
    """Seeded smooth random terrain: ``h`` a sum of ``n_modes`` plane waves of wavelength
    ``wavelength`` in random directions and phases, standard deviation ``amplitude``."""

    seed: int = 0
    amplitude: float = 0.01
    wavelength: float = 0.5
    n_modes: int = 16
    mirror: bool = False  # the terrain under x -> -x
    kind = TERRAIN
    name = "terrain"
    wave = "wavelength"

    def __post_init__(self):
        _check_modes(self.seed, self.wavelength, self.n_modes, self.mirror)
        check_real("amplitude", self.amplitude, low=0.0, high=SCALE)
        # the modes' slopes add up to at most sqrt(2 n_modes) amplitude 2 pi / wavelength
        slope = math.sqrt(2.0 * self.n_modes) * 2.0 * math.pi / self.wavelength
        _check_slope(self, slope, signed=False)

    def packed(self):
        table = _random_modes(self.seed, self.n_modes, self.wavelength, self.amplitude)
        return self.kind, np.zeros(5), _mirror_modes(table) if self.mirror else table

    def mirrored(self) -> Terrain:
        return dataclasses.replace(self, mirror=not self.mirror)


@dataclass(frozen=True)
class Cylinder(Surface):
    """A cylinder of radius ``radius``, its axis along ``(cos angle, sin angle)``, lying
    under ``q = 0`` (the top line): ``q`` is (axial, around) arc length rotated by
    ``angle``, so the metric is the identity. Centre line at ``z = -radius``."""

    radius: float = 1.0
    angle: float = 0.0
    kind = CYLINDER
    name = "cylinder"

    def __post_init__(self):
        check_real("radius", self.radius, low=1e-3, high=SCALE)
        check_real("angle", self.angle, low=-SCALE, high=SCALE)

    def packed(self):
        return self.kind, np.array([self.radius, *_direction(self.angle), 0.0, 0.0]), EMPTY

    def mirrored(self) -> Cylinder:
        return Cylinder(self.radius, _mirror_angle(self.angle))

    def check_resolution(self, spacing: float, extent: float) -> None:
        _check_round(self, spacing)


@dataclass(frozen=True)
class Sphere(Surface):
    """A sphere of radius ``radius`` centred at ``(0, 0, -radius)``, in the stereographic
    chart from its bottom pole onto the tangent plane at its top (``q = 0``): conformal,
    ``G = sigma^2 I`` with ``sigma = 1 / (1 + |q|^2 / (4 R^2))``, smooth everywhere but
    the bottom pole (``|q| -> inf``)."""

    radius: float = 1.0
    kind = SPHERE
    name = "sphere"

    def __post_init__(self):
        check_real("radius", self.radius, low=1e-3, high=SCALE)

    def packed(self):
        return self.kind, np.array([self.radius, 0.0, 0.0, 0.0, 0.0]), EMPTY

    def mirrored(self) -> Sphere:
        return self

    def check_resolution(self, spacing: float, extent: float) -> None:
        _check_round(self, spacing)
        why = (f"the body's length {extent:g} / pi: at rest it lies within the upper "
               f"hemisphere, where the stereographic chart is well conditioned")  # fmt: skip
        _check_at_least(self, "radius", self.radius, extent / math.pi, why)


FRICTION_FIELDS = {cls.name: cls for cls in (Uniform, Stripes, Gradient, Patches, Texture, Grid)}
SURFACES = {cls.name: cls for cls in (Plane, Washboard, Ratchet, Terrain, Cylinder, Sphere)}


@dataclass(frozen=True)
class Substrate:
    """The ground a body lies on: a friction field and a surface (flat, uniform by
    default)."""

    friction: FrictionField = field(default_factory=Uniform)
    surface: Surface = field(default_factory=Plane)

    def __post_init__(self):
        if not isinstance(self.friction, FrictionField):
            raise ValueError(f"friction must be a FrictionField, got {self.friction!r}")
        if not isinstance(self.surface, Surface):
            raise ValueError(f"surface must be a Surface, got {self.surface!r}")

    @property
    def is_trivial(self) -> bool:
        """Flat and uniform: a body steps exactly as without a substrate."""
        return self.friction.is_uniform and self.surface.is_flat

    def mirrored(self) -> Substrate:
        """The substrate under ``x -> -x``."""
        return Substrate(self.friction.mirrored(), self.surface.mirrored())

    def check_resolution(self, spacing: float, extent: float) -> None:
        """``ValueError`` naming the preset and its parameter if a chain of nodes
        ``spacing`` apart and ``extent`` long cannot resolve this ground: no friction or
        height wavelength below two spacings (the nodes' Nyquist limit), no patch radius
        below ``spacing / pi``, no grid cell below ``spacing``, a cylinder's radius at
        least ``spacing``, a sphere's at least that and ``extent / pi``."""
        self.friction.check_resolution(spacing, extent)
        self.surface.check_resolution(spacing, extent)

    def packed(self) -> tuple:
        """``(friction kind, params, table, surface kind, params, table)`` for the kernels."""
        return (*self.friction.packed(), *self.surface.packed())

    def kernel_array(self) -> np.ndarray:
        """``packed()`` as one float64 vector (a kernel argument that costs one array to pass):
        both kinds, both tables' shapes, the friction's 4 and the surface's 5 parameters,
        then both tables; ``unpack`` reads it back."""
        fk, fp, ft, sk, sp, st = self.packed()
        if fp.shape != (FRICTION_PARAMS,) or sp.shape != (SURFACE_PARAMS,):
            raise ValueError(f"packed parameters must be 4 and 5, got {fp.shape}, {sp.shape}")
        head = [fk, sk, *ft.shape, *st.shape]
        return np.concatenate([np.asarray(head, float), fp, sp, ft.ravel(), st.ravel()])


def _part(value, presets: dict, base: type, what: str):
    """One part from a preset name, a dict ``{"kind": name, **parameters}`` or an
    instance."""
    if isinstance(value, base):
        return value
    if isinstance(value, str):
        value = {"kind": value}
    if not isinstance(value, dict) or not isinstance(value.get("kind"), str):
        raise ValueError(
            f"substrate {what} must be one of {sorted(presets)}, a dict with 'kind' and its "
            f"parameters, or a {base.__name__}; got {value!r}"
        )
    kind = value["kind"].lower()
    if kind not in presets:
        raise ValueError(f"substrate {what} kind must be one of {sorted(presets)}, got {kind!r}")
    cls = presets[kind]
    names = [f.name for f in dataclasses.fields(cls)]
    unknown = sorted(set(value) - {"kind", *names})
    if unknown:
        raise ValueError(f"substrate {what} {kind!r} takes {names}, got unknown {unknown}")
    return cls(**{k: v for k, v in value.items() if k != "kind"})


def as_substrate(value) -> Substrate:
    """The ``substrate=`` keyword as a ``Substrate``: None or ``"flat"`` (flat, uniform
    ground), a preset name of a friction field (``"stripes"``, ...) or of a surface
    (``"washboard"``, ...) with its defaults, a dict ``{"friction": ..., "surface": ...}``
    whose values are preset names or dicts ``{"kind": name, **parameters}``, or a
    ``Substrate``."""
    if value is None:
        return Substrate()
    if isinstance(value, Substrate):
        return value
    if isinstance(value, str):
        name = value.lower()
        if name in SURFACES:
            return Substrate(surface=SURFACES[name]())
        if name in FRICTION_FIELDS:
            return Substrate(friction=FRICTION_FIELDS[name]())
        raise ValueError(
            f"substrate must be a preset name ({sorted({*SURFACES, *FRICTION_FIELDS})}), a "
            f"dict with 'friction' and/or 'surface', or a Substrate; got {value!r}"
        )
    if isinstance(value, dict):
        unknown = sorted(set(value) - {"friction", "surface"})
        if unknown:
            raise ValueError(f"substrate takes 'friction' and 'surface', got unknown {unknown}")
        friction = _part(
            value.get("friction", Uniform()), FRICTION_FIELDS, FrictionField, "friction"
        )
        surface = _part(value.get("surface", Plane()), SURFACES, Surface, "surface")
        return Substrate(friction, surface)
    raise ValueError(f"substrate must be None, a preset name, a dict or a Substrate, got {value!r}")


def keyword_substrate(name: str, value, spacing=None, extent=None) -> Substrate:
    """``as_substrate(value)`` for the keyword ``name``, and with ``spacing`` and ``extent``
    a body's nodes' (``Substrate.check_resolution``): its errors (a preset's own range
    checks included) as one-line ``ValueError``s that begin with ``name``."""
    try:
        substrate = as_substrate(value)
        if spacing is not None:
            substrate.check_resolution(spacing, extent)
        return substrate
    except (ValueError, TypeError) as error:
        message = " ".join(str(error).split())
        raise ValueError(message if message.startswith(name) else f"{name}: {message}") from None


@dataclass(frozen=True)
class SubstrateKeyword:
    """The range of a ``substrate=`` keyword, for a body's keyword table (beside ``Real``,
    ``Choice`` ... of ``physics.checks``): every value ``as_substrate`` reads."""

    def check(self, name: str, value) -> None:
        keyword_substrate(name, value)


# ----------------------------------------------------------------------------- bodies on charts


def placement(surface: Surface, points) -> np.ndarray:
    """Chart points ``(..., 2)`` where a body's points ``(..., 2)``, relative to its centre
    laid at ``q = 0``, land on ``surface``: by the exponential map at ``q = 0`` (every point
    at its distance from the centre, in its direction, along the surface) on the plane, the
    cylinder (its arc-length chart is that map: ``q = p``) and the sphere; by the planar
    coordinates (``q = p``, the vertical projection) under a height field."""
    points = np.asarray(points, dtype=np.float64)
    if not isinstance(surface, Sphere):
        return points.copy()
    rho = np.linalg.norm(points, axis=-1, keepdims=True)
    radius = surface.radius
    # |q| = 2 R tan(theta / 2) at the polar angle theta = rho / R from the top
    scale = np.divide(
        2.0 * radius * np.tan(rho / (2.0 * radius)), rho, out=np.ones_like(rho), where=rho > 0
    )
    return points * scale


def chart_translations(surface: Surface) -> np.ndarray:
    """``(k, 2)`` orthonormal chart directions ``d`` along which ``q -> q + t d`` is an
    isometry of ``surface`` and the metric has ``G d = d``: there a backward-Euler step in
    the chart keeps ``sum_i w_i d . q_i`` under fixed isotropic weights to round-off (see
    the module docstring). Both axes on the plane and the arc-length cylinder, the ridges'
    direction on a washboard or ratchet, none on terrain or the sphere."""
    if isinstance(surface, (Plane, Cylinder)):
        return np.eye(2)
    if isinstance(surface, (Washboard, Ratchet)):
        ex, ey = _direction(surface.angle)
        return np.array([[-ey, ex]])
    return np.zeros((0, 2))
