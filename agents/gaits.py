"""Open-loop gaits: the paper's travelling wave of bending moments (Worm-v0) and the sheet's
two-band contraction cycle (Sheet-v0)."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np

import crawl_env  # noqa: F401  (registers the ids)


def wave_moments(
    arc_length: np.ndarray, t: float, amplitude: float, omega: float, k: float
) -> np.ndarray:
    """``M_i = A sin(omega t - k s_i)`` at the interior nodes, ``arc_length: (n_nodes,)``."""
    return amplitude * np.sin(omega * t - k * arc_length[1:-1])


def rollout_wave(
    amplitude: float = 1.0,
    omega: float = 2.0 * math.pi,
    k: float = 2.0 * math.pi,
    seconds: float = 6.0,
    env_kwargs: dict | None = None,
    seed: int = 0,
) -> dict:
    """Drive ``crawl_env/Worm-v0`` (moments mode) with the paper's wave for ``seconds``.

    Moments are sampled at the middle of each control interval and held over it, as the
    wave action mode does. Returns the displacement of the centroid along +x (body
    lengths), the mean speed (body lengths per second) and the centroid track ``(m, 2)``.
    """
    kwargs = {"reset_noise_scale": 0.0, **(env_kwargs or {})}
    kwargs["action_mode"] = "moments"
    env = gym.make("crawl_env/Worm-v0", max_episode_steps=None, **kwargs).unwrapped
    env.reset(seed=seed)
    dt = env.params.dt
    s = env.params.arc_length
    n_steps = int(round(seconds / dt))
    track = [env.centroid.copy()]
    for step in range(n_steps):
        m = wave_moments(s, (step + 0.5) * dt, amplitude, omega, k)
        env.step(m / env.max_moment)
        track.append(env.centroid.copy())
    track = np.asarray(track)
    displacement = (track[-1, 0] - track[0, 0]) / env.params.length
    return {
        "displacement": float(displacement),
        "speed": float(displacement / (n_steps * dt)),
        "track": track,
        "positions": env.positions,
    }


def two_band_action(
    step: int, n_bands: int, period_steps: int, phase: float, amplitude: float, n_actions: int
) -> np.ndarray:
    """Sheet-v0 action ``(n_actions,)`` of the two-band cycle at control step ``step``.

    The rear half of the bands (``j < n_bands // 2``) and the front half contract as
    ``eps = amplitude max_contraction (1 - cos(2 pi (step + 1/2) / period_steps - lag)) / 2``,
    ``lag = 0`` at the rear and ``phase`` at the front; every band stays in full contact
    (friction actions, if any, at +1).
    """
    angle = 2.0 * math.pi * (step + 0.5) / period_steps
    lag = np.where(np.arange(n_bands) < n_bands // 2, 0.0, phase)
    action = np.ones(n_actions, dtype=np.float32)
    action[:n_bands] = amplitude * (1.0 - np.cos(angle - lag)) - 1.0
    return action


def rollout_two_band(
    n_steps: int,
    period_steps: int,
    phase: float,
    amplitude: float,
    env_kwargs: dict | None = None,
    num_envs: int = 1,
) -> np.ndarray:
    """Displacement (body lengths) after ``n_steps`` of two-band cycles in Sheet-v0.

    ``period_steps``, ``phase``, ``amplitude``: scalars or ``(num_envs,)`` arrays, one gait
    per env of one native vector env (seed 0 for each, so every gait starts as a single
    ``gym.make`` env with ``reset(seed=0)`` does). Returns ``(num_envs,)``.
    """
    env = gym.make_vec(
        "crawl_env/Sheet-v0",
        num_envs=num_envs,
        vectorization_mode="vector_entry_point",
        max_episode_steps=None,
        **(env_kwargs or {}),
    )
    env.reset(seed=[0] * num_envs)
    n_bands, n_actions = env.unwrapped.core.params.n_bands, env.single_action_space.shape[0]
    gaits = np.broadcast_arrays(period_steps, phase, amplitude, np.zeros(num_envs))[:3]
    total = np.zeros(num_envs)
    for step in range(n_steps):
        actions = [
            two_band_action(step, n_bands, *gait, n_actions) for gait in zip(*gaits, strict=True)
        ]
        total += env.step(np.array(actions))[1]
    env.close()
    return total
