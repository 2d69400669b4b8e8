"""How fast the worm's vector envs step on a substrate and on drawn ground, against flat
ground, in one run.

    python benchmarks/substrate_env_speed.py [--num-envs 8] [--steps 200] [--rounds 3]

``gym.make_vec`` of ``Worm-v0`` on flat ground, on a washboard and on a friction gradient
(one substrate for the batch: one batched kernel call a step), and of ``WormTerrain-v0``
on each family (each worm on its own ground: one kernel call per worm a step, and what
each node feels observed), under the same seeded random actions. Each configuration is
timed in each of ``--rounds`` rounds, interleaved, by the process's CPU time, and the best
round is kept; the load is printed. ``ratio`` is the env's worm-steps per second over
flat ``Worm-v0``'s in the same run (the physics alone: ``benchmarks/substrate_speed.py``).
"""

from __future__ import annotations

import argparse
import os
import time

import gymnasium as gym
import numpy as np

import crawl_env  # noqa: F401  (registers the ids)

CASES = {
    "Worm-v0 flat": ("crawl_env/Worm-v0", {}),
    "Worm-v0 washboard": ("crawl_env/Worm-v0", {"substrate": "washboard"}),
    "Worm-v0 gradient": ("crawl_env/Worm-v0", {"substrate": "gradient"}),
    **{f"WormTerrain-v0 {family}": ("crawl_env/WormTerrain-v0", {"terrain": family})
       for family in ("texture", "gradient", "washboard", "hills", "mixed")},
}  # fmt: skip


def seconds_per_round(env_id: str, kwargs: dict, num_envs: int, steps: int) -> float:
    """CPU seconds of ``steps`` steps of the vector env after a reset and 5 warm-up steps."""
    env = gym.make_vec(env_id, num_envs=num_envs, max_episode_steps=None, **kwargs)
    env.reset(seed=0)
    shape = (steps + 5, num_envs, *env.single_action_space.shape)
    actions = np.random.default_rng(0).uniform(-1, 1, shape).astype(np.float32)
    for a in actions[:5]:
        env.step(a)
    start = time.process_time()
    for a in actions[5:]:
        env.step(a)
    return time.process_time() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--num-envs", type=int, default=8)
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    best = dict.fromkeys(CASES, np.inf)
    for _ in range(args.rounds):
        for name, (env_id, kwargs) in CASES.items():
            seconds = seconds_per_round(env_id, kwargs, args.num_envs, args.steps)
            best[name] = min(best[name], seconds)
    flat = args.num_envs * args.steps / best["Worm-v0 flat"]
    print(f"load {os.getloadavg()[0]:.2f}, {args.num_envs} envs, {args.steps} steps")
    print(f"{'env':28s} {'worm-steps/s':>13s} {'ratio':>6s}")
    for name, seconds in best.items():
        rate = args.num_envs * args.steps / seconds
        print(f"{name:28s} {rate:13.0f} {rate / flat:6.2f}")


if __name__ == "__main__":
    main()
