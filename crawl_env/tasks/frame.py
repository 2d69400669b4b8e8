"""The worm's body frame for tasks that steer: its rear-to-front axis and how far it turned.

The *axis* of a chain of nodes ``x_0 .. x_{m-1}`` (node 0 the head) is the vector from the
centroid of its rear half to the centroid of its front half. The halves split the nodes
evenly: node ``i`` covers ``[i, i + 1)`` of ``[0, m)``, the front half is ``[0, m/2)``, so
for an odd count the middle node counts half to each (weights ``clip(m/2 - i, 0, 1)`` and
``clip(i + 1 - m/2, 0, 1)``, each summing to ``m/2``). Unlike the tail-to-head chord, the
axis averages over the whole body: a bent head or tail tilts it only as much as it moves
half the body's nodes.

The *heading angle* is the axis' angle, unwrapped: each step adds the signed angle from
the old axis to the new, ``atan2(old x new, old . new)`` in ``[-pi, pi]``, so a body that
turns twice round has turned ``4 pi``. A step that leaves the body where it was (a failed
solver step) turns it by exactly 0; an axis of zero length (the halves' centroids on top of
each other, a body folded onto itself) turns it by 0 as well, never by NaN.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def measure_axis(x, axis, angle, rotation, moving):
    """Axes of ``x: (N, m, 2)`` into ``axis: (N, 2)``. ``moving``: ``rotation: (N,)`` is
    the signed angle from the previous axis, added to the unwrapped ``angle: (N,)``;
    otherwise (a reset) ``angle`` is the axis' angle in ``(-pi, pi]`` and ``rotation`` 0."""
    m = x.shape[1]
    half = 0.5 * m
    for w in range(x.shape[0]):
        fx = 0.0
        fy = 0.0
        rx = 0.0
        ry = 0.0
        for i in range(m):
            front = min(max(half - i, 0.0), 1.0)
            rear = min(max(i + 1.0 - half, 0.0), 1.0)
            fx += front * x[w, i, 0]
            fy += front * x[w, i, 1]
            rx += rear * x[w, i, 0]
            ry += rear * x[w, i, 1]
        ax = (fx - rx) / half
        ay = (fy - ry) / half
        if moving:
            ox = axis[w, 0]
            oy = axis[w, 1]
            turn = np.arctan2(ox * ay - oy * ax, ox * ax + oy * ay)
            rotation[w] = turn
            angle[w] += turn
        else:
            rotation[w] = 0.0
            angle[w] = np.arctan2(ay, ax)
        axis[w, 0] = ax
        axis[w, 1] = ay


@njit(cache=True)
def in_frame(ax, ay, vx, vy, bound):
    """``(vx, vy)`` in the frame of the unit vector ``(ax, ay)``: along it (forward) and to
    its left, each clipped to ``[-bound, bound]``."""
    forward = min(max(ax * vx + ay * vy, -bound), bound)
    left = min(max(-ay * vx + ax * vy, -bound), bound)
    return forward, left


@njit(cache=True)
def to_body_frame(vectors, axis, scale, bound, out):
    """``vectors: (N, 2) / scale`` in the frame of ``axis: (N, 2)``, each component clipped
    to ``[-bound, bound]``: ``out[:, 0]`` along the axis (forward), ``out[:, 1]`` to its
    left. A zero axis is taken as ``+x``."""
    for w in range(vectors.shape[0]):
        ax = axis[w, 0]
        ay = axis[w, 1]
        norm = np.sqrt(ax * ax + ay * ay)
        if norm > 0.0:
            ax /= norm
            ay /= norm
        else:
            ax = 1.0
            ay = 0.0
        vx = vectors[w, 0] / scale
        vy = vectors[w, 1] / scale
        out[w, 0], out[w, 1] = in_frame(ax, ay, vx, vy, bound)


class BodyAxis:
    """The axis and heading angle of ``num`` worms (see the module docstring).

    Buffers: ``axis: (N, 2)`` (rear-to-front vector, not normalised), ``angle: (N,)`` (the
    unwrapped heading angle, rad), ``rotation: (N,)`` (the last step's turn, rad).
    """

    def __init__(self, num: int):
        self.axis = np.zeros((num, 2))
        self.angle = np.zeros(num)
        self.rotation = np.zeros(num)

    def measure(self, positions: np.ndarray, rows, moving: bool) -> None:
        """Measure bodies ``rows`` of ``positions: (N, m, 2)`` after a step (``moving``) or
        a reset."""
        measure_axis(
            positions[rows], self.axis[rows], self.angle[rows], self.rotation[rows], moving
        )
