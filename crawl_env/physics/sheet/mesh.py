"""Structured P1 mesh of the square sheet and its plane-stress assembly (numpy/scipy only).

Conventions, fixed once here:

- The reference sheet is ``[0, L]^2`` with ``nx x ny`` rectangular cells. Node ``(i, j)`` sits at
  ``(i L / nx, j L / ny)``, ``i = 0..nx`` along x, ``j = 0..ny`` along y, and has index
  ``n = i (ny + 1) + j`` (x-major). Its degrees of freedom are ``2 n`` (x) and ``2 n + 1`` (y).
- Each cell with corners ``a = (i, j)``, ``b = (i+1, j)``, ``c = (i+1, j+1)``, ``d = (i, j+1)``
  is split into two counter-clockwise triangles: along the diagonal ``b-d``, giving
  ``(a, b, d)`` and ``(b, c, d)``, in the lower half (``j < ny / 2``), and along ``a-c``,
  giving ``(a, b, c)`` and ``(a, c, d)``, in the upper half (``diagonals="halves"``, the
  default). For even ``ny`` the mesh is thus its own mirror image about ``y = L / 2``, which
  the solver exploits (``mirror_basis``). With ``diagonals="quadrants"`` the right half
  (``i >= nx / 2``) takes the other diagonal of each cell: for even ``nx`` and ``ny`` the
  mesh is then also its own mirror image about ``x = L / 2`` (so that a mirrored experiment
  is exactly the mirror image of the original).
- Plane stress, unit thickness, small strain, Voigt order ``(eps_xx, eps_yy, gamma_xy)`` with
  the engineering shear strain ``gamma_xy = 2 eps_xy``.
- Band ``j`` (``j = 0..n_bands-1``, counted from x = 0) holds the elements whose centroid has
  ``j L / n_bands <= x < (j + 1) L / n_bands``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp


@dataclass(frozen=True)
class SheetMesh:
    """Reference geometry and element operators of the structured sheet mesh.

    Attributes:
        nodes: ``(n_nodes, 2)`` reference positions.
        triangles: ``(n_elements, 3)`` node indices, counter-clockwise.
        areas: ``(n_elements,)`` reference element areas.
        gradients: ``(n_elements, 3, 2)`` shape-function gradients ``dN_a/dX``.
        element_band: ``(n_elements,)`` band index of each element.
    """

    nodes: np.ndarray
    triangles: np.ndarray
    areas: np.ndarray
    gradients: np.ndarray
    element_band: np.ndarray

    @property
    def n_nodes(self) -> int:
        return self.nodes.shape[0]

    @property
    def n_dofs(self) -> int:
        return 2 * self.n_nodes

    @property
    def n_elements(self) -> int:
        return self.triangles.shape[0]

    @property
    def element_dofs(self) -> np.ndarray:
        """``(n_elements, 6)`` dof indices ``(x0, y0, x1, y1, x2, y2)`` of each element."""
        return np.stack([2 * self.triangles, 2 * self.triangles + 1], axis=-1).reshape(-1, 6)


DIAGONALS = ("halves", "quadrants")  # how cells are split (see the module docstring)


def structured_mesh(
    nx: int, ny: int, length: float, n_bands: int, diagonals: str = "halves"
) -> SheetMesh:
    """The ``nx x ny`` cell mesh of ``[0, length]^2`` with its elements sorted into bands."""
    ii, jj = np.meshgrid(np.arange(nx + 1), np.arange(ny + 1), indexing="ij")
    nodes = np.stack([ii.ravel() * length / nx, jj.ravel() * length / ny], axis=1)
    ci, cj = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    a = (ci * (ny + 1) + cj).ravel()
    b, c, d = a + (ny + 1), a + (ny + 2), a + 1
    along_bd = 2 * cj.ravel() < ny  # the lower half
    if diagonals == "quadrants":
        along_bd = along_bd == (2 * ci.ravel() < nx)  # and the mirror image on the right
    along_bd = along_bd[:, None]
    first = np.where(along_bd, np.stack([a, b, d], 1), np.stack([a, b, c], 1))
    second = np.where(along_bd, np.stack([b, c, d], 1), np.stack([a, c, d], 1))
    triangles = np.concatenate([first, second])
    corners = nodes[triangles]  # (n_elements, 3, 2)
    gradients, areas = triangle_gradients(corners)
    centroid_x = corners[:, :, 0].mean(axis=1)
    element_band = np.minimum((centroid_x * n_bands / length).astype(np.int64), n_bands - 1)
    return SheetMesh(nodes, triangles, areas, gradients, element_band)


def triangle_gradients(corners: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Shape-function gradients ``dN_a/dX`` ``(n_elements, 3, 2)`` and areas
    ``(n_elements,)`` of counter-clockwise triangles ``corners: (n_elements, 3, 2)``."""
    edge1, edge2 = corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]
    twice_area = edge1[:, 0] * edge2[:, 1] - edge1[:, 1] * edge2[:, 0]
    # dN_a/dx = (y_b - y_c) / 2A, dN_a/dy = (x_c - x_b) / 2A for (a, b, c) cyclic.
    nxt, prv = corners[:, [1, 2, 0]], corners[:, [2, 0, 1]]
    gradients = np.stack([nxt[..., 1] - prv[..., 1], prv[..., 0] - nxt[..., 0]], axis=-1)
    gradients /= twice_area[:, None, None]
    return gradients, 0.5 * twice_area


