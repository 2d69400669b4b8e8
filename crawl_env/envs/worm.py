"""Worm-v0: the overdamped worm of Munoz, Condamin & Doste (Example 2) as a Gymnasium env."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from crawl_env.physics.checks import check_action, check_positive, check_real
from crawl_env.physics.friction import resolve_friction
from crawl_env.physics.worm import WormParams, advance, straight_positions
from crawl_env.physics.worm_features import observe

ACTION_MODES = ("moments", "wave")
MAX_SPEED = 100.0  # observed centroid speed is clipped to this, body lengths per second


class WormEnv(gym.Env):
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

    The env integrates the phase, ``phi += w dt``, so changing the frequency never makes
    it jump; moments are sampled at the middle of the interval (zero-order hold). ``k > 0``
    is a wave travelling head to tail.

    Finite actions outside ``[-1, 1]`` are clipped; NaN, inf or a wrong shape raise
    ``ValueError``.

    ## Observation Space
    ``Box(-high, high, (2 n_segments + 2,), float32)`` (``+ 2`` in wave mode), egocentric:

    | Slice            | Meaning                                             | Unit  | Bound    |
    |------------------|-----------------------------------------------------|-------|----------|
    | ``[0, n-1)``     | joint angles ``theta_i``, head to tail              | rad   | pi       |
    | ``[n-1, 2n-2)``  | joint angle rates over the last interval            | rad/s | pi / dt  |
    | ``[2n-2, 2n)``   | heading (tail-to-head unit vector) ``cos, sin``     | -     | 1        |
    | ``[2n, 2n+2)``   | centroid velocity in the heading frame (fwd, left)  | L/s   | 100 (*)  |
    | ``[2n+2, 2n+4)`` | wave mode only: ``cos(phi), sin(phi)``              | -     | 1        |

    (*) clipped. Rates use the angle change wrapped to ``[-pi, pi]``.

    (``n = n_segments``; the position of the worm is not observed: the task is the same
    everywhere.)

    ## Rewards
    ``reward = (xbar_new - xbar_old) / length``: the displacement of the centroid along +x
    in body lengths, so the return is the net displacement. ``info`` holds
    ``reward_forward`` (the same), ``x_position``, ``x_velocity`` (L/s), ``centroid`` and
    ``contact_centroid`` ``(2,)`` (equal here: every node has the same friction weight),
    ``heading`` ``(2,)``, ``newton_iterations`` and ``substep_halvings`` of the solver.
    There is no cost term.

    ## Starting State
    Straight, head along +x, centroid at the origin: ``x_i = (L/2 - s_i, 0)``, plus
    uniform noise in ``[-reset_noise_scale, reset_noise_scale]`` (body lengths) on every
    coordinate. ``reset_noise_scale=0`` gives the exact straight start. In wave mode the
    phase starts at 0.

    ## Episode End
    Never terminates; truncated after 1000 steps (50 s at ``dt=0.05``) by the
    registration's ``max_episode_steps``.

    ## Arguments
    | Argument            | Default     | Meaning                                               |
    |---------------------|-------------|-------------------------------------------------------|
    | n_segments          | 20          | segments (``>= 2``)                                   |
    | length              | 1.0         | body length ``L``                                     |
    | stretch_stiffness   | 1000.0      | ``k_s``                                               |
    | bend_stiffness      | 1.0         | ``k_b``                                               |
    | friction            | ``"paper"`` | preset: ``paper`` (K=10), ``isotropic``, ``agar``     |
    |                     |             | (K=40), ``water`` (K=1.5); see ``physics.friction``   |
    | mu_t, mu_n          | None        | explicit coefficients, override the preset            |
    | max_moment          | 1.0         | moment of a unit action                               |
    | dt                  | 0.05        | control interval                                      |
    | action_mode         | "moments"   | ``"moments"`` or ``"wave"``                           |
    | omega_max           | pi / dt     | wave mode: top frequency (the Nyquist limit of dt)    |
    | k_max               | pi n / L    | wave mode: top wave number (the grid's Nyquist limit) |
    | reset_noise_scale   | 0.001       | reset noise, body lengths                             |
    | n_substeps          | 2           | SDIRK2 steps per interval (refine to check accuracy)  |
    | newton_tol          | 1e-10       | Newton residual tolerance (relative)                  |
    | render_mode         | None        | ``"rgb_array"``                                       |

    ## Version History
    * v0: initial release.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 20}

    def __init__(
        self,
        n_segments: int = 20,
        length: float = 1.0,
        stretch_stiffness: float = 1000.0,
        bend_stiffness: float = 1.0,
        friction: str = "paper",
        mu_t: float | None = None,
        mu_n: float | None = None,
        max_moment: float = 1.0,
        dt: float = 0.05,
        action_mode: str = "moments",
        omega_max: float | None = None,
        k_max: float | None = None,
        reset_noise_scale: float = 1e-3,
        n_substeps: int = 2,
        newton_tol: float = 1e-10,
        render_mode: str | None = None,
    ):
        mu_t, mu_n = resolve_friction(friction, mu_t, mu_n)
        self.params = WormParams(
            n_segments=n_segments,
            length=length,
            stretch_stiffness=stretch_stiffness,
            bend_stiffness=bend_stiffness,
            mu_t=mu_t,
            mu_n=mu_n,
            dt=dt,
            n_substeps=n_substeps,
            newton_tol=newton_tol,
        )
        if action_mode not in ACTION_MODES:
            raise ValueError(f"action_mode must be one of {ACTION_MODES}, got {action_mode!r}")
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.max_moment = check_positive("max_moment", max_moment)
        self.omega_max = check_positive(
            "omega_max", math.pi / self.params.dt if omega_max is None else omega_max
        )
        self.k_max = check_positive(
            "k_max", math.pi * n_segments / length if k_max is None else k_max
        )
        self.reset_noise_scale = check_real(
            "reset_noise_scale", reset_noise_scale, low=0.0, high=0.1 * length / n_segments
        )
        self.action_mode = action_mode
        self.render_mode = render_mode

        n = self.params.n_segments
        n_act = n - 1 if action_mode == "moments" else 3
        self.action_space = spaces.Box(-1.0, 1.0, (n_act,), np.float32)
        rate = math.pi / self.params.dt
        high = [math.pi] * (n - 1) + [rate] * (n - 1) + [1.0, 1.0] + [MAX_SPEED] * 2
        if action_mode == "wave":
            high += [1.0, 1.0]
        high = np.array(high, dtype=np.float32)
        n_obs = high.size
        self.observation_space = spaces.Box(-high, high, dtype=np.float32)

        nodes = self.params.n_nodes
        self._x = np.zeros((1, nodes, 2))
        self._x_new = np.zeros((1, nodes, 2))
        self._moments = np.zeros((1, nodes))  # per node, ends stay zero
        self._stats = np.zeros((1, 3), dtype=np.int64)
        self._angles = np.zeros((1, n - 1))
        self._centroid = np.zeros((1, 2))
        self._obs = np.zeros((1, n_obs), dtype=np.float32)
        self._reward = np.zeros(1)
        self._arc_interior = self.params.arc_length[1:-1]
        self._phase = 0.0
        self._track: list[np.ndarray] = []  # centroid history, kept when rendering

    # -- state accessors -------------------------------------------------------------
    @property
    def positions(self) -> np.ndarray:
        """A copy of the node positions, ``(n_nodes, 2)``, head first."""
        return self._x[0].copy()

    @property
    def centroid(self) -> np.ndarray:
        """A copy of the centroid, ``(2,)``."""
        return self._centroid[0].copy()

    # -- gymnasium API ---------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        x = straight_positions(self.params)
        s = self.reset_noise_scale
        if s > 0:
            x = x + self.np_random.uniform(-s, s, size=x.shape)
        self._x[0] = x
        self._centroid[0] = x.mean(axis=0)
        self._phase = 0.0
        observe(
            self._x,
            self._angles,
            self._centroid,
            self.params.dt,
            self.params.length,
            MAX_SPEED,
            self._obs,
            self._reward,
        )
        n = self.params.n_segments
        self._obs[0, n - 1 : 2 * n - 2] = 0.0  # no rates and no velocity at rest
        self._obs[0, 2 * n : 2 * n + 2] = 0.0
        self._reward[0] = 0.0
        self._track = [self.centroid] if self.render_mode else []
        return self._observation(), self._info()

    def step(self, action):
        a = check_action(action, self.action_space.shape)
        self._set_moments(a)
        advance(self.params, self._x, self._moments, self._x_new, self._stats)
        self._x, self._x_new = self._x_new, self._x
        observe(
            self._x,
            self._angles,
            self._centroid,
            self.params.dt,
            self.params.length,
            MAX_SPEED,
            self._obs,
            self._reward,
        )
        if self.render_mode:
            self._track.append(self.centroid)
        return self._observation(), float(self._reward[0]), False, False, self._info()

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        from crawl_env.render.worm import draw_worm

        return draw_worm(self._x[0], np.asarray(self._track), self.params.length)

    # -- helpers ---------------------------------------------------------------------
    def _set_moments(self, a: np.ndarray) -> None:
        """Fill the per-node moments for this interval from a clipped action."""
        if self.action_mode == "moments":
            self._moments[0, 1:-1] = self.max_moment * a
            return
        amplitude = self.max_moment * 0.5 * (a[0] + 1.0)
        omega = self.omega_max * 0.5 * (a[1] + 1.0)
        k = self.k_max * a[2]
        dt = self.params.dt
        phase_mid = self._phase + 0.5 * omega * dt
        self._moments[0, 1:-1] = amplitude * np.sin(phase_mid - k * self._arc_interior)
        self._phase = (self._phase + omega * dt) % (2.0 * math.pi)

    def _observation(self) -> np.ndarray:
        if self.action_mode == "wave":
            self._obs[0, -2] = math.cos(self._phase)
            self._obs[0, -1] = math.sin(self._phase)
        return self._obs[0].copy()

    def _info(self) -> dict:
        c = self._centroid[0]
        n = self.params.n_segments
        return {
            "reward_forward": float(self._reward[0]),
            "x_position": float(c[0]),
            "x_velocity": float(self._reward[0] / self.params.dt),
            "centroid": c.copy(),
            "contact_centroid": c.copy(),
            "heading": self._obs[0, 2 * n - 2 : 2 * n].astype(np.float64),
            "newton_iterations": int(self._stats[0, 0]),
            "substep_halvings": int(self._stats[0, 1]),
        }
