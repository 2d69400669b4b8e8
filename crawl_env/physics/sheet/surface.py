"""The finite-strain sheet on a substrate: a membrane on a surface, over a friction field.

``build_sheet`` picks :class:`SurfaceSheet` for finite kinematics whenever the substrate is
not flat and uniform or friction acts on the reference area; flat, uniform ground with
current-area friction keeps :class:`~crawl_env.physics.sheet.finite.FiniteSheet` and its
kernels, bit for bit. The physics (``sheet.membrane`` has the equations):

- **On the surface, through its chart.** Each node's unknown is its chart point (the chart
  of ``crawl_env.physics.substrate``), so nodes cannot leave the surface and its normal
  reaction never enters; velocities, friction and the balance live in the tangent plane.
  The chart is the natural coordinate for the exact statements: on the plane and the
  arc-length cylinder a chart translation is an isometry with a unit metric, and the step
  keeps ``sum_i w_i q_i`` (the axial centroid and ``R`` times the mean angle about the
  axis) to round-off under fixed isotropic weights, as the flat sheet keeps its centroid.
- **Strain in 3-D.** Triangles are flat in 3-D through their nodes; strains are the
  membrane's (``C = F^T F`` of the ``3 x 2`` deformation gradient), so the elastic energy is
  frame-invariant: zero net force and zero net torque in 3-D, whatever the surface.
- **Grown on the surface.** The sheet is laid on the surface by the exponential map at its
  centre (``substrate.placement``: every node at its reference distance from the centre, in
  its direction; ``q = X - (L/2, L/2)`` on the plane and the cylinder), and each triangle's
  rest shape is its shape there, so it starts stress-free (a cap grown on the sphere).
- **Friction** per unit current or reference area (``SheetParams.friction_area``), times
  the bands' multipliers and the friction field where each node is at the step's start
  (``sheet.fields``).

The state is the flat ``(n_dofs,)`` chart displacement ``u`` from the rest positions;
``positions(u)`` are chart points in the sheet's frame (``q + (L/2, L/2)``: the flat sheet's
positions on the plane), ``surface_positions(u)`` the 3-D points in the same frame (for a
render), ``body_centroid`` and ``contact_centroid`` weighted means of ``positions``. The
band strains of ``measure`` are band means of ``du/dX`` over the flat reference mesh.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from crawl_env.physics.sheet.finite import FiniteSheet
from crawl_env.physics.sheet.membrane import residual, tangent, weights
from crawl_env.physics.sheet.mesh import triangle_gradients
from crawl_env.physics.sheet.params import SheetParams
from crawl_env.physics.sheet.system import banded_system
from crawl_env.physics.substrate import chart_translations, placement


def rest_geometry(surface, chart: np.ndarray, triangles: np.ndarray):
    """Rest-frame gradients ``(n_elements, 3, 2)`` and areas ``(n_elements,)`` of the flat
    3-D triangles through the chart points ``chart: (n_nodes, 2)``: each in the orthonormal
    frame ``(e_1, e_2)`` of its plane, ``e_1`` along the image of the chart's x direction
    and ``e_1 x e_2`` along the surface's normal."""
    X = surface.evaluate(chart)[0][triangles]  # (n_elements, 3, 3)
    edges = np.stack([X[:, 1] - X[:, 0], X[:, 2] - X[:, 0]], axis=-1)  # (n_elements, 3, 2)
    q = chart[triangles]
    chart_edges = np.stack([q[:, 1] - q[:, 0], q[:, 2] - q[:, 0]], axis=-1)  # (n_el, 2, 2)
    along_x = np.einsum("eab,eb->ea", edges, np.linalg.inv(chart_edges)[:, :, 0])
    e1 = along_x / np.linalg.norm(along_x, axis=-1, keepdims=True)
    normal = np.cross(edges[..., 0], edges[..., 1])
    normal /= np.linalg.norm(normal, axis=-1, keepdims=True)
    e2 = np.cross(normal, e1)
    relative = X - X[:, :1]
    flat = np.stack(
        [np.einsum("eka,ea->ek", relative, e1), np.einsum("eka,ea->ek", relative, e2)], axis=-1
    )
    return triangle_gradients(flat)


