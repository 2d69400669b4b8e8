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
