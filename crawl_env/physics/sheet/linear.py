"""The contractile finite-element sheet of the paper's Example 1 (numpy/scipy/numba only).

A square sheet ``[0, L]^2`` lies flat on a viscous substrate over its whole area. It is a
plane-stress, small-strain linear elastic solid (``youngs_modulus`` E, ``poisson_ratio`` nu)
meshed with P1 triangles (see ``crawl_env.physics.sheet.mesh`` for the mesh conventions).

- **Contraction.** ``n_bands`` vertical bands of equal width each carry an isotropic
  eigenstrain ``eps_j >= 0``: the stress is ``sigma = C (eps(u) + eps_j I)``, so a
  contracting band's stress-free state is shrunk by ``eps_j``. The contraction enters the
  balance as the nodal force ``f_c = sum_j eps_j F_j`` with zero net force and torque.
- **Friction.** Per unit reference area the substrate resists sliding with ``mu * m_j``,
  ``m_j`` the friction multiplier of band ``j`` (``1`` = full contact, ``0`` = lifted).
  Lumped to nodes: ``w_i = sum_e mu m_e A_e / 3`` and the force on node ``i`` is ``-w_i v_i``.
- **Friction floor.** Multipliers are raised to ``FRICTION_FLOOR = 1e-3`` before use. A
  lifted band thus keeps a thousandth of its friction: with every band lifted the system
  stays positive definite (``K`` alone is singular: rigid motions cost no energy), so a step
  never divides by zero, and the floor's effect on motion is at the 1e-3 level.
- **Time step.** Backward Euler on the overdamped balance ``W v + K u = f_c`` is one linear
  solve per step, ``(W/dt + K) u_new = W u_old / dt + f_c``. The matrix is symmetric
  positive definite and banded. For even ``ny`` the mesh is mirror-symmetric about
  ``y = L/2`` and bands are vertical, so the system splits exactly into symmetric and
  antisymmetric fields, each of about half the bandwidth: the solve runs in that basis
  (``mesh.mirror_basis``), a numba banded Cholesky (``sheet.banded``). The factor is
  cached and reused while the friction multipliers are unchanged.
- **Centroids.** Positions are ``x = X + u``. The body centroid is the mean of nodal
  positions weighted by lumped area ``A_e / 3``; the contact centroid is weighted by ``w_i``.
  The rows of ``K`` and every ``F_j`` sum to zero, so with friction held fixed the contact
  centroid does not move, whatever the contraction. The solve alone would keep it only to
  the matrix's condition times round-off (1e-9 L at ``dt = 1e4`` viscous times); each step
  therefore ends by translating its solution onto ``sum_i w_i (u_new - u_old)_i = 0``
  (``banded.translate_to_balance``; a translation leaves ``K u`` unchanged), which holds it
  to round-off at every setting.
- **Substrate.** A friction field (``SheetParams.substrate``) multiplies each node's
  weight by ``m(q)`` where it is at the start of the step (``sheet.fields`` says why there);
  the weights then lose the mirror symmetry, and the step factors ``W/dt + K`` anew in the
  natural basis each time. The balance ``sum_i w_i (u_new - u_old)_i = 0`` with those
  weights stays exact to round-off. Curved surfaces need finite kinematics.

Band ``0`` is the one at ``x = 0``: crawling along +x, it is the rear. Displacements ``u`` are
flat ``(n_dofs,)`` vectors, ``u[2 i]`` and ``u[2 i + 1]`` the x and y
displacement of node ``i``; batched functions take a leading ``batch`` axis.
"""

from __future__ import annotations

import numba
import numpy as np

from crawl_env.physics.sheet.banded import implicit_step
from crawl_env.physics.sheet.fields import field_step
from crawl_env.physics.sheet.mesh import (
    band_contraction_forces,
    band_node_areas,
    mirror_nodes,
    plane_stress_elasticity,
    stiffness_matrix,
    structured_mesh,
)
from crawl_env.physics.sheet.params import FRICTION_FLOOR, SheetParams
from crawl_env.physics.sheet.system import banded_system


