"""The contractile sheet in finite strain (numpy/numba only): ``kinematics="finite"``.

The same square sheet, mesh, bands and friction multipliers as the linear sheet
(``crawl_env.physics.sheet.linear``), with three changes that make it exact at large strain:

- **Material.** A compressible neo-Hookean solid, ``W(F) = mu/2 (tr(F^T F) - 2) - mu ln J
  + lambda/2 (ln J)^2``, with the plane-stress Lame constants of ``youngs_modulus`` and
  ``poisson_ratio`` (``sheet_mesh.plane_stress_lame``), so that it linearises to the
  linear sheet.
- **Contraction.** A multiplicative eigenstrain, ``F = F_e F_c``: a band contracted by
  ``eps`` has ``F_c = (1 - eps) I`` (``contraction="isotropic"``, its stress-free area
  shrinks by ``(1 - eps)^2``) or ``diag(1 - eps, 1 / (1 - eps))`` (``"isochoric"``: shorter
  along x, longer along y, same area). The energy of an element is
  ``det(F_c) A_e W(F_e)``.
- **Friction over the current area.** Node ``i`` weighs ``w_i(x) = sum_e mu m_e a_e(x) / 3``
  with ``a_e`` the deformed triangle's area: the substrate resists each unit of *current*
  contact area. The contact centroid is ``sum_i w_i(x) x_i / sum_i w_i(x)``.

Backward Euler, ``W(x_new) (x_new - x_old) / dt = f_int(x_new)``, is solved by
``sheet.finite_solver``. Internal forces sum to zero, so each step satisfies
``sum_i w_i(x_new) (x_new - x_old) = 0`` (to round-off): with homogeneous friction the
contact centroid moves only because the weights change, i.e. because areas change
non-uniformly. As ``max_contraction -> 0`` the model reduces to the linear sheet, with
relative differences of the order of the strain.

This class is the sheet on flat, uniform ground with current-area friction, stepped by the
flat kernels of ``sheet.hyper``; any other substrate, or ``friction_area="reference"``,
takes :class:`~crawl_env.physics.sheet.surface.SurfaceSheet` (``build_sheet`` chooses).

The body centroid stays the mean of nodal positions weighted by lumped *reference* area
(the centre of mass); over a cycle that returns the sheet to its shape it moves exactly as
the contact centroid does. The friction floor (``FRICTION_FLOOR``) applies unchanged.
"""

from __future__ import annotations

import numpy as np

from crawl_env.physics.sheet.finite_solver import FAILED, finite_step, flat_surface
from crawl_env.physics.sheet.hyper import current_weights, residual, tangent, weighted_centroids
from crawl_env.physics.sheet.linear import FRICTION_FLOOR, Sheet, SheetParams
from crawl_env.physics.sheet.mesh import plane_stress_lame


def build_sheet(params: SheetParams) -> Sheet:
    """The sheet of ``params``: :class:`Sheet` (linear kinematics), :class:`FiniteSheet`
    (finite, on flat and uniform ground with current-area friction) or
    :class:`~crawl_env.physics.sheet.surface.SurfaceSheet` (finite, any other substrate or
    reference-area friction)."""
    if params.kinematics != "finite":
        return Sheet(params)
    if on_flat_kernels(params):
        return FiniteSheet(params)
    from crawl_env.physics.sheet.surface import SurfaceSheet  # it builds on FiniteSheet

    return SurfaceSheet(params)


def on_flat_kernels(params: SheetParams) -> bool:
    """Whether the finite sheet of ``params`` steps on the flat kernels (``sheet.hyper``)."""
    return params.substrate.is_trivial and params.friction_area == "current"


