"""Env steps per second of every crawl_env id against MuJoCo's Swimmer-v5, same run.

    python benchmarks/throughput.py [--steps 5000]

Each env is made with ``gym.make`` (the wrappers a user gets), warmed up, then stepped
with uniformly random actions; the table prints steps/s and the ratio to Swimmer-v5.
Swimmer needs ``pip install "gymnasium[mujoco]"`` (the ``bench`` extra).
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym

import crawl_env


def steps_per_second(env_id: str, steps: int, seed: int = 0) -> float:
    env = gym.make(env_id)
    env.reset(seed=seed)
    env.action_space.seed(seed)
    actions = [env.action_space.sample() for _ in range(steps)]
    for a in actions[:200]:  # warm-up: compiled kernels, caches
        env.step(a)
    start = time.perf_counter()
    for a in actions:
        _, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            env.reset()
    elapsed = time.perf_counter() - start
    env.close()
    return steps / elapsed


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=5000, help="timed steps per env")
    args = parser.parse_args(argv)
    rows = []
    try:
        rows.append(("Swimmer-v5 (MuJoCo)", steps_per_second("Swimmer-v5", args.steps)))
    except (gym.error.DependencyNotInstalled, ImportError) as err:
        print(f"Swimmer-v5 unavailable ({err}); install gymnasium[mujoco] for the comparison")
    rows += [(env_id, steps_per_second(env_id, args.steps)) for env_id in crawl_env.ENV_IDS]
    swimmer = rows[0][1] if rows[0][0].startswith("Swimmer") else None
    print(f"{'env':28s} {'steps/s':>10s} {'x Swimmer':>10s}")
    for name, sps in rows:
        ratio = f"{sps / swimmer:10.2f}" if swimmer else f"{'-':>10s}"
        print(f"{name:28s} {sps:10.0f} {ratio}")


if __name__ == "__main__":
    main()
