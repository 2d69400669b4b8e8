"""The sheet's parameters (``SheetParams``), shared by every sheet class, and their ranges."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from crawl_env.physics.checks import POSITIVE, Choice, Int, Real, check_int, check_ranges
from crawl_env.physics.sheet.mesh import DIAGONALS
from crawl_env.physics.substrate import Substrate, as_substrate

FRICTION_FLOOR = 1e-3  # smallest friction multiplier the solver uses, relative to mu
KINEMATICS = ("linear", "finite")  # small strain (this module) or finite strain (sheet_finite)
CONTRACTIONS = ("isotropic", "isochoric")  # F_c = (1 - eps) I or diag(1 - eps, 1 / (1 - eps))
FRICTION_AREAS = ("current", "reference")  # the area friction acts on (finite kinematics)
FINITE_MAX_CONTRACTION = 0.5  # the finite-strain solver is tested up to here (bang-bang, lifted)
MIN_RADIUS = math.sqrt(2.0) / math.pi  # lengths: the sheet lies within a quarter turn

# The one range of each field of ``SheetParams`` (the checks across fields, and the
# substrate's own, are in its ``__post_init__``); the sheet's env keywords take theirs from
# here (``crawl_env.bodies.sheet_config.SHEET_RANGES``).
PARAM_RANGES = {
    "nx": Int(1, 64),
    "ny": Int(1, 64),
    "n_bands": Int(1, 64),  # and <= nx
    "length": POSITIVE,
    "youngs_modulus": POSITIVE,
    # nu -> -1 makes the shear modulus E / (2 (1 + nu)) blow up: the step's Cholesky fails
    "poisson_ratio": Real(-0.99, 0.5, high_open=True),
    "mu": POSITIVE,
    "dt": POSITIVE,
    "max_contraction": Real(0.0, 1.0, high_open=True),  # and <= 0.5 in finite strain
    "min_friction": Real(0.0, 1.0),
    "kinematics": Choice(KINEMATICS),
    "contraction": Choice(CONTRACTIONS),  # isochoric: finite only
    "newton_tol": Real(1e-15, 1e-3),  # finite only
    "friction_area": Choice(FRICTION_AREAS),  # reference: finite only makes a difference
    "diagonals": Choice(DIAGONALS),
}


@dataclass(frozen=True)
class SheetParams:
    """Parameters of the sheet; every field is checked on construction against its range in
    ``PARAM_RANGES`` (dimensional ones in ``[1e-6, 1e6]``).

    Attributes:
        nx, ny: cells along x and y (``1 .. 64``).
        n_bands: vertical bands of equal width, ``1 <= n_bands <= nx``.
        length: side ``L`` of the square reference sheet.
        youngs_modulus: ``E`` (force per length, unit thickness).
        poisson_ratio: ``nu`` in ``[-0.99, 0.5)``.
        mu: friction per unit area and unit velocity of a band in full contact.
        dt: time step; the viscous time is ``mu L^2 / E``.
        max_contraction: eigenstrain of a fully contracted band, in ``[0, 1)`` (``[0, 0.5]``
            with finite kinematics).
        min_friction: friction multiplier of a fully lifted band, in ``[0, 1]`` (the solver
            still floors it at ``FRICTION_FLOOR``).
        kinematics: ``"linear"`` (small strain, :class:`Sheet`) or ``"finite"`` (neo-Hookean,
            :class:`~crawl_env.physics.sheet.finite.FiniteSheet`).
        contraction: ``"isotropic"`` or, with finite kinematics only, ``"isochoric"``
            (area-preserving, shortening along x).
        newton_tol: finite kinematics only: the Newton iteration stops once its estimated
            position error is below ``newton_tol * length`` (in ``[1e-15, 1e-3]``).
        substrate: the ground, anything ``crawl_env.physics.substrate.as_substrate`` reads
            (None: flat and uniform). Its origin lies under the sheet's centre at rest: a
            node at ``x`` is at the chart point ``q = x - (L/2, L/2)``. A friction field
            multiplies the bands' multipliers where each node is at the start of each step
            (``sheet.fields``); a curved surface needs finite kinematics and carries the
            sheet as a membrane (``sheet.surface``), with a radius of at least
            ``sqrt(2) L / pi``.
        friction_area: finite kinematics: friction per unit ``"current"`` (deformed) area, or
            per unit ``"reference"`` area (fixed weights). The linear sheet's areas never
            change (small strain): for it the two are the same.
        diagonals: how cells are split into triangles, ``"halves"`` or ``"quadrants"``
            (also mirror-symmetric about ``x = L/2`` for even ``nx``; see ``sheet.mesh``).
    """

    nx: int = 12
    ny: int = 12
    n_bands: int = 6
    length: float = 1.0
    youngs_modulus: float = 1.0
    poisson_ratio: float = 0.3
    mu: float = 1.0
    dt: float = 0.05
    max_contraction: float = 0.1
    min_friction: float = 0.0
    kinematics: str = "linear"
    contraction: str = "isotropic"
    newton_tol: float = 1e-8
    substrate: Substrate = field(default_factory=Substrate)
    friction_area: str = "current"
    diagonals: str = "halves"

    def __post_init__(self) -> None:
        check_ranges(PARAM_RANGES, {name: getattr(self, name) for name in PARAM_RANGES})
        check_int("n_bands", self.n_bands, 1, self.nx)
        if self.contraction == "isochoric" and self.kinematics != "finite":
            raise ValueError("contraction='isochoric' needs kinematics='finite'")
        if self.kinematics == "finite" and self.max_contraction > FINITE_MAX_CONTRACTION:
            raise ValueError(
                f"max_contraction must be in [0, {FINITE_MAX_CONTRACTION}] with kinematics="
                f"'finite' (the solver's tested range), got {self.max_contraction}"
            )
        object.__setattr__(self, "substrate", as_substrate(self.substrate))
        self._check_surface()

    def _check_surface(self) -> None:
        surface = self.substrate.surface
        if surface.is_flat:
            return
        if self.kinematics != "finite":
            raise ValueError(
                f"substrate surface {surface.name!r} needs kinematics='finite' (the linear "
                "sheet is a plane-stress body on flat ground)"
            )
        radius = getattr(surface, "radius", math.inf)
        if radius < MIN_RADIUS * self.length:
            raise ValueError(
                f"substrate {surface.name} radius must be >= sqrt(2) length / pi = "
                f"{MIN_RADIUS * self.length:.6g} (the sheet within a quarter turn), got {radius}"
            )

    @property
    def viscous_time(self) -> float:
        """``mu L^2 / E``, the time scale of viscous relaxation of the whole sheet."""
        return self.mu * self.length**2 / self.youngs_modulus

    @property
    def band_width(self) -> float:
        return self.length / self.n_bands

    @property
    def band_centers(self) -> np.ndarray:
        """``(n_bands,)`` x coordinate of each band's centre line."""
        return (np.arange(self.n_bands) + 0.5) * self.band_width

    @property
    def centre(self) -> tuple[float, float]:
        """``(L/2, L/2)``: the sheet's centre at rest, over the substrate's origin."""
        return 0.5 * self.length, 0.5 * self.length
