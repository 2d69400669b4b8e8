"""The implicit step of the finite-strain sheet: backward Euler solved by Newton (numba).

One step of length ``dt`` from ``u_old`` solves ``R(u) = W(u) (u - u_old) / dt + dPi/du = 0``
(``sheet.hyper``) in two phases:

1. **Chord iteration on the linear sheet's matrix.** ``u <- u - P^-1 R(u)`` with
   ``P = K + W_ref / dt``, the small-strain stiffness plus the friction of the reference
   configuration: exactly the matrix of the linear sheet's step, so its banded Cholesky
   factor in the mirror basis (``sheet.banded``) is reused, and cached per sheet while
   the friction multipliers do not change. ``P`` is the tangent of ``R`` at the reference
   state, so the iteration contracts at a rate of the order of the strain (measured: about
   0.1 at the default ``max_contraction = 0.1``), further accelerated by a secant
   (depth-one Anderson) correction: a step costs a few residuals and triangular solves and
   no assembly (about 7 at the defaults).
2. **Newton's method on the consistent tangent** (``sheet_hyper.tangent``: elasticity,
   friction and the friction weights' dependence on the configuration; banded LU with
   partial pivoting, as the tangent need not be definite), when the chord iteration
   contracts slower than ``CHORD_MAX_RATE`` per iteration or inverts an element (large
   strains, or lifted bands whose geometric stiffness ``P`` lacks). A Newton update that
   would invert an element is halved until it does not.

Both phases stop after the first update ``du`` with ``|du|_max <= newton_tol * length``
(the error left after it is smaller still: the updates contract). A step that Newton
cannot solve is retried as 2, 4, ... backward-Euler substeps, up to
``2**MAX_HALVINGS``; beyond that the sheet is flagged as failed (never a silently wrong
state).

**Exactness.** The internal forces sum to zero in every configuration, so
``sum_i R_i(u) = sum_i w_i(u) (u_i - u_old_i) / dt``; a converged step leaves it at the
tolerance, not at round-off. Each (sub)step therefore ends by translating the sheet by
``c = -sum_i w_i (u_i - u_old_i) / sum_i w_i``, which changes neither the weights nor the
internal forces (both translation invariant) and makes ``sum_i w_i(u_new) (u_new - u_old)
= 0`` hold to round-off: the discrete ``integral mu v dS = 0`` over the current area.

**Two models.** The same iteration steps the flat sheet (``sheet.hyper``) and the membrane
on a surface (``sheet.membrane``, ``sheet.surface``), chosen by the flag of ``surface`` in
``shared`` (below): None for the flat sheet, which then compiles none of the membrane's
kernels. On a surface the translation runs only along the chart directions that
are isometries of the surface with a unit metric along them (``substrate.chart_translations``:
both on the plane and the arc-length cylinder, the ridges' direction on a washboard, none on
the sphere), and the friction field is evaluated at the start of each (sub)step
(``sheet.fields``).
"""

from __future__ import annotations

import numba
import numpy as np
from numba import types
from numba.extending import overload

from crawl_env.physics.kernels import copy_into, max_abs  # max_abs: no temporary, NaN-aware
from crawl_env.physics.sheet.banded import (
    AXES,
    back_substitute,
    factor_shifted,
    forward_substitute,
    lu_factor_band,
    lu_solve_band,
    solve_two_blocks,
    translate_to_balance,
)
from crawl_env.physics.sheet.fields import node_multipliers
from crawl_env.physics.sheet.hyper import current_weights, residual, tangent
from crawl_env.physics.sheet.membrane import residual as membrane_residual
from crawl_env.physics.sheet.membrane import tangent as membrane_tangent
from crawl_env.physics.sheet.membrane import weights as membrane_weights
from crawl_env.physics.substrate import UNIFORM

CHORD_MAX_RATE = 0.5  # a slower contraction of the chord iteration switches to Newton
MAX_CHORD_ITER = 30
MAX_NEWTON_ITER = 30
MAX_LINE_HALVINGS = 30  # halvings of a Newton update that would invert an element
MAX_HALVINGS = 8  # a step Newton cannot solve is split into up to 2**8 substeps
PARALLEL_MIN_BATCH = 4  # batches at least this large are spread over the CPU cores

# stats columns of finite_step
CHORD, NEWTON, HALVINGS, FAILED = 0, 1, 2, 3


# ``geo``, the first argument of the kernels below, is the membrane's scratch, or None for
# the flat sheet: numba compiles a kernel for the types of its arguments and drops a branch
# on ``geo is None`` before typing it, so the flat sheet compiles the flat kernels only.


