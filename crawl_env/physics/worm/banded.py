"""Banded LU factorisation with partial pivoting (numba), for the worm's Newton systems.

Compact storage, as LAPACK's ``gbtrf``/``gbtrs`` but by rows: an ``(n, n)`` matrix with
``kl`` sub- and ``ku`` super-diagonals is held in ``ab: (n, band_width(kl, ku))`` with
``A[r, c] = ab[r, c - r + kl]``. The ``kl`` extra columns on the right hold the fill-in
that row swaps create (LU's upper factor has ``kl + ku`` super-diagonals at most).
Factorisation ``O(n kl (kl + ku))``, solve ``O(n (kl + ku))``.

The worm's systems (``kl = ku = BAND = 5``) go through :func:`factor_worm` and
:func:`solve_worm`: while no row swap is needed (every column passes the threshold test of
:func:`lu_factor_band`, which at the worm's defaults is every column of every matrix), a
factorisation without pivoting whose inner loops have a fixed width the compiler unrolls;
otherwise the general threshold-pivoting one. Without swaps both compute the same factors to
the last bit; the swap-free one stores the reciprocals of the pivots on the diagonal, so its
solve multiplies instead of dividing.
"""

from __future__ import annotations

import numpy as np
from numba import njit

PIVOT_THRESHOLD = 0.1  # keep the diagonal pivot while |a_jj| >= this * max |a_rj|
BAND = 5  # the worm's kl = ku: a node couples to two neighbours each side, 2 dofs a node
NO_SWAPS = -1  # piv[0] of a factorisation made without row swaps (solve_worm's fast path)


@njit(cache=True)
def band_width(kl, ku):
    """Columns of the compact storage: ``kl`` below, the diagonal, ``ku`` above, ``kl`` of
    fill-in."""
    return 2 * kl + ku + 1


@njit(cache=True)
def lu_factor_band(ab, piv, kl, ku):
    """Factor ``ab`` in place; ``piv: (n,)`` receives the row swapped with each row.

    Threshold partial pivoting: the diagonal is kept while it is at least
    ``PIVOT_THRESHOLD`` times the largest entry below it (the usual sparse-LU rule, as
    stable in practice), so rows are swapped only when needed and the fill-in stays small.
    Each row tracks its last non-zero column, so elimination touches only the band and the
    fill-in that swaps create. Entries right of the band (``ab[r, kl + ku + 1:]``) must be
    zero on entry. Returns False when a pivot is zero or not finite; ``ab`` and ``piv`` are
    then unusable.
    """
    n = ab.shape[0]
    reach = np.empty(n, dtype=np.int64)
    for r in range(n):
        reach[r] = min(n - 1, r + ku)
    for j in range(n):
        last = min(n - 1, j + kl)
        p = j
        diag = abs(ab[j, kl])
        best = diag
        for r in range(j + 1, last + 1):
            v = abs(ab[r, j - r + kl])
            if v > best:
                best = v
                p = r
        if not (best > 0.0 and best < np.inf):
            return False
        if diag >= PIVOT_THRESHOLD * best:
            p = j
        piv[j] = p
        if p != j:
            cend = max(reach[j], reach[p])
            for c in range(j, cend + 1):
                tmp = ab[j, c - j + kl]
                ab[j, c - j + kl] = ab[p, c - p + kl]
                ab[p, c - p + kl] = tmp
            reach[p] = cend
            reach[j] = cend
        cend = reach[j]
        inv = 1.0 / ab[j, kl]
        for r in range(j + 1, last + 1):
            off = j - r + kl  # A[r, j] = ab[r, off]; A[r, c] = ab[r, off + c - j]
            f = ab[r, off] * inv
            ab[r, off] = f
            if f != 0.0:
                for k in range(1, cend - j + 1):
                    ab[r, off + k] -= f * ab[j, kl + k]
                if cend > reach[r]:
                    reach[r] = cend
    return True


@njit(cache=True)
def lu_solve_band(ab, piv, rhs, kl, ku):
    """Solve ``A x = rhs`` in place with the factors from :func:`lu_factor_band`."""
    n = ab.shape[0]
    for j in range(n):
        p = piv[j]
        if p != j:
            tmp = rhs[j]
            rhs[j] = rhs[p]
            rhs[p] = tmp
        rj = rhs[j]
        for r in range(j + 1, min(n - 1, j + kl) + 1):
            rhs[r] -= ab[r, j - r + kl] * rj
    for j in range(n - 1, -1, -1):
        acc = rhs[j]
        for c in range(j + 1, min(n - 1, j + kl + ku) + 1):
            acc -= ab[j, c - j + kl] * rhs[c]
        rhs[j] = acc / ab[j, kl]


