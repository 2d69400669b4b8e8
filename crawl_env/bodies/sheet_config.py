"""The sheet's keywords: their ranges, and the pure function resolving them into the
sheet's parameters and actuation (``sheet_config``).

An action of ``n_actions`` entries in ``[-1, 1]`` (``action_layout``): the contraction of
each band, ``eps_j = max_contraction (a + 1) / 2``, rear (``x = 0``) to front, then, with
``friction_control``, each band's friction multiplier, ``m_j = min_friction + (1 -
min_friction) (a + 1) / 2``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from crawl_env.bodies.base import ActionBlock, TimeUnit, refined
from crawl_env.physics.checks import Flag, Int, Real, check_ranges, check_real
from crawl_env.physics.sheet.params import PARAM_RANGES, SheetParams

DEFAULT_RESET_NOISE = 1e-3  # body lengths, or a tenth of a cell if that is smaller
# A step longer than this many viscous times mu L^2 / E would leave the friction term, which
# alone pins the stiffness's rigid motions, below the round-off of the stiffness: the
# Cholesky factorisation would break down.
MAX_VISCOUS_STEPS = 1e4
# the sheet's time is in the units of dt; its natural scale is the viscous time mu L^2 / E
VISCOUS_TIME = TimeUnit("time units", " per unit time", "t")
_P = SheetParams  # the physics' defaults, read once below

SHEET_RANGES = {  # every keyword of sheet_config; the physical ones are SheetParams' own
    "nx": PARAM_RANGES["nx"],
    "ny": PARAM_RANGES["ny"],
    "n_bands": PARAM_RANGES["n_bands"],  # and <= nx
    "length": PARAM_RANGES["length"],
    "youngs_modulus": PARAM_RANGES["youngs_modulus"],
    "poisson_ratio": PARAM_RANGES["poisson_ratio"],
    "mu": PARAM_RANGES["mu"],
    "max_contraction": PARAM_RANGES["max_contraction"],
    "friction_control": Flag(),
    "min_friction": PARAM_RANGES["min_friction"],
    "dt": PARAM_RANGES["dt"],  # and <= MAX_VISCOUS_STEPS viscous times mu L^2 / E
    "reset_noise_scale": Real(0.0, 0.1, optional=True),  # and <= a tenth of a cell
    "n_substeps": Int(1, 64),
    "kinematics": PARAM_RANGES["kinematics"],
    "contraction": PARAM_RANGES["contraction"],  # isochoric: finite only
    "newton_tol": PARAM_RANGES["newton_tol"],  # finite only
}


@dataclass(frozen=True)
class SheetConfig:
    """A sheet's keywords resolved and validated (``sheet_config``): its physics
    (``params``, whose ``dt`` is the control interval) and how an action drives it."""

    params: SheetParams
    friction_control: bool  # actions also set every band's friction (lifting)
    reset_noise_scale: float  # body lengths
    n_substeps: int  # solver steps per control interval, each dt / n_substeps

    @property
    def anisotropy(self) -> float:
        """NaN: friction per unit area has no ``mu_n / mu_t`` (it is isotropic)."""
        return math.nan

    @property
    def n_actions(self) -> int:
        return self.params.n_bands * (2 if self.friction_control else 1)

    @property
    def action_layout(self) -> tuple[ActionBlock, ...]:
        """The band contractions and, with ``friction_control``, the band frictions."""
        bands = self.params.n_bands
        contraction = ActionBlock("contraction", "band", 0, bands)
        if not self.friction_control:
            return (contraction,)
        return contraction, ActionBlock("friction", "band", bands, 2 * bands)

    def refined_keywords(self) -> dict:
        """4x the substeps (``bodies.base.refined``); the linear step is one exact solve."""
        return refined(self.n_substeps)


def sheet_config(
    nx: int = _P.nx,
    ny: int = _P.ny,
    n_bands: int = _P.n_bands,
    length: float = _P.length,
    youngs_modulus: float = _P.youngs_modulus,
    poisson_ratio: float = _P.poisson_ratio,
    mu: float = _P.mu,
    max_contraction: float = _P.max_contraction,
    friction_control: bool = True,
    min_friction: float = _P.min_friction,
    dt: float = _P.dt,
    reset_noise_scale: float | None = None,
    n_substeps: int = 1,
    kinematics: str = _P.kinematics,
    contraction: str = _P.contraction,
    newton_tol: float = _P.newton_tol,
) -> SheetConfig:
    """The sheet's keywords (each an argument of its env, see ``SheetEnv``) checked against
    ``SHEET_RANGES`` and each other, resolved: the reset noise defaults to
    ``min(1e-3, 0.1 / max(nx, ny))`` body lengths."""
    check_ranges(SHEET_RANGES, locals())
    params = SheetParams(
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
    if dt > MAX_VISCOUS_STEPS * params.viscous_time:
        raise ValueError(
            f"dt must be <= {MAX_VISCOUS_STEPS:g} viscous times mu length^2 / "
            f"youngs_modulus = {MAX_VISCOUS_STEPS * params.viscous_time:g}, got {dt:g}"
        )
    cell = 1.0 / max(nx, ny)  # in body lengths
    if reset_noise_scale is None:
        reset_noise_scale = min(DEFAULT_RESET_NOISE, 0.1 * cell)
    check_real("reset_noise_scale", reset_noise_scale, low=0.0, high=0.1 * cell)
    return SheetConfig(
        params=params,
        friction_control=bool(friction_control),
        reset_noise_scale=float(reset_noise_scale),
        n_substeps=int(n_substeps),
    )
