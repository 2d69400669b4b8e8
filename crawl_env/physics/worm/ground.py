"""The ground under the worm's solver: which kernels a substrate needs, packed for numba.

Three paths, chosen once per call from the substrate (``pack``):

=============  ===================================================================
``FLAT``       flat, uniform ground: the flat kernels of ``worm.forces``, untouched
               (every trajectory on it is what it was before substrates existed)
``FIELD``      flat ground with a friction field ``m(q)``: the flat forces and Newton
               matrix with the node weights ``w_i m(q_i)``, plus ``m``'s gradient in
               the Newton matrix (``add_field_blocks``)
``SURFACE``    any other surface (with or without a field): ``worm.surface``
=============  ===================================================================

A field is evaluated where each node is at the end of a stage (inside the implicit step),
and multiplies the body's own per-node multipliers (lifting). ``pack`` turns a substrate
into a ``Ground``: the path and the substrate as one float vector, the kernels' argument;
on flat, uniform ground that vector is None. Numba compiles a kernel for the types of its
arguments and drops a branch on ``ground is None`` before it types it, so a worm on flat
ground compiles the flat kernels only (a third of the code, and of the cold start), and a
worm on any other ground compiles every path.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from crawl_env.physics.kernels import max_abs
from crawl_env.physics.substrate import Substrate, as_substrate, friction_many, unpack
from crawl_env.physics.worm.banded import BAND, band_width, from_band
from crawl_env.physics.worm.forces import (
    CHORD_COLS,
    SEG_COLS,
    _add_block,
    add_friction,
    add_internal_forces,
    geometry,
    newton_matrix,
)
from crawl_env.physics.worm.surface import (
    DN_,
    F_,
    GN_,
    J_,
    M_,
    MODES_,
    W_,
    X_,
    measured_residual,
    surface_residual,
    surface_scratch,
)
from crawl_env.physics.worm.surface_matrix import surface_newton_matrix

FLAT, FIELD, SURFACE = range(3)


class Ground(NamedTuple):
    """A substrate packed for the kernels: its path and ``Substrate.kernel_array()``, None
    on flat, uniform ground (the ``FLAT`` path)."""

    path: int
    array: np.ndarray


def _path(substrate: Substrate) -> int:
    if substrate.is_trivial:
        return FLAT
    return FIELD if substrate.surface.is_flat else SURFACE


FLAT_GROUND = Ground(FLAT, None)
_PACKED: dict[int, tuple[object, Ground]] = {}  # by id, the object kept alive beside it


def pack(substrate=None) -> Ground:
    """The substrate for the kernels, from any value of the ``substrate=`` keyword (None, a
    preset name, a dict, a ``Substrate``) or a ``Ground`` already packed. A ``Substrate`` or
    a name is packed once (the hot path: a body may hold the ``Ground`` itself)."""
    if substrate is None:
        return FLAT_GROUND
    if isinstance(substrate, Ground):
        return substrate
    entry = _PACKED.get(id(substrate))
    if entry is not None and entry[0] is substrate:
        return entry[1]
    value = as_substrate(substrate)
    ground = FLAT_GROUND if value.is_trivial else Ground(_path(value), value.kernel_array())
    if isinstance(substrate, (Substrate, str)) and len(_PACKED) < 1024:
        _PACKED[id(substrate)] = (substrate, ground)
    return ground


@njit(cache=True, inline="always")
def field_weights(ground, q, weights, gw):
    """``fric[i] = (m, dm/dx, dm/dy)`` of the field at ``q_i`` and ``w[i] = weights[i] m``,
    ``q: (n_nodes, 2)``, into the scratch ``gw`` (``fric, w = gw[M_], gw[W_]``)."""
    fk, fp, ft, _, _, _ = unpack(ground)
    fric, out = gw[M_], gw[W_]
    friction_many(fk, fp, ft, q, fric, gw[MODES_])
    for i in range(q.shape[0]):
        out[i] = weights[i] * fric[i, 0]


@njit(cache=True)
def add_field_blocks(chord, disp, weights, fric, mu_t, mu_n, ab):
    """Add ``w_i D_i disp_i (grad m_i)^T``, the field's share of ``d(W m D disp)/dq``, to
    the diagonal blocks of ``ab`` (``chord`` the flat chord tangents of ``worm.forces``)."""
    dmu = mu_n - mu_t
    for i in range(disp.shape[0]):
        tx, ty = chord[i, 0], chord[i, 1]
        td = dmu * (tx * disp[i, 0] + ty * disp[i, 1])
        fx = weights[i] * (mu_n * disp[i, 0] - tx * td)
        fy = weights[i] * (mu_n * disp[i, 1] - ty * td)
        gx, gy = fric[i, 1], fric[i, 2]
        _add_block(ab, i, i, 1.0, fx * gx, fx * gy, fy * gx, fy * gy)


@njit(cache=True)
def stage_scratch(n_nodes):
    """Per-worm scratch of the solver, allocated once per control interval; the kernels
    index the tuple by position, in this order."""
    return (
        np.empty((n_nodes, 2)),  # residual
        np.empty((n_nodes, 2)),  # displacement over the stage
        np.empty(2 * n_nodes),  # right-hand side / Newton update
        np.empty((3, 2, 2)),  # d(force)/da of one joint
        np.empty((3, 2, 2)),  # d(force)/db of one joint
        np.empty((n_nodes, 2)),  # stage-1 solution
        np.empty((n_nodes, 2)),  # stage-2 base point
        np.empty((n_nodes - 1, SEG_COLS)),  # segment geometry of the iterate
        np.empty((n_nodes, CHORD_COLS)),  # chord tangents of the iterate
        np.zeros(1),  # Newton matrix coefficient c of the factors in ab (0: none)
    )


@njit(cache=True)
def flat_residual(xn, base, moments, weights, c, l0, k_s, k_b, mu_t, mu_n, work):
    """Measure ``xn`` into the scratch and set ``res = W D(xn)(xn - base) - c G(xn)``,
    ``disp = xn - base``; returns ``max |res|``."""
    res, disp, seg, chord = work[0], work[1], work[7], work[8]
    geometry(xn, l0, seg, chord)
    res[:] = 0.0
    add_internal_forces(seg, chord, moments, l0, k_s, k_b, -c, res)
    for i in range(xn.shape[0]):
        disp[i, 0] = xn[i, 0] - base[i, 0]
        disp[i, 1] = xn[i, 1] - base[i, 1]
    add_friction(chord, disp, weights, mu_t, mu_n, res)
    return max_abs(res.ravel())


@njit(cache=True, inline="always")
def stage_residual(path, ground, xn, base, moments, weights, c, l0, k_s, k_b, mu_t, mu_n, work,
                   gw, measured):  # fmt: skip
    """``flat_residual`` on the substrate's path (``ground``): on flat, uniform ground (``ground``
    None) the flat one itself; with a field, the flat one with the weights ``w_i m(x_i)``.

    ``measured``: ``gw`` holds the substrate's measurement of this very ``xn`` (the field, or
    the surface's frames and forces) under these moments and weights, made by the last call;
    it is used as it is (the same values: the solver's guess is often the point its last
    residual measured). Ignored on flat, uniform ground."""
    if ground is None:
        return flat_residual(xn, base, moments, weights, c, l0, k_s, k_b, mu_t, mu_n, work)
    if path == FIELD:
        if not measured:
            field_weights(ground, xn, weights, gw)
        return flat_residual(xn, base, moments, gw[W_], c, l0, k_s, k_b, mu_t, mu_n, work)
    if measured:
        return measured_residual(xn, base, weights, c, mu_t, mu_n, work[0], work[1], gw)
    return surface_residual(xn, base, moments, weights, c, l0, k_s, k_b, mu_t, mu_n, ground,
                            work[0], work[1], gw)  # fmt: skip


@njit(cache=True, inline="always")
def stage_matrix(path, ground, xn, moments, weights, c, l0, k_s, k_b, mu_t, mu_n, ab, work, gw):
    """The Newton matrix of ``stage_residual`` at the iterate it measured last."""
    disp, da, db, seg, chord = work[1], work[3], work[4], work[7], work[8]
    if ground is None:
        newton_matrix(seg, chord, disp, moments, weights, c, l0, k_s, k_b, mu_t, mu_n, ab, da, db)
    elif path == FIELD:
        newton_matrix(seg, chord, disp, moments, gw[W_], c, l0, k_s, k_b, mu_t, mu_n, ab, da, db)
        add_field_blocks(chord, disp, weights, gw[M_], mu_t, mu_n, ab)
    else:
        surface_newton_matrix(xn, disp, moments, weights, c, l0, k_s, k_b, mu_t, mu_n, ground,
                              gw, ab)  # fmt: skip


# -- allocating wrappers, one worm: references for tests and diagnostics --


def dense_stage(params, q, base, moments, weights, c, substrate=None, matrix=True):
    """The stage residual ``R(q): (n_nodes, 2)`` on ``substrate`` and (``matrix``) its Newton
    matrix ``dR/dq: (2 n_nodes, 2 n_nodes)``, dense; ``q, base: (n_nodes, 2)``, per-node
    ``moments, weights: (n_nodes,)``, ``params`` a ``WormParams``."""
    path, ground = pack(substrate)
    q = np.ascontiguousarray(q, dtype=np.float64)
    n = q.shape[0]
    work, gw = stage_scratch(n), surface_scratch(0 if path == FLAT else n)
    args = (params.rest_length, params.stretch_stiffness, params.bend_stiffness, params.mu_t,
            params.mu_n)  # fmt: skip
    moments = np.asarray(moments, dtype=np.float64)
    weights = np.asarray(weights, dtype=np.float64)
    base = np.ascontiguousarray(base, dtype=np.float64)
    stage_residual(path, ground, q, base, moments, weights, c, *args, work, gw, False)
    if not matrix:
        return work[0].copy(), None
    ab = np.empty((2 * n, band_width(BAND, BAND)))
    stage_matrix(path, ground, q, moments, weights, c, *args, ab, work, gw)
    return work[0].copy(), from_band(ab, BAND, BAND)


def surface_force_terms(params, q, moments, substrate) -> dict:
    """The internal forces of one worm ``q: (n_nodes, 2)`` on a surface, per-node ``moments:
    (n_nodes,)``: ``X`` its 3-D nodes, ``F`` the 3-D forces and ``g`` the bending energy's
    normal gradient (``(n_nodes, 3)`` each), ``Q = J^T F - dn^T g`` the chart's ``(n_nodes,
    2)``."""
    path, ground = pack(substrate)
    if path != SURFACE:
        raise ValueError(f"surface_force_terms needs a curved surface, got {substrate!r}")
    q = np.ascontiguousarray(q, dtype=np.float64)
    n = q.shape[0]
    work, gw = stage_scratch(n), surface_scratch(n)
    args = (params.rest_length, params.stretch_stiffness, params.bend_stiffness, params.mu_t,
            params.mu_n)  # fmt: skip
    moments = np.asarray(moments, dtype=np.float64)
    residual = np.empty((n, 2))
    surface_residual(q, q, moments, np.ones(n), -1.0, *args, ground, residual, work[1], gw)
    return {"X": gw[X_].copy(), "F": gw[F_].copy(), "g": gw[GN_].copy(), "Q": residual,
            "J": gw[J_].copy(), "dn": gw[DN_].copy()}  # fmt: skip


def chart_velocity(params, q, moments, weights, substrate=None) -> np.ndarray:
    """``dq/dt = K(q)^-1 Q(q)`` of one worm on ``substrate``, ``(n_nodes, 2)``: the ODE the
    implicit step integrates (``K`` the chart's friction matrix, block diagonal), for a
    ``solve_ivp`` reference; arguments as in ``dense_stage``."""
    q = np.ascontiguousarray(q, dtype=np.float64)
    force, _ = dense_stage(params, q, q, moments, weights, -1.0, substrate, matrix=False)
    columns = [dense_stage(params, q, q - e, moments, weights, 0.0, substrate, matrix=False)[0]
               for e in (np.array([1.0, 0.0]), np.array([0.0, 1.0]))]  # fmt: skip
    friction = np.stack(columns, axis=-1)  # K_i e_b in column b
    return np.linalg.solve(friction, force[:, :, None])[:, :, 0]


def converged_trajectory(params, moments, x0, substrate=None, rtol: float = 1e-10):
    """The same ODE solved by ``scipy.integrate.solve_ivp`` (Radau, ``rtol``) instead of the
    implicit step: the positions ``(T + 1, n_nodes, 2)`` after each control step of
    ``moments: (T, n_segments - 1)`` (held over each) from ``x0: (n_nodes, 2)``."""
    from scipy.integrate import solve_ivp

    n = params.n_nodes
    q = np.array(x0, dtype=np.float64).ravel()
    track = [q.reshape(n, 2)]
    for interior in np.asarray(moments, dtype=np.float64):
        full = np.zeros(n)
        full[1:-1] = interior

        def rhs(_t, y, m=full):
            return chart_velocity(params, y.reshape(n, 2), m, np.ones(n), substrate).ravel()

        solution = solve_ivp(rhs, (0.0, params.dt), q, method="Radau", rtol=rtol,
                             atol=1e-3 * rtol)  # fmt: skip
        q = solution.y[:, -1]
        track.append(q.reshape(n, 2))
    return np.asarray(track)
