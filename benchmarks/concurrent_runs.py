"""One ``crawl train`` alone against two at once on the same machine: the thread policy.

    python benchmarks/concurrent_runs.py [--timesteps 100000] [--csv PATH]

For each thread setting (``--threads 0``: every core for numba and torch; ``--threads 1``:
the default of a run, and what ``crawl sweep`` gives each of two trials on 2 cores) and
OpenMP wait policy (``unset``: the user chose none, so ``crawl`` runs its OpenMP threads
passive; ``ACTIVE``: OpenMP's spinning, chosen by the user), train
``configs/worm_ppo.yaml`` for ``--timesteps`` steps once alone, then twice at once, and
print each run's training rate (environment steps per second of wall-clock, from its
``metrics.json``) and the two runs' combined rate as a share of one run alone; the table
also goes to ``--csv``, with the machine's load average before and after each row. Compare
the rows as ratios. A short run first fills numba's kernel cache, so that no row pays for
compilation.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from crawl_agents.runfiles import write_csv

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs" / "worm_ppo.yaml"
ROWS = ((0, "unset"), (1, "unset"), (0, "ACTIVE"))  # (--threads, OMP_WAIT_POLICY)


def start(timesteps: int, threads: int, policy: str, out: Path) -> subprocess.Popen:
    env = dict(os.environ)
    for name in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "OMP_WAIT_POLICY"):
        env.pop(name, None)  # let --threads (and crawl, for an unset policy) decide
    if policy != "unset":
        env["OMP_WAIT_POLICY"] = policy
    command = [sys.executable, "-m", "crawl_agents.cli", "train", str(CONFIG), "--no-progress"]
    command += ["--timesteps", str(timesteps), "--threads", str(threads), "--out", str(out)]
    return subprocess.Popen(command, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)


def rate(out: Path) -> float:
    """Steps per second of the run in ``out`` (training only, from ``metrics.json``)."""
    metrics = json.loads(next(out.glob("*/metrics.json")).read_text())
    return metrics["timesteps"] / metrics["wall_clock_seconds"]


def runs(count: int, timesteps: int, threads: int, policy: str, root: Path) -> list[float]:
    outs = [root / f"{policy}-{threads}-{count}-{i}" for i in range(count)]
    processes = [start(timesteps, threads, policy, out) for out in outs]
    for process in processes:
        _, err = process.communicate()
        if process.returncode:
            raise SystemExit(err.decode())
    return [rate(out) for out in outs]


def load() -> str:
    return " ".join(f"{value:.2f}" for value in os.getloadavg())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--timesteps", type=int, default=100_000)
    parser.add_argument(
        "--csv", type=Path, default=ROOT / "docs" / "results" / "concurrent_runs.csv"
    )
    args = parser.parse_args()
    print(f"load average {load()} on {os.cpu_count()} cores; "
          f"{args.timesteps} steps of {CONFIG.name} per run")  # fmt: skip
    print("| threads | OMP_WAIT_POLICY | alone (steps/s) | two at once, each | combined | "
          "combined / alone |")  # fmt: skip
    print("|---:|---|---:|---:|---:|---:|")
    table = []
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        runs(1, 4096, 0, "unset", root / "warm-up")  # fills numba's cache: no row compiles
        for threads, policy in ROWS:
            before = load()
            (alone,) = runs(1, args.timesteps, threads, policy, root)
            pair = runs(2, args.timesteps, threads, policy, root)
            label = "all cores" if threads == 0 else str(threads)
            print(f"| {label} | {policy} | {alone:,.0f} | {pair[0]:,.0f}, {pair[1]:,.0f} | "
                  f"{sum(pair):,.0f} | {sum(pair) / alone:.2f} |", flush=True)  # fmt: skip
            table.append({"threads": label, "omp_wait_policy": policy, "alone": round(alone),
                          "pair_first": round(pair[0]), "pair_second": round(pair[1]),
                          "combined_over_alone": round(sum(pair) / alone, 3),
                          "timesteps": args.timesteps, "load_before": before,
                          "load_after": load()})  # fmt: skip
            write(args.csv, table)  # after each row: a row that never ends keeps the others
    print(f"wrote {args.csv}")


def write(path: Path, table: list[dict]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    write_csv(path, table)


if __name__ == "__main__":
    main()