@njit(cache=True)
def _factor_no_swaps(ab):
    """Factor ``ab`` (``kl = ku = BAND``) without row swaps, the diagonal holding
    ``1 / u_jj``; False as soon as a column fails the threshold test (``ab`` is then partly
    overwritten) or a pivot is zero or not finite."""
    n = ab.shape[0]
    kl = BAND
    for j in range(n):
        diag = abs(ab[j, kl])
        if j + kl < n:  # a full band below: fixed-width loops
            best = diag
            for rr in range(1, BAND + 1):
                best = max(best, abs(ab[j + rr, kl - rr]))
            if not (diag > 0.0 and diag < np.inf and diag >= PIVOT_THRESHOLD * best):
                return False
            inv = 1.0 / ab[j, kl]
            ab[j, kl] = inv
            for rr in range(1, BAND + 1):
                f = ab[j + rr, kl - rr] * inv
                ab[j + rr, kl - rr] = f
                for k in range(1, BAND + 1):
                    ab[j + rr, kl - rr + k] -= f * ab[j, kl + k]
        else:
            last = n - 1
            best = diag
            for r in range(j + 1, last + 1):
                best = max(best, abs(ab[r, j - r + kl]))
            if not (diag > 0.0 and diag < np.inf and diag >= PIVOT_THRESHOLD * best):
                return False
            inv = 1.0 / ab[j, kl]
            ab[j, kl] = inv
            for r in range(j + 1, last + 1):
                off = j - r + kl
                f = ab[r, off] * inv
                ab[r, off] = f
                for k in range(1, last - j + 1):
                    ab[r, off + k] -= f * ab[j, kl + k]
    return True


@njit(cache=True)
def factor_worm(ab, piv):
    """Factor a worm Newton matrix in place; True on success. Tries the swap-free
    factorisation first; when a column needs a swap, returns False with ``piv[0] = 0`` and
    the matrix partly overwritten: the caller re-assembles it and calls
    :func:`factor_worm_pivoting`."""
    if _factor_no_swaps(ab):
        piv[0] = NO_SWAPS
        return True
    piv[0] = 0
    return False


@njit(cache=True)
def factor_worm_pivoting(ab, piv):
    """:func:`lu_factor_band` for a worm Newton matrix (``kl = ku = BAND``)."""
    return lu_factor_band(ab, piv, BAND, BAND)


@njit(cache=True)
def solve_worm(ab, piv, rhs):
    """Solve in place with the factors of :func:`factor_worm` or
    :func:`factor_worm_pivoting`."""
    if piv[0] != NO_SWAPS:
        lu_solve_band(ab, piv, rhs, BAND, BAND)
        return
    # row by row, the nearest (just computed) term last: the dependency chain from one row
    # to the next is one multiply-add and one multiply
    n = ab.shape[0]
    kl = BAND
    for r in range(n):
        if r >= kl:
            acc = ab[r, 0] * rhs[r - 5] + ab[r, 1] * rhs[r - 4]
            acc += ab[r, 2] * rhs[r - 3] + ab[r, 3] * rhs[r - 2]
            rhs[r] = (rhs[r] - acc) - ab[r, 4] * rhs[r - 1]
        else:
            acc = rhs[r]
            for j in range(r):
                acc -= ab[r, j - r + kl] * rhs[j]
            rhs[r] = acc
    for j in range(n - 1, -1, -1):
        if j + kl < n:
            acc = ab[j, kl + 5] * rhs[j + 5] + ab[j, kl + 4] * rhs[j + 4]
            acc += ab[j, kl + 3] * rhs[j + 3] + ab[j, kl + 2] * rhs[j + 2]
            rhs[j] = ((rhs[j] - acc) - ab[j, kl + 1] * rhs[j + 1]) * ab[j, kl]
        else:
            acc = rhs[j]
            for c in range(j + 1, n):
                acc -= ab[j, c - j + kl] * rhs[c]
            rhs[j] = acc * ab[j, kl]


@njit(cache=True)
def solve_worm_transposed(ab, piv, rhs):
    """Solve ``A^T y = rhs`` in place with the factors of :func:`factor_worm` or
    :func:`factor_worm_pivoting` (the discrete adjoint's solves).

    The elimination is ``M A = U`` with ``M = L_{n-1}^{-1} P_{n-1} ... L_0^{-1} P_0``, so
    ``A^{-T} = M^T U^{-T}``: a forward substitution with ``U^T``, then the eliminations
    transposed, last first, each followed by its row swap.
    """
    n = ab.shape[0]
    kl = BAND
    fast = piv[0] == NO_SWAPS
    reach = BAND if fast else 2 * BAND  # super-diagonals of U
    for j in range(n):
        acc = rhs[j]
        for c in range(max(0, j - reach), j):
            acc -= ab[c, j - c + kl] * rhs[c]
        rhs[j] = acc * ab[j, kl] if fast else acc / ab[j, kl]
    for j in range(n - 1, -1, -1):
        acc = rhs[j]
        for r in range(j + 1, min(n - 1, j + kl) + 1):
            acc -= ab[r, j - r + kl] * rhs[r]
        rhs[j] = acc
        if not fast:
            p = piv[j]
            if p != j:
                tmp = rhs[j]
                rhs[j] = rhs[p]
                rhs[p] = tmp


def to_band(a: np.ndarray, kl: int, ku: int) -> np.ndarray:
    """Compact storage of a dense banded matrix (entries outside the band are dropped)."""
    n = a.shape[0]
    ab = np.zeros((n, band_width(kl, ku)))
    for r in range(n):
        for c in range(max(0, r - kl), min(n, r + ku + 1)):
            ab[r, c - r + kl] = a[r, c]
    return ab


def from_band(ab: np.ndarray, kl: int, ku: int) -> np.ndarray:
    """The dense matrix of a compact banded one (the inverse of ``to_band``)."""
    n = ab.shape[0]
    a = np.zeros((n, n))
    for r in range(n):
        for c in range(max(0, r - kl), min(n, r + ku + 1)):
            a[r, c] = ab[r, c - r + kl]
    return a
