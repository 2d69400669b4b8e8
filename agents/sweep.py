"""Sweeps on Ray Tune: many ``crawl train`` runs (or open-loop waves) over a grid of settings.

A sweep file (``configs/sweeps/*.yaml``, values only, loaded strictly into ``SweepConfig``)
names the trial kind and the axes. Axis keys are dotted paths into the trial's config:
``env_kwargs.mu_t``, ``ppo.learning_rate``, ``total_timesteps`` for ``kind: train`` (an
``agents.config.ExperimentConfig`` read from ``base``); ``omega``, ``k``, ``env_kwargs.*`` for
``kind: baseline`` (a ``WaveTrial``). Each trial gets its own directory under the sweep
directory ``OUT``, which holds:

=====================  =====================================================================
sweep.yaml             the resolved sweep (an existing OUT resumes only the same sweep)
<trial>/run/           train trials: the ``crawl train`` run dir (config, model, metrics)
results.csv            one row per trial: status, axis values, K = mu_n/mu_t, metrics, error
speed_vs_K.png         speed against K: per K the best setting, a band over seeds
best.json              the best finished trial (its run dir for train sweeps)
=====================  =====================================================================

Failed trials are rows with their error; they do not stop the sweep. Running the same command
again on an interrupted sweep resumes it (``Tuner.restore``): finished trials are kept,
unfinished train trials continue from their PPO checkpoint.
"""

from __future__ import annotations

import copy
import csv
import dataclasses
import json
import os
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path

import gymnasium as gym
import numpy as np
import yaml

from agents.config import build_dataclass, config_from_dict, load_config
from crawl_env import body_of

KINDS = ("train", "baseline")
STATUSES = ("ok", "error", "unfinished")  # of a trial in results.csv
SAMPLERS = ("uniform", "loguniform", "randint", "choice")
METRICS = {  # reported per kind; the first is the one the sweep maximises
    "train": (
        "mean_speed",
        "std_speed",
        "mean_displacement",
        "baseline_speed",
        "speed_ratio",
        "timesteps",
        "wall_clock_seconds",
    ),
    "baseline": ("speed", "displacement"),
}


@dataclass
class WaveTrial:
    """One open-loop rollout of ``M_i = A sin(omega t - k s_i)``, ``A = max_moment``."""

    omega: float = 31.4159
    """Angular frequency, rad/s."""
    k: float = 9.163
    """Wave number, rad/L (``k > 0`` travels head to tail)."""
    seconds: float = 6.0
    """Rollout duration, s."""
    seed: int = 0
    """Reset seed."""
    env_kwargs: dict = field(default_factory=dict)
    """Worm-v0 keyword arguments (friction, mu_t, mu_n, bend_stiffness, ...)."""


