"""WormTurn-v0: the paper's worm asked to turn, as a Gymnasium env."""

from __future__ import annotations

from crawl_env.bodies.worm import WormBody
from crawl_env.envs.manual import argument_rows, section
from crawl_env.envs.worm import WormEnv
from crawl_env.tasks.base import TaskCore
from crawl_env.tasks.turn import Turn


class WormTurn(TaskCore):
    """The worm turning counter-clockwise: the batch core of ``WormTurn-v0``."""

    body_class = WormBody
    task_class = Turn


class WormTurnEnv(WormEnv):
    """Manual: ``MANUAL`` below, completed with the worm's action and argument tables."""

    core_class = WormTurn

    def _caption(self, time_unit: str) -> str | None:
        """``t = ... turned ... rad`` since the reset, for ``render`` (None before it)."""
        if not self._track:
            return None
        elapsed = (len(self._track) - 1) * self.params.dt
        return f"t = {elapsed:.2f}{time_unit}   turned {self._info()['rotation']:+.3f} rad"


MANUAL = """The paper's overdamped worm asked to turn: the return is its net rotation in radians.

## Description
The worm of ``Worm-v0`` (``n_segments`` elastic segments, node 0 the head, viscous
friction ``f = -(mu_t t t^T + mu_n n n^T) v`` at every node, no inertia, active bending
moments; J. J. Munoz, L. Condamin, D. Doste, *On the net displacement of contact surface
centroid in contractile bodies*, Example 2) is rewarded for turning counter-clockwise.
Its heading is the angle of the vector from the centroid of its rear half to that of its
front half, unwrapped (``crawl_env.tasks.frame``): an average over the whole body, which a
wagging head or tail tilts only a little.

Under isotropic friction (``friction="isotropic"``) the internal forces have zero net force
and zero net torque, so ``sum_i v_i = 0`` and ``sum_i x_i x v_i = 0``: **the centroid
cannot move, to round-off, but the worm can turn**, by cycling its shape, as a falling cat
turns with zero angular momentum. The rotation of a shape cycle is the curvature of that
constraint integrated over the area the cycle encloses in shape space; the curvature
vanishes at the straight shape, so small cycles about it turn the worm by the cube of their
amplitude, and the same cycle run backwards turns it back. Under anisotropic friction
(the default ``"paper"``) turning is easier: the worm can also crawl round in a circle.

## Action Space
{actions}

## Observation Space
``Box(-high, high, (2 n_segments + 1,), float32)`` (``+ 5`` in wave mode, ``+ n_segments
+ 1`` with ``friction_control``), egocentric:

| Slice            | Meaning                                                | Unit  | Bound   |
|------------------|--------------------------------------------------------|-------|---------|
| ``[0, n-1)``     | joint angles ``theta_i``, head to tail                 | rad   | pi      |
| ``[n-1, 2n-2)``  | joint angle rates over the last interval               | rad/s | pi / dt |
| ``2n-2``         | heading rate: the last step's turn over ``dt``         | rad/s | pi / dt |
| ``[2n-1, 2n+1)`` | centroid velocity in the body frame (forward, left)    | L/s   | 100 (*) |
| ``[2n+1, 2n+3)`` | wave mode only: ``cos(phi), sin(phi)``                 | -     | 1       |
| ``[2n+3, 2n+6)`` | wave mode only: the wave ``p`` in force (A, w, k)      | action| 1       |
| last ``n + 1``   | ``friction_control`` only: the multipliers ``m_i``     | -     | [0, 1]  |

(*) clipped. ``n = n_segments``; the body frame's forward axis is the rear-to-front axis.
Neither the position nor the heading is observed: how a shape change turns the worm does
not depend on where it is or where it points, so the joint angles and rates (its shape and
how it changes) and the heading rate are what a turning policy needs; the velocity shows
how much of the motion is crawling (zero under isotropic friction).

## Rewards
``reward = reward_rotation + reward_ctrl``: ``reward_rotation`` is the change of the
heading angle over the step, in radians, counter-clockwise positive (the return is the
net rotation; a clockwise turner earns a negative return), and ``reward_ctrl =
-ctrl_cost_weight |a|^2`` (0 by default). ``info`` holds both terms, ``rotation`` (the net
rotation since the reset, rad), ``heading_angle`` (the unwrapped heading, rad),
``centroid`` and ``contact_centroid`` ``(2,)``, ``heading`` (the tail-to-head unit
vector), the solver's ``newton_iterations`` and ``substep_halvings``, and
``solver_failed``.

## Starting State
As ``Worm-v0``: straight, head along +x, centroid at the origin (on a curved
``substrate`` the stress-free worm in contact; positions and the centroid are then chart
coordinates, the centroid that of the field's weights), plus uniform noise in
``[-reset_noise_scale, reset_noise_scale] L`` on every coordinate; the heading angle starts
at the axis' angle (0 up to the noise).

## Episode End
Never terminates; truncated after 1000 steps (50 s at ``dt=0.05``) by the registration's
``max_episode_steps``, or when the implicit solver cannot advance the worm (the worm keeps
its state, the step turns it by 0, ``info["solver_failed"]`` is True), as in ``Worm-v0``.

## Arguments
Each is checked at construction against its range (``crawl_env.bodies.keywords``, the
task's in ``crawl_env.tasks.turn``): a value outside is a ``ValueError`` naming it, an
unknown keyword a ``TypeError`` that suggests the closest.

| Argument           | Default     | Range             | Meaning                               |
|--------------------|-------------|-------------------|---------------------------------------|
{body_rows}
| ctrl_cost_weight   | 0.0         | [0, 1e6]          | weight of the squared-action cost     |
| render_mode        | None        | None, "rgb_array" | ``render()`` returns an RGB array     |

Stepping before ``reset()`` raises ``gymnasium.error.ResetNeeded``.

## Version History
* v0: initial release (crawl-env 0.2, on the body/task layer).
"""

WormTurnEnv.__doc__ = MANUAL.format(
    actions=section(WormEnv, "Action Space"), body_rows=argument_rows(WormEnv, WormBody)
)
