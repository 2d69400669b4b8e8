"""Saying what a slow step is doing, so that a command is never silent for long.

``phase(what)`` runs a block; if it is still running after ``announce_after`` seconds
(``ANNOUNCE_AFTER`` by default; 0 for a step known to be long: say it at once) it prints
``what ...`` on stderr, and when it ends, ``  done in 12.3 s``. A block that ends sooner
says nothing, so a warm cache is as quiet as it is quick. Messages go to stderr: stdout
stays the command's own output (one JSON document with ``--json``).
"""

from __future__ import annotations

import contextlib
import sys
import threading
import time

ANNOUNCE_AFTER = 3.0  # seconds a step may take before it says what it is doing


@contextlib.contextmanager
def phase(what: str, announce_after: float | None = None, stream=None):
    """Run the block, saying ``what`` it does if it takes longer than ``announce_after``."""
    delay = ANNOUNCE_AFTER if announce_after is None else announce_after
    announced = threading.Event()
    lock = threading.Lock()

    def announce() -> None:
        with lock:
            if not finished:
                print(f"{what} ...", file=stream or sys.stderr, flush=True)
                announced.set()

    finished = False
    started = time.monotonic()
    timer = None
    if delay <= 0:
        announce()
    else:
        timer = threading.Timer(delay, announce)
        timer.daemon = True
        timer.start()
    try:
        yield
    finally:
        with lock:
            finished = True
        if timer is not None:
            timer.cancel()
        if announced.is_set():
            seconds = time.monotonic() - started
            print(f"  done in {seconds:.1f} s", file=stream or sys.stderr, flush=True)
