"""A batch of the paper's overdamped worms: actuation, one batched step, measurements.

The physics is ``crawl_env.physics.worm.step``; this layer turns actions in ``[-1, 1]`` into
bending moments (or a travelling wave, ``action_mode="wave"``) and, with
``friction_control``, into per-node friction multipliers, steps every worm at once, and
measures what tasks and observations need: joint angles and rates, centroids, the heading.
The keywords are resolved once by ``bodies.worm_config.worm_config`` (their ranges, the
maps from actions to moments and multipliers); defaults shared with the physics come from
``WormParams`` (one source of truth).
"""

from __future__ import annotations

import math

import numpy as np
from gymnasium import spaces
from numba import njit

from crawl_env.bodies.base import SECONDS
from crawl_env.bodies.buffers import row_taker
from crawl_env.bodies.worm_config import WORM_RANGES, WormConfig, worm_config
from crawl_env.physics.checks import check_int
from crawl_env.physics.worm.step import (
    FAILED,
    HALVINGS,
    ITERATIONS,
    N_STATS,
    advance,
    straight_positions,
)
from crawl_env.physics.worm.wave import travelling_wave


@njit(cache=True)
def _proprioception(x, angles, centroid, previous, heading, head, dt, moving):
    """Measure every worm ``x: (N, n_nodes, 2)``: joint angles and rates into ``head``
    (rates over ``dt``, the angle change wrapped to ``[-pi, pi]``; zero unless ``moving``),
    ``angles`` updated; ``previous`` takes the old ``centroid``, ``centroid`` the new one;
    ``heading`` the tail-to-head unit vector."""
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
            head[w, j] = theta
            head[w, n_joints + j] = turn / dt if moving else 0.0
            angles[w, j] = theta
        cx = 0.0
        cy = 0.0
        for i in range(n_nodes):
            cx += x[w, i, 0]
            cy += x[w, i, 1]
        previous[w, 0] = centroid[w, 0]
        previous[w, 1] = centroid[w, 1]
        centroid[w, 0] = cx / n_nodes
        centroid[w, 1] = cy / n_nodes
        if not moving:
            previous[w, 0] = centroid[w, 0]
            previous[w, 1] = centroid[w, 1]
        hx = x[w, 0, 0] - x[w, n_nodes - 1, 0]
        hy = x[w, 0, 1] - x[w, n_nodes - 1, 1]
        norm = max(np.sqrt(hx * hx + hy * hy), 1e-12)
        heading[w, 0] = hx / norm
        heading[w, 1] = hy / norm


