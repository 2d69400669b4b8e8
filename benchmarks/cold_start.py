"""The cold start: the first ``gym.make`` and the first steps after a fresh install, when
numba compiles every kernel an env uses (issue 18).

    python benchmarks/cold_start.py [--out docs/results/cold_start.csv]

Each row runs in a fresh process with an empty numba cache of its own
(``NUMBA_CACHE_DIR``), so nothing compiled before counts: the worm and the finite sheet,
a single env (``gym.make``) and a native vector env of 64, and a single worm on a
washboard and sheet on a sphere (on flat, uniform ground only the flat kernels are
compiled; any other ground compiles those of fields and surfaces too); the seconds to import
``crawl_env``, to make the env, its first reset, its first step, its second step (warm),
and then the same in a second fresh process on the cache the first one wrote (what every
later run pays). The machine's load is printed first: on a shared machine, compare rows
as ratios within one run.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

from crawl_agents.runfiles import write_csv

CASES = [  # (label, env id, keywords, envs: 1 is gym.make, more a native vector env)
    ("worm", "crawl_env/Worm-v0", {}, 1),
    ("worm", "crawl_env/Worm-v0", {}, 64),
    ("washboard", "crawl_env/Worm-v0", {"substrate": "washboard"}, 1),
    ("finite sheet", "crawl_env/Sheet-v0", {"kinematics": "finite"}, 1),
    ("finite sheet", "crawl_env/Sheet-v0", {"kinematics": "finite"}, 64),
    ("sphere sheet", "crawl_env/Sheet-v0", {"kinematics": "finite", "substrate": "sphere"}, 1),
]
CHILD = textwrap.dedent(
    """
    import json, sys, time
    import numpy as np
    t0 = time.perf_counter()
    import gymnasium as gym
    import crawl_env
    env_id, kwargs, n = sys.argv[1], json.loads(sys.argv[2]), int(sys.argv[3])
    t1 = time.perf_counter()
    if n == 1:
        env = gym.make(env_id, **kwargs)
    else:
        env = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kwargs)
    t2 = time.perf_counter()
    env.reset(seed=0)
    t3 = time.perf_counter()
    action = np.zeros(env.action_space.shape, env.action_space.dtype)
    env.step(action)
    t4 = time.perf_counter()
    env.step(action)
    t5 = time.perf_counter()
    print(json.dumps({"import": t1 - t0, "make": t2 - t1, "reset": t3 - t2,
                      "first_step": t4 - t3, "second_step": t5 - t4}))
    """
)
PHASES = ("import", "make", "reset", "first_step", "second_step")


def measure(env_id: str, kwargs: dict, n: int, cache: str) -> dict:
    env = {**os.environ, "NUMBA_CACHE_DIR": cache}
    done = subprocess.run([sys.executable, "-c", CHILD, env_id, json.dumps(kwargs), str(n)],
                          env=env, capture_output=True, text=True, check=True)  # fmt: skip
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", help="also write the rows to this CSV")
    args = parser.parse_args()
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs")
    header = f"{'env':<13}{'envs':>5}  {'cache':<6}" + "".join(f"{p:>12}" for p in PHASES)
    print(header + f"{'total':>10}")
    rows = []
    for label, env_id, kwargs, n in CASES:
        with tempfile.TemporaryDirectory(prefix="numba-cold-") as cache:
            for state in ("cold", "warm"):
                times = measure(env_id, kwargs, n, cache)
                total = sum(times.values())
                rows.append({"env": label, "envs": n, "cache": state, **times, "total": total})
                cells = "".join(f"{times[p]:>11.2f}s" for p in PHASES)
                print(f"{label:<13}{n:>5}  {state:<6}{cells}{total:>9.1f}s", flush=True)
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        write_csv(args.out, ({k: round(v, 3) if isinstance(v, float) else v
                              for k, v in row.items()} for row in rows))  # fmt: skip


if __name__ == "__main__":
    main()
