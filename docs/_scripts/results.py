"""Regenerate the result files the documentation site shows: ``docs/results/``, ``docs/figures/``.

    python docs/_scripts/results.py --list              # the jobs, their commands, how long
    python docs/_scripts/results.py paper-example2      # run some jobs
    nice -n 19 python docs/_scripts/results.py --all    # every job, one after another (hours)

A job runs commands of the project (``crawl ...``, ``python benchmarks/...``) from the
repository's root, each writing into a scratch directory (``OUT`` below), and copies what
they write into the site: their CSV and JSON files to ``docs/results/<job>/``, their printed
tables to ``docs/results/<job>/<name>.md`` or ``.txt``, their figures to ``docs/figures/``.
It records ``docs/results/<job>/run.json``: the commands, the commit, the date, the
wall-clock and the load average before and after (the machine is shared: a timing is
comparable only within one run, at the load it was measured at). Every number a page of the
site quotes is read from these files (``docs/_scripts/views.py``), never typed by hand.

Commands run on one thread (``OMP_NUM_THREADS=MKL_NUM_THREADS=NUMBA_NUM_THREADS=1``) unless
the job measures threads itself.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"
RESULTS = DOCS / "results"
FIGURES = DOCS / "figures"
ONE_THREAD = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1"}


@dataclass(frozen=True)
class Step:
    """One command. ``argv`` may hold ``OUT`` (the scratch directory) and a ``*`` pattern
    under it (a run dir an earlier step made, which must match once); ``stdout`` names the
    file its printed output goes to (lines naming the scratch directory dropped); ``files``
    maps what it wrote in ``OUT`` (patterns too) to a file of the job's results or, as
    ``figures/NAME``, to ``docs/figures/NAME``."""

    argv: tuple[str, ...]
    stdout: str | None = None
    files: dict[str, str] = field(default_factory=dict)
    threads: dict[str, str] = field(default_factory=lambda: dict(ONE_THREAD))


@dataclass(frozen=True)
class Job:
    name: str
    about: str  # what it makes and roughly how long it takes on one thread
    steps: tuple[Step, ...]


def crawl(command: str, **kwargs) -> Step:
    """``crawl COMMAND`` (split as a shell would)."""
    return Step(("crawl", *shlex.split(command)), **kwargs)


def python(command: str, **kwargs) -> Step:
    return Step(("python", *shlex.split(command)), **kwargs)


def worm_inchworm(friction: str, floor: float) -> Step:
    """The lifting worm's best inchworm at one friction and lifting floor."""
    kwargs = shlex.quote(json.dumps({"friction": friction, "min_friction": floor}))
    best = {"OUT/worm_inchworm_best.json": f"worm_inchworm_{friction}_{floor:g}.json"}
    return crawl(f"baseline worm-inchworm --env-kwargs {kwargs} --out OUT", files=best)


def lift_optimum(friction: str) -> Step:
    kwargs = shlex.quote(json.dumps({"friction": friction}))
    files = {"OUT/worm_periodic.json": f"lift_{friction}.json",
             "OUT/worm_periodic_gait.png": f"figures/lift_optimum_{friction}.png"}  # fmt: skip
    command = f"optimize worm-periodic --env-id crawl_env/WormLift-v0 --env-kwargs {kwargs}"
    return crawl(f"{command} --out OUT", files=files)


AGENT_CONFIGS = ("worm_ppo", "worm_wave_ppo", "sheet_ppo")  # seed 0: about 15 minutes
SUBSTRATE_CONFIGS = ("worm_washboard_ppo", "worm_terrain_ppo", "sheet_sphere_ppo")


def evaluate(config: str) -> Step:
    """``crawl eval`` of a config's seed-0 run, as ``make demo`` runs it: its printout, its
    summary and its figures (the GIF of the main job's only: the others are megabytes)."""
    run = f"OUT/runs/{config}/*"
    files = {f"{run}/eval.json": f"eval_{config}.json",
             f"{run}/eval_actions.png": f"figures/gait_{config}.png",
             f"{run}/eval_track.png": f"figures/track_{config}.png"}  # fmt: skip
    if config == "worm_ppo":
        files[f"{run}/eval.gif"] = f"figures/{config}.gif"
    return crawl(f"eval '{run}' --verify --video", stdout=f"eval_{config}.txt", files=files)


def sweep(name: str, figure: str) -> Step:
    files = {f"OUT/{name}/results.csv": f"{name}.csv",
             f"OUT/{name}/speed_vs_K.png": f"figures/{figure}"}  # fmt: skip
    return crawl(f"sweep configs/sweeps/{name}.yaml --out OUT/{name}", files=files)


