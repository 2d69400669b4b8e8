"""crawl_env changes nothing process-wide: importing it, or making and stepping its envs,
leaves ``os.environ`` as it was (the thread settings of torch and of the user's own code
are theirs). The native vector envs still start numba's OpenMP threads sleeping between
parallel regions, unless the user chose OpenMP's wait policy.

Each check runs in a fresh interpreter: OpenMP reads its environment once, when numba first
starts its threads, and ``import crawl_env`` happens once per process.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

SCRIPT = """
import json, os, sys
before = dict(os.environ)
import numpy as np
import gymnasium as gym
import crawl_env
after_import = dict(os.environ)
vec = gym.make_vec("crawl_env/Worm-v0", num_envs=4)  # a batch the parallel kernel steps
vec.reset(seed=0)
vec.step(np.zeros((4, 19), np.float32))
import numba
changed = lambda now: sorted(k for k in {*before, *now} if before.get(k) != now.get(k))
print(json.dumps({"import": changed(after_import), "vector": changed(dict(os.environ)),
                  "layer": numba.threading_layer()}))
"""


def run(extra_env: dict) -> tuple[dict, str]:
    """The script's report and its stderr, in a fresh interpreter whose environment has no
    OpenMP wait policy, plus ``extra_env``; OpenMP prints its settings as it starts."""
    env = {k: v for k, v in os.environ.items() if k != "OMP_WAIT_POLICY"}
    env.update({"OMP_DISPLAY_ENV": "TRUE", **extra_env})
    done = subprocess.run(
        [sys.executable, "-c", SCRIPT], env=env, capture_output=True, text=True, check=True
    )
    return json.loads(done.stdout.splitlines()[-1]), done.stderr


def test_importing_and_stepping_crawl_env_leave_the_environment_unchanged():
    report, _ = run({})
    assert report["import"] == []
    assert report["vector"] == []


@pytest.mark.parametrize("chosen", [None, "ACTIVE"])
def test_numba_threads_of_a_vector_env_sleep_unless_the_user_chose(chosen):
    report, openmp_settings = run({"OMP_WAIT_POLICY": chosen} if chosen else {})
    if report["layer"] != "omp":
        pytest.skip(f"numba runs on its {report['layer']} threading layer here, not OpenMP")
    assert f"OMP_WAIT_POLICY = '{chosen or 'PASSIVE'}'" in openmp_settings
    assert report["vector"] == []