class FiniteSheet(Sheet):
    """The finite-strain sheet. Same interface as :class:`Sheet`; ``u: (..., n_dofs)``.

    ``contact_centroid`` and ``measure`` use the current-area weights; ``body_centroid``,
    ``band_moments`` and the band strains (band means of ``F - I``) are inherited. After
    every ``step_batch``, ``last_stats`` ``(batch, 4)`` holds per sheet the chord and Newton
    iterations, the substep halvings and a failure flag (see ``sheet.finite_solver``).
    """

    kinematics = "finite"
    flat_kernels = True  # steps on sheet.hyper (False: on sheet.membrane)

    def __init__(self, params: SheetParams):
        if self.flat_kernels and not on_flat_kernels(params):
            raise ValueError(
                "FiniteSheet is the finite sheet on flat, uniform ground with friction_area="
                "'current'; use crawl_env.physics.sheet.finite.build_sheet(params)"
            )
        super().__init__(params)
        mesh = self.mesh
        self.lame = plane_stress_lame(params.youngs_modulus, params.poisson_ratio)
        self._mesh_arrays = (mesh.triangles, mesh.gradients, mesh.areas, mesh.element_band)
        self._precond = self.system.precond  # two blocks in the mirror basis for even ny
        dofs = mesh.element_dofs
        self.bandwidth = int(np.abs(dofs[:, :, None] - dofs[:, None, :]).max())
        tol = params.newton_tol * params.length
        self._shared = (
            self._mesh_arrays,
            self.lame,
            self._precond,
            self.bandwidth,
            params.dt,
            tol,
            flat_surface(params.n_bands),
        )
        self._factors = np.zeros((0, *self.system.stiffness_band.shape))
        self._factor_friction = np.zeros((0, params.n_bands))
        self.last_stats = np.zeros((0, 4), dtype=np.int64)

    def inverse_contraction(self, contraction: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Diagonal ``(1 / c_x, 1 / c_y)`` of ``F_c^-1``, each ``(..., n_bands)``, of band
        eigenstrains ``contraction`` (``F_e = F F_c^-1``; read-only, may share memory)."""
        stretch = 1.0 - np.asarray(contraction, dtype=np.float64)
        inverse = 1.0 / stretch
        return (inverse, stretch) if self.params.contraction == "isochoric" else (inverse, inverse)

    def _weight_factors(self, friction: np.ndarray) -> np.ndarray:
        """``mu m / 3`` of the floored multipliers: a node's share of an element's weight."""
        return self.floored_friction(friction) * (self.params.mu / 3.0)

    def step_batch(
        self, u: np.ndarray, contraction: np.ndarray, friction: np.ndarray
    ) -> np.ndarray:
        """``u_new`` ``(batch, n_dofs)`` after one backward-Euler step of every sheet.

        ``u``: ``(batch, n_dofs)``; ``contraction``, ``friction``: ``(batch, n_bands)``.
        A sheet that cannot be stepped even in ``2**MAX_HALVINGS`` substeps keeps its ``u``
        and is flagged in ``last_stats[:, FAILED]`` (never an exception, so that one sheet's
        failure leaves the others of the batch alone).
        """
        u = np.ascontiguousarray(u, dtype=np.float64)
        batch = u.shape[0]
        if self._factors.shape[0] < batch:  # one cached preconditioner factor per sheet
            self._factors = np.zeros((batch, *self.system.stiffness_band.shape))
            self._factor_friction = np.full((batch, self.params.n_bands), np.nan)
        sx, sy = self.inverse_contraction(np.reshape(contraction, (batch, -1)))
        friction = self.floored_friction(np.reshape(friction, (batch, -1)))
        u_new = np.empty_like(u)
        self.last_stats = np.zeros((batch, 4), dtype=np.int64)
        sheets = (
            sx,
            sy,
            friction * (self.params.mu / 3.0),
            friction,
            self._factors,
            self._factor_friction,
            u,
            u_new,
            self.last_stats,
        )
        finite_step(self._shared, sheets)
        return u_new

    def current_weights(self, u: np.ndarray, friction: np.ndarray) -> np.ndarray:
        """Friction weights ``w_i(x)`` ``(n_nodes,)`` over the current area of one sheet."""
        w = np.empty(self.mesh.n_nodes)
        omega = self._weight_factors(friction)
        if not current_weights(self._mesh_arrays, omega, np.asarray(u, dtype=np.float64), w):
            raise ValueError("u inverts an element: the current area is not positive")
        return w

    def contact_weights(self, u: np.ndarray, friction: np.ndarray) -> np.ndarray:
        """Friction weights ``(n_nodes,)`` of one sheet: over the current area."""
        return self.current_weights(u, friction)

    def contact_centroid(self, u: np.ndarray, friction: np.ndarray) -> np.ndarray:
        """Current-area friction-weighted centroid ``(..., 2)``; ``friction: (..., n_bands)``."""
        u = np.asarray(u, dtype=np.float64)
        lead, n_bands = u.shape[:-1], self.params.n_bands
        omega = self._weight_factors(friction)
        if omega.shape[:-1] != lead:
            omega = np.broadcast_to(omega, (*lead, n_bands))
        flat_u = np.ascontiguousarray(u.reshape(-1, self.n_dofs))
        out = np.empty((flat_u.shape[0], 2))
        if not weighted_centroids(
            self._mesh_arrays,
            self.mesh.nodes,
            np.ascontiguousarray(omega.reshape(-1, n_bands)),
            flat_u,
            out,
        ):
            raise ValueError("u inverts an element: the current area is not positive")
        return out.reshape(*lead, 2)

    def measure(
        self, u: np.ndarray, friction: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Band strains ``(2 n_bands,)``, body and (current-area) contact centroids ``(2,)``."""
        strains, centroid, _ = super().measure(u, friction)
        return strains, centroid, self.contact_centroid(u, friction)

    def residual(self, u, u_old, contraction, friction) -> np.ndarray:
        """The backward-Euler residual ``R(u)`` ``(n_dofs,)`` of one sheet (``params.dt``)."""
        r, w = np.empty(self.n_dofs), np.empty(self.mesh.n_nodes)
        if not residual(*self._arguments(u, u_old, contraction, friction), r, w):
            raise ValueError("u inverts an element: the energy is not defined")
        return r

    def tangent(self, u, u_old, contraction, friction) -> np.ndarray:
        """The consistent tangent ``dR/du`` ``(n_dofs, n_dofs)`` of ``residual``, dense."""
        p, n = self.bandwidth, self.n_dofs
        band = np.zeros((n, 3 * p + 1))
        tangent(*self._arguments(u, u_old, contraction, friction), band, p)
        dense = np.zeros((n, n))
        columns, offsets = np.nonzero(band)
        dense[columns + offsets - 2 * p, columns] = band[columns, offsets]
        return dense

    def _arguments(self, u, u_old, contraction, friction) -> tuple:
        """``(mesh, material, bands, u, u_old, 1 / dt)`` of the ``sheet.hyper`` kernels."""
        bands = (*self.inverse_contraction(contraction), self._weight_factors(friction))
        u, u_old = np.asarray(u, dtype=np.float64), np.asarray(u_old, dtype=np.float64)
        return self._mesh_arrays, self.lame, bands, u, u_old, 1.0 / self.params.dt


__all__ = ["FAILED", "FRICTION_FLOOR", "FiniteSheet", "build_sheet"]
