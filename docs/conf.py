"""Sphinx configuration of the crawl-env site (``make docs``).

Before Sphinx reads a page, two scripts beside this file generate what the pages include:
``_scripts/env_pages.py`` (a page per registered id, from its docstring) and
``_scripts/views.py`` (Markdown tables and named numbers, from the result files under
``results/`` that ``_scripts/results.py`` regenerates). Tutorials are MyST-NB pages,
executed at every build; an error in a cell fails the build.
"""

from __future__ import annotations

import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
sys.path.insert(0, str(DOCS / "_scripts"))

import env_pages  # noqa: E402
import views  # noqa: E402

import crawl_env  # noqa: E402

project = "crawl-env"
author = "The crawl-env developers"
copyright = "2026, the crawl-env developers (MIT licence)"
release = version = crawl_env.__version__

extensions = ["myst_nb", "sphinxarg.ext", "sphinx_copybutton"]
source_suffix = {".md": "myst-nb"}
exclude_patterns = [
    "_build",
    "_generated",
    "_scripts",
    "jupyter_execute",
    "envs/generated/_*",
    "results/*/*",
    "figures",
]
nitpicky = True
smartquotes = False  # --options and "quotes" as typed, in the CLI reference too

myst_enable_extensions = ["colon_fence", "deflist", "substitution"]
myst_heading_anchors = 3
myst_substitutions = views.substitutions(DOCS)

nb_execution_mode = "force"  # every tutorial runs at every build
nb_execution_raise_on_error = True  # and a failing cell fails the build
nb_execution_timeout = 120

html_theme = "furo"
html_title = f"crawl-env {release}"
html_static_path: list[str] = []
html_show_sourcelink = False

env_pages.write_pages(DOCS)
views.write_tables(DOCS)
