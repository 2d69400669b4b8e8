"""The installed package: every source folder ships, under its import name."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

try:
    import tomllib
except ImportError:  # Python 3.10
    from pip._vendor import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]
CODE = {"crawl_env": "crawl_env", "agents": "crawl_agents"}  # folder: import name
DATA = {"configs": "crawl_agents.configs"}  # folders of data files, shipped as packages


def packages_of(folder: str, name: str, code: bool) -> dict[str, Path]:
    """Import name: directory, of every package under ``folder`` (code: those with an
    ``__init__.py``; data: every directory)."""
    root = ROOT / folder
    directories = (
        [init.parent for init in root.rglob("__init__.py")]
        if code
        else [root, *(p for p in root.rglob("*") if p.is_dir())]
    )
    return {".".join((name, *d.relative_to(root).parts)): d for d in directories}


def test_every_package_and_data_folder_is_listed_for_the_wheel():
    setuptools = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    code = {k: v for f, n in CODE.items() for k, v in packages_of(f, n, True).items()}
    data = {k: v for f, n in DATA.items() for k, v in packages_of(f, n, False).items()}
    assert sorted(setuptools["packages"]) == sorted({**code, **data})
    assert setuptools["package-dir"] == {
        "crawl_agents": "agents",
        "crawl_agents.configs": "configs",
    }
    for name, directory in data.items():  # every data file matches a package-data pattern
        files = (p for p in directory.iterdir() if p.is_file() and p.name != "__init__.py")
        suffixes = {p.suffix for p in files}
        assert suffixes <= {pattern.lstrip("*") for pattern in setuptools["package-data"][name]}


def test_no_module_imports_the_agents_folder_by_its_folder_name():
    # "agents" is only the repository's folder; importing it by that name would load a
    # second copy of every module beside crawl_agents (and collide with PyPI's "agents")
    pattern = re.compile(r"^\s*(from agents[. ]|import agents\b)", re.M)
    offenders = [
        str(path.relative_to(ROOT))
        for folder in ("crawl_env", "agents", "tests", "benchmarks")
        for path in (ROOT / folder).rglob("*.py")
        if pattern.search(path.read_text())
    ]
    assert offenders == []


def test_the_sb3_adapter_is_importable_from_the_package_without_loading_sb3_first():
    code = (
        "import sys, crawl_agents; loaded = 'stable_baselines3' in sys.modules; "
        "from crawl_agents import SB3VecEnv; from crawl_agents.vec_env import SB3VecEnv as S; "
        "assert not loaded and SB3VecEnv is S"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
