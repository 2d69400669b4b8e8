"""The README quotes result files as they are."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_the_readme_s_demo_output_is_the_file_its_regeneration_writes():
    readme = (ROOT / "README.md").read_text()
    name = "docs/results/agents/eval_worm_ppo.txt"
    after = readme.split(f"`{name}`", 1)[1]
    block = re.search(r"```\n(.*?)```", after, re.S).group(1)
    assert block == (ROOT / name).read_text()
