"""A batch of worms with the env-level conventions: action scaling, observation, reward.

Shared by ``WormEnv`` (a batch of one) and the native vector env (a batch of many), so the
two cannot drift apart. No Gymnasium API here beyond the spaces; the physics is in
``crawl_env.physics.worm``.
"""

from __future__ import annotations

import math

import numpy as np
from gymnasium import spaces

from crawl_env.envs.buffers import row_taker
from crawl_env.envs.keywords import WORM_RANGES, check_ranges
from crawl_env.physics.checks import check_action, check_int, check_positive, check_real
from crawl_env.physics.friction import resolve_friction
from crawl_env.physics.wave import travelling_wave
from crawl_env.physics.worm import (
    FAILED,
    HALVINGS,
    ITERATIONS,
    N_STATS,
    WormParams,
    advance,
    straight_positions,
)
from crawl_env.physics.worm_features import observe

ACTION_MODES = ("moments", "wave")
MAX_SPEED = 100.0  # observed centroid speed is clipped to this, body lengths per second
DEFAULT_RESET_NOISE = 1e-3  # body lengths, or a tenth of a segment if that is smaller


class WormBatch:
    """``num_worms`` worms stepped together; every keyword is a ``WormEnv`` argument.

    Buffers (read them, do not keep references across steps): ``obs: (N, n_obs) float32``,
    ``reward: (N,)``, ``centroid: (N, 2)``, ``positions: (N, n_nodes, 2)``,
    ``stats: (N, N_STATS)`` (the solver's counts, see ``physics.worm.step``), ``failed:
    (N,)`` bool.

    A worm whose implicit step fails within the solver's caps (see ``physics.worm``) keeps
    its state for that step: its reward is 0, its observation shows a body at rest, in wave
    mode its phase and wave do not advance, and ``failed[w]`` is True. The envs end that
    worm's episode (``truncated``); every other worm's step is unaffected.
    """

    KEYWORD_RANGES = WORM_RANGES  # the range of every keyword (crawl_env.envs.keywords)

    def __init__(
        self,
        num_worms: int = 1,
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
        wave_time_constant: float = 0.5,
        reset_noise_scale: float | None = None,
        n_substeps: int = 4,
        newton_tol: float = 1e-4,
    ):
        check_ranges(WORM_RANGES, locals())
        num = check_int("num_envs", num_worms, 1)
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
        self.action_mode = action_mode
        self.max_moment = check_positive("max_moment", max_moment)
        nyquist_omega, nyquist_k = math.pi / self.params.dt, math.pi * n_segments / length
        self.omega_max = nyquist_omega if omega_max is None else omega_max
        self.k_max = nyquist_k if k_max is None else k_max
        check_real("omega_max", self.omega_max, low=0.0, high=nyquist_omega, low_open=True)
        check_real("k_max", self.k_max, low=0.0, high=nyquist_k, low_open=True)
        self.wave_time_constant = check_real("wave_time_constant", wave_time_constant, low=0.0)
        self._wave_alpha = (
            -math.expm1(-self.params.dt / self.wave_time_constant)
            if self.wave_time_constant > 0
            else 1.0
        )
        segment = 1.0 / n_segments  # in body lengths
        if reset_noise_scale is None:
            reset_noise_scale = min(DEFAULT_RESET_NOISE, 0.1 * segment)
        self.reset_noise_scale = check_real(
            "reset_noise_scale", reset_noise_scale, low=0.0, high=0.1 * segment
        )

        n = self.params.n_segments
        n_act = n - 1 if action_mode == "moments" else 3
        self.single_action_space = spaces.Box(-1.0, 1.0, (n_act,), np.float32)
        rate = math.pi / self.params.dt
        high = [math.pi] * (n - 1) + [rate] * (n - 1) + [1.0, 1.0] + [MAX_SPEED] * 2
        if action_mode == "wave":
            high += [1.0] * 5  # cos, sin of the phase; the wave's (A, w, k) in action units
        high = np.array(high, dtype=np.float32)
        self.single_observation_space = spaces.Box(-high, high, dtype=np.float32)

        nodes = self.params.n_nodes
        self.num_worms = num
        self.positions = np.zeros((num, nodes, 2))
        self._x_new = np.zeros((num, nodes, 2))
        self._moments = np.zeros((num, nodes))  # per node, ends stay zero
        self._friction = np.ones((num, nodes))  # per-node friction multipliers
        self.stats = np.zeros((num, N_STATS), dtype=np.int64)
        self.failed = np.zeros(num, dtype=bool)
        self._angles = np.zeros((num, n - 1))
        self.centroid = np.zeros((num, 2))
        self.obs = np.zeros((num, high.size), dtype=np.float32)
        self.reward = np.zeros(num)
        self.phase = np.zeros(num)
        self.wave = np.zeros((num, 3))  # wave mode: current (A, w, k), in action units
        self._wave_set = np.zeros(num, dtype=bool)  # False until the episode's first action
        self._arc_interior = self.params.arc_length[1:-1]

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
        self.centroid[index] = x.mean(axis=0)
        self.phase[index] = 0.0
        self.wave[index] = 0.0
        self._wave_set[index] = False
        self.failed[index] = False
        self.stats[index] = 0
        row = slice(index, index + 1)
        observe(
            self.positions[row],
            self._angles[row],
            self.centroid[row],
            self.params.dt,
            self.params.length,
            MAX_SPEED,
            self.obs[row],
            self.reward[row],
        )
        n = self.params.n_segments
        self.obs[index, n - 1 : 2 * n - 2] = 0.0  # no rates and no velocity at rest
        self.obs[index, 2 * n : 2 * n + 2] = 0.0
        self.reward[index] = 0.0
        self._write_wave_observation()

    def step(self, actions) -> None:
        """Advance every worm one control interval under ``actions: (N, n_act)``."""
        a = check_action(actions, (self.num_worms, *self.single_action_space.shape))
        before = self._set_moments(a)
        advance(self.params, self.positions, self._moments, self._friction, self._x_new, self.stats)
        np.not_equal(self.stats[:, FAILED], 0, out=self.failed)
        if before is not None and self.failed.any():  # a failed step keeps its wave too
            phase, wave, wave_set = before
            self.phase[self.failed] = phase[self.failed]
            self.wave[self.failed] = wave[self.failed]
            self._wave_set[self.failed] = wave_set[self.failed]
        self.positions, self._x_new = self._x_new, self.positions
        observe(
            self.positions,
            self._angles,
            self.centroid,
            self.params.dt,
            self.params.length,
            MAX_SPEED,
            self.obs,
            self.reward,
        )
        self._write_wave_observation()

    def info(self, index: int | None = None) -> dict:
        """Per-worm reward terms and diagnostics: arrays with a leading ``(N,)`` axis, or the
        values of worm ``index`` alone (numpy scalars and ``(2,)`` arrays)."""
        rows, take = row_taker(index)
        n = self.params.n_segments
        return {
            "reward_forward": take(self.reward[rows]),
            "x_position": take(self.centroid[rows, 0]),
            "x_velocity": self.reward[rows] / self.params.dt,
            "centroid": take(self.centroid[rows]),
            "contact_centroid": take(self.centroid[rows]),
            "heading": self.obs[rows, 2 * n - 2 : 2 * n].astype(np.float64),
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

    def _set_moments(self, a: np.ndarray):
        """Fill the per-node moments for this interval from clipped actions ``(N, n_act)``.

        Wave mode advances the phase and the wave and returns their previous values
        ``(phase, wave, wave_set)``, for a failed step to restore; moments mode returns None.
        """
        if self.action_mode == "moments":
            np.multiply(a, self.max_moment, out=self._moments[:, 1:-1])
            return None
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

    def _write_wave_observation(self) -> None:
        if self.action_mode == "wave":
            self.obs[:, -5] = np.cos(self.phase)
            self.obs[:, -4] = np.sin(self.phase)
            self.obs[:, -3:] = self.wave