@numba.njit(cache=True, fastmath=True)
def measure_rows(operator, offset, band_area, u, friction, out):
    """``out = [operator @ u + offset, contact centroid]``, ``(rows + 2,)``: one sheet's band
    strains, body centroid and band moments (``Sheet.measure_operator`` and
    ``measure_offset``), then its contact centroid (the body layer's compiled pass)."""
    rows = operator.shape[0]
    n_bands = band_area.shape[0]
    for r in range(rows):
        acc = offset[r]
        for i in range(u.shape[0]):
            acc += operator[r, i] * u[i]
        out[r] = acc
    weight = 0.0
    out[rows] = 0.0
    out[rows + 1] = 0.0
    first_moment = rows - 2 * n_bands  # band moments x, then y, end the operator rows
    for b in range(n_bands):
        m = max(friction[b], FRICTION_FLOOR)
        weight += m * band_area[b]
        out[rows] += m * out[first_moment + b]
        out[rows + 1] += m * out[first_moment + n_bands + b]
    out[rows] /= weight
    out[rows + 1] /= weight


class Sheet:
    """The assembled sheet: mesh, stiffness, band operators, and the implicit step.

    Everything is built once from ``params``; the only mutable state is the cache of the
    last Cholesky factor (keyed on the friction multipliers), which never changes results.
    ``build_sheet`` picks this class or the finite-strain subclass from ``params.kinematics``.
    """

    kinematics = "linear"

    def __init__(self, params: SheetParams):
        if params.kinematics != self.kinematics:
            raise ValueError(
                f"{type(self).__name__} is the {self.kinematics} sheet, got kinematics="
                f"{params.kinematics!r}; use crawl_env.physics.sheet.finite.build_sheet(params)"
            )
        self.params = params
        p = params
        self.mesh = structured_mesh(p.nx, p.ny, p.length, p.n_bands, p.diagonals)
        self.rest_positions = self.mesh.nodes  # (n_nodes, 2): positions are rest + u
        self.surface = p.substrate.surface
        self.elasticity = plane_stress_elasticity(p.youngs_modulus, p.poisson_ratio)
        self.stiffness = stiffness_matrix(self.mesh, self.elasticity)
        self.band_forces = band_contraction_forces(self.mesh, self.elasticity, p.n_bands)
        self.band_areas = band_node_areas(self.mesh, p.n_bands)  # (n_bands, n_nodes)
        if p.ny % 2 == 0:  # make the lumped areas exactly mirror-symmetric
            self.band_areas = 0.5 * (self.band_areas + self.band_areas[:, mirror_nodes(p.nx, p.ny)])
        self.node_areas = self.band_areas.sum(axis=0)
        self._build_solver()
        self._build_measure()

    def _build_solver(self) -> None:
        """The step's operators in the mirror-parity basis (``sheet.system``): there ``K`` and
        ``W`` are block diagonal (symmetric and antisymmetric fields), so one banded Cholesky
        of half the bandwidth serves both blocks. Entries coupling the blocks are round-off
        (``|.| < 1e-14 |K|``) and are dropped."""
        p = self.params
        shifts = np.repeat(p.mu * self.band_areas / p.dt, 2, axis=1)  # (n_bands, n_dofs)
        self.system = banded_system(self.stiffness, shifts, p.nx, p.ny)
        self._band_forces = self.system.transform(self.band_forces)
        self._factor = np.zeros_like(self.system.stiffness_band)
        self._factor_friction = np.full(p.n_bands, np.nan)
        self._work = np.zeros(self.system.stiffness_band.shape[0])
        self._field = p.substrate.friction.packed()
        if not p.substrate.friction.is_uniform:  # the weights lose the mirror symmetry
            natural = banded_system(self.stiffness, shifts, p.nx, p.ny, mirror=False)
            self._field_system = (natural.stiffness_band, self.band_forces, self.band_areas)

    def _build_measure(self) -> None:
        """``measure_operator`` and ``measure_offset``: rows of band strains, body centroid,
        band moments (x then y), affine in ``u``."""
        n_bands, zero = self.params.n_bands, np.zeros(self.n_dofs)
        moments = self.band_moment_operator()
        moments_at_rest = self.band_moments(zero).T.ravel()
        total_area = self.band_area.sum()
        centroid = moments.reshape(2, n_bands, -1).sum(axis=1) / total_area
        centroid_at_rest = moments_at_rest.reshape(2, n_bands).sum(axis=1) / total_area
        self.measure_operator = np.vstack([self.band_strain_operator(), centroid, moments])
        self.measure_offset = np.concatenate(
            [np.zeros(2 * n_bands), centroid_at_rest, moments_at_rest]
        )

    @property
    def n_dofs(self) -> int:
        return self.mesh.n_dofs

    @property
    def reference_positions(self) -> np.ndarray:
        """``(n_nodes, 2)`` nodal positions of the undeformed sheet."""
        return self.rest_positions

    def floored_friction(self, friction: np.ndarray) -> np.ndarray:
        """Multipliers ``(..., n_bands)`` raised to ``FRICTION_FLOOR``, as the solver uses them."""
        return np.maximum(friction, FRICTION_FLOOR, dtype=np.float64)

    def friction_weights(self, friction: np.ndarray) -> np.ndarray:
        """Nodal friction weights ``w_i`` ``(..., n_nodes)`` of multipliers ``(..., n_bands)``
        on uniform ground (without the substrate's friction field)."""
        return self.params.mu * self.floored_friction(friction) @ self.band_areas

    def field_multipliers(self, u: np.ndarray) -> np.ndarray:
        """The substrate's friction field ``m(q_i)`` ``(..., n_nodes)`` where the nodes of
        ``u`` ``(..., n_dofs)`` are (``sheet.fields``)."""
        chart = self.positions(u) - np.array(self.params.centre)
        return self.params.substrate.friction.evaluate(chart)[0]

    def contact_weights(self, u: np.ndarray, friction: np.ndarray) -> np.ndarray:
        """Friction weights ``(..., n_nodes)`` of the sheets ``u`` ``(..., n_dofs)`` with band
        multipliers ``friction`` ``(..., n_bands)``: those a step from ``u`` uses."""
        return self.friction_weights(friction) * self.field_multipliers(u)

    def step(self, u: np.ndarray, contraction: np.ndarray, friction: np.ndarray) -> np.ndarray:
        """``u_new`` ``(n_dofs,)`` after one step from ``u`` ``(n_dofs,)``.

        ``contraction``: ``(n_bands,)`` band eigenstrains; ``friction``: ``(n_bands,)`` band
        friction multipliers (floored at ``FRICTION_FLOOR``).
        """
        return self.step_batch(
            np.reshape(u, (1, -1)), np.reshape(contraction, (1, -1)), np.reshape(friction, (1, -1))
        ).reshape(-1)

    def step_batch(
        self, u: np.ndarray, contraction: np.ndarray, friction: np.ndarray
    ) -> np.ndarray:
        """``u_new`` ``(batch, n_dofs)`` after one step of ``batch`` sheets sharing ``K``.

        ``u``: ``(batch, n_dofs)``; ``contraction``, ``friction``: ``(batch, n_bands)``. Sheets
        with the friction of the previous sheet (or of the previous call) reuse its factor.
        """
        u = np.ascontiguousarray(u, dtype=np.float64)
        u_new = np.empty_like(u)
        if not self.params.substrate.friction.is_uniform:
            field_step(
                self._field_system,
                self._field,
                self.rest_positions,
                np.array(self.params.centre),
                self.params.mu / self.params.dt,
                u,
                np.ascontiguousarray(contraction, dtype=np.float64),
                self.floored_friction(friction),
                u_new,
            )
            return u_new
        implicit_step(
            self.system.stiffness_band,
            self.system.band_shift,
            self._band_forces,
            self.system.gather_index,
            self.system.gather_value,
            self.system.scatter_index,
            self.system.scatter_value,
            self.band_areas,
            u,
            np.ascontiguousarray(contraction, dtype=np.float64),
            np.maximum(friction, FRICTION_FLOOR, dtype=np.float64),
            self._factor,
            self._factor_friction,
            self._work,
            u_new,
        )
        return u_new

    def hold(
        self, u: np.ndarray, contraction: np.ndarray, friction: np.ndarray, n_steps: int
    ) -> np.ndarray:
        """``u`` ``(n_dofs,)`` after ``n_steps`` steps under fixed contraction and friction."""
        for _ in range(n_steps):
            u = self.step(u, contraction, friction)
        return u

    def positions(self, u: np.ndarray) -> np.ndarray:
        """Nodal positions ``(..., n_nodes, 2)`` of displacements ``(..., n_dofs)``."""
        return self.rest_positions + np.reshape(u, (*np.shape(u)[:-1], -1, 2))

    def surface_positions(self, u: np.ndarray) -> np.ndarray:
        """3-D positions ``(..., n_nodes, 3)`` of the nodes, in the sheet's frame (the
        substrate's origin at ``(L/2, L/2, 0)``): ``(x, y, 0)`` on the plane."""
        centre = np.array(self.params.centre)
        X = self.surface.evaluate(self.positions(u) - centre)[0]
        X[..., :2] += centre
        return X

    def surface_centroid(self, u: np.ndarray, weights: np.ndarray | None = None) -> np.ndarray:
        """Weighted mean ``(..., 3)`` of ``surface_positions(u)``, by default with the nodes'
        rest areas (the centre of mass)."""
        w = self.node_areas if weights is None else np.asarray(weights)
        X = self.surface_positions(u)
        return np.einsum("...i,...ik->...k", w, X) / np.sum(w, axis=-1)[..., None]

    @property
    def band_area(self) -> np.ndarray:
        """``(n_bands,)`` reference area of each band."""
        return self.band_areas.sum(axis=1)

    def band_moments(self, u: np.ndarray) -> np.ndarray:
        """``(..., n_bands, 2)`` first area moments ``sum_i a_ij x_i`` of each band.

        ``a_ij`` is node ``i``'s lumped area in band ``j``; both centroids follow from these.
        """
        return self.band_areas @ self.positions(u)

    def band_moment_operator(self) -> np.ndarray:
        """``(2 n_bands, n_dofs)`` matrix ``M`` with ``band_moments(u)[..., j, k]`` equal to
        ``(M u)[k n_bands + j]`` plus its value at ``u = 0``."""
        operator = np.zeros((2, self.params.n_bands, self.n_dofs))
        operator[0, :, 0::2] = self.band_areas
        operator[1, :, 1::2] = self.band_areas
        return operator.reshape(2 * self.params.n_bands, self.n_dofs)

    def body_centroid(self, u: np.ndarray) -> np.ndarray:
        """Area-weighted centroid ``(..., 2)`` of the deformed sheet."""
        return self.band_moments(u).sum(axis=-2) / self.band_area.sum()

    def contact_centroid(self, u: np.ndarray, friction: np.ndarray) -> np.ndarray:
        """Friction-weighted centroid ``(..., 2)``; ``friction``: ``(..., n_bands)``."""
        if not self.params.substrate.friction.is_uniform:
            weights = self.contact_weights(u, friction)
            moments = np.einsum("...i,...ik->...k", weights, self.positions(u))
            return moments / weights.sum(axis=-1)[..., None]
        m = self.floored_friction(friction)
        moments = self.band_moments(u)
        return np.einsum("...j,...jk->...k", m, moments) / (m @ self.band_area)[..., None]

    def measure(
        self, u: np.ndarray, friction: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Band strains ``(2 n_bands,)``, body and contact centroids ``(2,)`` of one sheet.

        ``u``: ``(n_dofs,)``, ``friction``: ``(n_bands,)``. The same values as
        ``band_strain_operator() @ u``, ``body_centroid(u)`` and ``contact_centroid(u,
        friction)``, in one compiled pass: the single-sheet fast path of the environment.
        """
        n_bands = self.params.n_bands
        out = np.empty(self.measure_operator.shape[0] + 2)
        measure_rows(
            self.measure_operator,
            self.measure_offset,
            self.band_area,
            np.asarray(u, dtype=np.float64),
            np.asarray(friction, dtype=np.float64),
            out,
        )
        contact = out[-2:]
        if not self.params.substrate.friction.is_uniform:  # measure_rows weighs by band
            contact = self.contact_centroid(u, friction)
        return out[: 2 * n_bands], out[2 * n_bands : 2 * n_bands + 2], contact

    def band_strain_operator(self) -> np.ndarray:
        """``(2 n_bands, n_dofs)`` map from ``u`` to band-mean strains.

        Rows ``0..n_bands-1`` give each band's area-weighted mean ``eps_xx``, rows
        ``n_bands..2 n_bands-1`` its mean ``eps_yy``.
        """
        mesh, n_bands = self.mesh, self.params.n_bands
        g = mesh.gradients * mesh.areas[:, None, None]  # (n_elements, 3, 2)
        operator = np.zeros((2, n_bands, self.n_dofs))
        for axis in range(2):
            rows = np.broadcast_to(mesh.element_band[:, None], (mesh.n_elements, 3))
            np.add.at(operator[axis], (rows, 2 * mesh.triangles + axis), g[..., axis])
        band_area = np.bincount(mesh.element_band, weights=mesh.areas, minlength=n_bands)
        return (operator / band_area[:, None]).reshape(2 * n_bands, self.n_dofs)
