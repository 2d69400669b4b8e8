"""Exact gradients of the worm's discrete trajectory: the discrete adjoint of its implicit steps.

The forward pass is the solver of ``physics.worm.step`` itself (the same kernel, recording every
accepted SDIRK2 step: its start ``x0``, its stage solutions ``X1, X2`` and its size ``h``,
halved substeps included). Each stage solves ``R(X; b, M) = W D(X)(X - b) - c G(X; M) = 0``
with ``c = gamma h``; by the implicit function theorem ``dX = R_X^{-1} (W D(X) db +
c dG/dM dM)``, with ``R_X`` the Newton matrix at the stage solution. The backward pass walks
the recorded steps in reverse, and for each stage, with ``lam = dJ/dX``:

    mu = R_X^{-T} lam          (the analytic Newton matrix, banded LU, a transposed solve)
    dJ/db += W D(X) mu         (D is symmetric)
    dJ/dM += c (dG/dM)^T mu    (G is linear in the moments: ``moment_force_vjp``)
    dJ/dm_i -= mu_i . D_i(X) (X_i - b_i)   (the friction multipliers, ``W = diag(m)``)

and stage 2's base ``b = x0 + (1 - gamma)/gamma (X1 - x0)`` hands its share to ``X1`` and
``x0``. The gradient is that of the discrete map whose stages are solved exactly: with the
default ``newton_tol`` the recorded stages carry Newton's error (about ``1e-4 l0``), and the
gradient is exact to that order; ``newton_tol=1e-15`` (Newton to round-off) makes it exact
to round-off, which the tests check against central finite differences.

The objective is a weighted sum of the centroid's x coordinates along the trajectory,
``J = sum_k w_k xbar_k`` (``xbar_k`` after ``k`` control steps, ``k = 0 .. T``; on a friction
field the field's contact centroid, which the envs reward): the
displacement is ``w_T = 1/L, w_0 = -1/L``, a mean speed over a window its difference over
the window's duration. Under isotropic friction and fixed friction ``J`` does not depend
on the moments, and neither does its gradient: it vanishes to round-off. The multipliers
may change from step to step (a worm that lifts); the gradient with respect to them is
that of the same discrete map.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from crawl_env.physics.substrate import as_substrate
from crawl_env.physics.worm.banded import (
    BAND,
    band_width,
    factor_worm,
    factor_worm_pivoting,
    solve_worm_transposed,
)
from crawl_env.physics.worm.forces import add_friction, moment_force_vjp
from crawl_env.physics.worm.ground import (
    FIELD,
    SURFACE,
    pack,
    stage_matrix,
    stage_residual,
    stage_scratch,
)
from crawl_env.physics.worm.step import (
    FAILED,
    GAMMA,
    N_STATS,
    RATIO,
    WormParams,
    _advance_one,
    friction_multipliers,
    pad_moments,
)
from crawl_env.physics.worm.surface import (
    CHORD_,
    J_,
    M_,
    N_,
    SEG_,
    W_,
    add_surface_friction,
    ground_scratch,
    surface_moment_vjp,
)


class GradientError(RuntimeError):
    """The forward pass failed (a step exceeded the solver's caps): no gradient exists."""


@njit(cache=True)
def _stage_adjoint(X, base, moments, weights, c, prm, lam, grad_m, grad_w, lam_base, work,
                   path, ground, gw):  # fmt: skip
    """One stage backwards: ``lam = dJ/dX`` in; ``grad_m += c (dG/dM)^T mu``,
    ``grad_w -= mu_i . dR_i/dm_i`` and ``lam_base = K(X) mu`` (``dJ/db``) out, ``mu =
    R_X^{-T} lam``; ``K`` the friction matrix of the substrate's path. False if the Newton
    matrix cannot be factored."""
    l0, k_s, k_b, mu_t, mu_n = prm
    scratch, ab, piv, gm = work
    disp, rhs, seg, chord = scratch[1], scratch[2], scratch[7], scratch[8]
    n_nodes = X.shape[0]
    stage_residual(path, ground, X, base, moments, weights, c, l0, k_s, k_b, mu_t, mu_n, scratch,
                    gw, False)  # fmt: skip
    stage_matrix(path, ground, X, moments, weights, c, l0, k_s, k_b, mu_t, mu_n, ab, scratch, gw)
    if not factor_worm(ab, piv):
        stage_matrix(path, ground, X, moments, weights, c, l0, k_s, k_b, mu_t, mu_n, ab, scratch,
                      gw)  # fmt: skip
        if not factor_worm_pivoting(ab, piv):
            return False
    for i in range(n_nodes):
        rhs[2 * i] = lam[i, 0]
        rhs[2 * i + 1] = lam[i, 1]
    solve_worm_transposed(ab, piv, rhs)
    mu = rhs.reshape((n_nodes, 2))
    lam_base[:] = 0.0
    if ground is None:  # flat, uniform ground
        moment_force_vjp(seg, chord, l0, mu, gm)
        add_friction(chord, mu, weights, mu_t, mu_n, lam_base)
    elif path == SURFACE:
        surface_moment_vjp(gw[J_], gw[SEG_], gw[CHORD_], gw[N_], l0, mu, gm)
        add_surface_friction(gw[J_], gw[CHORD_], gw[M_], weights, mu_t, mu_n, mu, lam_base)
    elif path == FIELD:
        moment_force_vjp(seg, chord, l0, mu, gm)
        add_friction(chord, mu, gw[W_], mu_t, mu_n, lam_base)
    for i in range(n_nodes):
        grad_m[i] += c * gm[i]
    for i in range(n_nodes):  # mu_i . dR_i/dw_i = disp_i . (K mu)_i / w_i, K symmetric
        grad_w[i] -= (disp[i, 0] * lam_base[i, 0] + disp[i, 1] * lam_base[i, 1]) / weights[i]
    return True


@njit(cache=True)
def _step_adjoint(record, record_h, taken, moments, weights, prm, lam, grad_m, grad_w, path,
                  ground):  # fmt: skip
    """One control step backwards through its ``taken`` recorded SDIRK2 steps: ``lam`` is
    ``dJ/dx`` after the step on entry and before it on exit; ``grad_m, grad_w: (n_nodes,)``
    receive ``dJ/dM`` and ``dJ/dm`` of the step's held moments and friction multipliers.
    False if a matrix cannot be factored."""
    n_nodes = lam.shape[0]
    work = (
        stage_scratch(n_nodes),
        np.empty((2 * n_nodes, band_width(BAND, BAND))),
        np.empty(2 * n_nodes, dtype=np.int64),
        np.empty(n_nodes),
    )
    gw = ground_scratch(ground, n_nodes)
    base = np.empty((n_nodes, 2))
    lam_b = np.empty((n_nodes, 2))
    lam_x1 = np.empty((n_nodes, 2))
    grad_m[:] = 0.0
    grad_w[:] = 0.0
    for s in range(taken - 1, -1, -1):
        x0, x1, x2 = record[s, 0], record[s, 1], record[s, 2]
        c = GAMMA * record_h[s]
        for i in range(n_nodes):
            for d in range(2):
                base[i, d] = x0[i, d] + RATIO * (x1[i, d] - x0[i, d])
        # stage 2: X2 solves R(X2; b2), b2 = (1 - RATIO) x0 + RATIO X1
        if not _stage_adjoint(x2, base, moments, weights, c, prm, lam, grad_m, grad_w, lam_b,
                              work, path, ground, gw):  # fmt: skip
            return False
        for i in range(n_nodes):
            for d in range(2):
                lam_x1[i, d] = RATIO * lam_b[i, d]
                lam[i, d] = (1.0 - RATIO) * lam_b[i, d]
        # stage 1: X1 solves R(X1; x0)
        if not _stage_adjoint(x1, x0, moments, weights, c, prm, lam_x1, grad_m, grad_w, lam_b,
                              work, path, ground, gw):  # fmt: skip
            return False
        for i in range(n_nodes):
            for d in range(2):
                lam[i, d] += lam_b[i, d]
    return True


def centroid_x(x: np.ndarray, substrate=None) -> float:
    """``xbar`` of one worm ``x: (n_nodes, 2)`` on ``substrate``: the nodes' mean under
    uniform friction, else the contact centroid of the friction field, ``sum m(q_i) q_ix /
    sum m(q_i)`` (the centroid the envs reward and the functional below weighs)."""
    field = as_substrate(substrate).friction
    if field.is_uniform:
        return x[:, 0].mean()
    m, _ = field.evaluate(x)
    return float(m @ x[:, 0] / m.sum())


def _add_centroid_grad(lam: np.ndarray, weight: float, x: np.ndarray, field) -> None:
    """``lam += weight d xbar / dx`` at ``x: (n_nodes, 2)``: ``e_x / n``, or with a field
    ``(m_i e_x + (x_i - xbar) grad m_i) / sum m``."""
    if field is None:
        lam[:, 0] += weight / x.shape[0]
        return
    m, grad = field.evaluate(x)
    total = m.sum()
    xbar = m @ x[:, 0] / total
    lam[:, 0] += weight * m / total
    lam += weight * (x[:, 0] - xbar)[:, None] * grad / total


def centroid_functional_and_grad(
    params: WormParams,
    x0: np.ndarray,
    moments: np.ndarray,
    weights: np.ndarray,
    friction: np.ndarray | None = None,
    *,
    friction_grad: bool = False,
    substrate=None,
):
    """``J = sum_k weights[k] xbar_k`` along the trajectory of ``moments`` from ``x0``, and
    its exact gradient.

    Parameters
    ----------
    x0 : (n_nodes, 2) initial positions.
    moments : (T, n_segments - 1) interior moments of each control step.
    weights : (T + 1,) weight of the centroid's x coordinate after each step (0 = start).
    friction : per-node friction multipliers in (0, 1], held throughout ``(n_nodes,)`` or
        per control step ``(T, n_nodes)``; default 1.
    friction_grad : also return the gradient with respect to the multipliers.
    substrate : the ground, as in ``step`` (default flat, uniform); ``xbar`` is then the
        contact centroid of its friction field in chart coordinates, ``sum m(q_i) q_ix /
        sum m(q_i)`` (the planar ``x`` under a height field; the nodes' mean under uniform
        friction): the centroid the envs reward.

    Returns
    -------
    J : float
    grad_moments : (T, n_segments - 1)
    grad_x0 : (n_nodes, 2)
    x_final : (n_nodes, 2)
    grad_friction : (T, n_nodes), only with ``friction_grad``: of each step's multipliers
        (summed over the steps, that of multipliers held throughout).

    Raises
    ------
    GradientError if a forward step fails within the solver's caps.
    """
    moments = np.asarray(moments, dtype=np.float64)
    weights = np.asarray(weights, dtype=np.float64)
    n = params.n_nodes
    steps = moments.shape[0]
    if moments.shape != (steps, n - 2) or weights.shape != (steps + 1,):
        raise ValueError(
            f"moments must be (T, {n - 2}) and weights (T + 1,), got {moments.shape} and "
            f"{weights.shape}"
        )
    if friction is not None and np.ndim(friction) == 1:
        friction = np.broadcast_to(friction, (steps, n))
    w_node = friction_multipliers(friction, (steps, n))
    full = pad_moments(moments, n)
    x = np.array(x0, dtype=np.float64)
    if x.shape != (n, 2):
        raise ValueError(f"x0 must have shape ({n}, 2), got {x.shape}")
    path, ground = pack(substrate)
    ground_value = as_substrate(substrate)
    field = None if ground_value.friction.is_uniform else ground_value.friction
    records, xbar, track = [], [centroid_x(x, ground_value)], [x]
    stats = np.zeros(N_STATS, dtype=np.int64)
    capacity = params.n_substeps
    for k in range(steps):
        while True:  # grow the record until the step fits (a step is deterministic)
            record = np.empty((capacity, 3, n, 2))
            record_h = np.empty(capacity)
            out = np.empty_like(x)
            taken = _advance_one(x, full[k], w_node[k], path, ground, *params.kernel_args, out,
                                 stats, record, record_h)  # fmt: skip
            if taken <= capacity:
                break
            capacity = 2 * taken
        if stats[FAILED]:
            raise GradientError(f"the forward step {k} failed within the solver's caps")
        records.append((record, record_h, taken))
        x = out
        xbar.append(centroid_x(x, ground_value))
        track.append(x)
    value = float(np.dot(weights, xbar))
    lam = np.zeros((n, 2))
    _add_centroid_grad(lam, weights[steps], track[steps], field)
    grad = np.zeros((steps, n))
    grad_w = np.zeros((steps, n))
    prm = (params.rest_length, params.stretch_stiffness, params.bend_stiffness, params.mu_t,
           params.mu_n)  # fmt: skip
    for k in range(steps - 1, -1, -1):
        record, record_h, taken = records[k]
        ok = _step_adjoint(record, record_h, taken, full[k], w_node[k], prm, lam, grad[k],
                           grad_w[k], path, ground)  # fmt: skip
        if not ok:
            raise GradientError(f"the Newton matrix of step {k} cannot be factored")
        _add_centroid_grad(lam, weights[k], track[k], field)
    if friction_grad:
        return value, grad[:, 1:-1], lam, x, grad_w
    return value, grad[:, 1:-1], lam, x


def displacement_and_grad(params: WormParams, x0, moments, friction=None, substrate=None):
    """The centroid's displacement along +x in body lengths after ``moments: (T, n - 2)``
    from ``x0``, its gradient ``(T, n - 2)`` and its gradient with respect to ``x0`` (on
    ``substrate``, as in ``centroid_functional_and_grad``)."""
    steps = np.asarray(moments).shape[0]
    weights = np.zeros(steps + 1)
    weights[0], weights[steps] = -1.0 / params.length, 1.0 / params.length
    value, grad_m, grad_x0, _ = centroid_functional_and_grad(
        params, x0, moments, weights, friction, substrate=substrate
    )
    return value, grad_m, grad_x0
