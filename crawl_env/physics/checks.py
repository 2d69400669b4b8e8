"""Argument checks shared by the physics parameters and the environments.

Every check raises ``ValueError`` naming the parameter, the valid range and the value
received, so that a bad configuration fails at construction, not as a NaN later.
"""

from __future__ import annotations

import math

import numpy as np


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
