"""Sweeps on Ray Tune: many ``crawl train`` runs (or open-loop waves) over a grid of settings,
or an Optuna search, optionally with ASHA stopping the trials that trail.

The sweep file is a ``SweepConfig`` (``crawl_agents.sweep_config``). Each trial gets its own
directory under the sweep directory ``OUT``, which holds:

=====================  =====================================================================
sweep.yaml             the resolved sweep (an existing OUT resumes only the same sweep)
<trial>/run/           train trials: the ``crawl train`` run dir (config, model, metrics)
results.csv            one row per trial: status, axis values, K = mu_n/mu_t, metrics, the
                       Ray node it ran on, error
speed_vs_K.png         speed against K: per K the best setting, a band over seeds
best.json              the best finished trial (its run dir for train sweeps)
=====================  =====================================================================

Failed trials are rows with their error; they do not stop the sweep. Running the same command
again on an interrupted sweep resumes it (``Tuner.restore``): finished trials are kept,
unfinished train trials continue from their PPO checkpoint. Each train trial runs with
``max(1, cluster CPUs // concurrent trials)`` threads (unless the sweep fixes ``threads``).
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
from collections import defaultdict
from pathlib import Path

import numpy as np
import yaml

from crawl_agents.errors import UserError, user_errors
from crawl_agents.runfiles import write_csv, write_json, wrote
from crawl_agents.sweep_config import METRICS, SweepConfig, base_data, load_sweep, trial_config
from crawl_env import entry_of

STATUSES = ("ok", "stopped", "error", "unfinished")  # of a trial in results.csv
LOCAL_ONLY = "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"  # "0": a local Ray binds to 127.0.0.1 only


def anisotropy(env_id: str, env_kwargs: dict) -> float:
    """``K = mu_n / mu_t`` of the env's body (NaN for a body without one, the sheet); also
    validates the body's keywords."""
    return float(entry_of(env_id).configure(env_kwargs).anisotropy)


def run_trial(params: dict, sweep: SweepConfig, base: dict, out: str, threads: int) -> None:
    """Ray Tune function trainable: one trial. A train trial reports each periodic
    evaluation (what ASHA decides on) and its final metrics; a baseline trial reports once.

    A train trial's run dir is ``out/<trial>/run`` (not Tune's per-session working dir), so
    a resumed sweep finds the trial's PPO checkpoint there.
    """
    import ray
    from ray import tune

    cfg = trial_config(base, sweep.kind, {**sweep.fixed, **params})
    node = ray.get_runtime_context().get_node_id()
    if sweep.kind == "train":
        from crawl_agents.train import train

        if "threads" not in sweep.fixed:
            cfg = dataclasses.replace(cfg, threads=threads)
        K = anisotropy(cfg.env_id, cfg.env_kwargs)

        def report(summary: dict, timesteps: int) -> None:
            tune.report({"mean_speed": summary["mean_speed"], "timesteps": timesteps, "K": K})

        run_dir = Path(out) / Path(tune.get_context().get_trial_dir()).name / "run"
        resume = run_dir.is_dir()
        run_dir.mkdir(parents=True, exist_ok=True)
        metrics = train(cfg, run_dir, resume=resume, progress="lines", on_evaluation=report)
        metrics["run_dir"] = str(run_dir)
    else:
        from crawl_agents.families.worm_wave import wave_limits
        from crawl_agents.gaits import rollout_wave, worm_forward_id

        K = anisotropy(worm_forward_id(), cfg.env_kwargs)
        amplitude, _, _ = wave_limits(cfg.env_kwargs)
        metrics = rollout_wave(amplitude, cfg.omega, cfg.k, cfg.seconds, cfg.env_kwargs, cfg.seed)
    reported = {name: metrics[name] for name in METRICS[sweep.kind]}
    final = {"K": K, "run_dir": metrics.get("run_dir", ""), "node": node, "finished": True}
    tune.report({**reported, **final})


def param_space(sweep: SweepConfig) -> dict:
    """Tune's search space. Grid search: grid axes and seeds as ``grid_search``, random
    axes sampled. Optuna: grid axes as choices, random axes as distributions, one seed."""
    from ray import tune

    samplers = {
        "uniform": tune.uniform,
        "loguniform": tune.loguniform,
        "randint": tune.randint,
        "choice": lambda *values: tune.choice(list(values)),
    }
    axis = tune.grid_search if sweep.search == "grid" else tune.choice
    space = {key: axis(values) for key, values in sweep.grid.items()}
    for key, spec in sweep.random.items():
        ((sampler, args),) = spec.items()
        numbers = args if sampler == "choice" else [float(a) for a in args]
        space[key] = samplers[sampler](*numbers)
    space["seed"] = (
        tune.grid_search(list(sweep.seeds)) if sweep.search == "grid" else sweep.seeds[0]
    )
    return space


