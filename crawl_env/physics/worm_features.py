"""Egocentric features of worm states for observations and rewards (numba, batched).

One call computes, for every worm of a batch, what an env step reports, so the step pays
one kernel call instead of a dozen small numpy calls.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def observe(x, angles, centroid, dt, length, max_speed, obs, reward):
    """Fill ``obs`` and ``reward`` from new positions; update ``angles`` and ``centroid``.

    Parameters
    ----------
    x : (batch, n_nodes, 2) new positions.
    angles : (batch, n_nodes - 2) joint angles of the previous state (in/out).
    centroid : (batch, 2) centroid of the previous state (in/out).
    obs : (batch, >= 2 n_nodes) float32 out: joint angles, joint rates (angle change
        wrapped to [-pi, pi], over ``dt``), heading (tail-to-head unit vector), centroid
        velocity in the heading frame (forward, left; body lengths per time, clipped to
        ``max_speed``). Columns past ``2 n_nodes`` are left alone.
    reward : (batch,) out: centroid displacement along +x in body lengths.
    """
    batch, n_nodes = x.shape[0], x.shape[1]
    n_joints = n_nodes - 2
    two_pi = 2.0 * np.pi
    for w in range(batch):
        for j in range(n_joints):
            ax = x[w, j + 1, 0] - x[w, j, 0]
            ay = x[w, j + 1, 1] - x[w, j, 1]
            bx = x[w, j + 2, 0] - x[w, j + 1, 0]
            by = x[w, j + 2, 1] - x[w, j + 1, 1]
            theta = np.arctan2(ax * by - ay * bx, ax * bx + ay * by)
            turn = theta - angles[w, j]
            turn -= two_pi * np.round(turn / two_pi)
            obs[w, j] = theta
            obs[w, n_joints + j] = turn / dt
            angles[w, j] = theta
        cx = 0.0
        cy = 0.0
        for i in range(n_nodes):
            cx += x[w, i, 0]
            cy += x[w, i, 1]
        cx /= n_nodes
        cy /= n_nodes
        hx = x[w, 0, 0] - x[w, n_nodes - 1, 0]
        hy = x[w, 0, 1] - x[w, n_nodes - 1, 1]
        norm = max(np.sqrt(hx * hx + hy * hy), 1e-12)
        hx /= norm
        hy /= norm
        vx = (cx - centroid[w, 0]) / (dt * length)
        vy = (cy - centroid[w, 1]) / (dt * length)
        k = 2 * n_joints
        obs[w, k] = hx
        obs[w, k + 1] = hy
        obs[w, k + 2] = min(max(hx * vx + hy * vy, -max_speed), max_speed)
        obs[w, k + 3] = min(max(-hy * vx + hx * vy, -max_speed), max_speed)
        reward[w] = (cx - centroid[w, 0]) / length
        centroid[w, 0] = cx
        centroid[w, 1] = cy