def strain_operators(mesh: SheetMesh) -> np.ndarray:
    """``(n_elements, 3, 6)`` matrices ``B_e`` with Voigt strain ``eps_e = B_e u_e``."""
    gx, gy = mesh.gradients[..., 0], mesh.gradients[..., 1]
    strain = np.zeros((mesh.n_elements, 3, 6))
    strain[:, 0, 0::2] = gx
    strain[:, 1, 1::2] = gy
    strain[:, 2, 0::2] = gy
    strain[:, 2, 1::2] = gx
    return strain


def plane_stress_elasticity(youngs_modulus: float, poisson_ratio: float) -> np.ndarray:
    """``(3, 3)`` plane-stress matrix ``C`` with ``sigma = C eps`` in Voigt order."""
    nu = poisson_ratio
    return (
        youngs_modulus
        / (1.0 - nu**2)
        * np.array([[1.0, nu, 0.0], [nu, 1.0, 0.0], [0.0, 0.0, 0.5 * (1.0 - nu)]])
    )


def plane_stress_lame(youngs_modulus: float, poisson_ratio: float) -> tuple[float, float]:
    """2-D Lame constants ``(mu, lambda)`` of plane stress: ``C = lambda I x I + 2 mu I4``.

    ``mu = E / (2 (1 + nu))``, ``lambda = E nu / (1 - nu^2)``; they give the matrix of
    ``plane_stress_elasticity``. The 2-D bulk modulus ``lambda + mu = E / (2 (1 - nu))``
    stays finite as ``nu -> 1/2``: a plane-stress sheet of incompressible material still
    changes its area (it thins).
    """
    nu = poisson_ratio
    return youngs_modulus / (2.0 * (1.0 + nu)), youngs_modulus * nu / (1.0 - nu**2)


def stiffness_matrix(mesh: SheetMesh, elasticity: np.ndarray) -> sp.csr_matrix:
    """``(n_dofs, n_dofs)`` sparse stiffness ``K = sum_e A_e B_e^T C B_e``, symmetric PSD."""
    strain = strain_operators(mesh)
    element_k = np.einsum("e,eki,kl,elj->eij", mesh.areas, strain, elasticity, strain)
    dofs = mesh.element_dofs
    rows = np.repeat(dofs, 6, axis=1).ravel()
    cols = np.tile(dofs, (1, 6)).ravel()
    k = sp.coo_matrix((element_k.ravel(), (rows, cols)), shape=(mesh.n_dofs, mesh.n_dofs))
    return k.tocsr()


