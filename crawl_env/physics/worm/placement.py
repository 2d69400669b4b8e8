"""Where the worm lies on its substrate: the stress-free reset in contact, and what each node
feels and where it is in 3-D (for observations and the render).

The reset on a surface is a discrete geodesic: from the middle node (where the flat reset
has it) the chain is shot node by node toward the head and toward the tail, each new node
``l0`` away from the last in 3-D and keeping the joint straight within the tangent plane
(``n_i . (a x b) = 0``, the bending measure of ``worm.surface``). Every spring is at rest
length and every joint at zero bending: the worm is stress-free and, as its nodes are chart
points, in contact. On the plane it is ``straight_positions`` exactly.
"""

from __future__ import annotations

import math

import numpy as np

from crawl_env.physics.substrate import as_substrate
from crawl_env.physics.worm.step import WormParams, straight_positions

SHOOT_TOL = 1e-14  # in rest lengths: a node of the reset solves its two conditions to this
SHOOT_ITER = 50


def resting_positions(params: WormParams, substrate=None, heading: float = 0.0) -> np.ndarray:
    """The stress-free reset on ``substrate`` (the ``substrate=`` keyword's values), head
    along ``heading`` (radians from the chart's ``+x``) at the middle node: ``(n_nodes, 2)``
    chart coordinates. ``ValueError`` if the worm's nodes cannot resolve the substrate
    (``Substrate.check_resolution``) or the surface bends too sharply for the chain."""
    substrate = as_substrate(substrate)
    substrate.check_resolution(params.rest_length, params.length)
    surface = substrate.surface
    flat = straight_positions(params)
    c, s = math.cos(heading), math.sin(heading)
    if surface.is_flat:
        return flat if heading == 0.0 else flat @ np.array([[c, s], [-s, c]])
    n, mid, l0 = params.n_nodes, params.n_segments // 2, params.rest_length
    q = np.empty((n, 2))
    q[mid] = flat[mid, 0] * np.array([c, s])
    X, J, _ = surface.evaluate(q[mid])
    normal, _, _ = surface.normals(q[mid])
    tangent = J @ np.array([c, s])
    tangent /= np.linalg.norm(tangent)
    across = np.cross(normal, tangent)  # the first neighbours stay in the plane (t, n)
    for side, end in ((-1, -1), (1, n)):  # toward the head (node 0), toward the tail
        guess = q[mid] - side * l0 * np.array([c, s]) / np.linalg.norm(J @ [c, s])
        q[mid + side] = _shoot(surface, X, across, guess, l0)
        for j in range(mid + 2 * side, end, side):
            joint, beyond = j - side, j - 2 * side
            Xj, _, _ = surface.evaluate(q[joint])
            Xb, _, _ = surface.evaluate(q[beyond])
            nj, _, _ = surface.normals(q[joint])
            plane = np.cross(Xj - Xb, nj)  # n . (a x b) = 0: the new chord in the plane (b, n)
            q[j] = _shoot(surface, Xj, plane, 2.0 * q[joint] - q[beyond], l0)
    return q


def _shoot(surface, origin: np.ndarray, plane: np.ndarray, guess: np.ndarray, l0: float):
    """The chart point ``q`` with ``|X(q) - origin| = l0`` and ``(X(q) - origin) . plane = 0``,
    by Newton's method from ``guess`` (``plane`` normalised: both residuals are lengths,
    tested against ``SHOOT_TOL * l0`` at any scale of the body)."""
    plane = plane / np.linalg.norm(plane)
    q = np.array(guess, dtype=np.float64)
    for _ in range(SHOOT_ITER):
        X, J, _ = surface.evaluate(q)
        d = X - origin
        length = np.linalg.norm(d)
        residual = np.array([length - l0, d @ plane])
        if np.abs(residual).max() <= SHOOT_TOL * l0:
            return q
        jacobian = np.stack([d @ J / length, plane @ J])
        q -= np.linalg.solve(jacobian, residual)
    raise ValueError(f"cannot lay a worm of rest length {l0} on {surface!r}: it bends too sharply")


def contact_weights(friction, x, substrate=None) -> np.ndarray:
    """``w_i m(q_i)``, ``(batch, n_nodes)``: the weights of the friction-weighted (contact)
    centroid, for per-node multipliers ``friction: (batch, n_nodes)`` (None: 1) at ``x:
    (batch, n_nodes, 2)``."""
    m, _ = as_substrate(substrate).friction.evaluate(x)
    return m if friction is None else m * np.asarray(friction, dtype=np.float64)


def surface_points(x, substrate=None) -> tuple[np.ndarray, np.ndarray]:
    """The nodes in 3-D and the surface's unit normals under them, ``(..., n_nodes, 3)``
    each, for chart coordinates ``x: (..., n_nodes, 2)`` (the render's input)."""
    surface = as_substrate(substrate).surface
    X, _, _ = surface.evaluate(x)
    normal, _, _ = surface.normals(x)
    return X, normal


def felt(x, substrate=None) -> tuple[np.ndarray, np.ndarray]:
    """What each node feels, for an observation: the friction field's multiplier ``m:
    (..., n_nodes)`` and the slope of the ground under it, ``(..., n_nodes, 2)``: the
    horizontal components of the unit normal, negated (``grad h / |N|`` under a height
    field, zero on the plane)."""
    sub = as_substrate(substrate)
    m, _ = sub.friction.evaluate(x)
    normal, _, _ = sub.surface.normals(x)
    return m, -normal[..., :2]
