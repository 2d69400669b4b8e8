"""How well a worm policy crawls on ground it was not trained on: a table per terrain family.

    python benchmarks/terrain_robustness.py --flat RUN_DIR --terrain RUN_DIR
                                            [--seeds 5] [--out robustness.csv]

``--flat`` is a run of a worm trained on flat ground (``crawl train worm_ppo``), ``--terrain``
a run of ``crawl_env/WormTerrain-v0`` (``crawl train worm_terrain_ppo``). For each terrain
family (``crawl_env.bodies.terrain``: texture, gradient, washboard, hills) and each of
``--seeds`` seeds, ``WormTerrain-v0`` with ``terrain=FAMILY`` is reset with the seed, which
draws the ground; the terrain policy crawls one deterministic episode on it, and the flat
policy one on the same ground (its own env id and keywords with ``substrate=`` the drawn
ground; reset with the same seed, its reset noise is not the terrain env's). The flat
policy is also run on flat ground. The table gives each policy's mean and spread of speed
(L/s along +x over the episode) per family; ``--out`` writes one CSV row per episode.
Seeds start at 1000, away from those of training and of ``crawl eval``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from crawl_agents.config import make_env
from crawl_agents.evaluate import run_episode
from crawl_agents.runfiles import load_run, write_csv
from crawl_env.bodies.terrain import FAMILIES

TERRAIN_ID = "crawl_env/WormTerrain-v0"
FIRST_SEED = 1000


def speed(policy, env, seed: int) -> float:
    model, obs_normalizer, _, _ = policy
    return run_episode(model, obs_normalizer, env, seed)["speed"]


def episodes(flat, terrain, seeds: int) -> list[dict]:
    """One row per family (and ``flat``) and seed: the two policies' speeds."""
    flat_cfg, terrain_cfg = flat[2], terrain[2]
    if terrain_cfg.env_id != TERRAIN_ID:
        raise SystemExit(f"--terrain must be a run of {TERRAIN_ID}, not of {terrain_cfg.env_id}")
    seed_range = range(FIRST_SEED, FIRST_SEED + seeds)
    flat_env = make_env(flat_cfg.env_id, flat_cfg.env_kwargs)
    rows = [{"family": "flat", "seed": seed, "flat_policy": speed(flat, flat_env, seed),
             "terrain_policy": float("nan")} for seed in seed_range]  # fmt: skip
    for family in FAMILIES:
        terrain_env = make_env(TERRAIN_ID, {**terrain_cfg.env_kwargs, "terrain": family})
        for seed in seed_range:
            learned = speed(terrain, terrain_env, seed)
            ground = terrain_env.unwrapped.substrate
            on_ground = make_env(flat_cfg.env_id, {**flat_cfg.env_kwargs, "substrate": ground})
            rows.append({"family": family, "seed": seed, "terrain_policy": learned,
                         "flat_policy": speed(flat, on_ground, seed)})  # fmt: skip
    return rows


def spread(values: np.ndarray) -> str:
    return "-" if np.isnan(values).all() else f"{values.mean():.3f} +- {values.std():.3f}"


def table(rows: list[dict]) -> str:
    lines = ["| ground | flat-trained policy (L/s) | terrain-trained policy (L/s) |",
             "|---|---:|---:|"]  # fmt: skip
    for family in ("flat", *FAMILIES):
        mine = [r for r in rows if r["family"] == family]
        flat = np.array([r["flat_policy"] for r in mine])
        terrain = np.array([r["terrain_policy"] for r in mine])
        lines.append(f"| {family} | {spread(flat)} | {spread(terrain)} |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--flat", type=Path, required=True, help="run dir of a flat-ground worm")
    parser.add_argument("--terrain", type=Path, required=True, help=f"run dir of {TERRAIN_ID}")
    parser.add_argument("--seeds", type=int, default=5, help="episodes per family (default 5)")
    parser.add_argument("--out", type=Path, help="also write one CSV row per episode here")
    args = parser.parse_args()
    if args.seeds < 1:
        parser.error(f"--seeds must be at least 1, got {args.seeds}")
    rows = episodes(load_run(args.flat), load_run(args.terrain), args.seeds)
    print(f"{args.seeds} deterministic episodes per ground, seeds from {FIRST_SEED}\n")
    print(table(rows))
    if args.out:
        write_csv(args.out, rows)


if __name__ == "__main__":
    main()
