"""Banded LU factorisation with partial pivoting (numba), for the worm's Newton systems.

Dense ``(n, n)`` storage, but every loop is restricted to the band and its fill-in, as in
LAPACK's ``gbtrf``/``gbtrs``: factorisation ``O(n kl (kl + ku))``, solve ``O(n (kl + ku))``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

PIVOT_THRESHOLD = 0.1  # keep the diagonal pivot while |a_jj| >= this * max |a_rj|


@njit(cache=True)
def lu_factor_banded(a, piv, kl, ku):
    """Factor ``a: (n, n)`` in place (``kl`` sub-, ``ku`` super-diagonals); ``piv: (n,)``.

    Threshold partial pivoting: the diagonal is kept while it is at least ``PIVOT_THRESHOLD``
    times the largest entry below it (the usual sparse-LU rule, as stable in practice), so
    rows are swapped only when needed and the fill-in stays small. Each row tracks its last
    non-zero column, so elimination touches only the band and the fill-in that swaps create.
    Returns False when a pivot is zero or not finite; ``a`` and ``piv`` are then unusable.
    """
    n = a.shape[0]
    reach = np.empty(n, dtype=np.int64)
    for r in range(n):
        reach[r] = min(n - 1, r + ku)
    for j in range(n):
        last = min(n - 1, j + kl)
        p = j
        best = abs(a[j, j])
        diag = best
        for r in range(j + 1, last + 1):
            v = abs(a[r, j])
            if v > best:
                best = v
                p = r
        if not (best > 0.0 and np.isfinite(best)):
            return False
        if diag >= PIVOT_THRESHOLD * best:
            p = j
        piv[j] = p
        if p != j:
            cend = max(reach[j], reach[p])
            for c in range(j, cend + 1):
                tmp = a[j, c]
                a[j, c] = a[p, c]
                a[p, c] = tmp
            reach[p] = cend
            reach[j] = cend
        cend = reach[j]
        inv = 1.0 / a[j, j]
        for r in range(j + 1, last + 1):
            f = a[r, j] * inv
            a[r, j] = f
            if f != 0.0:
                for c in range(j + 1, cend + 1):
                    a[r, c] -= f * a[j, c]
                if cend > reach[r]:
                    reach[r] = cend
    return True


@njit(cache=True)
def lu_solve_banded(lu, piv, rhs, kl, ku):
    """Solve ``a x = rhs`` in place with the factors from :func:`lu_factor_banded`."""
    n = lu.shape[0]
    for j in range(n):
        p = piv[j]
        if p != j:
            tmp = rhs[j]
            rhs[j] = rhs[p]
            rhs[p] = tmp
        rj = rhs[j]
        for r in range(j + 1, min(n - 1, j + kl) + 1):
            rhs[r] -= lu[r, j] * rj
    for j in range(n - 1, -1, -1):
        acc = rhs[j]
        for c in range(j + 1, min(n - 1, j + kl + ku) + 1):
            acc -= lu[j, c] * rhs[c]
        rhs[j] = acc / lu[j, j]
