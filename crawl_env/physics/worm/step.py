"""The paper's overdamped worm: parameters, reset state and the implicit time step.

State ``x: (batch, n_nodes, 2)``, ``n_nodes = n_segments + 1``, node 0 the head. Bending
moments ``moments: (batch, n_segments - 1)`` act at the interior nodes ``1 .. n - 1`` in
head-to-tail order and are held constant over a control interval ``dt`` (zero-order hold).
Optional per-node friction multipliers ``friction: (batch, n_nodes)`` (default 1) scale both
friction coefficients of a node, held over the interval like the moments.

Each node obeys ``m_i D_i(x) v_i = G_i(x)`` (see ``worm.forces``). One control interval is
``n_substeps`` steps of the two-stage, second-order, L-stable SDIRK2 scheme (Alexander
1977, ``gamma = 1 - 1/sqrt(2)``), graded: the substeps grow in arithmetic progression,
``h_k = 2 k dt / (N (N + 1))`` for ``k = 1 .. N``, so the shortest comes right after the
moments jump, where the fast modes of the body relax (for the default ``N = 4``: 0.1, 0.2,
0.3, 0.4 of ``dt``; the fast gaits' error is two thirds of that of equal substeps at the
same cost). Each stage solves, for ``X``::

    W D(X) (X - b) = gamma h G(X)

with the friction matrix ``D`` at the new state too (fully implicit), by Newton's method on
the analytic Jacobian. Once the residual falls by more than ``1 / REUSE_RATIO`` in one
iteration, the next iterations reuse that factored matrix (the quadratic phase: a fresh
Jacobian would change the update below the tolerance); a slower fall refactors. Both
stages of SDIRK2 share the coefficient ``gamma h``, so a stage's first iteration reuses the
previous stage's factors, made at a nearby state. The Newton matrix is banded (a node
couples to two neighbours each side) and is solved by a banded LU with threshold partial
pivoting in compact band storage.

Convergence is tested on the residual: ``max_i |R_i| <= newton_tol * min(mu_t, mu_n) *
min_i m_i * l0`` (``R`` is a friction force times a time, so this bounds the position error
by about ``newton_tol * l0``). The default ``newton_tol = 1e-4`` keeps the displacement of
the fast gaits within 1e-5 of a fully converged Newton (the time discretisation is ~1e-2).

Bounded cost: a stage whose Newton iteration does not converge within ``max_newton_iter``
iterations, produces a non-finite value, or moves a node by more than ``2 l0`` in one
iteration is retried with half the step size, down to ``h / 2**max_halvings``; a control
interval may spend at most ``max_step_iterations`` Newton iterations in all. A worm that
cannot be advanced within those caps keeps its state and is flagged as failed
(``stats[w, 2] = 1``); the kernel never raises, and every worm of a batch is advanced by
its own iteration, independently of the others (bit for bit the same as alone).

Why the centroid is exact: under isotropic friction ``D = mu I`` and the columns of the
Newton matrix sum to ``m_i mu I`` (those of ``dG/dx`` sum to zero), so every Newton update
keeps ``sum_i m_i x_i`` fixed to round-off, converged or not: each stage ends with
``sum_i m_i (X_i - b_i) = 0``, and both stages' bases ``b`` have the weighted sum of the
step's start. With the multipliers held, the friction-weighted centroid ``sum_i m_i x_i /
sum_i m_i`` is therefore fixed to round-off, whatever the moments.

Lifting changes the multipliers from one control interval to the next, from ``m`` to
``m'``. The interval under ``m'`` keeps ``sum_i m'_i x_i`` at its value at the interval's
start, so exactly (to round-off)::

    sum_i m'_i x_new_i - sum_i m_i x_old_i = sum_i (m'_i - m_i) x_old_i

the discrete form of ``d/dt sum_i m_i x_i = sum_i (dm_i/dt) x_i``: the friction-weighted
centroid moves only through the friction's change in time, evaluated at the positions
where it happens. The new one is the new weights' centroid of the old positions,
``sum_i m'_i x_old_i / sum_i m'_i``.

Substrates (``substrate=``, see ``worm.ground``): with a friction field ``m(q)`` the weights
are ``w_i m(x_i)`` at each stage's solution (its gradient enters the Newton matrix), which
fixes no centroid; on a surface ``x`` holds the nodes' chart coordinates and each stage
solves ``K(X)(X - b) = c Q(X)``, the chart's friction matrix against the generalised
internal force (``worm.surface``). The argument above then holds along every translation
``e`` of the chart that is a symmetry of the surface with ``G e = e`` (ridges along ``y``,
a cylinder's axis): ``sum_i w_i e . x_i`` is fixed to round-off under isotropic, uniform
friction. Flat, uniform ground runs the flat kernels, bit for bit as without a substrate.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numba import njit, prange

from crawl_env.physics.checks import POSITIVE, Int, Real, check_ranges
from crawl_env.physics.kernels import copy_into, max_abs, same_values
from crawl_env.physics.worm.banded import (
    BAND,
    band_width,
    factor_worm,
    factor_worm_pivoting,
    solve_worm,
)
from crawl_env.physics.worm.ground import (
    FIELD,
    field_weights,
    pack,
    stage_matrix,
    stage_residual,
    stage_scratch,
)
from crawl_env.physics.worm.surface import LAST_, W_, ground_scratch

GAMMA = 1.0 - 1.0 / np.sqrt(2.0)  # SDIRK2 (Alexander 1977): L-stable, second order
RATIO = (1.0 - GAMMA) / GAMMA
MAX_NEWTON_STEP = 2.0  # in rest lengths; a larger Newton update is treated as divergence
REUSE_RATIO = 0.01  # keep the factored Newton matrix while the residual falls faster
PARALLEL_MIN_BATCH = 4  # batches at least this large are spread over the CPU cores
STEP_ROUNDOFF = 1e-13  # in rest lengths; a Newton update this small is at round-off
PREDICTED_FRACTION = 1.0  # converged when the predicted next residual is below this * tol

# stats columns of ``advance``: Newton updates, substep halvings, failed flag, and the work
# behind the updates (factorisations of the Newton matrix, residual evaluations)
ITERATIONS, HALVINGS, FAILED, FACTORIZATIONS, RESIDUALS = range(5)
N_STATS = 5


# The one range of each field of ``WormParams``; the worm's env keywords take theirs from
# here (``crawl_env.bodies.worm_config.WORM_RANGES``). The ranges keep every step's arithmetic
# finite (``crawl_env.bodies.keywords``) and one step a bounded amount of work.
PARAM_RANGES = {
    "n_segments": Int(2, 200),
    "length": POSITIVE,
    "stretch_stiffness": POSITIVE,
    "bend_stiffness": POSITIVE,
    "mu_t": POSITIVE,
    "mu_n": POSITIVE,
    "dt": POSITIVE,
    "n_substeps": Int(1, 64),
    "newton_tol": Real(1e-15, 1e-3),
    "max_newton_iter": Int(1),
    "max_halvings": Int(0, 30),
    "max_step_iterations": Int(1),
}


@dataclass(frozen=True)
class WormParams:
    """Physical and numerical parameters of the worm (SI-free: lengths in body lengths);
    each field is checked against its range in ``PARAM_RANGES``."""

    n_segments: int = 20
    length: float = 1.0  # body length L
    stretch_stiffness: float = 1000.0  # k_s, energy per squared length
    bend_stiffness: float = 1.0  # k_b, energy
    mu_t: float = 0.1  # tangential friction per node
    mu_n: float = 1.0  # normal friction per node
    dt: float = 0.05  # control interval
    n_substeps: int = 4  # graded SDIRK2 steps per control interval
    newton_tol: float = 1e-4  # relative residual tolerance (see module docstring)
    max_newton_iter: int = 20  # Newton iterations of one stage before it is halved
    max_halvings: int = 16  # a substep is halved at most this many times
    max_step_iterations: int = 1000  # Newton iterations one control interval may spend

    def __post_init__(self):
        check_ranges(PARAM_RANGES, {name: getattr(self, name) for name in PARAM_RANGES})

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

    @cached_property
    def substeps(self) -> np.ndarray:
        """The graded substep sizes of one control interval, ``(n_substeps,)`` (read-only)."""
        sizes = substep_sizes(self.dt, self.n_substeps)
        sizes.flags.writeable = False
        return sizes

    @cached_property
    def kernel_args(self) -> tuple:
        """The scalar arguments of the ``advance`` kernels, in their order."""
        return (
            self.substeps,
            self.rest_length,
            self.stretch_stiffness,
            self.bend_stiffness,
            self.mu_t,
            self.mu_n,
            self.newton_tol,
            self.max_newton_iter,
            self.max_halvings,
            self.max_step_iterations,
        )


def substep_sizes(dt: float, n_substeps: int) -> np.ndarray:
    """``h_k = 2 k dt / (N (N + 1))``, ``k = 1 .. N``: growing, summing to ``dt``."""
    k = np.arange(1, n_substeps + 1)
    return 2.0 * k * dt / (n_substeps * (n_substeps + 1))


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


def step(params: WormParams, x: np.ndarray, moments: np.ndarray, friction=None,
         substrate=None):  # fmt: skip
    """Advance every worm of the batch by one control interval ``params.dt``.

    Parameters
    ----------
    x : (batch, n_nodes, 2) positions (chart coordinates on a surface, see ``substrate``).
    moments : (batch, n_segments - 1) bending moments at the interior nodes, held over dt.
    friction : (batch, n_nodes) friction multipliers in (0, 1], default 1 (no lifting).
    substrate : the ground (``physics.substrate``: None for flat, uniform ground, a preset
        name, a dict or a ``Substrate``); its friction field multiplies ``friction``.

    Returns
    -------
    x_new : (batch, n_nodes, 2); a worm that failed keeps its state (see ``stats``).
    stats : (batch, N_STATS) int64: Newton iterations, substep halvings, failed flag (0/1),
        factorisations, residual evaluations.
    """
    x = np.ascontiguousarray(x, dtype=np.float64)
    moments = np.asarray(moments, dtype=np.float64)
    if x.ndim != 3 or x.shape[1:] != (params.n_nodes, 2):
        raise ValueError(f"x must have shape (batch, {params.n_nodes}, 2), got {x.shape}")
    if moments.shape != (x.shape[0], params.n_nodes - 2):
        raise ValueError(
            f"moments must have shape ({x.shape[0]}, {params.n_nodes - 2}), got {moments.shape}"
        )
    friction = friction_multipliers(friction, (x.shape[0], params.n_nodes))
    out = np.empty_like(x)
    stats = np.zeros((x.shape[0], N_STATS), dtype=np.int64)
    advance(params, x, pad_moments(moments, params.n_nodes), friction, out, stats, substrate)
    return out, stats


def friction_multipliers(friction, shape: tuple[int, ...]) -> np.ndarray:
    """``friction`` as a C-contiguous float64 array of ``shape`` (all ones if None), every
    multiplier in ``(0, 1]``; ``ValueError`` otherwise."""
    if friction is None:
        return np.ones(shape)
    friction = np.ascontiguousarray(friction, dtype=np.float64)
    if friction.shape != shape:
        raise ValueError(f"friction must have shape {shape}, got {friction.shape}")
    if not (np.all(friction > 0.0) and np.all(friction <= 1.0)):
        raise ValueError("friction multipliers must be in (0, 1]")
    return friction


def advance(params: WormParams, x, full_moments, friction, out, stats, substrate=None) -> None:
    """Kernel entry with caller-owned buffers (the envs' hot path); never raises on a
    failed worm: ``stats[w, FAILED] == 1`` and ``out[w] == x[w]`` flag it.

    ``x, out: (batch, n_nodes, 2)``, ``full_moments, friction: (batch, n_nodes)`` float64,
    ``stats: (batch, N_STATS)`` int64, all C-contiguous (the kernels do not check bounds);
    ``substrate`` as in ``step``, or the ``ground.Ground`` that ``ground.pack`` makes of it
    (a body packs its substrate once and passes that).
    """
    if stats.shape != (x.shape[0], N_STATS) or out.shape != x.shape:
        raise ValueError(f"advance needs stats: (batch, {N_STATS}) and out shaped like x")
    path, ground = pack(substrate)
    kernel = _advance_parallel if x.shape[0] >= PARALLEL_MIN_BATCH else _advance_serial
    kernel(x, full_moments, friction, path, ground, *params.kernel_args, out, stats)


# The stage solve and the SDIRK2 step are inlined into ``_advance_one``: numba links every
# callee into its caller's module and optimises and compiles it there again, so each level
# of calls between the entry points and the residual and matrix kernels costs cold-start
# seconds, not speed.
@njit(cache=True, inline="always")
def _solve_stage(base, moments, weights, c, prm, xn, ab, piv, work, budget, path, ground, gw):
    """Solve ``W D(X)(X - base) = c G(X)`` by Newton; ``xn`` holds the guess, then ``X``.

    The matrix is refactored at the current iterate unless the residual has just fallen by
    more than ``1 / REUSE_RATIO`` (see the module docstring); the first iteration reuses the
    previous stage's factors when they were made with the same ``c`` (``work[9]``). On a
    substrate, a guess that is the point the last residual measured (the stage before
    converged there, as most do) is not measured again: its field, or its surface's frames
    and forces, are in ``gw`` (``gw[LAST_]`` holds that point), and the residual is the same
    to the last bit.

    Converged when ``max |R| <= tol_abs``; or, after an update, when the residual it leaves
    behind, predicted from the last contraction (``R_k^2 / R_{k-1}``), is below
    ``PREDICTED_FRACTION * tol_abs`` (this saves the residual that would only confirm it);
    or when the Newton update is at round-off (``<= STEP_ROUNDOFF * l0``, for stiff settings
    whose residual cannot reach the tolerance).

    ``prm = (l0, k_s, k_b, mu_t, mu_n, tol_abs, max_iter)``. Returns the iteration count,
    or -1 on failure; ``budget[0]`` (iterations left in the control interval) is charged
    for every iteration and ends the solve when it runs out; ``budget[1]``, ``budget[2]``
    count factorisations and residual evaluations.
    """
    l0, k_s, k_b, mu_t, mu_n, tol_abs, max_iter = prm
    res, rhs, lu_coef = work[0], work[2], work[9]
    n_nodes = xn.shape[0]
    previous = 0.0
    for it in range(max_iter + 1):
        measured = False
        if ground is not None:  # a substrate's measurement of the guess is reused
            measured = it == 0 and same_values(xn, gw[LAST_])
            if not measured:
                copy_into(xn, gw[LAST_])
        rnorm = stage_residual(path, ground, xn, base, moments, weights, c, l0, k_s, k_b, mu_t,
                                mu_n, work, gw, measured)  # fmt: skip
        budget[2] += 1
        if rnorm <= tol_abs:
            return it
        if not np.isfinite(rnorm) or it == max_iter or budget[0] <= 0:
            lu_coef[0] = 0.0
            return -1
        budget[0] -= 1
        stale = lu_coef[0] != c if it == 0 else rnorm > REUSE_RATIO * previous
        if stale:
            lu_coef[0] = 0.0
            budget[1] += 1
            stage_matrix(path, ground, xn, moments, weights, c, l0, k_s, k_b, mu_t, mu_n, ab, work,
                          gw)  # fmt: skip
            if not factor_worm(ab, piv):
                stage_matrix(path, ground, xn, moments, weights, c, l0, k_s, k_b, mu_t, mu_n, ab,
                              work, gw)  # fmt: skip
                if not factor_worm_pivoting(ab, piv):
                    return -1
            lu_coef[0] = c
        # the residual after this update, estimated from the last contraction (linear
        # convergence, pessimistic once Newton converges quadratically)
        predicted = rnorm * rnorm / previous if it > 0 else np.inf
        previous = rnorm
        for i in range(n_nodes):
            rhs[2 * i] = -res[i, 0]
            rhs[2 * i + 1] = -res[i, 1]
        solve_worm(ab, piv, rhs)
        update = max_abs(rhs)
        if not update <= MAX_NEWTON_STEP * l0:
            lu_coef[0] = 0.0
            return -1
        for i in range(n_nodes):
            xn[i, 0] += rhs[2 * i]
            xn[i, 1] += rhs[2 * i + 1]
        if update <= STEP_ROUNDOFF * l0 or predicted <= PREDICTED_FRACTION * tol_abs:
            return it + 1
    return -1


@njit(cache=True, inline="always")
def _sdirk_step(x0, moments, weights, h, prm, xn, ab, piv, work, budget, path, ground, gw):
    """One SDIRK2 step of size ``h`` from ``x0`` into ``xn``; returns iterations or -1.

    Stage 1: ``W D(X1)(X1 - x0) = gamma h G(X1)``; stage 2: ``W D(X2)(X2 - b) = gamma h
    G(X2)`` with ``b = x0 + (1 - gamma)/gamma (X1 - x0)``; ``xn = X2`` (stiffly accurate).
    """
    x1, b = work[5], work[6]
    c = GAMMA * h
    copy_into(x0, x1)
    iterations = 0
    for stage in range(2):  # one call site of the (inlined) stage solve
        if stage == 1:
            for i in range(x0.shape[0]):
                for d in range(2):
                    b[i, d] = x0[i, d] + RATIO * (x1[i, d] - x0[i, d])
                    xn[i, d] = x1[i, d]
        base = x0 if stage == 0 else b
        guess = x1 if stage == 0 else xn
        it = _solve_stage(base, moments, weights, c, prm, guess, ab, piv, work, budget, path,
                          ground, gw)  # fmt: skip
        if it < 0:
            return -1
        iterations += it
    return iterations


@njit(cache=True)
def _advance_one(
    x, moments, weights, path, ground, substeps, l0, k_s, k_b, mu_t, mu_n, tol, max_iter,
    max_halvings, max_step_iterations, out, stats, record, record_h,
):  # fmt: skip
    """One control interval of one worm ``x -> out``; ``stats: (N_STATS,)`` (see
    ``step``). On failure ``out`` is left equal to ``x``.

    ``record: (capacity, 3, n_nodes, 2)``, ``record_h: (capacity,)``: each accepted SDIRK2
    step, in order, as its start, stage-1 and stage-2 solutions and its size (for the
    adjoint, ``worm.adjoint``); capacity 0 records nothing. Returns the number of steps
    taken, which exceeds the capacity when the record was too short (it is then partial).
    """
    n_nodes = x.shape[0]
    work = stage_scratch(n_nodes)
    gw = ground_scratch(ground, n_nodes)
    ab = np.empty((2 * n_nodes, band_width(BAND, BAND)))
    piv = np.empty(2 * n_nodes, dtype=np.int64)
    xn = np.empty((n_nodes, 2))
    if ground is None:  # flat, uniform ground
        w_min = weights.min()
    else:  # the field where the worm starts
        field_weights(ground, x, weights, gw)
        w_min = gw[W_].min()
        if path == FIELD:  # on a field this is all a residual measures: the first one reuses it
            copy_into(x, gw[LAST_])
    prm = (l0, k_s, k_b, mu_t, mu_n, tol * min(mu_t, mu_n) * w_min * l0, max_iter)
    budget = np.array([max_step_iterations, 0, 0])
    ticks = 1 << max_halvings  # a nominal substep in units of the smallest one
    copy_into(x, out)
    halvings = 0
    taken = 0
    failed = False
    for h_nominal in substeps:
        pos = 0
        level = 0
        while pos < ticks:
            size = ticks >> level
            h = h_nominal * size / ticks
            it = _sdirk_step(out, moments, weights, h, prm, xn, ab, piv, work, budget, path,
                             ground, gw)  # fmt: skip
            if it >= 0:
                if taken < record_h.shape[0]:
                    copy_into(out, record[taken, 0])
                    copy_into(work[5], record[taken, 1])
                    copy_into(xn, record[taken, 2])
                    record_h[taken] = h
                taken += 1
                copy_into(xn, out)
                pos += size
                if level > 0 and pos % (2 * size) == 0:
                    level -= 1
            else:
                level += 1
                halvings += 1
                if level > max_halvings or budget[0] <= 0:
                    failed = True
                    break
        if failed:
            break
    iters = max_step_iterations - budget[0]
    if failed:
        copy_into(x, out)
    stats[ITERATIONS] = iters
    stats[HALVINGS] = halvings
    stats[FAILED] = 1 if failed else 0
    stats[FACTORIZATIONS] = budget[1]
    stats[RESIDUALS] = budget[2]
    return taken


@njit(cache=True)
def _advance_serial(
    x, moments, weights, path, ground, substeps, l0, k_s, k_b, mu_t, mu_n, tol, max_iter,
    max_halvings, max_step_iterations, out, stats,
):  # fmt: skip
    """``_advance_one`` for each worm of the batch, on this thread."""
    record, record_h = np.empty((0, 3, x.shape[1], 2)), np.empty(0)
    for w in range(x.shape[0]):
        _advance_one(
            x[w], moments[w], weights[w], path, ground, substeps, l0, k_s, k_b, mu_t, mu_n, tol,
            max_iter, max_halvings, max_step_iterations, out[w], stats[w], record, record_h,
        )  # fmt: skip


# A second body, not ``njit(parallel=True)`` of the same function: numba's on-disk cache
# keys a function by name and signature only, so the two compilations would overwrite
# each other's cache entry.
@njit(cache=True, parallel=True)
def _advance_parallel(
    x, moments, weights, path, ground, substeps, l0, k_s, k_b, mu_t, mu_n, tol, max_iter,
    max_halvings, max_step_iterations, out, stats,
):  # fmt: skip
    """``_advance_one`` for each worm of the batch, the worms spread over the CPU cores.

    Each worm has its own Newton iteration, substep halving and scratch: a worm that needs
    many halvings delays, but never changes, the others.
    """
    record, record_h = np.empty((0, 3, x.shape[1], 2)), np.empty(0)
    for w in prange(x.shape[0]):
        _advance_one(
            x[w], moments[w], weights[w], path, ground, substeps, l0, k_s, k_b, mu_t, mu_n, tol,
            max_iter, max_halvings, max_step_iterations, out[w], stats[w], record, record_h,
        )  # fmt: skip
