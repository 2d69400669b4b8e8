"""Banded Cholesky factorisation and solve for the sheet's SPD system, as numba kernels.

A symmetric positive-definite ``(n, n)`` matrix ``M`` with half-bandwidth ``p`` is stored by
columns of its lower band, ``band[j, d] = M[j + d, j]`` for ``d = 0..p`` (the diagonal is
column 0), padded with ``p`` zero rows so that ``band`` has shape ``(n + p, p + 1)``; the
padding lets every update run over the full width ``p`` without tests at the end of the
matrix. The Cholesky factor ``L`` (``M = L L^T``) uses the same storage, except that its
diagonal column holds the reciprocals ``1 / L[j, j]`` (the solve multiplies by them).

At the sheet's default size (338 dofs, ``p = 14`` in the mirror basis) a factorisation and
solve take ~20 us. For comparison, on the same machine ``scipy.linalg.solveh_banded`` took
~860 us and LAPACK ``dpbtrf`` + ``dpbtrs`` (``scipy.linalg.lapack``) ~440 us for a
338-dof sheet system with ``p = 27``, where these kernels take ~50 us.
"""

from __future__ import annotations

import numba
import numpy as np

from crawl_env.physics.kernels import copy_into

AXES = np.eye(2)  # translations along x and y


@numba.njit(cache=True, fastmath=True)
def factor_shifted(
    stiffness_band: np.ndarray, shift: np.ndarray, factor: np.ndarray, y: np.ndarray
) -> None:
    """Factor ``K + diag(shift) = L L^T`` into ``factor`` and overwrite ``y`` with ``L^-1 y``.

    ``stiffness_band``, ``factor``: ``(n + p, p + 1)`` padded lower-band storage of ``K`` and
    of ``L`` (diagonal inverted); ``shift``: ``(n,)``, positive where ``K`` is singular;
    ``y``: ``(n + p,)`` right-hand side, zero past ``n``. The forward substitution rides
    along with the factorisation, column by column.
    """
    n = shift.shape[0]
    width = stiffness_band.shape[1]
    copy_into(stiffness_band, factor)
    for j in range(n):
        factor[j, 0] += shift[j]
    column = np.empty(width)
    for j in range(n):
        inverse_pivot = 1.0 / np.sqrt(factor[j, 0])
        factor[j, 0] = inverse_pivot
        for d in range(1, width):
            factor[j, d] *= inverse_pivot
            column[d] = factor[j, d]
        value = y[j] * inverse_pivot
        y[j] = value
        # Rank-one update of the trailing window: M[j+d1, j+d2] -= L[j+d1, j] L[j+d2, j].
        for d1 in range(1, width):
            lead = column[d1]
            y[j + d1] -= lead * value
            target = factor[j + d1]
            for k in range(width - d1):
                target[k] -= lead * column[d1 + k]


@numba.njit(cache=True, fastmath=True)
def forward_substitute(factor: np.ndarray, y: np.ndarray) -> None:
    """Overwrite ``y`` ``(n + p,)`` (zero past ``n``) with ``L^-1 y``."""
    width = factor.shape[1]
    for j in range(y.shape[0] - width + 1):
        value = y[j] * factor[j, 0]
        y[j] = value
        below = y[j + 1 : j + width]
        entries = factor[j, 1:]
        for k in range(width - 1):
            below[k] -= entries[k] * value


@numba.njit(cache=True, fastmath=True)
def back_substitute(factor: np.ndarray, y: np.ndarray) -> None:
    """Overwrite ``y`` ``(n + p,)`` with ``L^-T y`` (entries past ``n`` must be zero)."""
    width = factor.shape[1]
    for j in range(y.shape[0] - width, -1, -1):
        below = y[j + 1 : j + width]
        entries = factor[j, 1:]
        acc = y[j]
        for k in range(width - 1):
            acc -= entries[k] * below[k]
        y[j] = acc * factor[j, 0]


