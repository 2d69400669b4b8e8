"""Forward: crawl along +x. The task of ``Worm-v0``, ``WormWave-v1`` and ``Sheet-v0``.

Reward: the displacement of the body centroid along +x in body lengths (the return is the
net displacement), plus ``-ctrl_cost_weight |a|^2`` (``ctrl_cost_weight`` is 0 by default,
so that under isotropic friction the return is exactly zero). Observation: for a body with
a heading (the worm) the heading and the centroid velocity in its frame (forward, left; in
body lengths per unit time, clipped to ``MAX_SPEED``); for a body without (the sheet) the
centroid velocity along x and y. Never terminates.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from crawl_env.bodies.buffers import row_taker
from crawl_env.bodies.keywords import SCALE, Real, check_ranges
from crawl_env.tasks.base import Progress
from crawl_env.tasks.frame import in_frame

FORWARD_RANGES = {"ctrl_cost_weight": Real(0.0, SCALE)}  # see crawl_env.bodies.keywords
MAX_SPEED = 100.0  # observed egocentric speed is clipped to this, body lengths per unit time
UNBOUNDED = float(np.finfo(np.float32).max)  # finite stand-in for an unbounded entry


@njit(cache=True)
def _squares(actions, w):
    """``|a_w|^2``, row ``w`` of ``actions`` summed in order."""
    squares = 0.0
    for k in range(actions.shape[1]):
        squares += actions[w, k] * actions[w, k]
    return squares


@njit(cache=True)
def control_cost(actions, weight, out):
    """``out = -weight |a|^2`` per row of ``actions`` (the steering tasks' cost term)."""
    for w in range(actions.shape[0]):
        out[w] = -weight * _squares(actions, w)


@njit(cache=True)
def _forward(centroid, previous, heading, actions, dt, length, max_speed, weight, obs, terms):
    """One pass over the bodies: the task's observation ``obs`` (with a ``heading``: the
    heading and the velocity in its frame, clipped to ``max_speed``; without: the velocity
    along x and y) and ``terms: (N, 4)`` = reward, forward displacement (body lengths),
    control cost, x velocity."""
    for w in range(centroid.shape[0]):
        dx = centroid[w, 0] - previous[w, 0]
        forward = dx / length
        if heading.shape[0] > 0:
            vx = dx / (dt * length)
            vy = (centroid[w, 1] - previous[w, 1]) / (dt * length)
            hx = heading[w, 0]
            hy = heading[w, 1]
            obs[w, 0] = hx
            obs[w, 1] = hy
            obs[w, 2], obs[w, 3] = in_frame(hx, hy, vx, vy, max_speed)
            x_velocity = forward / dt
        else:
            vx = dx / (length * dt)
            obs[w, 0] = vx
            obs[w, 1] = (centroid[w, 1] - previous[w, 1]) / (length * dt)
            x_velocity = vx
        ctrl = -weight * _squares(actions, w)
        terms[w, 0] = forward + ctrl
        terms[w, 1] = forward
        terms[w, 2] = ctrl
        terms[w, 3] = x_velocity


def _column(k: int, doc: str) -> property:
    """Column ``k`` of a task's ``terms: (N, n_terms)``, read as an attribute."""
    return property(lambda task: task.terms[:, k], doc=doc)


class Forward:
    """Crawl along +x (see the module docstring); ``body`` is any ``crawl_env.bodies`` body.

    Buffers: ``reward``, ``reward_forward``, ``reward_ctrl``, ``x_velocity``, ``terminated``
    ``(N,)`` (the first four are the columns of ``terms: (N, 4)``, taken at each read: a
    view kept as an attribute would be cut from ``terms`` by a copy of the task).
    """

    NAME = "forward"
    KEYWORD_RANGES = FORWARD_RANGES
    PROGRESS = Progress("displacement", "L", "speed")
    EVAL_STATISTICS: tuple[str, ...] = ()

    def __init__(self, body, ctrl_cost_weight: float = 0.0):
        check_ranges(FORWARD_RANGES, locals())
        self.body = body
        self.ctrl_cost_weight = float(ctrl_cost_weight)
        self._egocentric = body.heading is not None
        bound = (np.array([1.0, 1.0, MAX_SPEED, MAX_SPEED]) if self._egocentric
                 else np.full(2, UNBOUNDED))  # fmt: skip
        self.obs_bounds = (-bound, bound)
        num = body.num
        self.terms = np.zeros((num, 4))
        self.terminated = np.zeros(num, dtype=bool)
        self._no_heading = np.zeros((0, 2))

    reward = _column(0, "the step's reward ``(N,)``")
    reward_forward = _column(1, "the step's displacement along +x in body lengths ``(N,)``")
    reward_ctrl = _column(2, "the step's control cost ``(N,)``")
    x_velocity = _column(3, "the centroid's velocity along x, body lengths per time ``(N,)``")

    def reset(self, index: int, rng: np.random.Generator) -> None:
        """No state of its own."""

    def progress_reading(self, index: int) -> float:
        """The centroid's x, in body lengths."""
        return float(self.body.centroid[index, 0] / self.body.params.length)

    def observe(self, actions, obs: np.ndarray, rows: slice, moving: bool) -> None:
        """The step's reward terms and the velocity entries of bodies ``rows``."""
        body, p = self.body, self.body.params
        if not moving:
            obs[:] = 0.0
            if self._egocentric:
                obs[:, :2] = body.heading[rows]
            self.terms[rows] = 0.0
            return
        heading = body.heading[rows] if self._egocentric else self._no_heading
        _forward(body.centroid[rows], body.previous_centroid[rows], heading, actions, p.dt,
                 p.length, MAX_SPEED, self.ctrl_cost_weight, obs, self.terms[rows])  # fmt: skip

    def info(self, index: int | None = None) -> dict:
        """``reward_forward``, ``reward_ctrl``, ``x_position``, ``x_velocity``."""
        rows, take = row_taker(index)
        return {
            "reward_forward": take(self.reward_forward[rows]),
            "reward_ctrl": take(self.reward_ctrl[rows]),
            "x_position": take(self.body.centroid[rows, 0]),
            "x_velocity": take(self.x_velocity[rows]),
        }