@numba.njit(cache=True)
def _residual(geo, model, u, u_old, inv_dt, r, w):
    """``R(u)`` of the model into ``r``, its weights into ``w``; False if inverted."""
    mesh, material, bands, (chart, contact, _) = model
    if geo is None:
        return residual(mesh, material, bands, u, u_old, inv_dt, r, w)
    return membrane_residual(mesh, material, bands, chart, contact, u, u_old, inv_dt, r, w, geo)


@numba.njit(cache=True)
def _tangent(geo, model, u, u_old, inv_dt, band, p):
    mesh, material, bands, (chart, contact, _) = model
    if geo is None:
        tangent(mesh, material, bands, u, u_old, inv_dt, band, p)
    else:
        membrane_tangent(mesh, material, bands, chart, contact, u, u_old, inv_dt, band, p, geo)


@numba.njit(cache=True)
def _weights(geo, model, u, w):
    """The friction weights of ``u`` into ``w``; False if an element is inverted."""
    mesh, _, bands, (chart, contact, _) = model
    if geo is None:
        return current_weights(mesh, bands[2], u, w)
    return membrane_weights(mesh, bands, chart, contact, u, w, geo)


@numba.njit(cache=True)
def _translate_to_balance(geo, model, u, u_old, w):
    """Translate ``u`` along the model's symmetric directions so that ``sum_i w_i(u) d . (u_i
    - u_old_i) = 0``; False if inverted."""
    if not _weights(geo, model, u, w):
        return False
    translate_to_balance(w, model[3][2], u_old, u)
    return True


@numba.njit(cache=True)
def _precondition(precond, friction, factor, factor_friction, r, work, shift, du):
    """``du = -P^-1 r`` with the linear sheet's matrix for ``friction`` (factor cached)."""
    stiffness_band, band_shift, gather_index, gather_value, scatter_index, scatter_value, split = (
        precond
    )
    n = r.shape[0]
    if not np.array_equal(friction, factor_friction):
        shift[:] = 0.0
        for b in range(friction.shape[0]):
            for i in range(n):
                shift[i] += friction[b] * band_shift[b, i]
        work[:] = 0.0
        factor_shifted(stiffness_band, shift, factor, work)
        copy_into(friction, factor_friction)
    work[:] = 0.0
    for i in range(n):
        work[i] = -(
            gather_value[i, 0] * r[gather_index[i, 0]] + gather_value[i, 1] * r[gather_index[i, 1]]
        )
    if split:  # the two mirror parities
        solve_two_blocks(factor, work)
    else:
        forward_substitute(factor, work)
        back_substitute(factor, work)
    for i in range(n):
        du[i] = scatter_value[i, 0] * work[scatter_index[i, 0]] + (
            scatter_value[i, 1] * work[scatter_index[i, 1]]
        )


@numba.njit(cache=True)
def _chord(geo, model, precond, friction, factor, factor_friction, u_old, dt, tol, u, scratch):
    """Phase 1 from ``u = u_old``; returns the iterations, negative if it gave up.

    The plain chord update is ``f = -P^-1 R(u)``; from the second iteration on it is
    accelerated by one secant step (Anderson mixing of depth one): with ``df = f - f_prev``
    and ``step`` the last change of ``u``, ``u += f - gamma (step + df)``,
    ``gamma = df . f / df . df``.
    """
    r, w, du, _, work, shift, f_prev, step = scratch
    copy_into(u_old, u)
    previous = np.inf
    for it in range(1, MAX_CHORD_ITER + 1):
        if not _residual(geo, model, u, u_old, 1.0 / dt, r, w):
            return -it
        _precondition(precond, friction, factor, factor_friction, r, work, shift, du)
        norm = max_abs(du)
        if norm <= tol:
            u += du
            return it if _translate_to_balance(geo, model, u, u_old, w) else -it
        if not norm < CHORD_MAX_RATE * previous:
            return -it
        if it == 1:  # no secant yet (and the history buffers hold no values)
            copy_into(du, f_prev)
            step[:] = 0.0
        num = 0.0
        den = 0.0
        for i in range(u.shape[0]):
            df = du[i] - f_prev[i]
            num += df * du[i]
            den += df * df
        gamma = num / den if den > 0.0 else 0.0
        for i in range(u.shape[0]):
            change = du[i] - gamma * (step[i] + du[i] - f_prev[i])
            f_prev[i] = du[i]
            step[i] = change
            u[i] += change
        previous = norm
    return -MAX_CHORD_ITER


