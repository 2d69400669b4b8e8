"""Progress you can see anywhere: a line at a fixed interval off a terminal, a bar that counts
towards the total on one."""

from __future__ import annotations

import io
import re
from types import SimpleNamespace

from crawl_agents.config import config_from_dict
from crawl_agents.progress import ProgressCallback, progress_line
from crawl_agents.train import train
from tests.agents.helpers import TINY, new_run

LINE = re.compile(
    r"progress [\d,]+/512 steps \(\d+\.\d%\) \| [\d,]+ steps/s \| elapsed \d:\d\d:\d\d \| "
    r"eta (\d:\d\d:\d\d|\?) \| last eval (-|-?\d\.\d{3} L/s) \| solver failures 0"
)


def test_the_progress_line_shows_steps_rate_elapsed_eta_last_evaluation_and_failures():
    assert progress_line(12_288, 600_000, 1234.4, 10.2, "1.234 L/s", 3) == (
        "progress 12,288/600,000 steps (2.0%) | 1,234 steps/s | elapsed 0:00:10 | eta 0:07:56"
        " | last eval 1.234 L/s | solver failures 3"
    )


def test_off_a_terminal_training_prints_progress_lines_and_a_last_one_at_the_end(tmp_path, capsys):
    cfg = {**TINY, "checkpoint_freq": 0}
    train(config_from_dict(cfg), new_run(tmp_path, **cfg), progress="auto", progress_every=0.05)
    lines = [line for line in capsys.readouterr().out.splitlines() if line.startswith("progress")]
    assert len(lines) >= 2 and all(LINE.fullmatch(line) for line in lines), lines
    assert lines[-1].startswith("progress 512/512 steps (100.0%)")
    assert "last eval - |" not in lines[-1]  # the evaluation at 256 steps is shown


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_on_a_terminal_the_bar_counts_towards_the_total_after_a_resume():
    run = SimpleNamespace(last_eval_text=lambda: "-", solver_failures=0, wall_clock=lambda: 0.0)
    stream = Terminal()
    callback = ProgressCallback(run, total=1024, mode="auto", stream=stream)
    callback.model = SimpleNamespace(num_timesteps=512)  # resumed at 512 of 1024 steps
    callback.on_training_start({}, {})
    assert callback.mode == "bar" and (callback.bar.n, callback.bar.total) == (512, 1024)
    callback.model.num_timesteps = 768
    callback.on_step()
    assert callback.bar.n == 768
    callback.on_training_end()
    assert "75%" in stream.getvalue() and "768/1.02k" in stream.getvalue()


def test_the_rate_and_eta_are_not_measured_across_the_first_step(monkeypatch):
    """The first step compiles the kernels (86 s on a cold cache): the first line's rate is
    that of the steps after it, 1,000 steps/s, and its ETA follows."""
    now = [0.0]
    monkeypatch.setattr("crawl_agents.progress.time", SimpleNamespace(monotonic=lambda: now[0]))
    run = SimpleNamespace(last_eval_text=lambda: "-", solver_failures=0, wall_clock=lambda: 116)
    stream = io.StringIO()
    callback = ProgressCallback(run, total=600_064, mode="lines", every=30.0, stream=stream)
    callback.model = SimpleNamespace(num_timesteps=0)
    callback.on_training_start({}, {})
    now[0], callback.model.num_timesteps = 86.0, 64
    callback.on_step()  # the first step, compiled
    now[0], callback.model.num_timesteps = 116.0, 64 + 30_000
    callback.on_step()  # 30,000 steps in 30 s
    assert stream.getvalue() == (
        "progress 30,064/600,064 steps (5.0%) | 1,000 steps/s | elapsed 0:01:56 | eta 0:09:30"
        " | last eval - | solver failures 0\n"
    )
