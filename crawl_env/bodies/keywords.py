"""The keywords of each env, their valid ranges, and the checks that enforce them.

Every env and native vector env is built from a batch core (``crawl_env.tasks.base.TaskCore``:
a body and a task). Its keywords are the signature of the body's ``configure`` (the pure
function that resolves them into the body's parameters and actuation, e.g.
``crawl_env.bodies.worm_config.worm_config``) followed by the task's ``__init__`` after
``body``. Two checks run at construction:

* ``check_keyword_names``: a keyword outside those signatures is a ``TypeError`` that names
  the env class the user asked for, suggests the closest valid keyword (``difflib``) and
  lists them all.
* ``check_ranges``: each value against its range in the body's or the task's table (one
  table per body, beside it: ``bodies.worm_config.WORM_RANGES``,
  ``bodies.sheet_config.SHEET_RANGES``; their physical entries are the physics parameters'
  own, ``physics.worm.step.PARAM_RANGES`` and ``physics.sheet.params.PARAM_RANGES``), a
  ``ValueError`` naming the keyword, the range and the value. The body's ``configure`` then
  checks the ranges that depend on other keywords (the reset noise against the segment or
  cell size, ``n_bands <= nx``, the Nyquist limits of the wave, the sheet's step against its
  viscous time).

The ranges keep every step's arithmetic finite: lengths, stiffnesses, frictions and times
are at most ``1e6`` and at least ``1e-6`` of their unit (products of a few of them stay far
from overflow and underflow), counts are bounded so that one step stays a bounded amount
of work. ``tests/envs/test_keywords.py`` draws every keyword of each signature across and
beyond these ranges (hypothesis) and asserts a ``ValueError`` naming a keyword, or finite
steps; a keyword added to a signature without a range fails that test.
"""

from __future__ import annotations

import difflib

from crawl_env.physics.checks import (  # the range types, for the tables of bodies and tasks
    SCALE,
    Choice,
    Flag,
    Int,
    Real,
    check_ranges,
)

__all__ = [
    "SCALE",
    "Choice",
    "Flag",
    "Int",
    "Real",
    "check_keyword_names",
    "check_ranges",
    "keyword_names",
]


def keyword_names(core_class) -> list[str]:
    """The keywords of a batch core (``crawl_env.tasks.base.TaskCore``): its body's, then
    its task's."""
    return core_class.keywords()


def check_keyword_names(owner: str, core_class, kwargs: dict, extra: tuple[str, ...]) -> None:
    """Raise ``TypeError`` for a keyword neither of ``core_class`` nor in ``extra``.

    ``owner`` is the class the user asked for (``WormEnv``, ``SheetVectorEnv``, ...); the
    message suggests the closest valid keyword and lists them all.
    """
    valid = sorted({*keyword_names(core_class), *extra})
    for name in kwargs:
        if name not in valid:
            close = difflib.get_close_matches(str(name), valid, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise TypeError(
                f"{owner} got an unexpected keyword argument {name!r}{hint}; "
                f"valid keywords: {', '.join(valid)}"
            )
