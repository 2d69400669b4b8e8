"""Optimal open-loop gaits of the worm: the yardstick no policy can beat from the same start.

The worm is deterministic, so the best open-loop sequence of moments from the reset state
bounds every policy's return. Two problems, both solved by a bounded quasi-Newton method
(``scipy.optimize.minimize(method="L-BFGS-B")``, ``|M_i| <= max_moment``) on exact gradients
of the discrete solver (``crawl_env.physics.worm.adjoint``):

* ``worm-periodic``: a sequence of ``P`` control steps repeated, its mean speed over a
  window after a transient (defaults 1 s and 3 s), ``P`` searched, from several starts (the
  best sine of the same period, random ones, a learned policy's last ``P`` actions); even
  periods glide-symmetric (see ``optimize_periodic``); of all runs, the gait fastest over a
  whole episode wins;
* ``worm-episode``: the whole episode's ``T x (n - 1)`` moments from the straight start,
  started from the best periodic gait (or a policy's actions).

The worm is its resolved configuration (``crawl_env.bodies.worm_config.WormConfig``, from
the env id and its keywords). A worm that lifts (``friction_control``) is optimised over
its friction multipliers too: each control step's *controls* are then laid out as its
actions (``action_layout``: the ``n - 1`` moments, then the ``n + 1`` multipliers), bounded
to ``[lift_floor, 1]``, with the exact gradient with respect to both (``friction_grad``);
the lifting inchworm (``crawl_agents.gaits.worm_inchworm_action``) is one more start.

Speeds are reported over the env's episode (1000 steps, 50 s, from the straight start), the
duration ``crawl eval`` measures a policy over, and checked on the refined worm
(``crawl_env.bodies.base.refined``: 4x the substeps, a 100x tighter Newton tolerance), as
``crawl eval --verify`` does. The ``crawl optimize`` commands are ``crawl_agents.optimize_jobs``;
the optimum ``crawl eval`` compares with is cached by ``crawl_agents.optimum_cache``.

On a substrate (the env's ``substrate=`` keyword, ``config.substrate``) every gait starts
from the worm's reset on it (``start_positions``) and is stepped, and differentiated, on
it: ``crawl optimize worm-periodic --env-kwargs '{"substrate": "washboard"}'``. A worm whose
ground is drawn per episode (``WormTerrain-v0``) has no one optimum and is refused.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
from scipy.optimize import minimize

from crawl_agents.gaits import worm_inchworm_action
from crawl_env import entry_of
from crawl_env.bodies.worm_config import WormConfig
from crawl_env.physics.worm.adjoint import (
    GradientError,
    centroid_functional_and_grad,
    centroid_x,
)
from crawl_env.physics.worm.ground import pack
from crawl_env.physics.worm.placement import resting_positions
from crawl_env.physics.worm.step import step
from crawl_env.physics.worm.wave import held_wave

PERIODS = (2, 3, 4, 5, 6, 8, 10)
FAILED_SPEED = -10.0  # objective of a sequence the solver cannot step (body lengths / s)


def worm_setup(env_id: str, env_kwargs: dict) -> tuple[WormConfig, int]:
    """``(config, episode steps)`` of a worm env so configured, in moments mode;
    ``ValueError`` for a worm whose ground is drawn per episode (no one ground to optimise
    a gait on)."""
    entry = entry_of(env_id)
    config = entry.configure({**env_kwargs, "action_mode": "moments"})
    if config.ground_is_drawn:
        raise ValueError(
            f"{env_id} draws its ground per episode: optimise on one ground, e.g. "
            "crawl_env/Worm-v0 with --env-kwargs '{\"substrate\": ...}'"
        )
    return config, entry.max_episode_steps


def start_positions(config: WormConfig) -> np.ndarray:
    """The worm's noiseless reset on its substrate, ``(n_nodes, 2)``: the start of every
    gait the optimiser rates (the env's with ``reset_noise_scale=0``)."""
    return resting_positions(config.params, config.substrate)


def refined(config: WormConfig) -> WormConfig:
    """The worm of ``config`` with the refined solver (``refined_keywords``)."""
    return dataclasses.replace(
        config, params=dataclasses.replace(config.params, **config.refined_keywords())
    )


def tile(theta: np.ndarray, steps: int) -> np.ndarray:
    """The periodic sequence ``theta: (P, columns)`` repeated over ``steps`` control steps."""
    return theta[np.arange(steps) % len(theta)]


def window_weights(steps: int, transient: int, dt: float, length: float) -> np.ndarray:
    """Weights of ``centroid_functional_and_grad`` for the mean speed (L/s) over steps
    ``transient .. steps``."""
    weights = np.zeros(steps + 1)
    scale = 1.0 / ((steps - transient) * dt * length)
    weights[transient], weights[steps] = -scale, scale
    return weights


def speed_of(config: WormConfig, controls: np.ndarray, transient: int = 0) -> float:
    """Mean speed (L/s) of ``controls: (T, n_actions)`` (physical controls laid out as the
    worm's actions) from the straight start over steps ``transient .. T``; ``FAILED_SPEED``
    if the solver cannot step it. On a substrate the centroid is the env's (and the
    adjoint's): the contact centroid of its friction field in chart coordinates."""
    params, ground = config.params, pack(config.substrate)
    moments, friction = config.split(controls)
    x = start_positions(config)[None]
    start = None
    for k, m in enumerate(moments):
        if k == transient:
            start = centroid_x(x[0], config.substrate)
        lift = None if friction is None else friction[k][None]
        x, stats = step(params, x, m[None], lift, substrate=ground)
        if stats[0, 2]:
            return FAILED_SPEED
    if start is None:
        start = centroid_x(x[0], config.substrate)
    seconds = (len(moments) - transient) * params.dt
    return float((centroid_x(x[0], config.substrate) - start) / (seconds * params.length))


def _objective(config, x0, steps, weights, expand, reduce):
    """``f(z) -> (-speed, -grad)`` for L-BFGS-B: ``expand`` maps the variables to the
    controls ``(steps, n_actions)``, ``reduce`` maps the controls' gradient back."""
    history = []

    def f(z):
        moments, friction = config.split(expand(z))
        try:
            value, grad, _, _, *grad_w = centroid_functional_and_grad(
                config.params, x0, moments, weights, friction,
                friction_grad=friction is not None, substrate=config.substrate,
            )  # fmt: skip
        except GradientError:
            history.append(FAILED_SPEED)
            return -FAILED_SPEED, np.zeros_like(z)
        history.append(value)
        return -value, -reduce(np.concatenate([grad, *grad_w], axis=1))

    return f, history


def mirror_signs(config: WormConfig) -> np.ndarray:
    """The mirror image of a step's controls (``y -> -y``): every moment changes sign, the
    friction multipliers do not. ``(n_actions,)`` of -1 and +1, block by block."""
    signs = np.ones(config.n_actions)
    for block in config.action_layout:
        if block.quantity == "moment":
            signs[block.columns] = -1.0
    return signs


def glide(half: np.ndarray, signs: np.ndarray) -> np.ndarray:
    """The period of a glide-symmetric gait from its first half: ``theta[p + P/2]`` is the
    mirror image of ``theta[p]`` (``signs``), ``half: (P/2, c)`` -> ``(P, c)``."""
    return np.concatenate([half, signs * half])


def _minimize(config, steps, transient, start, rows, expand, reduce, maxiter):
    """L-BFGS-B from ``start`` (clipped to the bounds) over ``rows`` steps of controls."""
    bounds = config.control_bounds()
    weights = window_weights(steps, transient, config.params.dt, config.params.length)
    f, history = _objective(config, start_positions(config), steps, weights, expand,
                            reduce)  # fmt: skip
    z0 = np.clip(start[:rows], bounds[:, 0], bounds[:, 1]).ravel()
    result = minimize(f, z0, jac=True, method="L-BFGS-B", bounds=np.tile(bounds, (rows, 1)),
                      options={"maxiter": maxiter})  # fmt: skip
    return result, history


def optimize_periodic(config: WormConfig, period: int, start: np.ndarray, transient: int = 20,
                      window: int = 60, maxiter: int = 200) -> dict:  # fmt: skip
    """Best periodic gait of ``period`` steps from ``start: (period, n_actions)``: mean
    speed over ``window`` steps after ``transient``; returns ``theta``, ``speed`` and
    ``history`` (the objective at every evaluation). A worm that lifts optimises its
    friction multipliers too, within ``[lift_floor, 1]``.

    An even period is searched among glide-symmetric gaits (the second half of the period
    mirrors the first, ``theta[p + P/2] = -theta[p]`` for the moments, the multipliers
    repeated, as a travelling wave and the lifting inchworm do): a gait without it turns
    the worm a little every period, so over an episode it crawls in circles however fast
    its window. An odd period is searched unconstrained.
    """
    steps, columns = transient + window, config.n_actions
    signs = mirror_signs(config)
    index = np.arange(steps) % period
    symmetric = period % 2 == 0
    rows = period // 2 if symmetric else period

    def full(z):
        theta = z.reshape(rows, columns)
        return glide(theta, signs) if symmetric else theta

    def expand(z):
        return full(z)[index]

    def reduce(grad):
        out = np.zeros((period, columns))
        np.add.at(out, index, grad)
        return (out[:rows] + signs * out[rows:] if symmetric else out).ravel()

    result, history = _minimize(config, steps, transient, start, rows, expand, reduce, maxiter)
    return {"theta": full(result.x), "speed": float(-result.fun), "history": history,
            "iterations": int(result.nit)}  # fmt: skip


def optimize_episode(config: WormConfig, start: np.ndarray, maxiter: int = 150) -> dict:
    """Best open-loop sequence of controls ``(T, n_actions)`` from the straight start, from
    ``start``: the episode's mean speed (L/s)."""
    steps, columns = start.shape

    def expand(z):
        return z.reshape(steps, columns)

    def reduce(grad):
        return grad.ravel()

    result, history = _minimize(config, steps, 0, start, steps, expand, reduce, maxiter)
    return {"moments": result.x.reshape(steps, columns), "speed": float(-result.fun),
            "history": history, "iterations": int(result.nit)}  # fmt: skip


def sine_start(config: WormConfig, period: int, k: float) -> np.ndarray:
    """The travelling sine of period ``period`` steps and wave number ``k`` at full
    amplitude, held over each control step as the wave mode holds it
    (``physics.worm.wave.held_wave``), ``(period, n - 1)``."""
    omega = 2.0 * math.pi / (period * config.params.dt)
    return np.array([held_wave(config.params, step, config.max_moment, omega, k)
                     for step in range(period)])  # fmt: skip


def inchworm_start(config: WormConfig, period: int) -> np.ndarray | None:
    """The lifting inchworm (``crawl_agents.gaits.worm_inchworm_action``: a quarter of the
    nodes grip, full amplitude) as the controls its actions set, for an even ``period >= 4``
    (bending and straightening share its half); None for other periods."""
    if period % 2 or period < 4:
        return None
    n, grip = config.params.n_segments, config.params.n_nodes // 4
    bend = (period // 2 + 1) // 2
    actions = np.array([worm_inchworm_action(k, n, 1.0, grip, bend, period // 2 - bend)
                        for k in range(period)])  # fmt: skip
    return np.hstack([config.moments_of(actions), config.friction_of(actions)])


def period_starts(config: WormConfig, period: int, k_start: float, rng: np.random.Generator,
                  random_starts: int, policy_actions) -> dict:  # fmt: skip
    """The starts of one period: the sine, random sequences, the policy's last actions; for
    a worm that lifts every node in full contact for the sine, random multipliers for the
    random starts, and the lifting inchworm."""
    n_moments, max_moment = config.n_moments, config.max_moment
    starts = {"sine": sine_start(config, period, k_start)}
    for i in range(random_starts):
        starts[f"random{i}"] = rng.uniform(-max_moment, max_moment, (period, n_moments))
    if policy_actions is not None:
        starts["policy"] = config.moments_of(policy_actions[-period:])
    if not config.friction_control:
        return starts
    contact = np.ones((period, config.n_actions - n_moments))
    starts = {name: np.hstack([start, contact]) for name, start in starts.items()}
    for i in range(random_starts):
        starts[f"random{i}"][:, n_moments:] = rng.uniform(config.lift_floor, 1.0, contact.shape)
    inchworm = inchworm_start(config, period)
    if inchworm is not None:
        starts["inchworm"] = inchworm
    return starts


def periodic_search(config: WormConfig, steps: int, periods=PERIODS, k_start: float = 9.163,
                    policy_actions: np.ndarray | None = None, random_starts: int = 1,
                    seed: int = 0, maxiter: int = 200, log=print) -> dict:  # fmt: skip
    """Every period in ``periods`` from its starts (``period_starts``); the result whose
    gait is fastest over an episode of ``steps`` from the straight start
    (``episode_speed``), with every run in ``runs``."""
    rng = np.random.default_rng(seed)
    runs, best = [], None
    for period in periods:
        starts = period_starts(config, period, k_start, rng, random_starts, policy_actions)
        for name, start in starts.items():
            begin = time.perf_counter()
            result = optimize_periodic(config, period, start, maxiter=maxiter)
            result["episode_speed"] = speed_of(config, tile(result["theta"], steps))
            runs.append({"period": period, "start": name, "window_speed": result["speed"],
                         "episode_speed": result["episode_speed"],
                         "iterations": result["iterations"]})  # fmt: skip
            seconds = time.perf_counter() - begin
            log(f"  period {period:2d} from {name:8s}: {result['speed']:.4f} L/s over the "
                f"window, {result['episode_speed']:.4f} over the episode "
                f"({result['iterations']} iterations, {seconds:.1f} s)")  # fmt: skip
            if best is None or result["episode_speed"] > best["episode_speed"]:
                best = {**result, "period": period, "start": name}
    best["runs"] = runs
    return best


def episode_report(config: WormConfig, controls: np.ndarray) -> dict:
    """Speed over the episode and its change on the refined worm (``refined``)."""
    speed = speed_of(config, controls)
    fine = speed_of(refined(config), controls)
    return {"episode_speed": speed, "verify_speed": fine,
            "verify_relative_change": abs(fine - speed) / abs(speed)}  # fmt: skip


def periodic_optimum(env_id: str, env_kwargs: dict, policy=None, periods=PERIODS,
                     random_starts: int = 1, seed: int = 0, maxiter: int = 200,
                     log=print) -> dict:  # fmt: skip
    """The best periodic gait of a worm env, as the JSON-able record ``crawl optimize
    worm-periodic`` writes (and ``crawl eval`` compares with)."""
    config, steps = worm_setup(env_id, env_kwargs)
    begin = time.perf_counter()
    best = periodic_search(config, steps, periods, policy_actions=policy,
                           random_starts=random_starts, seed=seed, maxiter=maxiter,
                           log=log)  # fmt: skip
    report = episode_report(config, tile(best["theta"], steps))
    return {
        "kind": "worm-periodic",
        "env_id": env_id,
        "env_kwargs": env_kwargs,
        "lifting": config.friction_control,
        "period": best["period"],
        "start": best["start"],
        "window_speed": best["speed"],
        "speed": report["episode_speed"],
        "seconds": steps * config.params.dt,
        "verify_speed": report["verify_speed"],
        "verify_relative_change": report["verify_relative_change"],
        "theta": best["theta"].tolist(),
        "runs": best["runs"],
        "history": best["history"],
        "wall_clock_seconds": time.perf_counter() - begin,
    }


def episode_optimum(env_id: str, env_kwargs: dict, start: np.ndarray, origin: str,
                    maxiter: int = 150) -> dict:  # fmt: skip
    """The best open-loop episode of a worm env from ``start`` (its ``origin``: the
    periodic gait or a policy), as the record ``crawl optimize worm-episode`` writes."""
    config, steps = worm_setup(env_id, env_kwargs)
    begin = time.perf_counter()
    best = optimize_episode(config, start, maxiter)
    report = episode_report(config, best["moments"])
    return {
        "kind": "worm-episode",
        "env_id": env_id,
        "env_kwargs": env_kwargs,
        "lifting": config.friction_control,
        "start": origin,
        "start_speed": speed_of(config, start),
        "speed": report["episode_speed"],
        "seconds": steps * config.params.dt,
        "verify_speed": report["verify_speed"],
        "verify_relative_change": report["verify_relative_change"],
        "iterations": best["iterations"],
        "history": best["history"],
        "moments": best["moments"].tolist(),  # controls, with the multipliers if lifting
        "wall_clock_seconds": time.perf_counter() - begin,
    }