class WormBody:
    """``num`` worms stepped together, configured by the keywords of ``worm_config`` (each a
    worm env argument); ``config`` is the resolved ``WormConfig``.

    Buffers (read them, do not keep references across steps): ``positions: (N, n_nodes,
    2)``, ``centroid``, ``previous_centroid``, ``contact_centroid``, ``heading: (N, 2)``,
    ``friction: (N, n_nodes)`` (the multipliers in force), ``stats: (N, N_STATS)`` (the
    solver's counts, see ``physics.worm.step``), ``failed: (N,)`` bool.

    A worm whose implicit step fails within the solver's caps (see ``physics.worm.step``) keeps
    its state for that step: its observation shows a body at rest, in wave mode its phase
    and wave do not advance, and ``failed[w]`` is True. The envs end that worm's episode
    (``truncated``); every other worm's step is unaffected.
    """

    NAME = "worm"
    TIME_UNIT = SECONDS  # dt is in seconds
    KEYWORD_RANGES = WORM_RANGES  # the range of every keyword (crawl_env.bodies.keywords)
    configure = staticmethod(worm_config)  # its signature is the list of keywords

    def __init__(self, num: int = 1, **keywords):
        self.config: WormConfig = worm_config(**keywords)
        self.num = check_int("num_envs", num, 1)
        config = self.config
        self.params = config.params
        self.action_mode = config.action_mode
        self.max_moment = config.max_moment
        self.omega_max, self.k_max = config.omega_max, config.k_max
        self.wave_time_constant = config.wave_time_constant
        self._wave_alpha = config.wave_alpha
        self.reset_noise_scale = config.reset_noise_scale
        self.friction_control = config.friction_control
        self.min_friction = config.min_friction

        n, nodes = self.params.n_segments, self.params.n_nodes
        self._n_drive = config.n_drive
        self.action_space = spaces.Box(-1.0, 1.0, (config.n_actions,), np.float32)
        rate = math.pi / self.params.dt
        head = np.array([math.pi] * (n - 1) + [rate] * (n - 1))
        self.head_bounds = (-head, head)
        tail_low, tail_high = [], []
        if self.action_mode == "wave":  # cos, sin of the phase; the wave (A, w, k), action units
            tail_low, tail_high = [-1.0] * 5, [1.0] * 5
        if self.friction_control:  # the friction multipliers in force
            tail_low, tail_high = tail_low + [0.0] * nodes, tail_high + [1.0] * nodes
        self.tail_bounds = (np.array(tail_low), np.array(tail_high))

        num = self.num
        self.positions = np.zeros((num, nodes, 2))
        self._x_new = np.zeros((num, nodes, 2))
        self._moments = np.zeros((num, nodes))  # per node, ends stay zero
        self.friction = np.ones((num, nodes))  # per-node friction multipliers in force
        self.stats = np.zeros((num, N_STATS), dtype=np.int64)
        self.failed = np.zeros(num, dtype=bool)
        self._angles = np.zeros((num, n - 1))
        self.centroid = np.zeros((num, 2))
        self.previous_centroid = np.zeros((num, 2))
        self._contact_centroid = np.zeros((num, 2))  # lifting only: see contact_centroid
        self.heading = np.zeros((num, 2))
        self.phase = np.zeros(num)
        self.wave = np.zeros((num, 3))  # wave mode: current (A, w, k), in action units
        self._wave_set = np.zeros(num, dtype=bool)  # False until the episode's first action
        self._arc_interior = self.params.arc_length[1:-1]

    @property
    def contact_centroid(self) -> np.ndarray:
        """The friction-weighted centroid ``(N, 2)``: the centroid itself unless the worm
        lifts (the same array, chosen at each read, not kept as an alias, which a copy of
        the body would turn into two arrays)."""
        return self._contact_centroid if self.friction_control else self.centroid

    @property
    def n_substeps(self) -> int:
        """Graded SDIRK2 steps per control interval."""
        return self.params.n_substeps

    def reset(self, index: int, rng: np.random.Generator) -> None:
        """Put worm ``index`` at the start state, drawing its reset noise from ``rng``."""
        x = straight_positions(self.params)
        s = self.reset_noise_scale * self.params.length
        if s > 0:
            x = x + rng.uniform(-s, s, size=x.shape)
        self.positions[index] = x
        self.phase[index] = 0.0
        self.wave[index] = 0.0
        self._wave_set[index] = False
        self.friction[index] = 1.0
        self.failed[index] = False
        self.stats[index] = 0

    def step(self, actions: np.ndarray) -> None:
        """Advance every worm one control interval under clipped ``actions: (N, n_act)``."""
        before = self._set_moments(actions)
        if self.friction_control:
            self.config.friction_of(actions, out=self.friction)
        advance(self.params, self.positions, self._moments, self.friction, self._x_new, self.stats)
        np.not_equal(self.stats[:, FAILED], 0, out=self.failed)
        if before is not None and self.failed.any():  # a failed step keeps its wave too
            phase, wave, wave_set = before
            self.phase[self.failed] = phase[self.failed]
            self.wave[self.failed] = wave[self.failed]
            self._wave_set[self.failed] = wave_set[self.failed]
        self.positions, self._x_new = self._x_new, self.positions

    def observe(self, head: np.ndarray, tail: np.ndarray, rows: slice, moving: bool) -> None:
        """Joint angles and rates into ``head``; the wave and the friction multipliers into
        ``tail``; the centroids and the heading of worms ``rows``."""
        _proprioception(
            self.positions[rows],
            self._angles[rows],
            self.centroid[rows],
            self.previous_centroid[rows],
            self.heading[rows],
            head,
            self.params.dt,
            moving,
        )
        k = 0
        if self.action_mode == "wave":
            tail[:, 0] = np.cos(self.phase[rows])
            tail[:, 1] = np.sin(self.phase[rows])
            tail[:, 2:5] = self.wave[rows]
            k = 5
        if self.friction_control:
            tail[:, k:] = self.friction[rows]
            weights = self.friction[rows, :, None]
            self.contact_centroid[rows] = (weights * self.positions[rows]).sum(axis=1) / (
                weights.sum(axis=1)
            )

    def info(self, index: int | None = None) -> dict:
        """Diagnostics: arrays with a leading ``(N,)`` axis, or worm ``index``'s values."""
        rows, take = row_taker(index)
        return {
            "centroid": take(self.centroid[rows]),
            "contact_centroid": take(self.contact_centroid[rows]),
            # as observed: in float32 (the ids' info has always held the observed heading)
            "heading": self.heading[rows].astype(np.float32).astype(np.float64),
            "newton_iterations": take(self.stats[rows, ITERATIONS]),
            "substep_halvings": take(self.stats[rows, HALVINGS]),
            "solver_failed": take(self.failed[rows]),
        }

    def wave_parameters(self) -> np.ndarray:
        """Wave mode: the wave in force per worm, ``(N, 3)``: amplitude, angular frequency
        (rad/s) and wave number (rad/L)."""
        return np.stack(
            [
                self.max_moment * 0.5 * (self.wave[:, 0] + 1.0),
                self.omega_max * 0.5 * (self.wave[:, 1] + 1.0),
                self.k_max * self.wave[:, 2],
            ],
            axis=1,
        )

    def _set_moments(self, actions: np.ndarray):
        """Fill the per-node moments for this interval from clipped ``actions: (N, n_act)``.

        Wave mode advances the phase and the wave and returns their previous values
        ``(phase, wave, wave_set)``, for a failed step to restore; moments mode returns None.
        """
        if self.action_mode == "moments":
            self.config.moments_of(actions, out=self._moments[:, 1:-1])
            return None
        a = actions[:, : self._n_drive]
        before = (self.phase, self.wave, self._wave_set.copy())
        # the first action of an episode sets the wave; later ones steer it through the lag
        lagged = self.wave + self._wave_alpha * (a - self.wave)
        self.wave = np.where(self._wave_set[:, None], lagged, a)
        self._wave_set[:] = True
        amplitude, omega, k = self.wave_parameters().T
        dt = self.params.dt
        phase_mid = self.phase + 0.5 * omega * dt
        self._moments[:, 1:-1] = travelling_wave(amplitude, phase_mid, k, self._arc_interior)
        self.phase = (self.phase + omega * dt) % (2.0 * math.pi)
        return before
