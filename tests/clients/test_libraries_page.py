"""Every snippet of ``docs/guide/libraries.md`` runs as written, each in a fresh interpreter
(a block whose first line is ``# library: NAME``). The RLlib snippet needs ``ray[rllib]``,
which pins its own Gymnasium: ``make test-rllib`` runs it in a venv of its own and sets
``CRAWL_REQUIRE_RLLIB=1``, which turns its skip elsewhere into a failure."""

from __future__ import annotations

import importlib.util
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

PAGE = Path(__file__).resolve().parents[2] / "docs" / "guide" / "libraries.md"
BLOCK = re.compile(r"^```python\n(# library: (\S+)\n.*?)^```$", re.M | re.S)
SNIPPETS = {name: code for code, name in BLOCK.findall(PAGE.read_text())}
NEEDS = {"torchrl": "torchrl", "skrl": "skrl", "stable-baselines3": "stable_baselines3",
         "cleanrl": "torch", "rllib": "ray.rllib"}  # fmt: skip


def available(module: str) -> bool:
    """``module`` imports here (``ray.rllib``: in a fresh interpreter, for the ray wheel
    ships it without the packages ``ray[rllib]`` adds)."""
    if module == "ray.rllib":
        return subprocess.run([sys.executable, "-c", f"import {module}"]).returncode == 0
    try:
        return importlib.util.find_spec(module) is not None
    except ModuleNotFoundError:  # a parent package is missing
        return False


def test_the_page_has_a_snippet_for_every_library():
    assert set(SNIPPETS) == {"gymnasium", "gymnasium-vector-wrappers", *NEEDS}


@pytest.mark.parametrize("name", sorted(SNIPPETS))
def test_a_snippet_of_the_libraries_page_runs(name):
    module = NEEDS.get(name)
    if module and not available(module):
        if name == "rllib" and not os.environ.get("CRAWL_REQUIRE_RLLIB"):
            pytest.skip("ray[rllib] pins its own Gymnasium: run make test-rllib")
        pytest.fail(f"the {name} snippet needs {module}: install the clients extra")
    done = subprocess.run([sys.executable, "-c", SNIPPETS[name]], capture_output=True,
                          text=True, timeout=600, cwd=PAGE.parents[2])  # fmt: skip
    assert done.returncode == 0, done.stderr[-3000:]
    assert done.stdout.strip()  # each snippet prints what it made
