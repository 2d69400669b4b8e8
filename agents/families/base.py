"""What a gait family is: an open-loop gait with a few parameters, searched for its best
member, for the bodies and tasks it drives.

A family says which envs it applies to by their classes, never their names: its ``body``
and ``task`` (an env whose core's body and task are, or derive from, these), and
``applies(config)`` for a condition on the body's resolved configuration (a worm that
lifts). It says how to search itself (``search``: the best gait of an env), how fast a gait
goes (``speed``), how to describe one (``describe``), which parameters define one
(``parameters``), and how its ``crawl baseline KIND`` command runs (``add_arguments``,
``run``). The grid families share ``GridFamily``'s command: every gait of the grid as CSV,
the best as JSON.
"""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym

from crawl_agents.errors import UserError, json_mapping, number, user_errors
from crawl_agents.runfiles import write_csv, wrote
from crawl_agents.tasks import measure_of
from crawl_env import entry_of, id_for


class GaitFamily:
    """One open-loop gait family (subclasses set the class attributes and the methods)."""

    kind: str  # "worm-wave": the gaits' "kind" and the ``crawl baseline KIND`` command
    help: str  # one line for ``crawl baseline --help``
    body: type  # the body class it actuates
    task: type  # the task class whose progress it is measured by
    parameters: tuple[str, ...]  # what defines a gait (its entries of eval.json's best_gait)
    rate_key = "speed"  # the entry of a searched gait that ranks it (its rate)
    per_episode = False  # its speed depends on the evaluation's episodes (a goal's aim)

    def applies(self, config) -> bool:
        """Whether it can drive the body so configured (``BodyConfig``)."""
        return True

    def fits(self, env_id: str, env_kwargs: dict) -> bool:
        """Whether it applies to ``env_id`` built with ``env_kwargs``."""
        entry = entry_of(env_id)
        return (
            issubclass(entry.body_class, self.body)
            and issubclass(entry.task_class, self.task)
            and self.applies(entry.configure(env_kwargs))
        )

    def home_id(self) -> str:
        """The id its command runs in: the one putting its body to its task, no keywords."""
        return id_for(self.body, self.task)

    def search(self, env_id: str, env_kwargs: dict) -> dict:
        """Its best gait in the env (a few seconds of rollouts), with ``kind``."""
        raise NotImplementedError

    def speed(self, env_id: str, gait: dict, seconds: float, env_kwargs: dict,
              seeds=(0,)) -> float:  # fmt: skip
        """The rate of the env's progress under ``gait`` over ``seconds`` (a speed, L per
        unit time; a turning rate, rad/s) from the start state of the episodes ``seeds``."""
        raise NotImplementedError

    def describe(self, gait: dict) -> str:
        """The gait's family and parameters in a few words."""
        raise NotImplementedError

    def summary(self, env_id: str, gait: dict, seconds: float, env_kwargs: dict,
                seeds) -> dict:  # fmt: skip
        """What ``crawl eval`` records of the gait over the evaluation (``seconds``, the
        episodes ``seeds``): ``best_gait_speed`` and ``best_gait_seconds``."""
        speed = self.speed(env_id, gait, seconds, env_kwargs, seeds)
        return {"best_gait_speed": speed, "best_gait_seconds": seconds}

    def add_arguments(self, parser) -> None:
        """The options of its ``crawl baseline`` command."""
        raise NotImplementedError

    def run(self, args) -> list[Path]:
        """Its ``crawl baseline`` command: search, print the best, return the files written."""
        raise NotImplementedError

    def check_env_kwargs(self, env_kwargs: dict) -> None:
        """Build the command's env once, so that a bad ``--env-kwargs`` is one line."""
        with user_errors("--env-kwargs"):
            gym.make(self.home_id(), **env_kwargs).close()

    def check_seconds(self, seconds: float, env_kwargs: dict) -> None:
        """Refuse a rollout shorter than one control step (it would have no speed)."""
        config = entry_of(self.home_id()).configure(env_kwargs)
        unit = entry_of(self.home_id()).body_class.TIME_UNIT.name
        if seconds < config.params.dt:
            raise UserError(f"--seconds must be at least one control step ({config.params.dt:g} "
                            f"{unit}), got {seconds:g}")  # fmt: skip


class GridFamily(GaitFamily):
    """A family searched over a fixed grid (``grid``): its command writes every gait of the
    grid as ``<kind>_grid.csv`` and the best as ``<kind>_best.json`` (dashes as underscores)."""

    seconds: float  # the command's default rollout duration, in the body's time unit
    command_kwargs: dict = {}  # the command's default --env-kwargs
    best_label = "best"  # how the command's line names the best gait

    def grid(self, env_id: str, env_kwargs: dict, seconds: float) -> list[dict]:
        """Every gait of the grid over ``seconds`` with its ``rate_key`` and progress."""
        raise NotImplementedError

    def search(self, env_id: str, env_kwargs: dict) -> dict:
        return {"kind": self.kind, **self.best_row(self.grid(env_id, env_kwargs, self.seconds))}

    def best_row(self, rows: list[dict]) -> dict:
        return max(rows, key=lambda row: row[self.rate_key])

    def files(self, out: Path) -> list[Path]:
        """The command's files: the grid's CSV and the best gait's JSON."""
        name = self.kind.replace("-", "_")
        return [out / f"{name}_grid.csv", out / f"{name}_best.json"]

    def add_arguments(self, parser) -> None:
        seconds, kwargs = self.seconds, self.command_kwargs
        parser.add_argument(
            "--seconds",
            type=number(float, above=0.0),
            default=seconds,
            help=f"rollout duration (default: {seconds:g})",
        )
        parser.add_argument(
            "--env-kwargs",
            type=json_mapping,
            default=kwargs,
            help=f"{self.home_id().split('/')[1]} kwargs as JSON (default: '{json.dumps(kwargs)}')",
        )
        parser.add_argument(
            "--out", default="runs/baseline", help="output dir (default: runs/baseline)"
        )

    def run(self, args) -> list[Path]:
        self.check_env_kwargs(args.env_kwargs)
        self.check_seconds(args.seconds, args.env_kwargs)
        rows = self.grid(self.home_id(), args.env_kwargs, args.seconds)
        written = self.files(Path(args.out))
        best = write_grid(self.kind, rows, written, args.seconds, args.env_kwargs, self.rate_key)
        print(self.report(best, args.seconds))
        return written

    def report(self, best: dict, seconds: float) -> str:
        """The command's line on the best gait: its rate and its progress in ``seconds``."""
        measure = measure_of(self.home_id())
        return (
            f"{self.best_label} {self.describe(best)}: {best[self.rate_key]:.4g} "
            f"{measure.rate_unit} "
            f"({measure.quantity} {best[measure.quantity]:.4g} {measure.unit} in {seconds:g} "
            f"{measure.time_unit})"
        )


def write_grid(kind: str, rows: list[dict], files: list[Path], seconds: float,
               env_kwargs: dict, key: str) -> dict:  # fmt: skip
    """Write every row to ``files[0]`` (CSV) and the row of the largest ``key``, with the
    run's settings, to ``files[1]`` (JSON); return that best row."""
    files[0].parent.mkdir(parents=True, exist_ok=True)
    write_csv(files[0], rows)
    best = {"kind": kind, **max(rows, key=lambda row: row[key]), "seconds": seconds,
            "env_kwargs": env_kwargs}  # fmt: skip
    files[1].write_text(json.dumps(best, indent=2))
    return best


def run_command(family: GaitFamily, args) -> None:
    """``crawl baseline KIND``: the family's command, then the line naming its files."""
    wrote(family.run(args))
