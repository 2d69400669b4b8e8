"""A slow step says what it is doing on stderr; a quick one says nothing."""

from __future__ import annotations

import io
import threading

from crawl_agents.phases import phase


def test_a_step_known_to_be_long_is_announced_at_once_and_its_end_said():
    stream = io.StringIO()
    with phase("computing the optimum", announce_after=0.0, stream=stream):
        assert stream.getvalue() == "computing the optimum ...\n"
    assert stream.getvalue().splitlines()[1].startswith("  done in ")


def test_a_step_that_ends_before_its_delay_says_nothing():
    stream = io.StringIO()
    with phase("compiling kernels", announce_after=3600.0, stream=stream):
        pass
    assert stream.getvalue() == ""


def test_a_step_still_running_after_its_delay_is_announced_while_it_runs():
    said = threading.Event()

    class Stream(io.StringIO):
        def write(self, text):
            said.set()
            return super().write(text)

    stream = Stream()
    with phase("compiling kernels", announce_after=0.01, stream=stream):
        assert said.wait(timeout=60.0)  # the block goes on until the timer has spoken
        assert stream.getvalue() == "compiling kernels ...\n"
    assert "done in" in stream.getvalue()


def test_messages_go_to_stderr_by_default(capsys):
    with phase("searching the best gait", announce_after=0.0):
        pass
    out, err = capsys.readouterr()
    assert out == "" and err.startswith("searching the best gait ...\n")


def test_training_and_evaluation_say_when_they_compile_kernels(tmp_path, monkeypatch, capsys):
    """Every phase announced at once (as on a cold numba cache, where the first step takes
    a minute or more): compiling, then the run; evaluation compiles its env too."""
    from crawl_agents import phases
    from crawl_agents.cli import main
    from tests.agents.helpers import new_run

    monkeypatch.setattr(phases, "ANNOUNCE_AFTER", 0.0)
    config = new_run(tmp_path / "config") / "config.yaml"
    main(["train", str(config), "--out", str(tmp_path / "runs"), "--no-progress"])
    err = capsys.readouterr().err
    assert err.startswith("compiling the physics kernels on first use (once, up to a few")
    (run_dir,) = (tmp_path / "runs").iterdir()
    main(["eval", str(run_dir), "--episodes", "1", "--no-optimum"])
    assert "compiling the physics kernels" in capsys.readouterr().err


def test_the_baseline_search_is_announced(monkeypatch, capsys):
    from crawl_agents import baseline, phases

    monkeypatch.setattr(phases, "ANNOUNCE_AFTER", 0.0)
    monkeypatch.setattr(baseline, "best_for", lambda *_: None)
    assert baseline.load_or_compute_best(None, "crawl_env/Worm-v0", {}) is None
    assert capsys.readouterr().err.startswith("searching the best open-loop gait of this env")
