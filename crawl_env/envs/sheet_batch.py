"""A batch of sheets with the env-level conventions: action scaling, observation, reward.

Shared by ``SheetEnv`` (a batch of one) and the native vector env (a batch of many), so the
two cannot drift apart. No Gymnasium API here beyond the spaces; the physics is in
``crawl_env.physics.sheet`` (``kinematics="linear"``) and ``crawl_env.physics.sheet_finite``
(``"finite"``). A step is one call of ``step_batch`` (every sheet shares the mesh, each has
its own friction) and one compiled pass that measures every sheet and writes its
observation and reward; the finite sheet then overwrites the contact centroid with its
current-area value.
"""

from __future__ import annotations

import dataclasses

import numba
import numpy as np
from gymnasium import spaces

from crawl_env.envs.buffers import row_taker
from crawl_env.envs.keywords import SHEET_RANGES, check_ranges
from crawl_env.physics.checks import check_action, check_int, check_real
from crawl_env.physics.sheet import SheetParams, _measure
from crawl_env.physics.sheet_finite import FAILED, FiniteSheet, build_sheet

UNBOUNDED = float(np.finfo(np.float32).max)  # finite stand-in for an unbounded entry
DEFAULT_RESET_NOISE = 1e-3  # body lengths, or a tenth of a cell if that is smaller
# A step longer than this many viscous times mu L^2 / E would leave the friction term, which
# alone pins the stiffness's rigid motions, below the round-off of the stiffness: the
# Cholesky factorisation would break down.
MAX_VISCOUS_STEPS = 1e4


@numba.njit(cache=True)
def _observe(
    operator,
    offset,
    band_area,
    u,
    contraction,
    friction,
    actions,
    ctrl_cost_weight,
    length,
    length_dt,
    moving,
    measured,
    velocity,
    reward_forward,
    reward_ctrl,
    reward,
    obs,
):
    """Measure every sheet and write its observation and reward terms, ``(batch, ...)``.

    ``measured`` rows are ``[band strains (2 n_bands), body centroid (2), band moments
    (2 n_bands), contact centroid (2)]`` as ``physics.sheet._measure`` writes them; on entry
    they hold the previous state, whose body centroid gives the step's displacement when
    ``moving`` (otherwise velocity and rewards are zero: a reset). ``actions``: clipped,
    ``(batch, n_act)``, for the control cost.
    """
    batch, n_bands = contraction.shape
    rows = operator.shape[0]
    first_centroid = 2 * n_bands
    for s in range(batch):
        row = measured[s]
        old_x = row[first_centroid]
        old_y = row[first_centroid + 1]
        _measure(operator, offset, band_area, u[s], friction[s], row)
        new_x = row[first_centroid]
        new_y = row[first_centroid + 1]
        if moving:
            velocity[s, 0] = (new_x - old_x) / length_dt
            velocity[s, 1] = (new_y - old_y) / length_dt
            forward = (new_x - old_x) / length
            squares = 0.0
            for k in range(actions.shape[1]):
                squares += actions[s, k] * actions[s, k]
            ctrl = -ctrl_cost_weight * squares
        else:
            velocity[s, 0] = 0.0
            velocity[s, 1] = 0.0
            forward = 0.0
            ctrl = 0.0
        reward_forward[s] = forward
        reward_ctrl[s] = ctrl
        reward[s] = forward + ctrl
        o = obs[s]
        for j in range(2 * n_bands):
            o[j] = row[j]
        for j in range(n_bands):
            o[2 * n_bands + j] = contraction[s, j]
            o[3 * n_bands + j] = friction[s, j]
        o[4 * n_bands] = velocity[s, 0]
        o[4 * n_bands + 1] = velocity[s, 1]
        o[4 * n_bands + 2] = (row[rows] - new_x) / length
        o[4 * n_bands + 3] = (row[rows + 1] - new_y) / length


