"""WormTerrain-v0: the paper's worm on ground drawn per episode, as a Gymnasium env."""

from __future__ import annotations

from crawl_env.bodies.worm_terrain import WormTerrainBody
from crawl_env.envs.manual import argument_rows, section
from crawl_env.envs.worm import WormEnv
from crawl_env.tasks.base import TaskCore
from crawl_env.tasks.forward import Forward


class WormTerrainForward(TaskCore):
    """The worm crawling along +x on ground drawn per episode: the core of
    ``WormTerrain-v0``."""

    body_class = WormTerrainBody
    task_class = Forward


class WormTerrainEnv(WormEnv):
    """Manual: ``MANUAL`` below, completed with the worm's action and argument tables."""

    core_class = WormTerrainForward

    @property
    def substrate(self):
        """The ground of the current episode (a ``crawl_env.physics.substrate.Substrate``)."""
        return self.body.substrate_of(0)


MANUAL = """The paper's overdamped worm crawling along +x on ground drawn anew each episode.

## Description
The worm of ``Worm-v0`` (``n_segments`` elastic segments, node 0 the head, viscous
friction ``f = -(mu_t t t^T + mu_n n n^T) v`` at every node, no inertia, active bending
moments; J. J. Munoz, L. Condamin, D. Doste, *On the net displacement of contact surface
centroid in contractile bodies*, Example 2) on a substrate drawn at every reset from a
seeded family (``crawl_env.bodies.terrain``): a smooth random friction texture, a friction
gradient, a washboard or random hills, in a random direction, with random scales
(``terrain="mixed"``, the default, draws one of the four). The episode's ground is fixed by
the reset's seed. A policy must crawl on whatever ground it finds: it observes what each
node feels, the friction multiplier and the slope of the ground under it
(``crawl_env.physics.worm.placement.felt``).

The ground is that of ``Worm-v0``'s ``substrate`` keyword (``crawl_env.physics.substrate``,
``docs/physics/substrates.md``): the state is the nodes' chart coordinates (the planar
coordinates under a height field), lengths, angles and velocities are taken on the
surface in 3-D, and friction acts in its tangent plane. Under isotropic friction
(``friction="isotropic"``) the ground itself is what can move the worm: a friction
gradient, a texture or a slope breaks the paper's theorem.

## Action Space
{actions}

## Observation Space
``Box(low, high, (5 n_segments + 5,), float32)`` (``+ 5`` in wave mode, ``+ n_segments
+ 1`` with ``friction_control``): the observation of ``Worm-v0``, then what each node feels:

| Slice            | Meaning                                             | Unit  | Bound    |
|------------------|-----------------------------------------------------|-------|----------|
| ``[0, 2n+2)``    | as ``Worm-v0``: joint angles and rates, heading,    |       |          |
|                  | centroid velocity in the heading frame              |       |          |
| (wave, lifting)  | as ``Worm-v0``                                      |       |          |
| next ``n + 1``   | the friction multiplier ``m(q_i)`` under each node, | -     | > 0 (*)  |
|                  | head to tail                                        |       |          |
| next ``n + 1``   | the slope under each node, ``x`` component          | -     | 1        |
| last ``n + 1``   | the slope under each node, ``y`` component          | -     | 1        |

(*) unbounded above on a gradient. ``n = n_segments``. The slope is the horizontal part of
the ground's unit normal, negated (``grad h / sqrt(1 + |grad h|^2)``), in the world
frame, which the heading entries relate to the body's.

## Rewards
As ``Worm-v0``: ``reward = reward_forward + reward_ctrl``, ``reward_forward`` the
displacement along +x of the contact centroid of the episode's friction field, ``sum
m(q_i) q_i / sum m(q_i)``, in chart coordinates and body lengths (the mean of the nodes
under uniform friction). ``info`` holds the terms of ``Worm-v0`` and ``terrain``, the
family the episode's ground was drawn from (``"texture"``, ``"gradient"``,
``"washboard"`` or ``"hills"``; with ``terrain="mixed"`` the one drawn).

## Starting State
The episode's ground is drawn from the reset's generator, then the worm is laid on it
stress-free and in contact, its middle node at the origin, its head along +x (straight
on a friction field), plus uniform noise in ``[-reset_noise_scale, reset_noise_scale] L``
on every coordinate.

## Episode End
As ``Worm-v0``: never terminates; truncated after 1000 steps (50 s at ``dt=0.05``) by the
registration's ``max_episode_steps``, or when the implicit solver cannot advance the worm
(``info["solver_failed"]``).

## Arguments
Each is checked at construction against its range (``crawl_env.bodies.keywords``): a value
outside is a ``ValueError`` naming it, an unknown keyword a ``TypeError`` that suggests the
closest. There is no ``substrate`` keyword: the ground is drawn. ``n_segments`` and
``length`` have narrower ranges than on ``Worm-v0``: the shortest wavelength drawn (0.2 L)
must span two segments (the nodes' Nyquist limit) and stay within the presets' ranges.

| Argument           | Default     | Range             | Meaning                               |
|--------------------|-------------|-------------------|---------------------------------------|
| n_segments         | 20          | 10 .. 200         | segments                              |
| length             | 1.0         | [5e-6, 1e6]       | body length ``L``                     |
{body_rows}
| terrain            | "mixed"     | mixed, texture,   | the family each episode's ground is   |
|                    |             | gradient,         | drawn from (``bodies.terrain``)       |
|                    |             | washboard, hills  |                                       |
| terrain_strength   | 1.0         | (0, 1]            | the families' amplitudes, contrasts   |
|                    |             |                   | and slopes, scaled                    |
| ctrl_cost_weight   | 0.0         | [0, 1e6]          | weight of the squared-action cost     |
| render_mode        | None        | None, "rgb_array" | ``render()`` returns an RGB array,    |
|                    |             |                   | the ground drawn under the worm       |

Stepping before ``reset()`` raises ``gymnasium.error.ResetNeeded``.

## Version History
* v0: initial release (crawl-env 0.3).
"""

WormTerrainEnv.__doc__ = MANUAL.format(
    actions=section(WormEnv, "Action Space"),
    body_rows=argument_rows(WormEnv, WormTerrainBody, skip=("n_segments", "length")),
)
