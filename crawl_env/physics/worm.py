"""The paper's overdamped worm: parameters, reset state and the implicit time step.

State ``x: (batch, n_nodes, 2)``, ``n_nodes = n_segments + 1``, node 0 the head. Bending
moments ``moments: (batch, n_segments - 1)`` act at the interior nodes ``1 .. n - 1`` in
head-to-tail order and are held constant over a control interval ``dt`` (zero-order hold).

Each node obeys ``D_i(x) v_i = G_i(x)`` (see ``worm_forces``). One control interval is
``n_substeps`` steps of the two-stage, second-order, L-stable SDIRK2 scheme (Alexander
1977, ``gamma = 1 - 1/sqrt(2)``). Each stage solves, for ``X``::

    D(X) (X - b) = gamma h G(X)

with the friction matrix ``D`` at the new state too (fully implicit), by Newton's method on
the analytic Jacobian. Once the residual falls by more than ``1 / REUSE_RATIO`` in one
iteration, the next iterations reuse that factored matrix (the quadratic phase: a fresh
Jacobian would change the update below the tolerance); a slower fall refactors. Both
stages of SDIRK2 share the coefficient ``gamma h``, so a stage's first iteration reuses the
previous stage's factors, made at a nearby state. The Newton matrix is banded (a node
couples to two neighbours each side) and is solved by a banded LU with partial pivoting.

Convergence is tested on the residual: ``max_i |R_i| <= newton_tol * min(mu_t, mu_n) * l0``
(``R`` is a friction force times a time, so this bounds the position error by about
``newton_tol * l0``). A step whose Newton iteration does not converge within
``max_newton_iter`` iterations, produces a non-finite value, or moves a node by more than
``2 l0`` in one iteration is retried with half the step size, down to
``h / 2**max_halvings``; if even that fails, :class:`SolverError` is raised, never a
silently wrong state.

Why the centroid is exact: under isotropic friction ``D = mu I`` and the columns of the
Newton matrix sum to ``mu I`` (those of ``dG/dx`` sum to zero), so every Newton update keeps
``sum_i x_i`` fixed to round-off, converged or not.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from crawl_env.physics.banded import lu_factor_banded, lu_solve_banded
from crawl_env.physics.checks import check_int, check_positive, check_real
from crawl_env.physics.worm_forces import (
    add_friction,
    add_friction_jacobian,
    add_internal_forces,
    add_internal_jacobian,
)

BAND = 5  # dof bandwidth: a node couples to two neighbours each side, 2 dofs a node
GAMMA = 1.0 - 1.0 / np.sqrt(2.0)  # SDIRK2 (Alexander 1977): L-stable, second order
RATIO = (1.0 - GAMMA) / GAMMA
MAX_NEWTON_STEP = 2.0  # in rest lengths; a larger Newton update is treated as divergence
REUSE_RATIO = 0.01  # keep the factored Newton matrix while the residual falls faster
PARALLEL_MIN_BATCH = 4  # batches at least this large are spread over the CPU cores
STEP_ROUNDOFF = 1e-13  # in rest lengths; a Newton update this small is at round-off


class SolverError(RuntimeError):
    """The implicit step failed even at the smallest allowed substep."""


@dataclass(frozen=True)
class WormParams:
    """Physical and numerical parameters of the worm (SI-free: lengths in body lengths)."""

    n_segments: int = 20
    length: float = 1.0  # body length L
    stretch_stiffness: float = 1000.0  # k_s, energy per squared length
    bend_stiffness: float = 1.0  # k_b, energy
    mu_t: float = 0.1  # tangential friction per node
    mu_n: float = 1.0  # normal friction per node
    dt: float = 0.05  # control interval
    n_substeps: int = 4  # SDIRK2 steps per control interval
    newton_tol: float = 1e-10  # relative residual tolerance (see module docstring)
    max_newton_iter: int = 40
    max_halvings: int = 20

    def __post_init__(self):
        check_int("n_segments", self.n_segments, 2)
        check_positive("length", self.length)
        check_positive("stretch_stiffness", self.stretch_stiffness)
        check_positive("bend_stiffness", self.bend_stiffness)
        check_positive("mu_t", self.mu_t)
        check_positive("mu_n", self.mu_n)
        check_positive("dt", self.dt)
        check_int("n_substeps", self.n_substeps, 1)
        check_real("newton_tol", self.newton_tol, low=1e-15, high=1e-3)
        check_int("max_newton_iter", self.max_newton_iter, 1)
        check_int("max_halvings", self.max_halvings, 0, 30)

    @property
    def n_nodes(self) -> int:
        return self.n_segments + 1

    @property
    def rest_length(self) -> float:
        """``l0 = L / n``."""
        return self.length / self.n_segments

    @property
    def arc_length(self) -> np.ndarray:
        """``s_i = i l0`` from the head, ``(n_nodes,)``."""
        return np.arange(self.n_nodes) * self.rest_length

    @property
    def anisotropy(self) -> float:
        """``K = mu_n / mu_t``."""
        return self.mu_n / self.mu_t


def straight_positions(params: WormParams) -> np.ndarray:
    """The reset shape: straight, head along +x, centroid at the origin, ``(n_nodes, 2)``."""
    x = np.zeros((params.n_nodes, 2))
    x[:, 0] = 0.5 * params.length - params.arc_length
    return x


def pad_moments(moments: np.ndarray, n_nodes: int) -> np.ndarray:
    """Interior moments ``(batch, n_nodes - 2)`` to per-node ``(batch, n_nodes)``, ends zero."""
    full = np.zeros((moments.shape[0], n_nodes))
    full[:, 1:-1] = moments
    return full


def step(params: WormParams, x: np.ndarray, moments: np.ndarray):
    """Advance every worm of the batch by one control interval ``params.dt``.

    Parameters
    ----------
    x : (batch, n_nodes, 2) positions.
    moments : (batch, n_segments - 1) bending moments at the interior nodes, held over dt.

    Returns
    -------
    x_new : (batch, n_nodes, 2)
    stats : (batch, 3) int64: Newton iterations, substep halvings, failed flag (0/1).

    Raises
    ------
    SolverError if a worm fails even at the smallest substep.
    """
    x = np.ascontiguousarray(x, dtype=np.float64)
    moments = np.asarray(moments, dtype=np.float64)
    if x.ndim != 3 or x.shape[1:] != (params.n_nodes, 2):
        raise ValueError(f"x must have shape (batch, {params.n_nodes}, 2), got {x.shape}")
    if moments.shape != (x.shape[0], params.n_nodes - 2):
        raise ValueError(
            f"moments must have shape ({x.shape[0]}, {params.n_nodes - 2}), got {moments.shape}"
        )
    out = np.empty_like(x)
    stats = np.zeros((x.shape[0], 3), dtype=np.int64)
    advance(params, x, pad_moments(moments, params.n_nodes), out, stats)
    return out, stats


def advance(params: WormParams, x, full_moments, out, stats) -> None:
    """Kernel entry with caller-owned buffers (the envs' hot path); raises on failure."""
    kernel = _advance_parallel if x.shape[0] >= PARALLEL_MIN_BATCH else _advance_serial
    kernel(
        x,
        full_moments,
        params.dt,
        params.n_substeps,
        params.rest_length,
        params.stretch_stiffness,
        params.bend_stiffness,
        params.mu_t,
        params.mu_n,
        params.newton_tol,
        params.max_newton_iter,
        params.max_halvings,
        out,
        stats,
    )
    if stats[:, 2].any():
        bad = np.flatnonzero(stats[:, 2])
        raise SolverError(
            f"implicit step failed for worm(s) {bad.tolist()} even at substep "
            f"dt / (n_substeps * 2**{params.max_halvings}); the state is left unchanged"
        )


@njit(cache=True)
def _max_abs(v):
    """``max |v_i|`` of a 1-d array, NaN if any entry is NaN (no temporary array)."""
    m = 0.0
    for i in range(v.size):
        a = abs(v[i])
        if a != a:
            return a
        if a > m:
            m = a
    return m


@njit(cache=True)
def _factor(x, disp, moments, c, l0, k_s, k_b, mu_t, mu_n, lu, piv, da, db):
    """Assemble and factor the Newton matrix ``d(D(x) disp - c G(x))/dx`` into ``lu``."""
    lu[:] = 0.0
    add_friction_jacobian(x, disp, mu_t, mu_n, l0, lu)
    add_internal_jacobian(x, moments, l0, k_s, k_b, -c, lu, da, db)
    return lu_factor_banded(lu, piv, BAND, BAND)


@njit(cache=True)
def _residual(xn, base, moments, c, l0, k_s, k_b, mu_t, mu_n, res, disp):
    """``res = D(xn)(xn - base) - c G(xn)``, ``disp = xn - base``; returns ``max |res|``."""
    n_nodes = xn.shape[0]
    res[:] = 0.0
    add_internal_forces(xn, moments, l0, k_s, k_b, res)
    for i in range(n_nodes):
        for d in range(2):
            disp[i, d] = xn[i, d] - base[i, d]
            res[i, d] *= -c
    add_friction(xn, disp, mu_t, mu_n, l0, res)
    return _max_abs(res.ravel())


@njit(cache=True)
def _solve_stage(base, moments, c, l0, k_s, k_b, mu_t, mu_n, tol, max_iter, xn, lu, piv, work):
    """Solve ``D(X)(X - base) = c G(X)`` by Newton; ``xn`` holds the guess, then ``X``.

    The matrix is refactored at the current iterate unless the residual has just fallen by
    more than ``1 / REUSE_RATIO`` (see the module docstring); the first iteration reuses the
    previous stage's factors when they were made with the same ``c`` (``work[7]`` holds it).

    Converged when ``max |R| <= tol * min(mu_t, mu_n) * l0``, or when the Newton update is
    at round-off (``<= STEP_ROUNDOFF * l0``, for stiff settings whose residual cannot reach
    the tolerance). Returns the iteration count, or -1 on failure.
    """
    res, disp, rhs, da, db, _, _, lu_coef = work
    n_nodes = xn.shape[0]
    tol_abs = tol * min(mu_t, mu_n) * l0
    previous = 0.0
    for it in range(max_iter + 1):
        rnorm = _residual(xn, base, moments, c, l0, k_s, k_b, mu_t, mu_n, res, disp)
        if rnorm <= tol_abs:
            return it
        if not np.isfinite(rnorm) or it == max_iter:
            lu_coef[0] = 0.0
            return -1
        stale = lu_coef[0] != c if it == 0 else rnorm > REUSE_RATIO * previous
        if stale:
            lu_coef[0] = 0.0
            if not _factor(xn, disp, moments, c, l0, k_s, k_b, mu_t, mu_n, lu, piv, da, db):
                return -1
            lu_coef[0] = c
        previous = rnorm
        for i in range(n_nodes):
            rhs[2 * i] = -res[i, 0]
            rhs[2 * i + 1] = -res[i, 1]
        lu_solve_banded(lu, piv, rhs, BAND, BAND)
        update = _max_abs(rhs)
        if not update <= MAX_NEWTON_STEP * l0:
            lu_coef[0] = 0.0
            return -1
        for i in range(n_nodes):
            xn[i, 0] += rhs[2 * i]
            xn[i, 1] += rhs[2 * i + 1]
        if update <= STEP_ROUNDOFF * l0:
            return it + 1
    return -1


@njit(cache=True)
def _sdirk_step(x0, moments, h, l0, k_s, k_b, mu_t, mu_n, tol, max_iter, xn, lu, piv, work):
    """One SDIRK2 step of size ``h`` from ``x0`` into ``xn``; returns iterations or -1.

    Stage 1: ``D(X1)(X1 - x0) = gamma h G(X1)``; stage 2: ``D(X2)(X2 - b) = gamma h G(X2)``
    with ``b = x0 + (1 - gamma)/gamma (X1 - x0)``; ``xn = X2`` (stiffly accurate).
    """
    x1, b = work[5], work[6]
    c = GAMMA * h
    x1[:] = x0
    it1 = _solve_stage(x0, moments, c, l0, k_s, k_b, mu_t, mu_n, tol, max_iter, x1, lu, piv, work)
    if it1 < 0:
        return -1
    for i in range(x0.shape[0]):
        for d in range(2):
            b[i, d] = x0[i, d] + RATIO * (x1[i, d] - x0[i, d])
            xn[i, d] = x1[i, d]
    it2 = _solve_stage(b, moments, c, l0, k_s, k_b, mu_t, mu_n, tol, max_iter, xn, lu, piv, work)
    return -1 if it2 < 0 else it1 + it2


@njit(cache=True)
def _advance_one(
    x, moments, dt, n_substeps, l0, k_s, k_b, mu_t, mu_n, tol, max_iter, max_halvings, out, stats
):
    """One control interval of one worm ``x -> out``; ``stats = (iterations, halvings,
    failed)``. On failure ``out`` is left equal to ``x``."""
    n_nodes = x.shape[0]
    ndof = 2 * n_nodes
    work = (
        np.empty((n_nodes, 2)),  # residual
        np.empty((n_nodes, 2)),  # displacement over the stage
        np.empty(ndof),  # right-hand side / Newton update
        np.empty((3, 2, 2)),  # d(force)/da of one joint
        np.empty((3, 2, 2)),  # d(force)/db of one joint
        np.empty((n_nodes, 2)),  # stage-1 solution
        np.empty((n_nodes, 2)),  # stage-2 base point
        np.zeros(1),  # Newton matrix coefficient c of the factors in lu (0: none)
    )
    lu = np.empty((ndof, ndof))
    piv = np.empty(ndof, dtype=np.int64)
    xn = np.empty((n_nodes, 2))
    h_nominal = dt / n_substeps
    ticks = 1 << max_halvings  # a nominal substep in units of the smallest one
    out[:] = x
    iters = 0
    halvings = 0
    failed = False
    for _ in range(n_substeps):
        pos = 0
        level = 0
        while pos < ticks:
            size = ticks >> level
            it = _sdirk_step(
                out,
                moments,
                h_nominal * size / ticks,
                l0,
                k_s,
                k_b,
                mu_t,
                mu_n,
                tol,
                max_iter,
                xn,
                lu,
                piv,
                work,
            )
            if it >= 0:
                out[:] = xn
                iters += it
                pos += size
                if level > 0 and pos % (2 * size) == 0:
                    level -= 1
            else:
                level += 1
                halvings += 1
                if level > max_halvings:
                    failed = True
                    break
        if failed:
            break
    if failed:
        out[:] = x
    stats[0] = iters
    stats[1] = halvings
    stats[2] = 1 if failed else 0


@njit(cache=True)
def _advance_serial(
    x, moments, dt, n_substeps, l0, k_s, k_b, mu_t, mu_n, tol, max_iter, max_halvings, out, stats
):
    """``_advance_one`` for each worm of the batch, on this thread."""
    for w in range(x.shape[0]):
        _advance_one(
            x[w],
            moments[w],
            dt,
            n_substeps,
            l0,
            k_s,
            k_b,
            mu_t,
            mu_n,
            tol,
            max_iter,
            max_halvings,
            out[w],
            stats[w],
        )


# A second body, not ``njit(parallel=True)`` of the same function: numba's on-disk cache
# keys a function by name and signature only, so the two compilations would overwrite
# each other's cache entry.
@njit(cache=True, parallel=True)
def _advance_parallel(
    x, moments, dt, n_substeps, l0, k_s, k_b, mu_t, mu_n, tol, max_iter, max_halvings, out, stats
):
    """``_advance_one`` for each worm of the batch, the worms spread over the CPU cores.

    Each worm has its own Newton iteration, substep halving and scratch: a worm that needs
    many halvings delays, but never changes, the others.
    """
    for w in prange(x.shape[0]):
        _advance_one(
            x[w],
            moments[w],
            dt,
            n_substeps,
            l0,
            k_s,
            k_b,
            mu_t,
            mu_n,
            tol,
            max_iter,
            max_halvings,
            out[w],
            stats[w],
        )