@numba.njit(cache=True)
def _newton(geo, model, u_old, dt, tol, p, u, scratch, band, pivots):
    """Phase 2 from ``u = u_old``; returns the iterations, negative if it failed."""
    r, w, du, trial = scratch[:4]
    copy_into(u_old, u)
    for it in range(1, MAX_NEWTON_ITER + 1):
        if not _residual(geo, model, u, u_old, 1.0 / dt, r, w):
            return -it
        band[:] = 0.0
        _tangent(geo, model, u, u_old, 1.0 / dt, band, p)
        if not lu_factor_band(band, p, pivots):
            return -it
        for i in range(du.shape[0]):
            du[i] = -r[i]
        lu_solve_band(band, p, pivots, du)
        scale = 1.0
        for _ in range(MAX_LINE_HALVINGS):
            for i in range(u.shape[0]):
                trial[i] = u[i] + scale * du[i]
            if _weights(geo, model, trial, w):
                break
            scale *= 0.5
        else:
            return -it
        copy_into(trial, u)
        norm = scale * max_abs(du)
        if not np.isfinite(norm):
            return -it
        if norm <= tol:
            return it if _translate_to_balance(geo, model, u, u_old, w) else -it
    return -MAX_NEWTON_ITER


@numba.njit(cache=True)
def _step_sheet(geo, shared, bands, friction, factor, factor_friction, u_old, u, stats):
    """One sheet's step into ``u`` (``shared`` and one row of each array of
    :func:`finite_step`; ``geo`` the membrane's scratch, or None)."""
    n = u.shape[0]
    scratch = (
        np.empty(n),  # r
        np.empty(n // 2),  # w
        np.empty(n),  # du
        np.empty(n),  # trial
        np.empty(factor.shape[0]),  # work
        np.empty(n),  # shift
        np.empty(n),  # f_prev
        np.empty(n),  # step
    )
    mesh, material, precond, p, dt, tol, surface = shared
    _, chart, field_spec, reference, directions = surface
    field = np.ones(chart[3].shape[0])  # the friction field at the (sub)step's start
    model = (mesh, material, bands, (chart, (field, reference), directions))
    stats[:] = 0
    varying = field_spec[0] != UNIFORM  # a uniform field stays at ones
    # ``geo is not None`` in the branch itself, so that the flat sheet compiles no field code
    if geo is not None and varying:
        node_multipliers(field_spec, chart[3], chart[4], u_old, field)
    its = _chord(geo, model, precond, friction, factor, factor_friction, u_old, dt, tol, u, scratch)
    stats[CHORD] = abs(its)
    if its > 0:
        return
    band, pivots = np.empty((n, 3 * p + 1)), np.empty(n, dtype=np.int64)
    start = np.empty(n)
    for halvings in range(MAX_HALVINGS + 1):
        h = dt / 2**halvings
        stats[HALVINGS] = halvings
        copy_into(u_old, start)
        for _ in range(2**halvings):
            if geo is not None and varying:
                node_multipliers(field_spec, chart[3], chart[4], start, field)
            its = _newton(geo, model, start, h, tol, p, u, scratch, band, pivots)
            stats[NEWTON] += abs(its)
            if its < 0:
                break
            copy_into(u, start)
        else:
            return
    stats[FAILED] = 1
    copy_into(u_old, u)


@numba.njit(cache=True)
def _step_row(membrane, shared, sheets, s):
    """Sheet ``s`` of the batch: the flat sheet's step (``membrane`` None: the membrane's
    scratch and kernels never typed), or the membrane's with its scratch."""
    sx, sy, omega, friction, factors, factor_friction, u_old, u_new, stats = sheets
    bands = (sx[s], sy[s], omega[s])
    row = (friction[s], factors[s], factor_friction[s], u_old[s], u_new[s], stats[s])
    _step_sheet(membrane_geometry(membrane, shared), shared, bands, *row)


def membrane_geometry(membrane, shared):
    """The membrane's per-sheet scratch ``(X, J, H, n)`` at its nodes, or None for the flat
    sheet (``membrane`` None). For numba kernels only: chosen by ``membrane``'s type as they
    compile, so that each sheet compiles one ``_step_sheet`` (numba types both sides of an
    ``is None`` test on a value that is not None)."""
    raise NotImplementedError("membrane_geometry is for numba kernels")


@overload(membrane_geometry, jit_options={"cache": True})
def _membrane_geometry(membrane, shared):
    if isinstance(membrane, types.NoneType):
        return lambda membrane, shared: None

    def geometry(membrane, shared):
        n_geo = shared[6][1][3].shape[0]  # the membrane's nodes
        return (
            np.empty((n_geo, 3)),
            np.empty((n_geo, 3, 2)),
            np.empty((n_geo, 3, 2, 2)),
            np.empty((n_geo, 3)),
        )

    return geometry


@numba.njit(cache=True)
def _serial(membrane, shared, sheets):
    for s in range(sheets[0].shape[0]):
        _step_row(membrane, shared, sheets, s)


@numba.njit(cache=True, parallel=True)
def _parallel(
    triangles,
    gradients,
    areas,
    element_band,
    lame_mu,
    lame_lambda,
    stiffness_band,
    band_shift,
    gather_index,
    gather_value,
    scatter_index,
    scatter_value,
    split,
    p,
    dt,
    tol,
    membrane,
    surface_kind,
    surface_params,
    surface_table,
    rest,
    centre,
    field_kind,
    field_params,
    field_table,
    reference,
    directions,
    sx,
    sy,
    omega,
    friction,
    factors,
    factor_friction,
    u_old,
    u_new,
    stats,
):
    # Flat arguments: numba's parallel loops cannot capture tuples of arrays.
    for s in numba.prange(u_old.shape[0]):
        mesh = (triangles, gradients, areas, element_band)
        precond = (
            stiffness_band,
            band_shift,
            gather_index,
            gather_value,
            scatter_index,
            scatter_value,
            split,
        )
        chart = (surface_kind, surface_params, surface_table, rest, centre)
        field_spec = (field_kind, field_params, field_table)
        surface = (membrane, chart, field_spec, reference, directions)
        shared = (mesh, (lame_mu, lame_lambda), precond, p, dt, tol, surface)
        sheets = (sx, sy, omega, friction, factors, factor_friction, u_old, u_new, stats)
        _step_row(membrane, shared, sheets, s)


def flat_surface(n_bands: int) -> tuple:
    """The ``surface`` entry of ``shared`` for the flat sheet: no membrane (None), no field."""
    chart = (0, np.zeros(5), np.zeros((0, 4)), np.zeros((0, 2)), np.zeros(2))
    return None, chart, (0, np.zeros(4), np.zeros((0, 4))), False, AXES


def finite_step(shared: tuple, sheets: tuple) -> None:
    """One backward-Euler step of every sheet of a batch (see the module docstring).

    ``shared = (mesh, material, precond, p, dt, tol, surface)``: ``mesh``, ``material`` as
    in ``sheet.hyper`` (or, on a surface, ``sheet.membrane``); ``precond`` the
    ``sheet.system.BandedSystem.precond`` of the chord iteration; ``p`` the dof
    half-bandwidth of the tangent; ``dt`` the step; ``tol = newton_tol * length``;
    ``surface = (membrane, chart, field, reference, directions)``: ``membrane`` True for the
    membrane, None for the flat sheet (only the flat kernels are compiled for it), its
    ``chart`` and area flag ``reference`` as ``sheet.membrane`` takes them, the friction
    ``field`` as ``(kind, params, table)``, and the ``(k, 2)`` orthonormal chart directions
    of the final translation (``flat_surface()`` for the flat sheet).

    ``sheets = (sx, sy, omega, friction, factors, factor_friction, u_old, u_new, stats)``,
    each with a leading ``batch`` axis: ``(batch, n_bands)`` the diagonal of ``F_c^-1``,
    the weight factors ``mu m / 3`` and the floored multipliers ``m`` (the key of the
    cached factor ``factors[s]``, ``factor_friction[s]``); ``(batch, n_dofs)`` the old and
    new displacements; ``stats`` ``(batch, 4)`` receives the chord and Newton iterations,
    the halvings and a failure flag. Batches of ``PARALLEL_MIN_BATCH`` or more sheets are
    spread over the CPU cores (each sheet is independent, so the result is the same).
    """
    if sheets[0].shape[0] < PARALLEL_MIN_BATCH:
        _serial(shared[6][0], shared, sheets)
    else:
        mesh, material, precond, p, dt, tol, surface = shared
        membrane, chart, field, reference, directions = surface
        _parallel(
            *mesh, *material, *precond, p, dt, tol, membrane, *chart, *field, reference,
            directions, *sheets,
        )  # fmt: skip
