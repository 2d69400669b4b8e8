"""The agents' targets: train each shipped config, evaluate it, verify it, print a table.

    python benchmarks/agent_targets.py [--seeds 0 1 2] [--configs worm_ppo ... worm_goal_ppo]
                                [--out runs/bench_agents] [--results FILE.json]

For every config and seed this runs ``crawl train CONFIG --seed S`` and then
``crawl eval RUN_DIR --verify`` (3 deterministic 50 s episodes, or 200 steps for the sheet;
the actions replayed with 4x the substeps and, for the worm and the finite-strain sheet, a
100x tighter Newton tolerance), and prints one row per run: training timesteps and
wall-clock, the policy's speed, the best open-loop gait's speed over the same duration,
their ratio, the target ratio of the issue, for the worm the policy's share of the optimal
periodic gait (``crawl_agents.optimize``, computed once per worm and cached; target 90% for the
main job's config), the solver-refinement change (target < 5%)
and the budget (timesteps, wall-clock) of the first periodic evaluation
(``eval_history.csv``) at the target speed. ``--results FILE.json`` also appends each run, as
it finishes, to a JSON list (every field of its row, the run dir and the load average).
About 6 minutes per seed for the three linear-sheet and worm configs on 2 cores, and 7
more for ``sheet_finite_ppo`` (one thread).

Targets: moments mode at least 1.2x the best travelling wave; wave mode at least 0.95x of
it; the sheet with friction control at least the tuned inchworm (1.0x); the finite-strain
sheet without lifting at least the best two-band cycle (1.0x); the lifting worm (paper
and isotropic friction) at least the best open-loop gait of its families (the wave and
the worm's inchworm, 1.0x); turning (WormTurn-v0, under the paper's and under isotropic
friction) at least the best open-loop turner (1.0x; the rates are in rad/s); the worm on a
washboard under isotropic friction, on the ground WormTerrain-v0 draws, and the finite
sheet on a sphere (fixed friction weights) at least the best open-loop gait on the same
ground (1.0x: the travelling wave, the two-band cycle). The goal task
(WormGoal-v0) has no target: its own table gives the success rate and the median time to
goal over 100 seeded episodes, the policy's next to the aimed open-loop wave's.
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import io
import json
import os
from pathlib import Path

from crawl_agents.cli import build_parser

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
TARGETS = {"worm_ppo": 1.2, "worm_wave_ppo": 0.95, "sheet_ppo": 1.0, "sheet_finite_ppo": 1.0,
           "worm_lift_ppo": 1.0, "worm_lift_isotropic_ppo": 1.0, "worm_turn_ppo": 1.0,
           "worm_turn_isotropic_ppo": 1.0, "worm_washboard_ppo": 1.0, "worm_terrain_ppo": 1.0,
           "sheet_sphere_ppo": 1.0}  # fmt: skip
GOAL_CONFIGS = {"worm_goal_ppo": 100}  # evaluation episodes
VERIFY_LIMIT = 0.05


def run(argv: list[str]) -> dict:
    """One ``crawl`` command, its printed output swallowed; its returned dict."""
    args = build_parser().parse_args(argv)
    with contextlib.redirect_stdout(io.StringIO()):
        return args.command(args)


def first_reached(run_dir: str, speed: float) -> tuple[int, float] | None:
    """``(timesteps, wall-clock s)`` of the first periodic evaluation at ``speed`` or faster."""
    with open(Path(run_dir) / "eval_history.csv") as stream:
        for entry in csv.DictReader(stream):
            if float(entry["mean_speed"]) >= speed:
                return int(entry["timesteps"]), float(entry["wall_clock"])
    return None


def bench(name: str, seed: int, out: Path) -> dict:
    metrics = run(
        ["train", str(CONFIGS / f"{name}.yaml"), "--seed", str(seed), "--out", str(out / name),
         "--no-progress"]
    )  # fmt: skip
    episodes = GOAL_CONFIGS.get(name, 3)
    summary = run(["eval", metrics["run_dir"], "--verify", "--episodes", str(episodes)])
    if name in GOAL_CONFIGS:
        return {"config": name, "seed": seed, "timesteps": metrics["timesteps"],
                "wall_clock": metrics["wall_clock_seconds"], "episodes": episodes,
                **summary}  # fmt: skip
    return {
        "config": name,
        "seed": seed,
        "timesteps": metrics["timesteps"],
        "wall_clock": metrics["wall_clock_seconds"],
        "speed": summary["mean_speed"],
        "baseline": summary["best_gait_speed"],
        "ratio": summary["speed_ratio"],
        "target": TARGETS[name],
        "optimum": summary.get("optimum_ratio"),
        "verify": summary["verify_relative_change"],
        "reached": first_reached(metrics["run_dir"], TARGETS[name] * summary["best_gait_speed"]),
        "run_dir": metrics["run_dir"],
    }


def row(r: dict) -> str:
    met = r["ratio"] >= r["target"] and r["verify"] < VERIFY_LIMIT
    optimum = "-" if r["optimum"] is None else f"{100 * r['optimum']:.1f}%"
    reached = "never"
    if r["reached"] is not None:
        reached = f"{r['reached'][0] // 1000}k, {r['reached'][1]:.0f} s"
    return (
        f"| `{r['config']}.yaml` | {r['seed']} | {r['timesteps'] // 1000}k"
        f" | {r['wall_clock']:.0f} s | {r['speed']:.4g} | {r['baseline']:.4g}"
        f" | {r['ratio']:.3f} | {r['target']:g} | {optimum}"
        f" | {100 * r['verify']:.1f}% | {reached} | {'yes' if met else '**no**'} |"
    )


def goal_row(r: dict) -> str:
    def median(prefix: str) -> str:
        value = r[f"{prefix}median_time_to_goal"]
        return "-" if value is None else f"{value:.2f} s"

    return (
        f"| `{r['config']}.yaml` | {r['seed']} | {r['timesteps'] // 1000}k"
        f" | {r['wall_clock']:.0f} s | {r['episodes']} | {r['success_rate']:.0%}"
        f" | {median('')} | {r['best_gait_success_rate']:.0%} | {median('best_gait_')}"
        f" | {100 * r['verify_relative_change']:.1f}% |"
    )


def append_result(path: Path, result: dict) -> None:
    """Append ``result`` to the JSON list in ``path`` (made if missing), with the machine's
    load average when it finished."""
    results = json.loads(path.read_text()) if path.exists() else []
    results.append({**result, "load_average": round(os.getloadavg()[0], 2)})
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(results, indent=1))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    names = [*TARGETS, *GOAL_CONFIGS]
    parser.add_argument("--configs", nargs="+", default=names, choices=names)
    parser.add_argument("--out", type=Path, default=Path("runs/bench_agents"))
    parser.add_argument("--results", type=Path, help="also append every run to this JSON list")
    args = parser.parse_args()
    tables = (
        (TARGETS, row, "| config | seed | timesteps | train wall-clock | speed | best open-loop"
         " | ratio | target | of the optimum | verify | target first reached | met |",
         "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|:---:|"),
        (GOAL_CONFIGS, goal_row, "| config | seed | timesteps | train wall-clock | episodes"
         " | reached | median time | open-loop reached | open-loop median time | verify |",
         "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"),
    )  # fmt: skip
    gap = ""  # a blank line between the tables
    for configs, make_row, header, rule in tables:
        names = [name for name in args.configs if name in configs]
        if names:
            print(f"{gap}{header}\n{rule}")
            gap = "\n"
        for name in names:
            for seed in args.seeds:
                result = bench(name, seed, args.out)
                print(make_row(result), flush=True)
                if args.results:
                    append_result(args.results, result)


if __name__ == "__main__":
    main()