class SurfaceSheet(FiniteSheet):
    """The finite-strain sheet on ``params.substrate``; the interface of
    :class:`FiniteSheet` (``u: (..., n_dofs)`` chart displacements)."""

    flat_kernels = False

    def __init__(self, params: SheetParams):
        super().__init__(params)
        p, mesh = params, self.mesh
        centre = np.array(p.centre)
        chart = placement(self.surface, mesh.nodes - centre)
        self.rest_positions = chart + centre
        gradients, areas = rest_geometry(self.surface, chart, mesh.triangles)
        self._mesh_arrays = (mesh.triangles, gradients, areas, mesh.element_band)
        self.rest_areas = areas  # (n_elements,) of the triangles on the surface
        self.band_areas = np.zeros((p.n_bands, mesh.n_nodes))
        np.add.at(self.band_areas, (mesh.element_band[:, None], mesh.triangles), areas[:, None] / 3)
        self.node_areas = self.band_areas.sum(axis=0)
        surface_kind, surface_params, surface_table = self.surface.packed()
        chart_spec = (surface_kind, surface_params, surface_table, self.rest_positions, centre)
        self._contact = p.friction_area == "reference"
        self._chart = chart_spec
        self.system = self._preconditioner()
        self._precond = self.system.precond
        self._shared = (
            self._mesh_arrays,
            self.lame,
            self._precond,
            *self._shared[3:6],
            (True, chart_spec, p.substrate.friction.packed(), self._contact, self.directions),
        )
        self._build_measure()

    @property
    def directions(self) -> np.ndarray:
        """``(k, 2)`` chart directions the step's final translation runs along
        (``substrate.chart_translations``)."""
        return np.ascontiguousarray(chart_translations(self.surface))

    def _geometry(self) -> tuple:
        n = self.mesh.n_nodes
        return np.empty((n, 3)), np.empty((n, 3, 2)), np.empty((n, 3, 2, 2)), np.empty((n, 3))

    def _preconditioner(self):
        """The chord iteration's matrix: the membrane's elastic tangent at rest (the
        geometry of the surface included) plus the rest weights times the diagonal of the
        metric at rest, in the mirror basis where the sheet on its surface is mirror
        symmetric about ``y = L/2``."""
        p, n = self.params, self.n_dofs
        zero = np.zeros(n)
        bands = (np.ones(p.n_bands), np.ones(p.n_bands), np.zeros(p.n_bands))
        contact = (np.ones(self.mesh.n_nodes), True)
        band = np.zeros((n, 3 * self.bandwidth + 1))
        args = (self._mesh_arrays, self.lame, bands, self._chart, contact, zero, zero, 1.0)
        tangent(*args, band, self.bandwidth, self._geometry())
        columns, offsets = np.nonzero(band)
        rows = columns + offsets - 2 * self.bandwidth
        stiffness = sp.coo_matrix((band[columns, offsets], (rows, columns)), shape=(n, n))
        stiffness = (0.5 * (stiffness + stiffness.T)).tocsr()
        _, J, _ = self.surface.evaluate(self.rest_positions - np.array(p.centre))
        metric = np.einsum("nab,nab->nb", J, J).reshape(-1)  # diag G at each node, per dof
        shifts = p.mu * np.repeat(self.band_areas, 2, axis=1) * metric / p.dt
        return banded_system(stiffness, shifts, p.nx, p.ny)

    def _arguments(self, u, u_old, contraction, friction) -> tuple:
        """``(mesh, material, bands, chart, contact, u, u_old, 1 / dt)`` of the
        ``sheet.membrane`` kernels, the friction field taken at ``u_old``."""
        bands = (*self.inverse_contraction(contraction), self._weight_factors(friction))
        u, u_old = np.asarray(u, dtype=np.float64), np.asarray(u_old, dtype=np.float64)
        contact = (self.field_multipliers(u_old), self._contact)
        return (
            self._mesh_arrays,
            self.lame,
            bands,
            self._chart,
            contact,
            u,
            u_old,
            1.0 / self.params.dt,
        )

    def residual(self, u, u_old, contraction, friction) -> np.ndarray:
        """The backward-Euler residual ``R(u)`` ``(n_dofs,)`` of one sheet (``params.dt``)."""
        r, w = np.empty(self.n_dofs), np.empty(self.mesh.n_nodes)
        if not residual(*self._arguments(u, u_old, contraction, friction), r, w, self._geometry()):
            raise ValueError("u inverts an element: the energy is not defined")
        return r

    def tangent(self, u, u_old, contraction, friction) -> np.ndarray:
        """The consistent tangent ``dR/du`` ``(n_dofs, n_dofs)`` of ``residual``, dense."""
        p, n = self.bandwidth, self.n_dofs
        band = np.zeros((n, 3 * p + 1))
        tangent(*self._arguments(u, u_old, contraction, friction), band, p, self._geometry())
        dense = np.zeros((n, n))
        columns, offsets = np.nonzero(band)
        dense[columns + offsets - 2 * p, columns] = band[columns, offsets]
        return dense

    def elastic_forces(self, u: np.ndarray, contraction: np.ndarray) -> np.ndarray:
        """The 3-D elastic forces ``-dPhi/dp`` ``(n_nodes, 3)`` on the nodes of one sheet
        ``u`` ``(n_dofs,)`` under band contractions ``(n_bands,)`` (zero sum, zero torque)."""
        geometry, friction = self._geometry(), np.ones(self.params.n_bands)
        r, w = np.empty(self.n_dofs), np.empty(self.mesh.n_nodes)
        if not residual(*self._arguments(u, u, contraction, friction), r, w, geometry):
            raise ValueError("u inverts an element: the energy is not defined")
        return -geometry[3]

    def contact_weights(self, u: np.ndarray, friction: np.ndarray) -> np.ndarray:
        """Friction weights ``(..., n_nodes)`` of the sheets ``u`` ``(..., n_dofs)``: the band
        multipliers ``friction`` ``(..., n_bands)`` times the current or reference areas
        (``friction_area``) times the friction field where the nodes are (those a step from
        ``u`` uses)."""
        return self._weights(u, friction, self._contact)

    def current_weights(self, u: np.ndarray, friction: np.ndarray) -> np.ndarray:
        """The weights over the current area ``(..., n_nodes)``, whatever ``friction_area``."""
        return self._weights(u, friction, False)

    def _weights(self, u, friction, reference: bool) -> np.ndarray:
        u = np.asarray(u, dtype=np.float64)
        n_bands, n_nodes = self.params.n_bands, self.mesh.n_nodes
        omega = np.broadcast_to(self._weight_factors(friction), (*u.shape[:-1], n_bands))
        flat_u, flat_omega = u.reshape(-1, self.n_dofs), omega.reshape(-1, n_bands)
        flat_field = np.reshape(self.field_multipliers(u), (-1, n_nodes))
        out = np.empty((flat_u.shape[0], n_nodes))
        geometry = self._geometry()
        for s in range(flat_u.shape[0]):
            omega_s = np.ascontiguousarray(flat_omega[s])
            contact = (np.ascontiguousarray(flat_field[s]), reference)
            bands = (omega_s, omega_s, omega_s)  # only the weight factors are read
            if not weights(
                self._mesh_arrays, bands, self._chart, contact, flat_u[s], out[s], geometry
            ):
                raise ValueError("u inverts an element: the current area is not positive")
        return out.reshape(*u.shape[:-1], n_nodes)

    def contact_centroid(self, u: np.ndarray, friction: np.ndarray) -> np.ndarray:
        """Friction-weighted mean ``(..., 2)`` of ``positions(u)``: on the plane and the
        cylinder (arc length) the quantity fixed weights keep."""
        w = self.contact_weights(u, friction)
        return np.einsum("...i,...ik->...k", w, self.positions(u)) / w.sum(axis=-1)[..., None]
