"""Open-loop gaits: the paper's travelling wave of bending moments, run through Worm-v0."""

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
