"""Open-loop baselines: the best gait of the families that drive an env, to compare every
agent with.

The families (``crawl_agents.families``) say which envs they drive (by the env's body and task
classes and the body's configuration): a worm crawling forward gets the travelling wave,
and if it lifts also the inchworm (the faster wins); a worm turning, the turning families;
a worm steering to a goal, the aimed circling wave; a sheet, its inchworm, or without
lifting its two-band cycle. ``crawl train`` writes the best gait to the run dir
(``baseline.json``) and ``crawl eval`` reads it back (or computes it).
"""

from __future__ import annotations

from pathlib import Path

from crawl_agents.families import best_for, family_of
from crawl_agents.phases import phase
from crawl_agents.runfiles import read_record, write_json
from crawl_agents.tasks import measure_of
from crawl_env import entry_of


def speed_for(env_id: str, gait: dict, seconds: float, env_kwargs: dict, seeds=(0,)) -> float:
    """The rate (L per unit time; for turning rad/s; for a goal the mean speed of closing
    on the goals of the episodes ``seeds``, each at most ``seconds`` long) of ``gait`` over
    ``seconds`` in the env so configured."""
    family = family_of(gait, env_id, env_kwargs)
    return family.speed(env_id, gait, seconds, env_kwargs, seeds)


def describe(gait: dict, env_id: str | None = None, env_kwargs: dict | None = None) -> str:
    """The gait's family and parameters, e.g. ``wave omega=31.42 rad/s, k=9.16 rad/L``
    (``env_id``: for a gait recorded without its kind)."""
    return family_of(gait, env_id, env_kwargs or {}).describe(gait)


def best_gait_over(
    run_dir: Path | None, env_id: str, env_kwargs: dict, seconds: float, seeds=(0,)
) -> dict:
    """The best open-loop gait of the env (``baseline.json`` of the run dir, computed if
    missing) and its speed over ``seconds``, the evaluation's duration: the one record of
    "the best gait" in ``metrics.json``, ``eval.json`` and the printouts, as
    ``best_gait`` (its family's parameters), ``best_gait_speed`` and ``best_gait_seconds``,
    and what else its family records (a goal's, over the evaluation's episodes ``seeds``:
    ``best_gait_success_rate``, ``best_gait_median_time_to_goal``). Empty for an env no
    family drives."""
    gait = load_or_compute_best(run_dir, env_id, env_kwargs)
    if gait is None:
        return {}
    family = family_of(gait, env_id, env_kwargs)
    parameters = ("kind", *family.parameters)
    summary = {"best_gait": {key: gait[key] for key in parameters if key in gait}}
    return {**summary, **family.summary(env_id, gait, seconds, env_kwargs, seeds)}


def describe_best(summary: dict, env_id: str) -> str:
    """``best gait   0.9776 L/s over 50 s (wave omega=..., k=...)`` from ``best_gait_over``."""
    if "best_gait" not in summary:
        entry = entry_of(env_id)
        return f"best gait   none: no open-loop gait family drives a {entry.body} at {entry.task}"
    measure = measure_of(env_id)
    return (
        f"best gait   {summary['best_gait_speed']:.4f} {measure.rate_unit} over "
        f"{summary['best_gait_seconds']:g} {measure.time_unit} "
        f"({describe(summary['best_gait'], env_id)})"
    )


def load_or_compute_best(run_dir: Path | None, env_id: str, env_kwargs: dict) -> dict | None:
    """Read ``run_dir/baseline.json`` if it exists, otherwise compute (and store) it; None
    for an env no family drives (nothing stored)."""
    path = run_dir / "baseline.json" if run_dir is not None else None
    if path is not None and path.exists():
        return read_record(path, "delete it to search the best gait again")
    with phase("searching the best open-loop gait of this env, the yardstick (once per run)"):
        gait = best_for(env_id, env_kwargs)
    if path is not None and gait is not None:
        write_json(path, gait)
    return gait
