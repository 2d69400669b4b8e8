"""Training progress you can see anywhere.

On a terminal a progress bar counts towards the run's total timesteps (after ``--resume``
it starts where the run stands, not at zero). Elsewhere (CI, ``| tee``, a sweep's log) a
compact line is printed at a fixed interval and once at the end (one line)::

    progress 12,288/600,000 steps (2.0%) | 1,234 steps/s | elapsed 0:00:10 | eta 0:07:56 |
    last eval 1.234 L/s | solver failures 0

The rate (and so the ETA) is measured from the end of the first step, which on a cold
numba cache compiles the physics kernels for tens of seconds; before a second step it is 0
and the ETA ``?``.
"""

from __future__ import annotations

import sys
import time

from stable_baselines3.common.callbacks import BaseCallback

MODES = ("auto", "bar", "lines", "none")


def clock_time(seconds: float) -> str:
    """``H:MM:SS``."""
    seconds = max(0, int(round(seconds)))
    return f"{seconds // 3600}:{seconds // 60 % 60:02d}:{seconds % 60:02d}"


def progress_line(
    steps: int, total: int, rate: float, elapsed: float, last_eval: str, failures: int
) -> str:
    """The non-terminal progress line (``rate`` in steps per second, ``elapsed`` in s)."""
    eta = clock_time((total - steps) / rate) if rate > 0 else "?"
    return (
        f"progress {steps:,}/{total:,} steps ({100 * steps / total:.1f}%) | {rate:,.0f} "
        f"steps/s | elapsed {clock_time(elapsed)} | eta {eta} | last eval {last_eval} | "
        f"solver failures {failures}"
    )


class ProgressCallback(BaseCallback):
    """A bar or lines for ``run`` (an ``crawl_agents.train.RunCallback``: wall-clock, last
    evaluation, solver failures) towards ``total`` timesteps.

    ``mode``: ``bar``, ``lines``, ``none``, or ``auto`` (a bar when ``stream`` is a
    terminal, else lines every ``every`` seconds).
    """

    def __init__(self, run, total: int, mode: str = "auto", every: float = 30.0, stream=None):
        super().__init__()
        if mode not in MODES:
            raise ValueError(f"progress mode must be one of {MODES}, got {mode!r}")
        self.run, self.total, self.every = run, total, every
        self.stream = stream if stream is not None else sys.stdout
        if mode == "auto":
            mode = "bar" if self.stream.isatty() else "lines"
        self.mode = mode
        self.bar = None
        self.last_line = time.monotonic()
        self.rate_from = None  # (time, timesteps) at the end of the first step

    def _on_training_start(self) -> None:
        self.last_line = time.monotonic()
        self.rate_from = None
        if self.mode == "bar":
            from tqdm import tqdm

            self.bar = tqdm(
                total=self.total,
                initial=self.num_timesteps,
                unit="step",
                unit_scale=True,
                file=self.stream,
                dynamic_ncols=True,
                smoothing=0.1,
            )

    def _on_step(self) -> bool:
        first = self.rate_from is None
        if first:  # the rate is measured from here: the first step may have compiled kernels
            self.rate_from = (time.monotonic(), self.num_timesteps)
        if self.bar is not None:
            self.bar.update(self.num_timesteps - self.bar.n)
            self.bar.set_postfix_str(
                f"eval {self.run.last_eval_text()}, failures {self.run.solver_failures}",
                refresh=False,
            )
        elif self.mode == "lines" and not first and time.monotonic() - self.last_line >= self.every:
            self.print_line()
        return True

    def _on_training_end(self) -> None:
        if self.mode == "lines":
            self.print_line()
        self.close()

    def print_line(self) -> None:
        self.last_line = now = time.monotonic()
        since, steps = self.rate_from or (now, self.num_timesteps)
        rate = (self.num_timesteps - steps) / (now - since) if now > since else 0.0
        line = progress_line(
            self.num_timesteps,
            self.total,
            rate,
            self.run.wall_clock(),
            self.run.last_eval_text(),
            self.run.solver_failures,
        )
        print(line, file=self.stream, flush=True)

    def close(self) -> None:
        """Finish the bar (before an interruption's last words)."""
        if self.bar is not None:
            self.bar.close()
            self.bar = None
