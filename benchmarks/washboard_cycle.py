"""What a worm policy does on a washboard: the limit cycle it settles into, how far each cycle
carries it against the ridges' wavelength, and the same cycle replayed open loop.

    python benchmarks/washboard_cycle.py RUN_DIR [--seed 0]

``RUN_DIR`` is a run of a worm on a washboard (``crawl train worm_washboard_ppo``). One
deterministic episode of the policy (seed ``--seed``); the period ``p`` (in control
steps, up to 40) with which its last 200 actions repeat most closely (the smallest one
within 0.01 if there is one), and how closely; then two rows: the policy, and its last
``p`` actions tiled from the same reset and applied open loop (the kind of gait ``crawl
optimize worm-periodic`` searches), each with its speed over the last half of the episode
and the centroid's advance over its last cycle, in body lengths and in ridge wavelengths.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from crawl_agents.config import make_env
from crawl_agents.evaluate import run_episode
from crawl_agents.runfiles import load_run
from crawl_env import entry_of
from crawl_env.physics.substrate import Washboard

MAX_PERIOD = 40
TAIL = 200  # the last actions searched for a period
REPEAT = 0.01  # an action difference between two periods this small counts as exact


def period_of(actions: np.ndarray) -> tuple[int, float]:
    """``(p, d)``: the smallest ``p`` with ``d = max |a[t] - a[t - p]| <= REPEAT`` over the
    last ``TAIL`` steps, or else the ``p`` of the smallest ``d``."""
    tail = actions[-TAIL:]
    gaps = [float(np.abs(tail[p:] - tail[:-p]).max()) for p in range(1, MAX_PERIOD + 1)]
    exact = [p for p, gap in enumerate(gaps, 1) if gap <= REPEAT]
    period = exact[0] if exact else int(np.argmin(gaps)) + 1
    return period, gaps[period - 1]


def centroid_track(cfg, actions: np.ndarray, seed: int) -> np.ndarray:
    """The centroid's x after the reset and after each of ``actions``, applied open loop."""
    env = make_env(cfg.env_id, cfg.env_kwargs)
    env.reset(seed=seed)
    track = [env.unwrapped.centroid[0]]
    for action in actions:
        env.step(action)
        track.append(env.unwrapped.centroid[0])
    return np.asarray(track)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("run", type=Path, help="run dir of a worm on a washboard")
    parser.add_argument("--seed", type=int, default=0, help="the episode's seed (default 0)")
    args = parser.parse_args()
    model, obs_normalizer, cfg, _ = load_run(args.run)
    surface = entry_of(cfg.env_id).configure(cfg.env_kwargs).substrate.surface
    if not isinstance(surface, Washboard):
        raise SystemExit(f"{args.run} is not a run on a washboard (its surface: {surface!r})")
    env = make_env(cfg.env_id, cfg.env_kwargs)
    episode = run_episode(model, obs_normalizer, env, args.seed)
    actions = episode["actions"]
    period, gap = period_of(actions)
    dt, length = env.unwrapped.params.dt, env.unwrapped.params.length
    cycle = actions[-period:]
    tiled = np.tile(cycle, (len(actions) // period + 1, 1))[: len(actions)]
    half = len(actions) // 2
    wavelength = surface.wavelength / length
    print(f"washboard: wavelength {wavelength:g} L, amplitude {surface.amplitude / length:g} L")
    print(
        f"the policy's last {TAIL} actions repeat most closely every {period} steps "
        f"({period * dt:g} s), to within {gap:.2g} (actions in [-1, 1])\n"
    )
    print("| gait | speed over the last half (L/s) | advance per cycle (L) | in wavelengths |")
    print("|---|---:|---:|---:|")
    for name, track in (("the policy (closed loop)", episode["track"][:, 0]),
                        ("its cycle, tiled from the reset (open loop)",
                         centroid_track(cfg, tiled, args.seed))):  # fmt: skip
        track = track / length
        speed = (track[-1] - track[half]) / ((len(actions) - half) * dt)
        advance = track[-1] - track[-1 - period]
        print(f"| {name} | {speed:.4f} | {advance:.6f} | {advance / wavelength:.6f} |")


if __name__ == "__main__":
    main()