def trial_count(sweep: SweepConfig) -> int:
    """How many trials the sweep runs."""
    if sweep.search == "optuna":
        return sweep.num_samples
    return (
        math.prod(len(values) for values in sweep.grid.values())
        * len(sweep.seeds)
        * (sweep.num_samples)
    )


def trial_threads(sweep: SweepConfig, cluster_cpus: int) -> int:
    """``max(1, cluster CPUs // concurrent trials)``: the threads each trial may use."""
    concurrent = min(trial_count(sweep), max(1, cluster_cpus // sweep.cpus_per_trial))
    return max(1, cluster_cpus // concurrent)


def tune_config(sweep: SweepConfig, base: dict):
    """Tune's ``TuneConfig``: the Optuna searcher and the ASHA scheduler when asked for."""
    from ray import tune

    options = {"num_samples": sweep.num_samples}
    if sweep.search == "optuna" or sweep.scheduler == "asha":
        options.update(metric=METRICS[sweep.kind][0], mode="max")
    if sweep.search == "optuna":
        from ray.tune.search.optuna import OptunaSearch

        options["search_alg"] = OptunaSearch(seed=sweep.seeds[0])
    if sweep.scheduler == "asha":
        from ray.tune.schedulers import ASHAScheduler

        trial = trial_config(base, sweep.kind, sweep.fixed | first_values(sweep))
        options["scheduler"] = ASHAScheduler(
            time_attr="timesteps",
            max_t=trial.total_timesteps,
            grace_period=sweep.asha_grace_period(trial),
            reduction_factor=sweep.reduction_factor,
        )
    return tune.TuneConfig(**options)


def first_values(sweep: SweepConfig) -> dict:
    """The first value of every axis (a representative trial)."""
    first = {key: values[0] for key, values in sweep.grid.items()}
    first.update({key: next(iter(spec.values()))[0] for key, spec in sweep.random.items()})
    return first


def error_message(error: BaseException) -> str:
    """The original exception of a failed trial, one line: ``ValueError: ...``."""
    cause = getattr(error, "cause", None) or error
    return f"{type(cause).__name__}: {cause}".splitlines()[0]


def result_rows(sweep: SweepConfig, results) -> list[dict]:
    """One row per trial of a Tune ``ResultGrid``, ordered by trial directory name.

    Status: ``ok`` (finished), ``stopped`` (ASHA stopped it after an evaluation that
    trailed; its last ``mean_speed`` and ``timesteps`` are in the row), ``error``, or
    ``unfinished`` (the sweep was interrupted).
    """
    rows = []
    for result in sorted(results, key=lambda r: Path(r.path).name):
        metrics = result.metrics or {}
        if result.error:
            status = "error"
        elif metrics.get("finished"):
            status = "ok"
        elif sweep.scheduler == "asha" and "timesteps" in metrics:
            status = "stopped"
        else:
            status = "unfinished"
        row = {"trial": Path(result.path).name, "status": status}
        # a restored sweep keeps no config for its failed trials; their params.json has it
        config = result.config or json.loads((Path(result.path) / "params.json").read_text())
        row.update({key: config.get(key) for key in [*sweep.axes, "seed"]})
        row["K"] = metrics.get("K", "")
        row.update({name: metrics.get(name, "") for name in METRICS[sweep.kind]})
        row["run_dir"] = metrics.get("run_dir", "")
        row["node"] = metrics.get("node", "")
        row["error"] = error_message(result.error) if result.error else ""
        rows.append(row)
    return rows


def speed_by_anisotropy(sweep: SweepConfig, rows: list[dict], metric: str) -> dict:
    """K -> ``metric`` over seeds of the best setting at that K (highest mean over seeds)."""
    groups = defaultdict(list)
    for row in rows:
        if row["status"] == "ok":
            groups[row["K"], tuple(str(row[key]) for key in sweep.axes)].append(row[metric])
    best = {}
    for (K, _), values in groups.items():
        if K not in best or np.mean(values) > np.mean(best[K]):
            best[K] = values
    return dict(sorted(best.items()))


def write_plot(sweep: SweepConfig, rows: list[dict], path: Path) -> None:
    """Speed against K on a log axis: mean over seeds, band from the slowest to the fastest."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    series = {
        "train": [("mean_speed", "PPO"), ("best_gait_speed", "best wave, same duration")],
        "baseline": [("speed", "best wave of the sweep")],
    }[sweep.kind]
    fig, ax = plt.subplots(figsize=(6, 4))
    for metric, label in series:
        by_k = speed_by_anisotropy(sweep, rows, metric)
        ks = np.array(list(by_k))
        ax.plot(ks, [np.mean(v) for v in by_k.values()], "o-", label=label)
        ax.fill_between(
            ks, [min(v) for v in by_k.values()], [max(v) for v in by_k.values()], alpha=0.25
        )
    ax.set_xscale("log")
    ax.set_xticks(ks, [f"{K:g}" for K in ks])
    ax.minorticks_off()
    ax.set_xlabel("friction anisotropy K = mu_n / mu_t")
    ax.set_ylabel("speed (body lengths / s)")
    ax.set_title(f"{sweep.name}: band over seeds {sweep.seeds}")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def connect(address: str | None, num_cpus: int) -> None:
    """Join the Ray cluster at ``address``, or start a local one with ``num_cpus`` whose
    servers listen on 127.0.0.1 only (never another cluster found on this machine)."""
    if not address:
        os.environ[LOCAL_ONLY] = "0"  # read by ray when it is imported ...
    import ray
    from ray._private import ray_constants

    if ray.is_initialized():
        return
    if address:
        with user_errors(f"--address {address}"):
            ray.init(address=address, log_to_driver=False)
        return
    enabled = ray_constants.ENABLE_RAY_CLUSTER
    ray_constants.ENABLE_RAY_CLUSTER = False  # ... and here, if it was imported before
    try:
        ray.init(address="local", num_cpus=num_cpus, include_dashboard=False, log_to_driver=False)
    finally:
        ray_constants.ENABLE_RAY_CLUSTER = enabled
        os.environ.pop(LOCAL_ONLY, None)


def run_sweep(sweep: SweepConfig, out: Path) -> dict:
    """Run (or resume) ``sweep`` in directory ``out``; write the table, plot and best trial."""
    import ray
    from ray import tune

    out = out.resolve()
    out.mkdir(parents=True, exist_ok=True)
    resolved = dataclasses.asdict(sweep)
    saved = out / "sweep.yaml"
    if saved.exists() and yaml.safe_load(saved.read_text()) != resolved:
        raise UserError(f"{out} holds a different sweep ({saved}); choose another --out")
    saved.write_text(yaml.safe_dump(resolved, sort_keys=False))
    base = base_data(sweep)
    threads = trial_threads(sweep, int(ray.cluster_resources().get("CPU", 1)))
    trainable = tune.with_resources(
        tune.with_parameters(run_trial, sweep=sweep, base=base, out=str(out), threads=threads),
        {"cpu": sweep.cpus_per_trial},
    )
    if tune.Tuner.can_restore(str(out)):
        tuner = tune.Tuner.restore(str(out), trainable, resume_errored=False)
    else:
        tuner = tune.Tuner(
            trainable,
            param_space=param_space(sweep),
            tune_config=tune_config(sweep, base),
            run_config=tune.RunConfig(
                name=out.name,
                storage_path=str(out.parent),
                failure_config=tune.FailureConfig(fail_fast=False),
                verbose=1,
            ),
        )
    rows = result_rows(sweep, tuner.fit())
    if not rows:  # Ray Tune took a Ctrl-C before it made a trial
        raise KeyboardInterrupt
    write_csv(out / "results.csv", rows)
    finished = [row for row in rows if row["status"] == "ok"]
    best = max(finished, key=lambda row: row[METRICS[sweep.kind][0]]) if finished else None
    write_json(out / "best.json", best)
    written = [out / "results.csv", out / "best.json"]
    if finished:
        write_plot(sweep, rows, out / "speed_vs_K.png")
        written.append(out / "speed_vs_K.png")
    return {"rows": rows, "best": best, "written": written}


def main(args) -> dict:
    """The ``crawl sweep`` command; ``args`` from ``crawl_agents.cli``."""
    with user_errors(args.sweep):
        sweep = load_sweep(args.sweep)
        overrides = {"num_samples": args.num_samples, "cpus_per_trial": args.cpus_per_trial}
        sweep = dataclasses.replace(sweep, **{k: v for k, v in overrides.items() if v is not None})
    out = Path(args.out or Path("runs/sweeps") / sweep.name)
    connect(args.address, args.num_cpus or os.cpu_count())
    summary = run_sweep(sweep, out)
    counts = {
        status: sum(row["status"] == status for row in summary["rows"]) for status in STATUSES
    }
    print(f"trials: {counts}")
    best = summary["best"]
    if best is not None:
        metric = METRICS[sweep.kind][0]
        where = best["run_dir"] or {key: best[key] for key in [*sweep.axes, "seed"]}
        print(f"best: {metric} {best[metric]:.4f} L/s, K={best['K']:g}: {where}")
    wrote(summary["written"])
    # Ray Tune takes Ctrl-C itself, saves the sweep and returns: a sweep that ends with a
    # trial unfinished was interrupted, and ends as crawl's Ctrl-C (exit status 130)
    if counts["unfinished"]:
        print("the sweep was interrupted: run the same command again to resume it")
        raise KeyboardInterrupt
    return summary
