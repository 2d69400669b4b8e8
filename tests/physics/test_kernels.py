"""The shared numba kernels: ``sin_cos`` against the library functions, the sums of plane
waves evaluated over many points at once against the same sums point by point (the friction
fields' likewise: ``test_substrate.py``), and ``same_values``."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numba import njit

from crawl_env.physics.kernels import REDUCTION_MAX, same_values, sin_cos
from crawl_env.physics.substrate import Terrain, _sum_of_modes, sum_of_modes_many


@njit(cache=True)
def _sin_cos_many(x, out):
    for i in range(x.size):
        out[i, 0], out[i, 1] = sin_cos(x[i])


def _sin_cos(x):
    out = np.empty((x.size, 2))
    _sin_cos_many(np.ascontiguousarray(x, dtype=np.float64), out)
    return out[:, 0], out[:, 1]


def test_sin_cos_is_within_two_ulp_of_one_of_the_library_functions():
    rng = np.random.default_rng(0)
    x = np.concatenate([rng.uniform(-4.0, 4.0, 200_000), rng.uniform(-1e3, 1e3, 200_000),
                        rng.uniform(-REDUCTION_MAX, REDUCTION_MAX, 100_000),
                        np.arange(-40, 41) * (np.pi / 4)])  # fmt: skip
    s, c = _sin_cos(x)
    assert np.abs(s - np.sin(x)).max() <= 2 * np.spacing(1.0)
    assert np.abs(c - np.cos(x)).max() <= 2 * np.spacing(1.0)
    # relative accuracy away from the zeros, where a sum of modes is large
    big = np.abs(np.sin(x)) > 1e-3
    assert np.all(np.abs(s - np.sin(x))[big] <= 8 * np.spacing(np.abs(np.sin(x)))[big])


def test_sin_cos_is_odd_and_even_and_exact_at_zero():
    x = np.random.default_rng(1).uniform(-50.0, 50.0, 100_000)
    s, c = _sin_cos(x)
    s_neg, c_neg = _sin_cos(-x)
    np.testing.assert_array_equal(s_neg, -s)
    np.testing.assert_array_equal(c_neg, c)
    s0, c0 = _sin_cos(np.array([0.0]))
    assert (s0[0], c0[0]) == (0.0, 1.0)


def test_sin_cos_falls_back_to_the_library_beyond_its_range_and_keeps_nan():
    x = np.array([2.0 * REDUCTION_MAX, -1e12, np.inf, np.nan])
    s, c = _sin_cos(x)
    np.testing.assert_array_equal(s[:2], [math.sin(v) for v in x[:2]])
    np.testing.assert_array_equal(c[:2], [math.cos(v) for v in x[:2]])
    assert np.all(np.isnan(s[2:])) and np.all(np.isnan(c[2:]))


@pytest.mark.parametrize("order", [1, 3])
def test_the_sum_of_modes_over_many_points_is_the_pointwise_sum_to_the_last_bit(order):
    table = Terrain(seed=4, n_modes=12).packed()[2]
    rng = np.random.default_rng(2)
    q = rng.uniform(-2.0, 2.0, (21, 2))
    q[7] = (3e4, -2e4)  # a phase beyond the reduction's range: the library's sine there
    out = np.full((10, q.shape[0]), np.nan)
    sum_of_modes_many(table, q, out, order)
    rows = 3 if order == 1 else 10
    for i in range(q.shape[0]):
        np.testing.assert_array_equal(out[:rows, i], _sum_of_modes(table, q[i, 0], q[i, 1])[:rows])


def test_same_values_compares_every_entry_and_nan_equals_nothing():
    a = np.arange(6.0).reshape(3, 2)
    assert same_values(a, a.copy())
    b = a.copy()
    b[2, 1] = np.nextafter(b[2, 1], 10.0)
    assert not same_values(a, b)
    assert same_values(np.array([0.0]), np.array([-0.0]))
    a[0, 0] = np.nan
    assert not same_values(a, a)