@numba.njit(cache=True)
def implicit_step(
    stiffness_band: np.ndarray,
    band_shift: np.ndarray,
    band_forces: np.ndarray,
    gather_index: np.ndarray,
    gather_value: np.ndarray,
    scatter_index: np.ndarray,
    scatter_value: np.ndarray,
    band_areas: np.ndarray,
    u_old: np.ndarray,
    contraction: np.ndarray,
    friction: np.ndarray,
    factor: np.ndarray,
    factor_friction: np.ndarray,
    work: np.ndarray,
    u_new: np.ndarray,
) -> None:
    """One backward-Euler step ``(W/dt + K) u_new = W u_old / dt + sum_j eps_j F_j`` per sheet.

    The system is solved in an orthogonal basis ``q = Q^T u`` in which it is banded:
    ``stiffness_band`` is ``Q^T K Q`` in padded band storage, ``band_shift`` ``(n_bands, n)``
    gives ``Q^T (W/dt) Q = diag(sum_j friction_j band_shift_j)``, ``band_forces``
    ``(n_bands, n)`` the ``Q^T F_j``. ``Q^T`` and ``Q`` have at most two entries a row, given
    as ``(n, 2)`` column indices and values by ``gather_*`` and ``scatter_*``.

    ``u_old``, ``u_new``: ``(batch, n)`` physical displacements; ``contraction``,
    ``friction``: ``(batch, n_bands)`` band eigenstrains and (floored, positive) friction
    multipliers. ``factor`` holds the Cholesky factor for the friction ``factor_friction``
    ``(n_bands,)``; it is refactored only when a sheet's friction differs, and both are
    updated in place, so they cache the factor across calls and across sheets. ``work``:
    ``(n + p,)`` scratch.

    The rows of ``K`` and the ``F_j`` sum to zero, so the exact solution has ``sum_i w_i
    (u_new - u_old)_i = 0``; the solve meets it only to the condition of the matrix times
    round-off (1e-9 L at ``dt = 1e4`` viscous times). ``band_areas`` ``(n_bands, n / 2)``
    gives the nodal weights ``w_i = sum_j friction_j band_areas[j, i]`` (up to ``mu``), and
    each sheet's solution is translated onto that balance (``translate_to_balance``), which
    leaves ``K u_new`` unchanged: the weighted sum is then exact to round-off.
    """
    batch, n = u_old.shape
    n_bands = band_shift.shape[0]
    shift = np.empty(n)
    weights = np.empty(n // 2)
    for s in range(batch):
        shift[:] = 0.0
        work[:] = 0.0
        for b in range(n_bands):
            m, eps = friction[s, b], contraction[s, b]
            for i in range(n):
                shift[i] += m * band_shift[b, i]
                work[i] += eps * band_forces[b, i]
        for i in range(n):
            q_old = (
                gather_value[i, 0] * u_old[s, gather_index[i, 0]]
                + gather_value[i, 1] * u_old[s, gather_index[i, 1]]
            )
            work[i] += shift[i] * q_old
        if np.array_equal(friction[s], factor_friction):
            forward_substitute(factor, work)
        else:
            factor_shifted(stiffness_band, shift, factor, work)
            copy_into(friction[s], factor_friction)
        back_substitute(factor, work)
        for i in range(n):
            u_new[s, i] = (
                scatter_value[i, 0] * work[scatter_index[i, 0]]
                + scatter_value[i, 1] * work[scatter_index[i, 1]]
            )
        for i in range(weights.shape[0]):
            weights[i] = 0.0
            for b in range(n_bands):
                weights[i] += friction[s, b] * band_areas[b, i]
        translate_to_balance(weights, AXES, u_old[s], u_new[s])


@numba.njit(cache=True)
def translate_to_balance(weights, directions, u_old, u_new):
    """Translate ``u_new`` ``(n_dofs,)`` along each of the orthonormal ``directions`` ``(k,
    2)`` so that ``sum_i w_i d . (u_new - u_old)_i = 0`` to round-off, ``weights: (n_dofs /
    2,)``. With both axes, ``sum_i w_i (u_new - u_old)_i = 0``."""
    for k in range(directions.shape[0]):
        dx, dy = directions[k, 0], directions[k, 1]
        total, shift = 0.0, 0.0
        for i in range(weights.shape[0]):
            total += weights[i]
            shift += weights[i] * (
                dx * (u_new[2 * i] - u_old[2 * i]) + dy * (u_new[2 * i + 1] - u_old[2 * i + 1])
            )
        shift /= total
        for i in range(weights.shape[0]):
            u_new[2 * i] -= shift * dx
            u_new[2 * i + 1] -= shift * dy


@numba.njit(cache=True)
def lu_factor_band(band: np.ndarray, p: int, pivots: np.ndarray) -> bool:
    """LU-factor in place, with partial pivoting, a matrix of ``p`` sub-/super-diagonals.

    Column storage with room for the fill-in of row interchanges (LAPACK's ``gbtrf``
    layout, transposed): ``band[j, 2 p + i - j] = M[i, j]``, shape ``(n, 3 p + 1)``,
    zero outside the band. ``pivots`` ``(n,)`` receives the row interchanges. Returns False
    if a pivot column is zero or not finite.
    """
    n = band.shape[0]
    base = 2 * p
    for k in range(n):
        last = min(n - 1, k + p)
        pivot = k
        best = abs(band[k, base])
        for i in range(k + 1, last + 1):
            value = abs(band[k, base + i - k])
            if value > best:
                best, pivot = value, i
        if not (best > 0.0 and np.isfinite(best)):
            return False
        pivots[k] = pivot
        end = min(n - 1, k + 2 * p)
        if pivot != k:
            for j in range(k, end + 1):
                top, low = base + k - j, base + pivot - j
                band[j, top], band[j, low] = band[j, low], band[j, top]
        inverse = 1.0 / band[k, base]
        for i in range(k + 1, last + 1):
            band[k, base + i - k] *= inverse
        for j in range(k + 1, end + 1):
            lead = band[j, base + k - j]
            if lead != 0.0:
                for i in range(k + 1, last + 1):
                    band[j, base + i - j] -= band[k, base + i - k] * lead
    return True


@numba.njit(cache=True)
def lu_solve_band(band: np.ndarray, p: int, pivots: np.ndarray, y: np.ndarray) -> None:
    """Overwrite ``y`` ``(n,)`` with ``M^-1 y`` from the factors of :func:`lu_factor_band`."""
    n = band.shape[0]
    base = 2 * p
    for k in range(n):
        pivot = pivots[k]
        if pivot != k:
            y[k], y[pivot] = y[pivot], y[k]
        value = y[k]
        for i in range(k + 1, min(n - 1, k + p) + 1):
            y[i] -= band[k, base + i - k] * value
    for j in range(n - 1, -1, -1):
        value = y[j] / band[j, base]
        y[j] = value
        for i in range(max(0, j - 2 * p), j):
            y[i] -= band[j, base + i - j] * value


@numba.njit(cache=True, fastmath=True)
def solve_two_blocks(factor: np.ndarray, y: np.ndarray) -> None:
    """Overwrite ``y`` ``(n + p,)`` with ``(L L^T)^-1 y`` for a factor of two equal blocks.

    ``factor`` as from :func:`factor_shifted`, of a matrix whose first and second halves do
    not couple (the mirror basis's two parities, even ``ny``). A triangular solve is a chain
    of dependent steps; the two halves' chains run side by side here, which hides their
    latency. The entries coupling the halves are zero, so the updates that reach across
    change nothing; each row's arithmetic is that of :func:`forward_substitute` and
    :func:`back_substitute`.
    """
    width = factor.shape[1]
    half = (y.shape[0] - width + 1) // 2
    for j in range(half):
        for row in (j, j + half):
            value = y[row] * factor[row, 0]
            y[row] = value
            for k in range(1, width):
                y[row + k] -= factor[row, k] * value
    for j in range(half - 1, -1, -1):
        for row in (j + half, j):
            acc = y[row]
            for k in range(1, width):
                acc -= factor[row, k] * y[row + k]
            y[row] = acc * factor[row, 0]
