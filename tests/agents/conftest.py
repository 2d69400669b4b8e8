"""Fixtures of the agent tests: one finished tiny run, trained once, copied per test."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from crawl_agents.config import config_from_dict
from crawl_agents.train import train
from tests.agents.helpers import TINY, new_run


@pytest.fixture(scope="session")
def trained(tmp_path_factory) -> Path:
    """A finished TINY run (checkpoint/, checkpoint.prev/, TensorBoard logs, metrics); never
    changed: a test takes its own copy, ``run_dir``."""
    run_dir = new_run(tmp_path_factory.mktemp("trained") / "run")
    train(config_from_dict(TINY), run_dir, progress="none")
    return run_dir


@pytest.fixture
def run_dir(trained, tmp_path) -> Path:
    """A copy of ``trained`` of the test's own."""
    return Path(shutil.copytree(trained, tmp_path / "run"))
