"""Worm-v0: the overdamped worm of Munoz, Condamin & Doste (Example 2) as a Gymnasium env."""

from __future__ import annotations

import numpy as np

from crawl_env.bodies.worm import WormBody
from crawl_env.envs.single import SingleBodyEnv
from crawl_env.tasks.base import TaskCore
from crawl_env.tasks.forward import Forward


class WormForward(TaskCore):
    """The worm crawling along +x: the batch core of ``Worm-v0`` and ``WormWave-v1``."""

    body_class = WormBody
    task_class = Forward


class WormEnv(SingleBodyEnv):
    r"""The paper's overdamped worm crawling on an anisotropic viscous substrate.

    ## Description
    A chain of ``n_segments`` elastic segments (nodes ``x_0..x_n``, **node 0 is the head**)
    lies on a substrate with viscous friction ``f = -(mu_t t t^T + mu_n n n^T) v`` at every
    node, ``t`` the local chord tangent. There is no inertia: each control interval the
    nodes move so that friction balances the elastic forces (stretching ``k_s``, bending
    ``k_b sin^2(theta)``) and the active bending moments chosen by the agent, each applied
    as three self-equilibrated forces (J. J. Munoz, L. Condamin, D. Doste, *On the net
    displacement of contact surface centroid in contractile bodies*, Example 2).

    The paper's theorem holds exactly: with isotropic friction (``mu_t == mu_n``) **no
    policy can move the centroid**; the return is zero to round-off. Crawling needs
    anisotropic friction; with ``mu_n > mu_t`` a bending wave travelling head to tail
    pushes the worm head first (+x).

    ``substrate`` puts the worm on real ground (``crawl_env.physics.substrate``, the model in
    ``docs/physics/substrates.md``): a friction field ``m(q)`` multiplying both coefficients
    where a node is (stripes, a gradient, patches, a seeded texture, a user grid) and a
    surface it lies on (a washboard, a ratchet, seeded random terrain, a cylinder, a sphere
    cap), given as a preset name (``"washboard"``), a dict ``{"surface": ..., "friction":
    ...}`` of preset names or ``{"kind": name, **parameters}`` dicts, or a ``Substrate``.
    The worm's state is then its nodes' chart coordinates ``q`` (the planar coordinates
    under a height field); lengths, angles and velocities are taken on the surface in 3-D
    and friction acts in its tangent plane. Flat, uniform ground (the default) is the
    paper's, and every id on it is what it was before substrates existed, bit for bit.
    Under isotropic friction a friction field or a surface can move the worm; on a
    washboard whose ridges run along ``y`` the ``y`` centroid stays fixed to round-off
    whatever the policy (the surface pushes only in ``x``-``z``).

    ## Action Space
    ``action_mode="moments"``: ``Box(-1, 1, (n_segments - 1,), float32)``.

    | Index | Meaning                                  | Physical value                   |
    |-------|------------------------------------------|----------------------------------|
    | i - 1 | bending moment at interior node i        | ``M_i = max_moment * a_{i-1}``   |

    (head to tail, ``i = 1 .. n_segments - 1``), held constant over the interval ``dt``.

    ``action_mode="wave"``: ``Box(-1, 1, (3,), float32)``, a travelling wave
    ``M_i = A sin(phi - k s_i)`` with ``s_i`` the arc length from the head:

    | Index | Meaning           | Range                                                    |
    |-------|-------------------|----------------------------------------------------------|
    | 0     | amplitude ``A``   | ``[0, max_moment]``, ``A = max_moment (a_0 + 1) / 2``    |
    | 1     | ang. freq ``w``   | ``[0, omega_max]``, ``w = omega_max (a_1 + 1) / 2``      |
    | 2     | wave number ``k`` | ``[-k_max, k_max]``, ``k = k_max a_2``                   |

    The action steers the wave through a first-order lag: the wave's parameters ``p`` (in
    action units) follow the clipped action ``a`` as ``dp/dt = (a - p) / tau`` with
    ``tau = wave_time_constant`` (0.5 s; integrated exactly, ``p += (1 - exp(-dt/tau))
    (a - p)``), except that the first action of an episode sets ``p`` directly. A constant
    action is therefore exactly the constant wave it names, from the first step; the lag
    filters the per-step exploration noise of a learning agent, which would otherwise
    scramble the wave (``wave_time_constant=0`` applies each action at once). The env
    integrates the phase, ``phi += w dt``, so changing the frequency never makes it jump;
    moments are sampled at the middle of the interval (zero-order hold). ``k > 0`` is a
    wave travelling head to tail.

    ``friction_control=True`` (lifting) appends one entry per node, head to tail
    (``n_segments + 1`` more): node ``i``'s friction multiplier ``m_i = min_friction +
    (1 - min_friction) (a + 1) / 2`` scales both of its coefficients over the interval
    (``a = -1`` lifts the node as far as allowed; the solver keeps ``m_i >= 1e-3``, so that
    a fully lifted worm still has a well-posed step). ``crawl_env/WormLift-v0`` is
    ``Worm-v0`` with ``friction_control=True``: ``Box(-1, 1, (2 n_segments,), float32)``,
    the ``n_segments - 1`` moments, then the ``n_segments + 1`` node frictions. Lifting is
    the one way to crawl under isotropic friction: grip with some nodes while the body
    changes shape, then with others (an inchworm).

    Finite actions outside ``[-1, 1]`` are clipped; NaN, inf, a wrong shape or anything but
    real numbers (booleans, complex numbers, strings, objects) raise ``ValueError``.

    ## Observation Space
    ``Box(-high, high, (2 n_segments + 2,), float32)`` (``+ 5`` in wave mode, ``+ n_segments
    + 1`` with ``friction_control``), egocentric:

    | Slice            | Meaning                                             | Unit  | Bound    |
    |------------------|-----------------------------------------------------|-------|----------|
    | ``[0, n-1)``     | joint angles ``theta_i``, head to tail              | rad   | pi       |
    | ``[n-1, 2n-2)``  | joint angle rates over the last interval            | rad/s | pi / dt  |
    | ``[2n-2, 2n)``   | heading (tail-to-head unit vector) ``cos, sin``     | -     | 1        |
    | ``[2n, 2n+2)``   | centroid velocity in the heading frame (fwd, left)  | L/s   | 100 (*)  |
    | ``[2n+2, 2n+4)`` | wave mode only: ``cos(phi), sin(phi)``              | -     | 1        |
    | ``[2n+4, 2n+7)`` | wave mode only: the wave ``p`` in force (A, w, k)   | action| 1        |
    | last ``n + 1``   | ``friction_control`` only: the multipliers ``m_i``  | -     | [0, 1]   |

    (*) clipped. Rates use the angle change wrapped to ``[-pi, pi]``.

    (``n = n_segments``; the position of the worm is not observed: the task is the same
    everywhere.)

    ## Rewards
    ``reward = reward_forward + reward_ctrl``: ``reward_forward = (xbar_new - xbar_old) /
    length``, the displacement of the centroid along +x in body lengths (the return is the
    net displacement; on a substrate ``xbar`` is the contact centroid of its friction field
    in chart coordinates, ``sum m(q_i) q_i / sum m(q_i)``, the mean of the nodes under
    uniform friction), and ``reward_ctrl = -ctrl_cost_weight |a|^2`` (0 by default, so that
    under isotropic friction the return is exactly zero). ``info`` holds both terms,
    ``x_position``, ``x_velocity`` (L/s), ``centroid`` and ``contact_centroid`` ``(2,)``
    (the friction-weighted centroid ``sum m_i x_i / sum m_i``, with the field's ``m(q_i)``
    in ``m_i`` on a substrate; the centroid itself unless the worm lifts), ``heading``
    ``(2,)``, ``newton_iterations`` and ``substep_halvings`` of the solver, and
    ``solver_failed`` (see Episode End). With every node's multiplier
    held, isotropic friction keeps the contact centroid fixed to round-off; lifting moves it
    only through the multipliers' change in time: a step under new multipliers ``m'`` puts
    it at ``sum m'_i x_i / sum m'_i`` of the positions *before* the step, to round-off (see
    ``crawl_env.physics.worm.step``).

    ## Starting State
    Straight, head along +x, centroid at the origin: ``x_i = (L/2 - s_i, 0)`` (on a curved
    surface the stress-free worm in contact, every spring at rest length and every joint
    straight within the tangent plane, its middle node where the flat worm's is), plus
    uniform noise in ``[-reset_noise_scale, reset_noise_scale] L`` on every coordinate.
    ``reset_noise_scale=0`` gives the exact straight start. In wave mode the phase starts
    at 0 and the wave ``p`` is observed as 0 until the first action sets it.

    ## Episode End
    Never terminates; truncated after 1000 steps (50 s at ``dt=0.05``) by the
    registration's ``max_episode_steps``. Also truncated when the implicit solver cannot
    advance the worm within its caps (a folded, crumpled worm, e.g. ``max_moment`` several
    times ``bend_stiffness``): the worm keeps its last valid state, the step's reward is 0,
    in wave mode the phase and the wave do not advance, and ``info["solver_failed"]`` is
    True. Stepping on without a reset continues from that state.

    ## Arguments
    Each is checked at construction against its range (``crawl_env.bodies.keywords``): a
    value outside is a ``ValueError`` naming it, an unknown keyword a ``TypeError`` that
    suggests the closest. The model is scale-free; choose units in which the dimensional
    arguments lie in ``[1e-6, 1e6]`` (the defaults are of order one). Scale-free means the
    arguments scale together: ``length`` alone changes the worm's dimensionless numbers
    (``max_moment / (k_s l0^2)``, ``l0 = L / n_segments``, is how far a moment stretches a
    segment): a much shorter worm under the default moments and stiffnesses stretches by
    several of its segments in one step, and under strong actions the solver cannot
    advance it: keep ``max_moment / (k_s l0^2)`` near the default's (0.4).

    | Argument           | Default     | Range             | Meaning                               |
    |--------------------|-------------|-------------------|---------------------------------------|
    | n_segments         | 20          | 2 .. 200          | segments                              |
    | length             | 1.0         | [1e-6, 1e6]       | body length ``L``                     |
    | stretch_stiffness  | 1000.0      | [1e-6, 1e6]       | ``k_s``                               |
    | bend_stiffness     | 1.0         | [1e-6, 1e6]       | ``k_b``                               |
    | friction           | ``"paper"`` | preset, any case  | ``paper`` (K=10), ``isotropic``,      |
    |                    |             |                   | ``agar`` (K=40), ``water`` (K=1.5)    |
    | mu_t, mu_n         | None        | [1e-6, 1e6]       | explicit coefficients, override it    |
    | max_moment         | 1.0         | [1e-6, 1e6]       | moment of a unit action               |
    | dt                 | 0.05        | [1e-6, 1e6]       | control interval                      |
    | action_mode        | "moments"   | moments, wave     | what an action sets                   |
    | omega_max          | pi / dt     | (0, pi / dt]      | wave mode: top frequency (Nyquist)    |
    | k_max              | pi n / L    | (0, pi n / L]     | wave mode: top wave number (Nyquist)  |
    | wave_time_constant | 0.5         | [0, 1e6]          | wave mode: lag behind the action, s   |
    | reset_noise_scale  | None        | [0, 0.1 / n]      | reset noise in body lengths; None:    |
    |                    |             |                   | ``min(1e-3, 0.1 / n)``                |
    | n_substeps         | 4           | 1 .. 64           | graded SDIRK2 steps per interval      |
    |                    |             |                   | (0.1, 0.2, 0.3, 0.4 dt at 4; accuracy)|
    | newton_tol         | 1e-4        | [1e-15, 1e-3]     | Newton residual tolerance (of ``l0``) |
    | friction_control   | False       | True, False       | actions also set node friction (lift) |
    | min_friction       | 0.0         | [0, 1]            | multiplier of a fully lifted node     |
    |                    |             |                   | (the solver's floor is 1e-3)          |
    | substrate          | None        | None, a preset,   | the ground: a friction field and a    |
    |                    |             | a dict, a         | surface (flat, uniform if None); the  |
    |                    |             | ``Substrate``     | presets' ranges are theirs (lengths   |
    |                    |             |                   | in the units of ``length``), and the  |
    |                    |             |                   | nodes must resolve it: no wavelength  |
    |                    |             |                   | below ``2 L / n_segments`` (the       |
    |                    |             |                   | presets' table and these bounds:      |
    |                    |             |                   | ``docs/physics/substrates.md``)       |
    | ctrl_cost_weight   | 0.0         | [0, 1e6]          | weight of the squared-action cost     |
    | render_mode        | None        | None, "rgb_array" | ``render()`` returns an RGB array     |

    Stepping before ``reset()`` raises ``gymnasium.error.ResetNeeded``.

    ## Version History
    * crawl-env 0.3: the keyword ``substrate`` (friction fields and curved ground); at its
      default every id is unchanged bit for bit.
    * ``WormLift-v0``: the lifting worm gets its own id (``friction_control=True``), for
      tools that cannot pass keywords (RL Zoo's evaluation env).
    * crawl-env 0.2, the body/task layer: the keywords ``friction_control``,
      ``min_friction`` (lifting) and ``ctrl_cost_weight``, and ``info["reward_ctrl"]``; at
      their defaults the ids are unchanged bit for bit (tested against trajectories
      recorded before the layer).
    * crawl-env 0.2 (same ids, same model): the solver's substeps are graded and its Newton
      tolerance is 1e-4 (was 1e-10); trajectories differ from 0.1 by about 1%, the size of
      the time-discretisation error (1.5% on the fastest gait, 2.3% before). A step the
      solver cannot complete truncates the episode (``info["solver_failed"]``) instead of
      raising an error.
    * ``WormWave-v1``: the wave follows the action through a first-order lag
      (``wave_time_constant``, default 0.5 s) and is observed (+3 entries). ``Worm-v0``
      with ``action_mode="wave"`` changed the same way (its default moments mode did not);
      ``wave_time_constant=0`` gives the dynamics of ``WormWave-v0`` (observation aside).
    * v0, unchanged at the defaults: ``reset_noise_scale`` is applied in body lengths, as
      documented (it was absolute, which differs for ``length != 1``), and defaults to
      ``min(1e-3, 0.1 / n)``, so that no valid body is refused.
    * v0: initial release.
    """

    core_class = WormForward

    @property
    def action_mode(self) -> str:
        return self.body.action_mode

    @property
    def max_moment(self) -> float:
        return self.body.max_moment

    @property
    def omega_max(self) -> float:
        return self.body.omega_max

    @property
    def k_max(self) -> float:
        return self.body.k_max

    @property
    def positions(self) -> np.ndarray:
        """A copy of the node positions, ``(n_nodes, 2)``, head first."""
        return self.body.positions[0].copy()

    @property
    def wave_parameters(self) -> np.ndarray | None:
        """Wave mode: the wave in force, ``(A, omega, k)`` in moment units, rad/s, rad/L
        (None in moments mode)."""
        if self.action_mode != "wave":
            return None
        return self.body.wave_parameters()[0]

    @property
    def phase(self) -> float:
        """The integrated wave phase (wave mode), radians."""
        return float(self.body.phase[0])

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        from crawl_env.render.worm import draw_worm

        return draw_worm(
            self.positions,
            np.asarray(self._track).reshape(-1, 2),
            self.params.length,
            caption=self._caption(" s"),
            substrate=self.body.substrate_of(0),
        ).array()
