"""The banded linear system of a sheet's step, in the mirror-parity basis where it splits.

Every sheet's step solves (the linear sheet) or is preconditioned by (the finite ones) a
matrix ``K + diag(sum_j m_j s_j)``: a sparse symmetric stiffness ``K`` plus a diagonal
friction term, ``s_j`` ``(n_dofs,)`` the shift of band ``j`` at unit multiplier ``m_j``. When
the matrix is its own mirror image about ``y = L / 2`` (even ``ny``, a mirror-symmetric
mesh, surface and friction), the mirror basis (``mesh.mirror_basis``) splits it into the
symmetric and antisymmetric fields, two blocks of about half the bandwidth each; otherwise
the basis is the identity. ``banded_system`` finds out which, from the matrix itself.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from crawl_env.physics.sheet.mesh import mirror_basis

MIRROR_COUPLING = 1e-13  # entries coupling the two parities, relative: round-off below this


def two_per_row(matrix: sp.csr_matrix) -> tuple[np.ndarray, np.ndarray]:
    """Columns ``(n, 2)`` and values ``(n, 2)`` of a sparse matrix with <= 2 entries a row."""
    matrix = matrix.tocsr()
    matrix.sort_indices()
    counts = np.diff(matrix.indptr)
    columns = np.zeros((matrix.shape[0], 2), dtype=np.int64)
    values = np.zeros((matrix.shape[0], 2))
    slot = np.arange(matrix.nnz) - np.repeat(matrix.indptr[:-1], counts)
    rows = np.repeat(np.arange(matrix.shape[0]), counts)
    columns[rows, slot] = matrix.indices
    values[rows, slot] = matrix.data
    return columns, values


@dataclass(frozen=True)
class BandedSystem:
    """``K`` and the band shifts in a basis ``Q`` (``q = Q^T u``) where they are banded.

    Attributes:
        basis: ``(n_dofs, n_dofs)`` orthogonal ``Q``, at most two entries a row.
        split: whether ``Q`` is the mirror basis (two uncoupled blocks).
        stiffness_band: ``Q^T K Q``, lower band in the padded storage of ``sheet.banded``.
        band_shift: ``(n_bands, n_dofs)`` the diagonal of ``Q^T diag(s_j) Q``.
        gather_index, gather_value: ``Q^T`` as ``(n_dofs, 2)`` columns and values.
        scatter_index, scatter_value: ``Q`` likewise.
    """

    basis: sp.csr_matrix
    split: bool
    stiffness_band: np.ndarray
    band_shift: np.ndarray
    gather_index: np.ndarray
    gather_value: np.ndarray
    scatter_index: np.ndarray
    scatter_value: np.ndarray

    @property
    def precond(self) -> tuple:
        """The tuple the finite solvers' chord iteration takes (``_precondition``)."""
        return (
            self.stiffness_band,
            self.band_shift,
            self.gather_index,
            self.gather_value,
            self.scatter_index,
            self.scatter_value,
            self.split,
        )

    def transform(self, vectors: np.ndarray) -> np.ndarray:
        """``Q^T v`` of each row of ``vectors`` ``(k, n_dofs)``, contiguous."""
        return np.ascontiguousarray((self.basis.T @ vectors.T).T)


def _lower_band(reduced: sp.coo_matrix, n_first: int) -> tuple[np.ndarray, float]:
    """Padded lower band of ``reduced`` without the entries coupling its first ``n_first``
    rows and columns to the others, and the largest of those, relative to the largest."""
    same_block = (reduced.row < n_first) == (reduced.col < n_first)
    scale = np.abs(reduced.data).max()
    coupling = np.abs(reduced.data[~same_block]).max(initial=0.0) / scale
    lower = same_block & (reduced.row >= reduced.col)
    rows, cols, vals = reduced.row[lower], reduced.col[lower], reduced.data[lower]
    half_bandwidth = int((rows - cols).max())
    band = np.zeros((reduced.shape[0] + half_bandwidth, half_bandwidth + 1))
    np.add.at(band, (cols, rows - cols), vals)
    return band, coupling


def banded_system(
    stiffness: sp.spmatrix, shifts: np.ndarray, nx: int, ny: int, mirror: bool = True
) -> BandedSystem:
    """The system of ``stiffness`` ``(n_dofs, n_dofs)`` and band ``shifts`` ``(n_bands,
    n_dofs)`` on the ``nx x ny`` mesh: in the mirror basis if ``mirror`` and ``ny`` is even
    and the matrix does not couple the parities beyond round-off, else in the identity."""
    n_dofs = stiffness.shape[0]
    if mirror and ny % 2 == 0:
        basis = mirror_basis(nx, ny)
        band, coupling = _lower_band((basis.T @ stiffness @ basis).tocoo(), n_dofs // 2)
        image = shifts.reshape(shifts.shape[0], nx + 1, ny + 1, 2)[:, :, ::-1]
        asymmetry = np.abs(image.reshape(shifts.shape) - shifts).max() / np.abs(shifts).max()
        if max(coupling, asymmetry) <= MIRROR_COUPLING:
            return _system(basis, True, band, shifts)
    basis = sp.identity(n_dofs, format="csr")
    band, _ = _lower_band((basis.T @ stiffness @ basis).tocoo(), n_dofs)
    return _system(basis, False, band, shifts)


def _system(basis, split, band, shifts) -> BandedSystem:
    # The shifts are diagonal and (if split) mirror-symmetric, so Q^T diag(s) Q is diagonal
    # with entries (Q*Q)^T s.
    band_shift = np.ascontiguousarray((basis.multiply(basis).T @ shifts.T).T)
    gather_index, gather_value = two_per_row(basis.T.tocsr())  # q = Q^T u
    scatter_index, scatter_value = two_per_row(basis)  # u = Q q
    return BandedSystem(
        basis, split, band, band_shift, gather_index, gather_value, scatter_index, scatter_value
    )
