"""``crawl`` and each subcommand answer --help."""

from __future__ import annotations

import subprocess
import sys

import pytest

from agents.cli import main


@pytest.mark.parametrize(
    "argv",
    [[], ["train"], ["eval"], ["baseline"], ["baseline", "worm-wave"], ["paper"]],
)
def test_help_exits_cleanly(argv, capsys):
    with pytest.raises(SystemExit) as exit_info:
        main([*argv, "--help"])
    assert exit_info.value.code == 0
    assert "usage: crawl" in capsys.readouterr().out


def test_console_entry_point_runs():
    result = subprocess.run(
        [sys.executable, "-m", "agents.cli", "--help"], capture_output=True, text=True
    )
    assert result.returncode == 0
    assert "train" in result.stdout and "baseline" in result.stdout


def test_train_without_config_or_resume_is_an_error():
    with pytest.raises(SystemExit, match="CONFIG"):
        main(["train"])