def band_contraction_forces(mesh: SheetMesh, elasticity: np.ndarray, n_bands: int) -> np.ndarray:
    """``(n_bands, n_dofs)`` nodal forces ``F_j`` of a unit isotropic eigenstrain in band ``j``.

    The eigenstrain ``eps_c I`` adds ``C (eps_c, eps_c, 0)`` to the stress, hence the internal
    force ``A_e B_e^T C (1, 1, 0) eps_c`` per element; ``F_j`` is minus its sum over band
    ``j``. Each element's x (and y) entries sum to zero, so every ``F_j`` has zero net force.
    """
    strain = strain_operators(mesh)
    element_f = -np.einsum("e,eki,k->ei", mesh.areas, strain, elasticity @ [1.0, 1.0, 0.0])
    forces = np.zeros((n_bands, mesh.n_dofs))
    np.add.at(forces, (mesh.element_band[:, None], mesh.element_dofs), element_f)
    return forces


def band_node_areas(mesh: SheetMesh, n_bands: int) -> np.ndarray:
    """``(n_bands, n_nodes)`` lumped reference area ``sum_{e in band j, e ∋ i} A_e / 3``."""
    areas = np.zeros((n_bands, mesh.n_nodes))
    np.add.at(areas, (mesh.element_band[:, None], mesh.triangles), mesh.areas[:, None] / 3.0)
    return areas


def mirror_nodes(nx: int, ny: int) -> np.ndarray:
    """``(n_nodes,)`` index of each node's mirror image about ``y = L / 2``."""
    ii, jj = np.meshgrid(np.arange(nx + 1), np.arange(ny + 1), indexing="ij")
    return (ii * (ny + 1) + (ny - jj)).ravel()


def mirror_basis(nx: int, ny: int) -> sp.csr_matrix:
    """``(n_dofs, n_dofs)`` orthogonal ``Q`` splitting displacements by mirror parity.

    For even ``ny`` the columns are first the fields symmetric under the reflection
    ``y -> L - y`` (``u_x`` even, ``u_y`` odd), then the antisymmetric ones, each ordered by
    node over the lower half ``j <= ny / 2`` (x-major). A mirror-symmetric operator is block
    diagonal in this basis, and each block has about half the bandwidth of the original. For
    odd ``ny`` the mesh has no mirror symmetry and ``Q`` is the identity.
    """
    n_dofs = 2 * (nx + 1) * (ny + 1)
    if ny % 2:
        return sp.identity(n_dofs, format="csr")
    half = ny // 2
    ii, jj = np.meshgrid(np.arange(nx + 1), np.arange(half + 1), indexing="ij")
    node = (ii * (ny + 1) + jj).ravel()
    image = (ii * (ny + 1) + (ny - jj)).ravel()
    mid = (jj == half).ravel()
    # A midline node is its own image: two halves of 0.5 add up to a unit column.
    s = np.where(mid, 0.5, np.sqrt(0.5))
    offset = np.concatenate([[0], np.cumsum(2 - mid)])[:-1]
    n_half = 2 * node.size - mid.sum()
    sym_x, sym_y = offset, offset + 1
    anti_x, anti_y = n_half + offset, n_half + offset + 1 - mid
    keep = ~mid
    entries = [  # (rows, columns, values) of each family of basis vectors
        (2 * node, sym_x, s),
        (2 * image, sym_x, s),
        (2 * node[keep] + 1, sym_y[keep], s[keep]),
        (2 * image[keep] + 1, sym_y[keep], -s[keep]),
        (2 * node[keep], anti_x[keep], s[keep]),
        (2 * image[keep], anti_x[keep], -s[keep]),
        (2 * node + 1, anti_y, s),
        (2 * image + 1, anti_y, s),
    ]
    rows, cols, vals = (np.concatenate(part) for part in zip(*entries, strict=True))
    return sp.coo_matrix((vals, (rows, cols)), shape=(n_dofs, n_dofs)).tocsr()
