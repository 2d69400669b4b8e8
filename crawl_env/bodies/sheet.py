"""A batch of contractile sheets: band actuation, one batched step, measurements.

The physics is ``crawl_env.physics.sheet.linear`` (``kinematics="linear"``) and
``crawl_env.physics.sheet.finite`` (``"finite"``); this layer turns actions in ``[-1, 1]``
into band contractions and, with ``friction_control``, band friction multipliers, steps
every sheet at once (one ``step_batch`` call per substep: the sheets share the mesh, each
has its own friction) and measures them in one compiled pass: band strains, the body
centroid and the contact centroid (over the current area with finite kinematics).
The keywords are resolved once by ``bodies.sheet_config.sheet_config``; defaults shared
with the physics come from ``SheetParams`` (one source of truth).
"""

from __future__ import annotations

import dataclasses

import numba
import numpy as np
from gymnasium import spaces

from crawl_env.bodies.buffers import row_taker
from crawl_env.bodies.sheet_config import SHEET_RANGES, VISCOUS_TIME, SheetConfig, sheet_config
from crawl_env.physics.checks import check_int
from crawl_env.physics.sheet.finite import FAILED, FiniteSheet, build_sheet
from crawl_env.physics.sheet.linear import measure_rows

UNBOUNDED = float(np.finfo(np.float32).max)  # finite stand-in for an unbounded entry


@numba.njit(cache=True)
def _measure_sheets(
    operator, offset, band_area, u, contraction, friction, measured, previous, head, tail,
    length, moving,
):  # fmt: skip
    """Measure every sheet ``u: (batch, n_dofs)``: ``measured`` rows ``[band strains
    (2 n_bands), body centroid (2), band moments (2 n_bands), contact centroid (2)]`` (as
    ``physics.sheet.measure_rows`` writes them; ``previous`` takes the old body centroid, or
    the new one unless ``moving``); ``head`` the strains, contractions and frictions,
    ``tail`` the contact centroid's offset from the body centroid in body lengths."""
    batch, n_bands = contraction.shape
    rows = operator.shape[0]
    first_centroid = 2 * n_bands
    for s in range(batch):
        row = measured[s]
        previous[s, 0] = row[first_centroid]
        previous[s, 1] = row[first_centroid + 1]
        measure_rows(operator, offset, band_area, u[s], friction[s], row)
        new_x = row[first_centroid]
        new_y = row[first_centroid + 1]
        if not moving:
            previous[s, 0] = new_x
            previous[s, 1] = new_y
        h = head[s]
        for j in range(2 * n_bands):
            h[j] = row[j]
        for j in range(n_bands):
            h[2 * n_bands + j] = contraction[s, j]
            h[3 * n_bands + j] = friction[s, j]
        tail[s, 0] = (row[rows] - new_x) / length
        tail[s, 1] = (row[rows + 1] - new_y) / length


