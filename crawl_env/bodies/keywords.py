"""The keywords of each body's env, their valid ranges, and the checks that enforce them.

Every env and native vector env is built from a batch core (``crawl_env.tasks.base.TaskCore``:
a body and a task) whose bodies' and tasks' ``__init__`` signatures *are* the list of
keywords. Two checks run at construction:

* ``check_keyword_names``: a keyword outside that signature is a ``TypeError`` that names
  the env class the user asked for, suggests the closest valid keyword (``difflib``) and
  lists them all.
* ``check_ranges``: each value against its range in the body's table below, a
  ``ValueError`` naming the keyword, the range and the value. The bodies then check
  the ranges that depend on other keywords (the reset noise against the segment or cell
  size, ``n_bands <= nx``, the Nyquist limits of the wave, the sheet's step against its
  viscous time).

The ranges keep every step's arithmetic finite: lengths, stiffnesses, frictions and times
are at most ``1e6`` and at least ``1e-6`` of their unit (products of a few of them stay far
from overflow and underflow), counts are bounded so that one step stays a bounded amount
of work. ``tests/envs/test_keywords.py`` draws every keyword of each signature across and
beyond these ranges (hypothesis) and asserts a ``ValueError`` naming a keyword, or finite
steps; a keyword added to a signature without a range here fails that test.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass

from crawl_env.physics.checks import check_int, check_real
from crawl_env.physics.friction import FRICTION_PRESETS

SCALE = 1e6  # dimensional keywords lie in [1 / SCALE, SCALE]


@dataclass(frozen=True)
class Real:
    """A finite real in ``[low, high]`` (``low_open``/``high_open`` exclude an end);
    ``optional``: ``None`` is allowed (the core then picks the default)."""

    low: float
    high: float
    low_open: bool = False
    high_open: bool = False
    optional: bool = False

    def check(self, name: str, value) -> None:
        if value is None and self.optional:
            return
        check_real(
            name,
            value,
            low=self.low,
            high=self.high,
            low_open=self.low_open,
            high_open=self.high_open,
        )


@dataclass(frozen=True)
class Int:
    """An integer in ``[low, high]``."""

    low: int
    high: int

    def check(self, name: str, value) -> None:
        check_int(name, value, self.low, self.high)


@dataclass(frozen=True)
class Choice:
    """One of the strings ``options`` (compared case-insensitively with ``ignore_case``)."""

    options: tuple[str, ...]
    ignore_case: bool = False

    def check(self, name: str, value) -> None:
        if isinstance(value, str) and self.ignore_case:
            value = value.lower()
        if not isinstance(value, str) or value not in self.options:
            raise ValueError(f"{name} must be one of {list(self.options)}, got {value!r}")


@dataclass(frozen=True)
class Flag:
    """``True`` or ``False``."""

    def check(self, name: str, value) -> None:
        if not isinstance(value, bool):
            raise ValueError(f"{name} must be True or False, got {value!r}")


POSITIVE = Real(1.0 / SCALE, SCALE)

WORM_RANGES = {
    "n_segments": Int(2, 200),
    "length": POSITIVE,
    "stretch_stiffness": POSITIVE,
    "bend_stiffness": POSITIVE,
    "friction": Choice(tuple(FRICTION_PRESETS), ignore_case=True),
    "mu_t": Real(1.0 / SCALE, SCALE, optional=True),
    "mu_n": Real(1.0 / SCALE, SCALE, optional=True),
    "max_moment": POSITIVE,
    "dt": POSITIVE,
    "action_mode": Choice(("moments", "wave")),
    "omega_max": Real(0.0, SCALE, low_open=True, optional=True),  # and <= pi / dt
    "k_max": Real(0.0, SCALE, low_open=True, optional=True),  # and <= pi n / L
    "wave_time_constant": Real(0.0, SCALE),
    "reset_noise_scale": Real(0.0, 0.1, optional=True),  # and <= a tenth of a segment
    "n_substeps": Int(1, 64),
    "newton_tol": Real(1e-15, 1e-3),
    "friction_control": Flag(),
    "min_friction": Real(0.0, 1.0),
}

SHEET_RANGES = {
    "nx": Int(1, 64),
    "ny": Int(1, 64),
    "n_bands": Int(1, 64),  # and <= nx
    "length": POSITIVE,
    "youngs_modulus": POSITIVE,
    # nu -> -1 makes the shear modulus E / (2 (1 + nu)) blow up: the step's Cholesky fails
    "poisson_ratio": Real(-0.99, 0.5, high_open=True),
    "mu": POSITIVE,
    "max_contraction": Real(0.0, 1.0, high_open=True),
    "friction_control": Flag(),
    "min_friction": Real(0.0, 1.0),
    "dt": POSITIVE,  # and <= 1e4 viscous times mu L^2 / E (bodies.sheet.MAX_VISCOUS_STEPS)
    "reset_noise_scale": Real(0.0, 0.1, optional=True),  # and <= a tenth of a cell
    "n_substeps": Int(1, 64),
    "kinematics": Choice(("linear", "finite")),
    "contraction": Choice(("isotropic", "isochoric")),  # isochoric: finite only
    "newton_tol": Real(1e-15, 1e-3),  # finite only
}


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


def check_ranges(ranges: dict, values: dict) -> None:
    """Check every keyword of ``ranges`` present in ``values`` against its range."""
    for name, valid in ranges.items():
        if name in values:
            valid.check(name, values[name])
