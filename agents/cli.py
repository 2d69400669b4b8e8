"""``crawl``: train, evaluate and baseline agents for the crawl_env environments.

    crawl train configs/worm_ppo.yaml            # PPO, writes runs/<env>-seed<s>-<time>/
    crawl train --resume runs/Worm-v0-seed0-...  # continue an interrupted run
    crawl eval runs/Worm-v0-seed0-... --verify   # deterministic episodes vs best open-loop wave
    crawl baseline worm-wave                     # (omega, k) grid of the paper's wave
    crawl baseline sheet-two-band                # finite sheet, no lifting: two-band cycles
    crawl paper example1 | example2 | theory     # the paper's figures; theory: finite strain
    crawl sweep configs/sweeps/k_ppo.yaml        # Ray Tune grid/random search of trials

Heavy imports (torch, SB3) happen inside each command, so `crawl --help` is instant.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import json
import sys
from pathlib import Path

PAPER_EXAMPLES = {
    "example1": "agents.example1",  # the contractile sheet (Example 1)
    "example2": "agents.example2",  # the worm sweep figure (Example 2)
    "theory": "agents.paper.theory",  # finite-strain sheet: net displacement per cycle
}


def add_train_parser(subparsers) -> None:
    parser = subparsers.add_parser("train", help="train PPO from a YAML experiment config")
    parser.add_argument(
        "config", nargs="?", help="YAML experiment file (see configs/); not needed with --resume"
    )
    parser.add_argument(
        "--timesteps",
        type=int,
        help="override total_timesteps (with --resume: the new total to reach)",
    )
    parser.add_argument("--seed", type=int, help="override the config's seed")
    parser.add_argument(
        "--out", default="runs", help="parent directory of the new run dir (default: runs)"
    )
    parser.add_argument(
        "--resume",
        metavar="RUN_DIR",
        help="continue RUN_DIR from its last checkpoint, keeping its timestep count and config",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.set_defaults(command=run_train)


def add_eval_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        "eval", help="evaluate a trained run against the best open-loop gait"
    )
    parser.add_argument("run", metavar="RUN_DIR|MODEL", help="a run dir or its model.zip")
    parser.add_argument(
        "--episodes", type=int, default=3, help="deterministic episodes (default: 3)"
    )
    parser.add_argument("--video", action="store_true", help="also write eval.gif")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    parser.add_argument(
        "--verify",
        action="store_true",
        help="replay the first episode's "
        "actions with 4x substeps and newton_tol/100; report the change",
    )
    parser.set_defaults(command=run_eval)


def add_baseline_parser(subparsers) -> None:
    parser = subparsers.add_parser("baseline", help="open-loop baselines")
    kinds = parser.add_subparsers(dest="kind", required=True, metavar="KIND")
    wave = kinds.add_parser(
        "worm-wave", help="grid over (omega, k) of M = A sin(omega t - k s), A = max_moment"
    )
    wave.add_argument(
        "--omegas",
        type=float,
        nargs="+",
        help="angular frequencies, rad/s (default: 20 values up to the Nyquist limit pi/dt)",
    )
    wave.add_argument(
        "--ks",
        type=float,
        nargs="+",
        help="wave numbers, rad/L (default: 49 values over [-pi n/L, pi n/L])",
    )
    wave.add_argument("--seconds", type=float, default=6.0, help="rollout duration, s (default: 6)")
    wave.add_argument(
        "--env-kwargs",
        type=json.loads,
        default={},
        help='Worm-v0 kwargs as JSON, e.g. \'{"friction": "agar"}\'',
    )
    wave.add_argument("--out", default="runs/baseline", help="output dir (default: runs/baseline)")
    wave.set_defaults(command=run_baseline)
    add_sheet_baseline(
        kinds,
        "sheet-inchworm",
        "the sheet's inchworm with its timing (steps per half cycle) and split searched",
        {},
        run_inchworm_baseline,
    )
    add_sheet_baseline(
        kinds,
        "sheet-two-band",
        "the sheet's two-band contraction cycle (rear and front halves, no lifting) with its "
        "period, phase and amplitude searched",
        {"kinematics": "finite", "friction_control": False},
        run_two_band_baseline,
    )


def add_sheet_baseline(kinds, name: str, help_text: str, env_kwargs: dict, command) -> None:
    """A ``crawl baseline`` subcommand for a Sheet-v0 gait family: --seconds/--env-kwargs/--out."""
    parser = kinds.add_parser(name, help=help_text)
    parser.add_argument(
        "--seconds", type=float, default=10.0, help="rollout duration (default: 10)"
    )
    parser.add_argument(
        "--env-kwargs",
        type=json.loads,
        default=env_kwargs,
        help=f"Sheet-v0 kwargs as JSON (default: '{json.dumps(env_kwargs)}')",
    )
    parser.add_argument(
        "--out", default="runs/baseline", help="output dir (default: runs/baseline)"
    )
    parser.set_defaults(command=command)


def run_two_band_baseline(args) -> None:
    from agents import baseline

    best = baseline.run_sheet_two_band(args.seconds, Path(args.out), args.env_kwargs)
    print(
        f"best {baseline.describe(best)}: {best['speed']:.3e} L per unit time "
        f"(displacement {best['displacement']:.3e} L in {args.seconds:g}); wrote "
        f"{args.out}/sheet_two_band_grid.csv and sheet_two_band_best.json"
    )


def run_inchworm_baseline(args) -> None:
    from agents import baseline

    best = baseline.run_sheet_inchworm(args.seconds, Path(args.out), args.env_kwargs)
    print(
        f"best {baseline.describe(best)}: {best['speed']:.4f} L per unit time "
        f"(displacement {best['displacement']:.3f} L in {args.seconds:g}); wrote "
        f"{args.out}/sheet_inchworm_grid.csv and sheet_inchworm_best.json"
    )


def add_paper_parser(subparsers) -> None:
    parser = subparsers.add_parser("paper", help="reproduce the paper's figures")
    parser.add_argument("example", choices=sorted(PAPER_EXAMPLES), help="which figure")
    parser.add_argument("rest", nargs=argparse.REMAINDER, help="arguments for the example")
    parser.set_defaults(command=run_paper)


def add_sweep_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        "sweep", help="run a grid/random sweep of train or baseline trials on Ray Tune"
    )
    parser.add_argument("sweep", metavar="SWEEP", help="sweep YAML file (see configs/sweeps/)")
    parser.add_argument(
        "--address",
        help="Ray cluster to join, e.g. 'auto' or HOST:6379 (default: start a local Ray)",
    )
    parser.add_argument(
        "--num-cpus", type=int, help="CPUs of the local Ray (default: all); not with --address"
    )
    parser.add_argument(
        "--num-samples", type=int, help="override num_samples (repeats of the grid)"
    )
    parser.add_argument("--cpus-per-trial", type=int, help="override cpus_per_trial")
    parser.add_argument(
        "--out",
        help="sweep directory; an existing one is resumed (default: runs/sweeps/<name>)",
    )
    parser.set_defaults(command=run_sweep)


def run_train(args) -> dict:
    from agents import train

    return train.main(args)


def run_eval(args) -> dict:
    from agents import evaluate

    return evaluate.main(args)


def run_baseline(args) -> None:
    from agents import baseline

    default_omegas, default_ks = baseline.default_grid(args.env_kwargs)
    best = baseline.run_worm_wave(
        args.omegas or default_omegas,
        args.ks or default_ks,
        args.seconds,
        Path(args.out),
        args.env_kwargs,
    )
    print(
        f"best wave: {best['speed']:.4f} L/s at omega={best['omega']:.3f} rad/s, "
        f"k={best['k']:.3f} rad/L (displacement {best['displacement']:.3f} L in "
        f"{args.seconds:g} s); wrote {args.out}/worm_wave_grid.csv, .png, worm_wave_best.json"
    )
    refined = best["refined"]
    print(
        f"refined:   {refined['speed']:.4f} L/s at omega={refined['omega']:.3f} rad/s, "
        f"k={refined['k']:.3f} rad/L"
    )
    if best["on_edge"]:
        print("warning: the best gait lies on the edge of the grid; widen it", file=sys.stderr)


def run_sweep(args) -> None:
    from agents import sweep

    sweep.main(args)


def run_paper(args) -> None:
    module_name = PAPER_EXAMPLES[args.example]
    if importlib.util.find_spec(module_name) is None:
        raise SystemExit(f"crawl paper {args.example}: {module_name} is not written yet")
    importlib.import_module(module_name).main(args.rest)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="crawl", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    subparsers = parser.add_subparsers(dest="command_name", required=True, metavar="COMMAND")
    add_train_parser(subparsers)
    add_eval_parser(subparsers)
    add_baseline_parser(subparsers)
    add_paper_parser(subparsers)
    add_sweep_parser(subparsers)
    return parser


def main(argv: list[str] | None = None) -> None:
    args = build_parser().parse_args(argv)
    args.command(args)


if __name__ == "__main__":
    main()
