"""Numba kernels shared by every body's solver."""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True)
def max_abs(v):
    """``max |v_i|`` of a 1-d array, NaN if any entry is NaN (no temporary array)."""
    m = 0.0
    for i in range(v.size):
        a = abs(v[i])
        if a != a:
            return a
        if a > m:
            m = a
    return m


@njit(cache=True)
def copy_into(src, dst):
    """``dst[...] = src`` for two C-contiguous arrays of one size, element by element: a
    slice assignment between arrays compiles the formatting of its shape-mismatch error
    into every kernel above it (seconds of each cold start)."""
    flat_src, flat_dst = src.reshape(src.size), dst.reshape(dst.size)
    for k in range(flat_src.size):
        flat_dst[k] = flat_src[k]


@njit(cache=True)
def same_values(a, b):
    """Whether two C-contiguous arrays of one size hold the same values, element by element
    (NaN equals nothing)."""
    flat_a, flat_b = a.reshape(a.size), b.reshape(b.size)
    for k in range(flat_a.size):
        if flat_a[k] != flat_b[k]:
            return False
    return True


# sin and cos of one argument together, as fdlibm computes them for moderate arguments: x =
# k pi/2 + r by a two-part Cody-Waite reduction (the first 33 bits of pi/2, so k * PIO2_HI is
# exact for |k| < 2**20, and the rest), then fdlibm's kernel polynomials on |r| <= pi/4
PIO2_HI = 1.57079632673412561417e00
PIO2_LO = 6.07710050650619224932e-11
TWO_OVER_PI = 6.36619772367581382433e-01
REDUCTION_MAX = 1.0e5  # beyond |x| this, the libm functions
_S1, _S2, _S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
_S4, _S5, _S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
_C1, _C2, _C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
_C4, _C5, _C6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11


@njit(cache=True, inline="always")
def sin_cos(x):
    """``(sin x, cos x)`` within 2 ulp of 1 (absolute error <= 2.3e-16), a few times faster
    than ``math.sin`` and ``math.cos`` one after the other (one reduction, no library call,
    and a loop of them vectorises); odd and even like them. For the sums of plane waves of
    the substrates."""
    if not abs(x) <= REDUCTION_MAX:  # also NaN
        return math.sin(x), math.cos(x)
    return reduced_sin_cos(x)


@njit(cache=True, inline="always")
def reduced_sin_cos(x):
    """``sin_cos(x)`` for ``|x| <= REDUCTION_MAX`` (no test, no library call)."""
    k = math.floor(x * TWO_OVER_PI + 0.5)
    r = (x - k * PIO2_HI) - k * PIO2_LO
    z = r * r
    s = r + r * z * (_S1 + z * (_S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6)))))
    c = 1.0 - 0.5 * z + z * z * (_C1 + z * (_C2 + z * (_C3 + z * (_C4 + z * (_C5 + z * _C6)))))
    quadrant = k - 4.0 * math.floor(0.25 * k)
    if quadrant == 0.0:
        return s, c
    if quadrant == 1.0:
        return c, -s
    if quadrant == 2.0:
        return -s, -c
    return -c, s
