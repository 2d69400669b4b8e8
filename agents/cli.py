"""``crawl``: train, evaluate and baseline agents for the crawl_env environments.

    crawl train configs/worm_ppo.yaml            # PPO, writes runs/<env>-seed<s>-<time>/
    crawl train --resume runs/Worm-v0-seed0-...  # continue an interrupted run
    crawl eval runs/Worm-v0-seed0-... --verify   # deterministic episodes vs best open-loop wave
    crawl baseline worm-wave                     # (omega, k) grid of the paper's wave
    crawl baseline sheet-two-band                # finite sheet, no lifting: two-band cycles
    crawl baseline worm-turn                     # WormTurn-v0: shape cycles, circling waves
    crawl baseline worm-goal                     # WormGoal-v0: the circling wave aimed at goals
    crawl baseline worm-inchworm                 # the lifting worm's inchworm
    crawl optimize worm-periodic                 # the optimal periodic gait (the yardstick)
    crawl paper example1 | example2 | theory     # the paper's figures; theory: finite strain
    crawl paper optimum                          # the optimal gait against K and max_moment
    crawl paper turning                          # shape cycles turn the worm, centroid fixed
    crawl paper curvature --out DIR              # the sheet on a cylinder and a sphere
    crawl paper substrates --out DIR             # the worm on friction fields and terrain
    crawl sweep configs/sweeps/k_ppo.yaml        # Ray Tune grid/random search of trials

Heavy imports (torch, SB3) happen inside each command, so `crawl --help` is instant.
A mistake (bad config, unknown env id or keyword, missing or corrupted file, missing extra)
is one line on stderr and exit status 2; --debug shows the traceback instead. Ctrl-C ends
with status 130 and no traceback (crawl train prints its resume command last).
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import json
import os
import sys

from crawl_agents.errors import CommandParser, UserError, json_mapping, number, require_extra

PAPER_EXAMPLES = {
    "example1": "crawl_agents.paper.example1",  # the contractile sheet (Example 1)
    "example2": "crawl_agents.paper.example2",  # the worm sweep figure (Example 2)
    "theory": "crawl_agents.paper.theory",  # finite-strain sheet: net displacement per cycle
    "optimum": "crawl_agents.paper.optimum",  # the worm's optimal gait against K and max_moment
    "turning": "crawl_agents.paper.turning",  # the worm turning with its centroid fixed (tables)
    "curvature": "crawl_agents.paper.curvature",  # the sheet on a cylinder and a sphere
    "substrates": "crawl_agents.paper.substrates",  # the worm on friction fields and terrain
}


def common_options() -> argparse.ArgumentParser:
    """Options every command takes."""
    parent = argparse.ArgumentParser(add_help=False)
    parent.add_argument(
        "--debug", action="store_true", help="show the traceback of an error instead of one line"
    )
    return parent


def add_train_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        "train", help="train PPO from a YAML experiment config", parents=[common_options()]
    )
    parser.add_argument(
        "config",
        nargs="?",
        help="YAML experiment file, or the name of a shipped one (worm_ppo: configs/"
        "worm_ppo.yaml, in the package); not with --resume",
    )
    parser.add_argument(
        "--timesteps",
        type=number(int, minimum=1),
        help="override total_timesteps (with --resume: the new total to reach)",
    )
    parser.add_argument("--seed", type=number(int, minimum=0), help="override the config's seed")
    parser.add_argument(
        "--out", default="runs", help="parent directory of the new run dir (default: runs)"
    )
    parser.add_argument(
        "--resume",
        metavar="RUN_DIR",
        help="continue RUN_DIR from its last checkpoint, keeping its timestep count and config",
    )
    parser.add_argument(
        "--threads",
        type=number(int, minimum=0),
        help="numba and torch threads (and OMP/MKL_NUM_THREADS of subprocesses); "
        "default: the config's threads (1 unless it says), 0 = all cores",
    )
    parser.add_argument(
        "--no-progress", action="store_true", help="no progress bar and no progress lines"
    )
    parser.add_argument(
        "--progress-every",
        type=number(float, above=0.0),
        default=30.0,
        metavar="SECONDS",
        help="when stdout is not a terminal, print a progress line this often (default: 30)",
    )
    parser.set_defaults(command=run_train)


def add_eval_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        "eval",
        help="evaluate a trained run against the best open-loop gait",
        parents=[common_options()],
    )
    parser.add_argument("run", metavar="RUN_DIR|MODEL", help="a run dir or its model.zip")
    parser.add_argument(
        "--episodes",
        type=number(int, minimum=1),
        default=3,
        help="deterministic episodes (default: 3)",
    )
    parser.add_argument("--video", action="store_true", help="also write eval.gif")
    parser.add_argument(
        "--json",
        action="store_true",
        help="print the summary as one JSON document on stdout (every message on stderr)",
    )
    parser.add_argument(
        "--verify",
        action="store_true",
        help="replay the first episode's "
        "actions with 4x substeps and newton_tol/100; report the change",
    )
    parser.add_argument(
        "--trust-pickles",
        action="store_true",
        help="load the pickled vecnormalize.pkl of a run written before vecnormalize.npz "
        "(a pickle can run any code: only for runs from a source you trust)",
    )
    parser.add_argument(
        "--no-optimum",
        action="store_true",
        help="skip the comparison with the optimal periodic gait (computed once per worm)",
    )
    parser.set_defaults(command=run_eval)


def add_baseline_parser(subparsers) -> None:
    """``crawl baseline KIND``, one subcommand per gait family (``crawl_agents.families``)."""
    from crawl_agents.families import FAMILIES

    parser = subparsers.add_parser("baseline", help="open-loop baselines")
    common = common_options()
    kinds = parser.add_subparsers(dest="kind", required=True, metavar="KIND")
    for family in FAMILIES:
        sub = kinds.add_parser(family.kind, help=family.help, parents=[common])
        family.add_arguments(sub)
        sub.set_defaults(command=run_baseline)


def add_optimize_parser(subparsers) -> None:
    from crawl_agents.config import DEFAULT_ENV_ID
    from crawl_agents.optimize import PERIODS

    parser = subparsers.add_parser(
        "optimize", help="optimal open-loop gaits of the worm (exact gradients, L-BFGS-B)"
    )
    kinds = parser.add_subparsers(dest="kind", required=True, metavar="KIND")
    common = common_options()
    helps = {
        "worm-periodic": "the best periodic moment sequence (period searched)",
        "worm-episode": "the best open-loop sequence of a whole episode",
    }
    for kind, text in helps.items():
        sub = kinds.add_parser(kind, help=text, parents=[common])
        source = sub.add_mutually_exclusive_group()
        source.add_argument("--run", metavar="RUN_DIR", help="a run's env; its policy starts too")
        source.add_argument("--config", help="a YAML experiment file's env")
        sub.add_argument(
            "--trust-pickles",
            action="store_true",
            help="with --run: load its pickled vecnormalize.pkl (a run written before .npz)",
        )
        sub.add_argument("--env-id", default=DEFAULT_ENV_ID, help=f"default: {DEFAULT_ENV_ID}")
        sub.add_argument("--env-kwargs", type=json_mapping, default={}, help="env kwargs, JSON")
        sub.add_argument(
            "--periods",
            type=number(int, minimum=1),
            nargs="+",
            default=list(PERIODS),
            help=f"periods to search, control steps (default: {list(PERIODS)})",
        )
        sub.add_argument(
            "--random-starts",
            type=number(int, minimum=0),
            default=1,
            help="random starts per period, beside the sine's (default: 1)",
        )
        sub.add_argument(
            "--maxiter",
            type=number(int, minimum=1),
            default=200,
            help="L-BFGS-B iterations per run (default: 200)",
        )
        sub.add_argument(
            "--seed", type=number(int, minimum=0), default=0, help="random starts' seed"
        )
        sub.add_argument("--out", default="runs/optimize", help="default: runs/optimize")
        sub.set_defaults(command=run_optimize)


def run_optimize(args) -> dict:
    require_extra("matplotlib", "yaml")
    from crawl_agents import optimize_jobs

    jobs = {
        "worm-periodic": optimize_jobs.main_periodic,
        "worm-episode": optimize_jobs.main_episode,
    }
    return jobs[args.kind](args)


def add_paper_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        "paper", help="reproduce the paper's figures", parents=[common_options()]
    )
    parser.add_argument("example", choices=sorted(PAPER_EXAMPLES), help="which figure")
    parser.add_argument("rest", nargs=argparse.REMAINDER, help="arguments for the example")
    parser.set_defaults(command=run_paper)


def add_sweep_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        "sweep",
        help="run a grid, random or Optuna sweep of train or baseline trials on Ray Tune",
        parents=[common_options()],
    )
    parser.add_argument("sweep", metavar="SWEEP", help="sweep YAML file (see configs/sweeps/)")
    parser.add_argument(
        "--address",
        help="Ray cluster to join, e.g. 'auto' or HOST:6379 (default: start a local Ray)",
    )
    parser.add_argument(
        "--num-cpus",
        type=number(int, minimum=1),
        help="CPUs of the local Ray (default: all); not with --address",
    )
    parser.add_argument(
        "--num-samples",
        type=number(int, minimum=1),
        help="override num_samples (repeats of the grid)",
    )
    parser.add_argument(
        "--cpus-per-trial", type=number(int, minimum=1), help="override cpus_per_trial"
    )
    parser.add_argument(
        "--out",
        help="sweep directory; an existing one is resumed (default: runs/sweeps/<name>)",
    )
    parser.set_defaults(command=run_sweep)


def run_train(args) -> dict:
    require_extra("stable_baselines3", "torch", "yaml", "matplotlib", "tqdm")
    from crawl_agents import train

    return train.main(args)


def run_eval(args) -> dict:
    require_extra("stable_baselines3", "torch", "yaml", "matplotlib")
    from crawl_agents import evaluate

    return evaluate.main(args)


def run_baseline(args) -> None:
    require_extra("matplotlib")
    from crawl_agents.families import family
    from crawl_agents.families.base import run_command

    run_command(family(args.kind), args)


def run_sweep(args) -> None:
    require_extra("ray", "optuna", "stable_baselines3", "torch", "yaml", "matplotlib")
    from crawl_agents import sweep

    sweep.main(args)


def run_paper(args) -> None:
    require_extra("matplotlib")
    importlib.import_module(PAPER_EXAMPLES[args.example]).main(args.rest)


class VersionAction(argparse.Action):
    """``crawl --version``: ``crawl-env <version>`` (``crawl_env.__version__``, imported only
    when asked, so that ``crawl --help`` stays instant)."""

    def __init__(self, option_strings, dest, **kwargs):
        super().__init__(option_strings, dest, nargs=0, help="print crawl-env's version")

    def __call__(self, parser, namespace, values, option_string=None):
        from crawl_env import __version__

        print(f"crawl-env {__version__}")
        parser.exit()


def build_parser() -> argparse.ArgumentParser:
    parser = CommandParser(
        prog="crawl", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--version", action=VersionAction)
    subparsers = parser.add_subparsers(dest="command_name", required=True, metavar="COMMAND")
    add_train_parser(subparsers)
    add_eval_parser(subparsers)
    add_baseline_parser(subparsers)
    add_optimize_parser(subparsers)
    add_paper_parser(subparsers)
    add_sweep_parser(subparsers)
    for leaf in leaf_parsers(parser):
        leaf.set_defaults(command_parser=leaf)
    return parser


def parse(parser: argparse.ArgumentParser, argv: list[str] | None) -> argparse.Namespace:
    """The parsed command line; an unknown flag is one line naming the subcommand it was
    given to (argparse would name ``crawl``)."""
    args, unknown = parser.parse_known_args(argv)
    if unknown:
        leaf = getattr(args, "command_parser", parser)
        leaf.error(f"unrecognized arguments: {' '.join(unknown)}")
    return args


def leaf_parsers(parser: argparse.ArgumentParser):
    """Every parser below ``parser`` that runs a command (no subcommands of its own)."""
    for action in parser._subparsers._group_actions if parser._subparsers else ():
        for sub in action.choices.values():
            if sub._subparsers is None:
                yield sub
            else:
                yield from leaf_parsers(sub)


def run_command(args) -> None:
    """Run the parsed command. With ``--json`` everything it prints goes to stderr, and
    stdout gets the one JSON document it returns."""
    if not getattr(args, "json", False):
        args.command(args)
        return
    with contextlib.redirect_stdout(sys.stderr):
        document = args.command(args)
    print(json.dumps(document, indent=2))


def main(argv: list[str] | None = None) -> None:
    """Run a command; a ``UserError`` is one line on stderr and exit status 2 (with
    ``--debug`` the traceback instead), Ctrl-C exit status 130 without a traceback.

    A ``crawl`` process and those it starts run OpenMP (torch's, numba's) with threads that
    sleep between parallel regions unless the user chose a policy, so that runs sharing a
    machine do not spin against each other (``benchmarks/concurrent_runs.py``): set here,
    before any command imports torch, never by importing the libraries."""
    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
    args = parse(build_parser(), argv)
    try:
        run_command(args)
    except UserError as error:
        if args.debug:
            raise
        print(f"{args.command_parser.prog}: {error}", file=sys.stderr)
        raise SystemExit(2) from None
    except KeyboardInterrupt:
        if args.debug:
            raise
        raise SystemExit(130) from None


if __name__ == "__main__":
    main()