class SheetBatch:
    """``num_worms`` sheets stepped together; every keyword is a ``SheetEnv`` argument.

    (``num_worms`` is the batch size; the name is the batch-core protocol's, see
    ``crawl_env.vector.BatchVectorEnv``.)

    Buffers (read them, do not keep references across steps): ``obs: (N, n_obs) float32``,
    ``reward: (N,)``, ``u: (N, n_dofs)`` nodal displacements, ``contraction`` and
    ``friction: (N, n_bands)`` of the last step, ``centroid`` and ``contact_centroid:
    (N, 2)``, ``velocity: (N, 2)`` (body centroid, body lengths per unit time),
    ``reward_forward`` and ``reward_ctrl: (N,)``.
    """

    KEYWORD_RANGES = SHEET_RANGES  # the range of every keyword (crawl_env.envs.keywords)

    def __init__(
        self,
        num_worms: int = 1,
        nx: int = 12,
        ny: int = 12,
        n_bands: int = 6,
        length: float = 1.0,
        youngs_modulus: float = 1.0,
        poisson_ratio: float = 0.3,
        mu: float = 1.0,
        max_contraction: float = 0.1,
        friction_control: bool = True,
        min_friction: float = 0.0,
        dt: float = 0.05,
        reset_noise_scale: float | None = None,
        ctrl_cost_weight: float = 0.0,
        n_substeps: int = 1,
        kinematics: str = "linear",
        contraction: str = "isotropic",
        newton_tol: float = 1e-8,
    ):
        check_ranges(SHEET_RANGES, locals())
        num = check_int("num_envs", num_worms, 1)
        self.n_substeps = check_int("n_substeps", n_substeps, 1)
        self.params = SheetParams(
            nx=nx,
            ny=ny,
            n_bands=n_bands,
            length=length,
            youngs_modulus=youngs_modulus,
            poisson_ratio=poisson_ratio,
            mu=mu,
            dt=dt,
            max_contraction=max_contraction,
            min_friction=min_friction,
            kinematics=kinematics,
            contraction=contraction,
            newton_tol=newton_tol,
        )
        if not isinstance(friction_control, (bool, np.bool_)):
            raise ValueError(f"friction_control must be True or False, got {friction_control!r}")
        self.friction_control = bool(friction_control)
        if dt > MAX_VISCOUS_STEPS * self.params.viscous_time:
            raise ValueError(
                f"dt must be <= {MAX_VISCOUS_STEPS:g} viscous times mu length^2 / "
                f"youngs_modulus = {MAX_VISCOUS_STEPS * self.params.viscous_time:g}, got {dt:g}"
            )
        cell = 1.0 / max(nx, ny)  # in body lengths
        if reset_noise_scale is None:
            reset_noise_scale = min(DEFAULT_RESET_NOISE, 0.1 * cell)
        self.reset_noise_scale = check_real(
            "reset_noise_scale", reset_noise_scale, low=0.0, high=0.1 * cell
        )
        self.ctrl_cost_weight = check_real("ctrl_cost_weight", ctrl_cost_weight, low=0.0)
        # the solver steps dt / n_substeps; the env reports per control interval dt
        self.sheet = build_sheet(dataclasses.replace(self.params, dt=dt / self.n_substeps))
        n_actions = 2 * n_bands if self.friction_control else n_bands
        self.single_action_space = spaces.Box(-1.0, 1.0, (n_actions,), np.float32)
        self.single_observation_space = self._observation_box()

        self.num_worms = num
        self.u = np.zeros((num, self.sheet.n_dofs))
        self.contraction = np.zeros((num, n_bands))
        self.friction = np.ones((num, n_bands))
        n_rows = self.sheet._measure_operator.shape[0]
        self._measured = np.zeros((num, n_rows + 2))  # see _observe
        self.centroid = self._measured[:, 2 * n_bands : 2 * n_bands + 2]  # views
        self.contact_centroid = self._measured[:, n_rows:]
        self.velocity = np.zeros((num, 2))
        self.reward_forward = np.zeros(num)
        self.reward_ctrl = np.zeros(num)
        self.reward = np.zeros(num)
        self.failed = np.zeros(num, dtype=bool)  # finite kinematics: the step could not be taken
        self.obs = np.zeros((num, 4 * n_bands + 4), dtype=np.float32)
        self._no_actions = np.zeros((num, n_actions))
        self._observe(slice(None), self._no_actions, moving=False)

    def _observation_box(self) -> spaces.Box:
        """Bounds of ``SheetEnv``'s observation table; ``UNBOUNDED`` stands in for infinity."""
        n_bands, p = self.params.n_bands, self.params
        low = np.concatenate(
            [
                np.full(2 * n_bands, -UNBOUNDED),
                np.zeros(2 * n_bands),
                np.full(2, -UNBOUNDED),
                np.full(2, -2.0),
            ]
        )
        high = np.concatenate(
            [
                np.full(2 * n_bands, UNBOUNDED),
                np.full(n_bands, p.max_contraction),
                np.ones(n_bands),
                np.full(2, UNBOUNDED),
                np.full(2, 2.0),
            ]
        )
        return spaces.Box(low.astype(np.float32), high.astype(np.float32), dtype=np.float32)

    def reset(self, index: int, rng: np.random.Generator) -> None:
        """Put sheet ``index`` at the start state, drawing its reset noise from ``rng``."""
        noise = self.reset_noise_scale * self.params.length
        self.u[index] = rng.uniform(-noise, noise, self.sheet.n_dofs)
        self.contraction[index] = 0.0
        self.friction[index] = 1.0
        self._observe(slice(index, index + 1), self._no_actions, moving=False)

    def step(self, actions) -> None:
        """Advance every sheet one step under ``actions: (N, n_act)``."""
        a = check_action(actions, (self.num_worms, *self.single_action_space.shape))
        p, n_bands = self.params, self.params.n_bands
        np.multiply(p.max_contraction * 0.5, a[:, :n_bands] + 1.0, out=self.contraction)
        if self.friction_control:
            np.multiply((1.0 - p.min_friction) * 0.5, a[:, n_bands:] + 1.0, out=self.friction)
            self.friction += p.min_friction
        before = self.u
        self.failed[:] = False
        for _ in range(self.n_substeps):  # friction is held, so each factor is reused
            self.u = self.sheet.step_batch(self.u, self.contraction, self.friction)
            if self.params.kinematics == "finite":  # the linear step is one solve: never fails
                self.failed |= self.sheet.last_stats[:, FAILED] != 0
        if self.failed.any():  # a failed sheet keeps its state for the whole control step
            self.u[self.failed] = before[self.failed]
        self._observe(slice(None), a, moving=True)

    def info(self, index: int | None = None) -> dict:
        """``SheetEnv``'s info: arrays with a leading ``(N,)`` axis, or the values of sheet
        ``index`` alone."""
        rows, take = row_taker(index)
        return {
            "centroid": take(self.centroid[rows]),
            "contact_centroid": take(self.contact_centroid[rows]),
            "x_position": take(self.centroid[rows, 0]),
            "x_velocity": take(self.velocity[rows, 0]),
            "reward_forward": take(self.reward_forward[rows]),
            "reward_ctrl": take(self.reward_ctrl[rows]),
            "solver_failed": take(self.failed[rows]),
        }

    def _observe(self, rows: slice, actions: np.ndarray, moving: bool) -> None:
        p, sheet = self.params, self.sheet
        _observe(
            sheet._measure_operator,
            sheet._measure_offset,
            sheet._band_area,
            self.u[rows],
            self.contraction[rows],
            self.friction[rows],
            actions[rows],
            self.ctrl_cost_weight,
            p.length,
            p.length * p.dt,
            moving,
            self._measured[rows],
            self.velocity[rows],
            self.reward_forward[rows],
            self.reward_ctrl[rows],
            self.reward[rows],
            self.obs[rows],
        )
        if isinstance(sheet, FiniteSheet):  # the contact centroid over the current area
            n_bands = p.n_bands
            contact = sheet.contact_centroid(self.u[rows], self.friction[rows])
            self.contact_centroid[rows] = contact
            offset = (contact - self.centroid[rows]) / p.length
            self.obs[rows, 4 * n_bands + 2 : 4 * n_bands + 4] = offset