# fmt: off
JOBS = (
    Job("paper-example1", "the sheet's Example 1 and the inchworm's speed (~10 s)", (
        crawl("paper example1 --out OUT", files={"OUT/example1.csv": "example1.csv",
                                                 "OUT/example1.png": "figures/example1.png"}),
        crawl("paper example1 --inchworm", stdout="inchworm.txt"))),
    Job("paper-example2", "the worm's Example 2 sweeps (~5 s)", (
        crawl("paper example2 --out OUT", stdout="best.txt", files={
            "OUT/example2.csv": "example2.csv", "OUT/example2.png": "figures/example2.png"}),)),
    Job("paper-theory", "the finite-strain experiments and convergence tables (~1 min)", (
        crawl("paper theory --out OUT", stdout="tables.md", files={
            "OUT/theory.csv": "theory.csv", "OUT/theory.png": "figures/theory.png"}),)),
    Job("paper-turning", "the two-mode shape cycle's turn against its amplitude (~10 s)", (
        crawl("paper turning", stdout="isotropic.md"),
        crawl("paper turning --friction paper", stdout="paper.md"))),
    Job("bench-worm-accuracy", "the worm solver against solve_ivp (~2 min)", (
        python("benchmarks/worm_accuracy.py", stdout="accuracy.txt"),)),
    Job("bench-cold-start", "first steps on an empty numba cache (~8 min)", (
        python("benchmarks/cold_start.py --out OUT/cold_start.csv", stdout="cold_start.txt",
               files={"OUT/cold_start.csv": "cold_start.csv"}),)),
    Job("bench-wave-noise", "exploration noise against the wave mode's lag (~30 s)", (
        python("benchmarks/wave_noise.py", stdout="wave_noise.md"),)),
    Job("baseline-worm-wave", "the (omega, k) grid of the paper's wave (~1 min)", (
        crawl("baseline worm-wave --out OUT", stdout="best.txt", files={
            "OUT/worm_wave_best.json": "worm_wave_best.json",
            "OUT/worm_wave_grid.csv": "worm_wave_grid.csv",
            "OUT/worm_wave_grid.png": "figures/worm_wave_grid.png"}),)),
    Job("baseline-sheet", "the sheet's inchworm and two-band cycle (~1 min)", (
        crawl("baseline sheet-inchworm --out OUT",
              files={"OUT/sheet_inchworm_best.json": "sheet_inchworm_best.json"}),
        crawl("baseline sheet-two-band --out OUT",
              files={"OUT/sheet_two_band_best.json": "sheet_two_band_best.json"}))),
    Job("baseline-worm-inchworm", "the lifting worm's inchworm per floor and friction (~2 min)",
        tuple(worm_inchworm(friction, floor) for friction in ("isotropic", "paper")
              for floor in (0.0, 0.01, 0.03, 0.1, 0.3))),
    Job("baseline-worm-steering", "the turning and goal baselines (~1 min)", (
        crawl("""baseline worm-turn --env-kwargs '{"friction": "isotropic"}' --out OUT""",
              files={"OUT/worm_turn_best.json": "turn_isotropic.json"}),
        crawl("baseline worm-turn --out OUT", files={"OUT/worm_turn_best.json": "turn_paper.json"}),
        crawl("baseline worm-goal --out OUT", files={"OUT/worm_goal_best.json": "goal.json"}))),
    Job("optimize-worm", "the optimal periodic gait and episode of Worm-v0 (~3 min)", (
        crawl("optimize worm-periodic --out OUT", stdout="periodic.txt", files={
            "OUT/worm_periodic.json": "worm_periodic.json",
            "OUT/worm_periodic_gait.png": "figures/optimum_gait.png",
            "OUT/worm_periodic_history.png": "figures/optimum_history.png"}),
        crawl("optimize worm-episode --out OUT", stdout="episode.txt",
              files={"OUT/worm_episode.json": "worm_episode.json"}))),
    Job("agents", "PPO on the fast configs, seed 0, evaluated and verified (~20 min)", (
        python(f"benchmarks/agent_targets.py --seeds 0 --configs {' '.join(AGENT_CONFIGS)} "
               "--out OUT/runs --results OUT/agent_targets.json", stdout="agent_targets.md",
               files={"OUT/agent_targets.json": "agent_targets.json"}),
        *(evaluate(config) for config in AGENT_CONFIGS))),
    Job("agents-substrates", "PPO on the washboard, on drawn terrain and on the sphere, and "
        "the flat policy on every terrain family (~30 min)", (
        python(f"benchmarks/agent_targets.py --seeds 0 --configs {' '.join(SUBSTRATE_CONFIGS)} "
               "--out OUT/runs --results OUT/agent_targets.json", stdout="agent_targets.md",
               files={"OUT/agent_targets.json": "agent_targets.json"}),
        *(evaluate(config) for config in SUBSTRATE_CONFIGS),
        python("benchmarks/washboard_cycle.py 'OUT/runs/worm_washboard_ppo/*'", stdout="cycle.md"),
        crawl("train worm_ppo --out OUT/runs/worm_ppo --no-progress"),
        python("benchmarks/terrain_robustness.py --flat 'OUT/runs/worm_ppo/*' "
               "--terrain 'OUT/runs/worm_terrain_ppo/*' --out OUT/robustness.csv",
               stdout="robustness.md", files={"OUT/robustness.csv": "robustness.csv"}))),
    Job("bench-throughput", "env steps/s against Swimmer-v5 (~4 min; gymnasium[mujoco])", (
        python("benchmarks/throughput.py", stdout="throughput.txt"),)),
    Job("optimize-lift", "the optimal lifting gaits, isotropic and paper friction (~8 min)", (
        lift_optimum("isotropic"), lift_optimum("paper"))),
    Job("sweep-k", "open-loop waves and short PPO runs against K on Ray Tune (~10 min)", (
        sweep("k_baseline", "speed_vs_K_baseline.png"), sweep("k_ppo", "speed_vs_K.png"))),
    Job("bench-concurrent", "one training alone against two at once (~10 min, both cores)", (
        python("benchmarks/concurrent_runs.py", stdout="concurrent.md", threads={}),)),
    Job("paper-optimum", "the optimal gait against K and max_moment (~40 min)", (
        crawl("paper optimum --out OUT", files={
            "OUT/optimum_vs_K.csv": "optimum_vs_K.csv",
            "OUT/optimum_vs_moment.csv": "optimum_vs_moment.csv",
            "OUT/optimum_study.png": "figures/optimum_study.png"}),)),
)
# fmt: on
JOB_NAMES = tuple(job.name for job in JOBS)


