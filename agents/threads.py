"""The thread policy of a run: how many threads numba (the batched physics) and torch use,
and the thread variables of the subprocesses a run starts (SubprocVecEnv workers), so that
several runs on one machine (a sweep, a test suite beside a training) do not spin against
each other.
"""

from __future__ import annotations

import contextlib
import os

import numba
import torch

from crawl_env.vector import start_thread_pool

# Not NUMBA_NUM_THREADS: numba re-reads it at every compilation and refuses a value other
# than the one its thread pool started with, so exporting it in-process breaks the first
# kernel compiled inside the block (a fresh cache). Subprocess workers step single envs,
# whose kernels are serial; numba's threads there are never started.
THREAD_VARIABLES = ("OMP_NUM_THREADS", "MKL_NUM_THREADS")


def resolve_threads(threads: int) -> int:
    """The thread count of a run: ``threads``, or with 0 every core this process may use
    (at most NUMBA_NUM_THREADS, which numba reads from the environment)."""
    if threads:
        return threads
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return max(1, min(cores or 1, numba.config.NUMBA_NUM_THREADS))


@contextlib.contextmanager
def thread_policy(threads: int):
    """Run the block with ``threads`` numba and torch threads, and the thread variables of
    any subprocess it starts set to it; restore everything afterwards."""
    saved_env = {name: os.environ.get(name) for name in THREAD_VARIABLES}
    start_thread_pool()  # numba's threads sleep between parallel regions
    saved = numba.get_num_threads(), torch.get_num_threads()
    numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
    torch.set_num_threads(threads)
    os.environ.update({name: str(threads) for name in THREAD_VARIABLES})
    try:
        yield
    finally:
        numba.set_num_threads(saved[0])
        torch.set_num_threads(saved[1])
        for name, value in saved_env.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value