class SheetBody:
    """``num`` sheets stepped together, configured by the keywords of ``sheet_config`` (each
    a sheet env argument); ``config`` is the resolved ``SheetConfig``.

    Buffers (read them, do not keep references across steps): ``u: (N, n_dofs)`` nodal
    displacements, ``contraction`` and ``friction: (N, n_bands)`` of the last step,
    ``centroid``, ``previous_centroid`` and ``contact_centroid: (N, 2)``, ``failed: (N,)``
    (finite kinematics: the step could not be taken, the sheet kept its state).
    """

    NAME = "sheet"
    TIME_UNIT = VISCOUS_TIME
    KEYWORD_RANGES = SHEET_RANGES  # the range of every keyword (crawl_env.bodies.keywords)
    configure = staticmethod(sheet_config)  # its signature is the list of keywords
    heading = None  # a square sheet has no heading

    def __init__(self, num: int = 1, **keywords):
        self.config: SheetConfig = sheet_config(**keywords)
        self.num = check_int("num_envs", num, 1)
        self.params, self.n_substeps = self.config.params, self.config.n_substeps
        self.friction_control = self.config.friction_control
        self.reset_noise_scale = self.config.reset_noise_scale
        dt, n_bands = self.params.dt, self.params.n_bands
        # the solver steps dt / n_substeps; the env reports per control interval dt
        self.sheet = build_sheet(dataclasses.replace(self.params, dt=dt / self.n_substeps))
        self._band_area = self.sheet.band_area
        self.action_space = spaces.Box(-1.0, 1.0, (self.config.n_actions,), np.float32)
        self.head_bounds = (
            np.concatenate([np.full(2 * n_bands, -UNBOUNDED), np.zeros(2 * n_bands)]),
            np.concatenate(
                [
                    np.full(2 * n_bands, UNBOUNDED),
                    np.full(n_bands, self.params.max_contraction),
                    np.ones(n_bands),
                ]
            ),
        )
        self.tail_bounds = (np.full(2, -2.0), np.full(2, 2.0))

        num = self.num
        self.u = np.zeros((num, self.sheet.n_dofs))
        self.contraction = np.zeros((num, n_bands))
        self.friction = np.ones((num, n_bands))
        n_rows = self.sheet.measure_operator.shape[0]
        self._measured = np.zeros((num, n_rows + 2))  # see _measure_sheets
        self.previous_centroid = np.zeros((num, 2))
        self.failed = np.zeros(num, dtype=bool)

    # The centroids are columns of the measurements, taken at each read: a view kept as an
    # attribute would be cut from them by a copy of the body (tests/envs/test_copies.py).
    @property
    def centroid(self) -> np.ndarray:
        n_bands = self.params.n_bands
        return self._measured[:, 2 * n_bands : 2 * n_bands + 2]

    @property
    def contact_centroid(self) -> np.ndarray:
        return self._measured[:, -2:]

    def reset(self, index: int, rng: np.random.Generator) -> None:
        """Put sheet ``index`` at the start state, drawing its reset noise from ``rng``."""
        noise = self.reset_noise_scale * self.params.length
        self.u[index] = rng.uniform(-noise, noise, self.sheet.n_dofs)
        self.contraction[index] = 0.0
        self.friction[index] = 1.0
        self.failed[index] = False

    def step(self, actions: np.ndarray) -> None:
        """Advance every sheet one step under clipped ``actions: (N, n_act)``."""
        p, n_bands = self.params, self.params.n_bands
        np.multiply(p.max_contraction * 0.5, actions[:, :n_bands] + 1.0, out=self.contraction)
        if self.friction_control:
            np.multiply((1.0 - p.min_friction) * 0.5, actions[:, n_bands:] + 1.0, out=self.friction)
            self.friction += p.min_friction
        before = self.u
        self.failed[:] = False
        for _ in range(self.n_substeps):  # friction is held, so each factor is reused
            self.u = self.sheet.step_batch(self.u, self.contraction, self.friction)
            if self.params.kinematics == "finite":  # the linear step is one solve: never fails
                self.failed |= self.sheet.last_stats[:, FAILED] != 0
        if self.failed.any():  # a failed sheet keeps its state for the whole control step
            self.u[self.failed] = before[self.failed]

    def observe(self, head: np.ndarray, tail: np.ndarray, rows: slice, moving: bool) -> None:
        """Band strains, contractions and frictions into ``head``; the contact centroid's
        offset into ``tail``; the centroids of sheets ``rows``."""
        p, sheet = self.params, self.sheet
        _measure_sheets(
            sheet.measure_operator,
            sheet.measure_offset,
            self._band_area,
            self.u[rows],
            self.contraction[rows],
            self.friction[rows],
            self._measured[rows],
            self.previous_centroid[rows],
            head,
            tail,
            p.length,
            moving,
        )
        if isinstance(sheet, FiniteSheet):  # the contact centroid over the current area
            contact = sheet.contact_centroid(self.u[rows], self.friction[rows])
            self.contact_centroid[rows] = contact
            tail[:] = (contact - self.centroid[rows]) / p.length

    def info(self, index: int | None = None) -> dict:
        """Diagnostics: arrays with a leading ``(N,)`` axis, or sheet ``index``'s values."""
        rows, take = row_taker(index)
        return {
            "centroid": take(self.centroid[rows]),
            "contact_centroid": take(self.contact_centroid[rows]),
            "solver_failed": take(self.failed[rows]),
        }