def executable(name: str) -> str:
    """``crawl`` and ``python`` of this interpreter's environment."""
    if name == "python":
        return sys.executable
    return str(Path(sys.executable).with_name(name))


def load_average() -> list[float]:
    return [round(value, 2) for value in os.getloadavg()]


def resolve(arg: str, out: Path) -> str:
    """``arg`` with ``OUT`` replaced by the scratch directory, a pattern by its one match."""
    if arg != "OUT" and not arg.startswith("OUT/"):
        return arg
    path = arg.replace("OUT", str(out), 1)
    if "*" not in path:
        return path
    matches = sorted(Path("/").glob(path.lstrip("/")))
    if len(matches) != 1:
        raise SystemExit(f"{arg} matches {len(matches)} paths, not one")
    return str(matches[0])


def run_step(step: Step, out: Path, target: Path) -> dict:
    """Run one command with ``OUT`` replaced; copy its outputs; return its record."""
    argv = [resolve(arg, out) for arg in step.argv]
    argv[0] = executable(argv[0])
    env = {**os.environ, **step.threads}
    started, load = time.time(), load_average()
    completed = subprocess.run(argv, cwd=ROOT, env=env, capture_output=True, text=True)
    if completed.returncode:
        sys.stderr.write(completed.stderr)
        raise SystemExit(f"{shlex.join(step.argv)} failed (exit {completed.returncode})")
    if step.stdout:
        kept = [line for line in completed.stdout.splitlines() if str(out) not in line]
        (target / step.stdout).write_text("\n".join(kept).strip("\n") + "\n")
    for source, destination in step.files.items():
        path = DOCS / destination if destination.startswith("figures/") else target / destination
        path.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(resolve(source, out), path)
    return {
        "command": shlex.join(step.argv),
        "seconds": round(time.time() - started, 1),
        "load_average_before": load,
        "load_average_after": load_average(),
        "threads": step.threads or "the command's own",
        "stdout": step.stdout,
        "files": sorted(step.files.values()),
    }


def commit() -> str:
    described = subprocess.run(["git", "describe", "--always", "--dirty"], cwd=ROOT,
                               capture_output=True, text=True)  # fmt: skip
    return described.stdout.strip()


def run_job(job: Job) -> None:
    target = RESULTS / job.name
    target.mkdir(parents=True, exist_ok=True)
    print(f"{job.name}: {job.about}", flush=True)
    with tempfile.TemporaryDirectory(prefix=f"{job.name}-") as scratch:
        steps = [run_step(step, Path(scratch), target) for step in job.steps]
    record = {
        "job": job.name,
        "regenerate": f"python docs/_scripts/results.py {job.name}",
        "commit": commit(),
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "cpus": os.cpu_count(),
        "steps": steps,
    }
    (target / "run.json").write_text(json.dumps(record, indent=1) + "\n")
    print(f"  done in {sum(s['seconds'] for s in steps):.0f} s -> {target}", flush=True)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("jobs", nargs="*", metavar="JOB", help=f"of {', '.join(JOB_NAMES)}")
    parser.add_argument("--all", action="store_true", help="every job, in the order listed")
    parser.add_argument("--list", action="store_true", help="list the jobs and their commands")
    args = parser.parse_args(argv)
    unknown = sorted(set(args.jobs) - set(JOB_NAMES))
    if unknown:
        parser.error(f"unknown jobs {unknown}; known: {', '.join(JOB_NAMES)}")
    if args.list or not (args.jobs or args.all):
        for job in JOBS:
            print(f"{job.name:24s} {job.about}")
            for step in job.steps:
                print(f"{'':26s}{shlex.join(step.argv)}")
        return
    for job in JOBS if args.all else [j for j in JOBS if j.name in args.jobs]:
        run_job(job)


if __name__ == "__main__":
    main()