@dataclass
class SweepConfig:
    """A sweep: the trial kind, the settings every trial shares, and the axes."""

    kind: str = "train"
    """``train``: each trial is ``crawl train`` + its final evaluation; ``baseline``: each
    trial rolls out one open-loop travelling wave (``agents.gaits.rollout_wave``)."""
    name: str = "sweep"
    """Default output directory name, ``runs/sweeps/<name>``."""
    base: str = ""
    """Experiment YAML every train trial starts from (relative to the current directory);
    not used by baseline sweeps."""
    fixed: dict = field(default_factory=dict)
    """Dotted key -> value applied to every trial, e.g. ``total_timesteps: 50000``."""
    grid: dict = field(default_factory=dict)
    """Dotted key -> list of values; every combination is a trial."""
    random: dict = field(default_factory=dict)
    """Dotted key -> ``{uniform|loguniform|randint: [low, high]}`` or ``{choice: [...]}``,
    drawn afresh for each sample."""
    seeds: list[int] = field(default_factory=lambda: [0])
    """Seeds; every grid point runs once per seed."""
    num_samples: int = 1
    """Repeats of the whole grid (each with new random draws)."""
    cpus_per_trial: int = 1
    """CPUs Ray reserves per trial; concurrency is the cluster's CPUs over this."""

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"kind must be one of {KINDS}, got {self.kind!r}")
        if self.kind == "train" and not Path(self.base).is_file():
            raise ValueError(f"base must name an experiment YAML file, got {self.base!r}")
        if self.kind == "baseline" and self.base:
            raise ValueError("base is only for kind 'train'; baseline trials are WaveTrial")
        for key, values in self.grid.items():
            if not isinstance(values, list) or not values:
                raise ValueError(f"grid.{key} must be a non-empty list, got {values!r}")
        for key, spec in self.random.items():
            check_sampler(key, spec)
        for key in set(self.grid) & set(self.random):
            raise ValueError(f"{key!r} is both a grid and a random axis")
        if "seed" in self.axes or not self.seeds:
            raise ValueError("seeds go in 'seeds' (a non-empty list), not in an axis")
        for name in ("num_samples", "cpus_per_trial"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")
        first = {key: values[0] for key, values in self.grid.items()}
        first.update({key: next(iter(spec.values()))[0] for key, spec in self.random.items()})
        trial_config(base_data(self), self.kind, {**self.fixed, **first})  # raises if invalid

    @property
    def axes(self) -> list[str]:
        """The swept dotted keys, grid first."""
        return [*self.grid, *self.random]


def check_sampler(key: str, spec) -> None:
    """Raise unless ``spec`` is ``{sampler: [low, high]}`` or ``{choice: [values]}``."""
    if not isinstance(spec, dict) or len(spec) != 1 or next(iter(spec)) not in SAMPLERS:
        raise ValueError(
            f"random.{key} must be one mapping {{sampler: args}}, sampler one of "
            f"{SAMPLERS}; got {spec!r}"
        )
    ((sampler, args),) = spec.items()
    if not isinstance(args, list) or (sampler != "choice" and len(args) != 2):
        raise ValueError(f"random.{key}.{sampler} needs [low, high], got {args!r}")


def load_sweep(path: str | Path) -> SweepConfig:
    """Read a sweep YAML file; unknown keys and invalid axes are errors naming the key."""
    with open(path) as stream:
        return build_dataclass(SweepConfig, yaml.safe_load(stream) or {})


def set_dotted(data: dict, key: str, value) -> None:
    """``data[a][b] = value`` for ``key = "a.b"``, creating mappings on the way."""
    *parents, last = key.split(".")
    for parent in parents:
        data = data.setdefault(parent, {})
        if not isinstance(data, dict):
            raise ValueError(f"{key}: {parent!r} is not a mapping")
    data[last] = value


def base_data(sweep: SweepConfig) -> dict:
    """The settings trials start from: the ``base`` experiment, or ``WaveTrial`` defaults.

    Read once on the driver and shipped to the trials, so cluster nodes need no copy of it.
    """
    base = load_config(sweep.base) if sweep.kind == "train" else WaveTrial()
    return dataclasses.asdict(base)


def trial_config(base: dict, kind: str, params: dict):
    """The validated config of one trial: ``base`` with the dotted ``params`` set."""
    data = copy.deepcopy(base)
    for key, value in params.items():
        set_dotted(data, key, value)
    return config_from_dict(data) if kind == "train" else build_dataclass(WaveTrial, data)


def anisotropy(env_id: str, env_kwargs: dict) -> float:
    """``K = mu_n / mu_t`` of a worm env (NaN for the sheet); also validates the kwargs."""
    params = gym.make(env_id, **env_kwargs).unwrapped.params
    return float(params.anisotropy) if body_of(env_id) == "worm" else float("nan")


def run_trial(params: dict, sweep: SweepConfig, base: dict, out: str) -> None:
    """Ray Tune function trainable: one trial, its metrics reported once at the end.

    A train trial's run dir is ``out/<trial>/run`` (not Tune's per-session working dir), so
    a resumed sweep finds the trial's PPO checkpoint there.
    """
    from ray import tune

    cfg = trial_config(base, sweep.kind, {**sweep.fixed, **params})
    if sweep.kind == "train":
        from agents.train import train

        K = anisotropy(cfg.env_id, cfg.env_kwargs)
        run_dir = Path(out) / Path(tune.get_context().get_trial_dir()).name / "run"
        resume = (run_dir / "checkpoint" / "model.zip").exists()
        run_dir.mkdir(parents=True, exist_ok=True)
        metrics = train(cfg, run_dir, resume=resume, progress_bar=False)
        metrics["run_dir"] = str(run_dir)
    else:
        from agents.baseline import wave_limits
        from agents.gaits import rollout_wave

        K = anisotropy("crawl_env/Worm-v0", cfg.env_kwargs)
        amplitude, _, _ = wave_limits(cfg.env_kwargs)
        metrics = rollout_wave(amplitude, cfg.omega, cfg.k, cfg.seconds, cfg.env_kwargs, cfg.seed)
    reported = {name: metrics[name] for name in METRICS[sweep.kind]}
    tune.report({**reported, "K": K, "run_dir": metrics.get("run_dir", "")})


def param_space(sweep: SweepConfig) -> dict:
    """Tune's search space: grid axes and seeds as ``grid_search``, random axes sampled."""
    from ray import tune

    samplers = {
        "uniform": tune.uniform,
        "loguniform": tune.loguniform,
        "randint": tune.randint,
        "choice": lambda *values: tune.choice(list(values)),
    }
    space = {key: tune.grid_search(values) for key, values in sweep.grid.items()}
    for key, spec in sweep.random.items():
        ((sampler, args),) = spec.items()
        numbers = args if sampler == "choice" else [float(a) for a in args]
        space[key] = samplers[sampler](*numbers)
    space["seed"] = tune.grid_search(list(sweep.seeds))
    return space


def error_message(error: BaseException) -> str:
    """The original exception of a failed trial, one line: ``ValueError: ...``."""
    cause = getattr(error, "cause", None) or error
    return f"{type(cause).__name__}: {cause}".splitlines()[0]


def result_rows(sweep: SweepConfig, results) -> list[dict]:
    """One row per trial of a Tune ``ResultGrid``, ordered by trial directory name."""
    rows = []
    for result in sorted(results, key=lambda r: Path(r.path).name):
        metrics = result.metrics or {}
        finished = METRICS[sweep.kind][0] in metrics
        status = "error" if result.error else "ok" if finished else "unfinished"
        row = {"trial": Path(result.path).name, "status": status}
        # a restored sweep keeps no config for its failed trials; their params.json has it
        config = result.config or json.loads((Path(result.path) / "params.json").read_text())
        row.update({key: config.get(key) for key in [*sweep.axes, "seed"]})
        row["K"] = metrics.get("K", "")
        row.update({name: metrics.get(name, "") for name in METRICS[sweep.kind]})
        row["run_dir"] = metrics.get("run_dir", "")
        row["error"] = error_message(result.error) if result.error else ""
        rows.append(row)
    return rows


def write_table(rows: list[dict], path: Path) -> None:
    with open(path, "w", newline="") as stream:
        writer = csv.DictWriter(stream, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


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
        "train": [("mean_speed", "PPO"), ("baseline_speed", "best wave (grid)")],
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
    """Join the Ray cluster at ``address``, or start a local one with ``num_cpus``."""
    import ray

    if ray.is_initialized():
        return
    if address:
        ray.init(address=address, log_to_driver=False)
    else:
        ray.init(num_cpus=num_cpus, include_dashboard=False, log_to_driver=False)


def run_sweep(sweep: SweepConfig, out: Path) -> dict:
    """Run (or resume) ``sweep`` in directory ``out``; write the table, plot and best trial."""
    from ray import tune

    out = out.resolve()
    out.mkdir(parents=True, exist_ok=True)
    resolved = dataclasses.asdict(sweep)
    saved = out / "sweep.yaml"
    if saved.exists() and yaml.safe_load(saved.read_text()) != resolved:
        raise SystemExit(f"{out} holds a different sweep ({saved}); choose another --out")
    saved.write_text(yaml.safe_dump(resolved, sort_keys=False))
    trainable = tune.with_resources(
        tune.with_parameters(run_trial, sweep=sweep, base=base_data(sweep), out=str(out)),
        {"cpu": sweep.cpus_per_trial},
    )
    if tune.Tuner.can_restore(str(out)):
        tuner = tune.Tuner.restore(str(out), trainable, resume_errored=False)
    else:
        tuner = tune.Tuner(
            trainable,
            param_space=param_space(sweep),
            tune_config=tune.TuneConfig(num_samples=sweep.num_samples),
            run_config=tune.RunConfig(
                name=out.name,
                storage_path=str(out.parent),
                failure_config=tune.FailureConfig(fail_fast=False),
                verbose=1,
            ),
        )
    rows = result_rows(sweep, tuner.fit())
    write_table(rows, out / "results.csv")
    finished = [row for row in rows if row["status"] == "ok"]
    best = max(finished, key=lambda row: row[METRICS[sweep.kind][0]]) if finished else None
    (out / "best.json").write_text(json.dumps(best, indent=2))
    if finished:
        write_plot(sweep, rows, out / "speed_vs_K.png")
    return {"rows": rows, "best": best}


def main(args) -> dict:
    """The ``crawl sweep`` command; ``args`` from ``agents.cli``."""
    sweep = load_sweep(args.sweep)
    overrides = {"num_samples": args.num_samples, "cpus_per_trial": args.cpus_per_trial}
    sweep = dataclasses.replace(sweep, **{k: v for k, v in overrides.items() if v is not None})
    out = Path(args.out or Path("runs/sweeps") / sweep.name)
    connect(args.address, args.num_cpus or os.cpu_count())
    summary = run_sweep(sweep, out)
    counts = {
        status: sum(row["status"] == status for row in summary["rows"]) for status in STATUSES
    }
    print(f"trials: {counts}; wrote {out}/results.csv")
    if counts["unfinished"]:
        print("the sweep was interrupted: run the same command again to resume it")
    best = summary["best"]
    if best is not None:
        metric = METRICS[sweep.kind][0]
        where = best["run_dir"] or {key: best[key] for key in [*sweep.axes, "seed"]}
        print(f"best: {metric} {best[metric]:.4f} L/s, K={best['K']:g}: {where}")
    return summary
