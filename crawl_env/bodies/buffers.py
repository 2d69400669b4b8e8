"""Reading the batch cores' buffers for ``info``: what a caller may keep across steps."""

from __future__ import annotations

import numpy as np


def _own(value):
    """A value of one body that the caller may keep: numpy scalars are immutable, arrays
    (rows of a buffer) are copied."""
    return value.copy() if isinstance(value, np.ndarray) else value


def row_taker(index: int | None):
    """``(rows, take)`` for a core's ``info(index)``: ``buffer[rows]`` selects the whole
    batch (``index`` None) or one body, and ``take`` turns it into a value the caller owns
    (a copy of the batch's rows, or the body's own scalar or array)."""
    if index is None:
        return slice(None), np.copy
    return index, _own
