"""WormGoal-v0: the paper's worm asked to steer to a goal point, as a Gymnasium env."""

from __future__ import annotations

import numpy as np

from crawl_env.bodies.worm import WormBody
from crawl_env.envs.manual import argument_rows, section
from crawl_env.envs.worm import WormEnv
from crawl_env.tasks.base import TaskCore
from crawl_env.tasks.goal import Goal

GOAL_COLOUR = (230, 160, 30)


class WormGoal(TaskCore):
    """The worm steering to a goal point: the batch core of ``WormGoal-v0``."""

    body_class = WormBody
    task_class = Goal


class WormGoalEnv(WormEnv):
    """Manual: ``MANUAL`` below, completed with the worm's action and argument tables."""

    core_class = WormGoal

    @property
    def goal(self) -> np.ndarray:
        """A copy of the goal point, ``(2,)``, in world coordinates."""
        return self.task.goal[0].copy()

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        from crawl_env.render.worm import draw_worm

        canvas = draw_worm(
            self.positions,
            np.asarray(self._track).reshape(-1, 2),
            self.params.length,
            caption=self._caption(" s"),
            substrate=self.body.substrate_of(0),
        )
        canvas.circle(self.goal, max(3.0, self.task.goal_radius * self.params.length
                                     * canvas.scale), GOAL_COLOUR)  # fmt: skip
        return canvas.array()

    def _caption(self, time_unit: str) -> str | None:
        """``t = ... goal ... L away`` since the reset, for ``render`` (None before it)."""
        if not self._track:
            return None
        elapsed = (len(self._track) - 1) * self.params.dt
        return f"t = {elapsed:.2f}{time_unit}   goal {self.task.distance[0]:.2f} L away"


MANUAL = """The paper's overdamped worm asked to steer its centroid to a goal point.

## Description
The worm of ``Worm-v0`` (``n_segments`` elastic segments, node 0 the head, viscous
friction ``f = -(mu_t t t^T + mu_n n n^T) v`` at every node, no inertia, active bending
moments; J. J. Munoz, L. Condamin, D. Doste, *On the net displacement of contact surface
centroid in contractile bodies*, Example 2) starts each episode with a goal point drawn
around it and is rewarded for bringing its centroid there: it must turn towards the goal
and crawl to it, steering as it goes (a closed-loop task; no single open-loop gait
reaches every goal). The goal is observed in the body frame, whose forward axis points
from the centroid of the rear half to that of the front half (``crawl_env.tasks.frame``).

Under isotropic friction (``friction="isotropic"``) the centroid cannot move, so no goal
is ever reached and the return is zero to round-off.

## Action Space
{actions}

## Observation Space
``Box(low, high, (2 n_segments + 3,), float32)`` (``+ 5`` in wave mode, ``+ n_segments
+ 1`` with ``friction_control``), egocentric:

| Slice            | Meaning                                                | Unit  | Bound   |
|------------------|--------------------------------------------------------|-------|---------|
| ``[0, n-1)``     | joint angles ``theta_i``, head to tail                 | rad   | pi      |
| ``[n-1, 2n-2)``  | joint angle rates over the last interval               | rad/s | pi / dt |
| ``2n-2``         | distance from the centroid to the goal                 | L     | >= 0    |
| ``[2n-1, 2n+1)`` | cosine, sine of the goal's bearing in the body frame   | -     | 1       |
| ``[2n+1, 2n+3)`` | centroid velocity in the body frame (forward, left)    | L/s   | 100 (*) |
| ``[2n+3, 2n+5)`` | wave mode only: ``cos(phi), sin(phi)``                 | -     | 1       |
| ``[2n+5, 2n+8)`` | wave mode only: the wave ``p`` in force (A, w, k)      | action| 1       |
| last ``n + 1``   | ``friction_control`` only: the multipliers ``m_i``     | -     | [0, 1]  |

(*) clipped. ``n = n_segments``; the bearing is measured from the body's forward axis,
counter-clockwise positive (a goal at its left has sine 1). The world position and the
heading are not observed: the task looks the same wherever the worm is.

## Rewards
``reward = reward_progress + reward_goal + reward_ctrl``: ``reward_progress = (r_old -
r_new) / L``, the decrease of the centroid's distance ``r`` to the goal in body lengths
(the return without the bonus is the distance closed); ``reward_goal = goal_bonus`` on the
step that brings the centroid within ``goal_radius`` body lengths of the goal, else 0;
``reward_ctrl = -ctrl_cost_weight |a|^2`` (0 by default). ``info`` holds the three terms,
``goal`` ``(2,)`` (world coordinates), ``goal_distance`` (L), ``is_success`` (the goal
reached this step), ``centroid`` and ``contact_centroid`` ``(2,)``, ``heading`` (the
tail-to-head unit vector), the solver's ``newton_iterations`` and ``substep_halvings``,
and ``solver_failed``.

## Starting State
As ``Worm-v0``: straight, head along +x, centroid at the origin (on a curved
``substrate`` the stress-free worm in contact; positions and the centroid are then chart
coordinates, the centroid that of the field's weights), plus uniform noise in
``[-reset_noise_scale, reset_noise_scale] L`` on every coordinate. Then the goal is drawn
from the env's generator (seeded by ``reset(seed=...)``, so an episode is determined by its
seed): a distance uniform in ``[goal_distance_min, goal_distance_max]`` body lengths from
the centroid and a bearing uniform in ``[goal_bearing_min, goal_bearing_max]`` from the
body's forward axis.

## Episode End
Terminated when the centroid comes within ``goal_radius`` body lengths of the goal.
Truncated after 1000 steps (50 s at ``dt=0.05``) by the registration's
``max_episode_steps``, or when the implicit solver cannot advance the worm (the worm keeps
its state, the step's progress is 0, ``info["solver_failed"]`` is True), as in ``Worm-v0``.

## Arguments
Each is checked at construction against its range (``crawl_env.bodies.keywords``, the
task's in ``crawl_env.tasks.goal``): a value outside is a ``ValueError`` naming it, an
unknown keyword a ``TypeError`` that suggests the closest.

| Argument           | Default     | Range             | Meaning                               |
|--------------------|-------------|-------------------|---------------------------------------|
{body_rows}
| goal_distance_min  | 1.0         | (goal_radius, 1e6]| nearest goal, body lengths            |
| goal_distance_max  | 3.0         | [min, 1e6]        | farthest goal, body lengths           |
| goal_bearing_min   | -pi         | [-pi, pi]         | goal bearing from the start heading,  |
| goal_bearing_max   | pi          | [min, pi]         | rad, counter-clockwise positive       |
| goal_radius        | 0.25        | (0, min)          | reached within this, body lengths     |
| goal_bonus         | 1.0         | [0, 1e6]          | reward for reaching the goal          |
| ctrl_cost_weight   | 0.0         | [0, 1e6]          | weight of the squared-action cost     |
| render_mode        | None        | None, "rgb_array" | ``render()`` returns an RGB array     |

Stepping before ``reset()`` raises ``gymnasium.error.ResetNeeded``.

## Version History
* v0: initial release (crawl-env 0.2, on the body/task layer).
"""

WormGoalEnv.__doc__ = MANUAL.format(
    actions=section(WormEnv, "Action Space"), body_rows=argument_rows(WormEnv, WormBody)
)
