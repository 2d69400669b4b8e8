"""Argument checks shared by the physics parameters and the environments.

Every check raises ``ValueError`` naming the parameter, the valid range and the value
received, so that a bad configuration fails at construction, not as a NaN later.

A *range table* maps names to ``Real``, ``Int``, ``Choice`` or ``Flag`` (``check_ranges``
checks a mapping of values against it). Each physical parameter's range is written once,
in the table of its parameters (``physics.worm.step.PARAM_RANGES``,
``physics.sheet.params.PARAM_RANGES``); a body's keyword table
(``crawl_env.bodies.worm_config.WORM_RANGES``, ...) takes those entries from there and adds its
actuation's, so the physics and the env can never accept different values.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

SCALE = 1e6  # dimensional parameters lie in [1 / SCALE, SCALE]


def check_int(name: str, value, minimum: int, maximum: int | None = None) -> int:
    """Return ``value`` as an int, or raise if it is not an integer in [minimum, maximum]."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name} must be an integer, got {value!r}")
    if value < minimum or (maximum is not None and value > maximum):
        upper = "" if maximum is None else f" and <= {maximum}"
        raise ValueError(f"{name} must be >= {minimum}{upper}, got {value}")
    return int(value)


def check_real(
    name: str,
    value,
    *,
    low: float = -math.inf,
    high: float = math.inf,
    low_open: bool = False,
    high_open: bool = False,
) -> float:
    """Return ``value`` as a float, or raise if it is not a finite number in the interval.

    ``low_open``/``high_open`` exclude the end points: ``check_real("dt", dt, low=0,
    low_open=True)`` accepts ``dt > 0`` only.
    """
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"{name} must be a real number, got {value!r}")
    value = float(value)
    below = value <= low if low_open else value < low
    above = value >= high if high_open else value > high
    if not math.isfinite(value) or below or above:
        left = "(" if low_open else "["
        right = ")" if high_open else "]"
        raise ValueError(f"{name} must be finite and in {left}{low}, {high}{right}, got {value}")
    return value


def check_positive(name: str, value) -> float:
    """Return ``value`` as a float, or raise if it is not finite and > 0."""
    return check_real(name, value, low=0.0, low_open=True)


def check_action(action, shape: tuple[int, ...]) -> np.ndarray:
    """Return ``action`` as float64 clipped to [-1, 1]; raise on a wrong type, a wrong shape
    or NaN/inf.

    Real numbers (integer or floating dtypes) are accepted; booleans, complex numbers,
    strings and object arrays are not. Finite values outside [-1, 1] are clipped, not
    rejected: that is the documented contract of every crawl_env action space.
    """
    raw = np.asarray(action)
    if raw.dtype.kind not in "iuf":
        raise ValueError(f"action must be an array of real numbers, got dtype {raw.dtype}")
    a = raw.astype(np.float64, copy=False)
    if a.shape != shape:
        raise ValueError(f"action must have shape {shape}, got {a.shape}")
    if not np.isfinite(a).all():
        raise ValueError(f"action must be finite (no NaN or inf), got {a}")
    clipped = np.maximum(a, -1.0)  # a new array: the caller's action is left alone
    return np.minimum(clipped, 1.0, out=clipped)


@dataclass(frozen=True)
class Real:
    """A finite real in ``[low, high]`` (``low_open``/``high_open`` exclude an end);
    ``optional``: ``None`` is allowed (the caller then picks the default)."""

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
    """An integer in ``[low, high]`` (no upper bound if ``high`` is None)."""

    low: int
    high: int | None = None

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


def check_ranges(ranges: dict, values: dict) -> None:
    """Check every name of ``ranges`` present in ``values`` against its range."""
    for name, valid in ranges.items():
        if name in values:
            valid.check(name, values[name])
