"""Exact gradients on real ground: the discrete adjoint with friction fields and surfaces
against central finite differences, and zero where symmetry keeps the displacement zero."""

from __future__ import annotations

import math

import numpy as np
import pytest

from crawl_env.physics.substrate import (
    Cylinder,
    Gradient,
    Ratchet,
    Sphere,
    Stripes,
    Substrate,
    Terrain,
    Texture,
    Washboard,
)
from crawl_env.physics.worm.adjoint import centroid_functional_and_grad, displacement_and_grad
from crawl_env.physics.worm.placement import resting_positions
from crawl_env.physics.worm.step import HALVINGS, WormParams, step

SUBSTRATES = {
    "gradient": Substrate(friction=Gradient(slope=0.8, angle=0.3)),
    "stripes": Substrate(friction=Stripes(period=0.3, contrast=0.5)),
    "washboard": Substrate(surface=Washboard(0.03, 0.3, angle=0.2)),
    "ratchet": Substrate(surface=Ratchet(0.02, 0.3)),
    "cylinder": Substrate(surface=Cylinder(0.8, 0.4)),
    "sphere": Substrate(surface=Sphere(0.9)),
    "terrain and texture": Substrate(
        Texture(seed=1, contrast=0.3), Terrain(seed=2, amplitude=0.02)
    ),
}


def start_and_moments(params, substrate, steps: int, seed: int):
    rng = np.random.default_rng(seed)
    x0 = resting_positions(params, substrate) + rng.uniform(-1e-3, 1e-3, (params.n_nodes, 2))
    return x0, rng.uniform(-1, 1, (steps, params.n_segments - 1))


@pytest.mark.parametrize("name", SUBSTRATES)
@pytest.mark.parametrize("mu_t", [0.1, 1.0], ids=["anisotropic", "isotropic"])
def test_gradient_on_real_ground_matches_central_finite_differences(name, mu_t):
    """Moments, the start and lifting multipliers that change every step, Newton to
    round-off: the directional derivatives of the displacement to 1e-6 (the perturbed runs
    halve the same substeps, so that the finite differences difference one smooth map)."""
    substrate = SUBSTRATES[name]
    params = WormParams(n_segments=8, mu_t=mu_t, newton_tol=1e-15)
    x0, moments = start_and_moments(params, substrate, 10, seed=1)
    rng = np.random.default_rng(2)
    lift = np.maximum(rng.uniform(-0.3, 0.9, (10, params.n_nodes)), 0.05)
    weights = np.zeros(11)
    weights[0], weights[10] = -1.0, 1.0

    def objective(m, x, w):
        return centroid_functional_and_grad(params, x, m, weights, w, friction_grad=True,
                                            substrate=substrate)  # fmt: skip

    def halvings(m, x, w):
        pattern, x = [], x[None]
        for mk, wk in zip(m, w, strict=True):
            x, stats = step(params, x, mk[None], wk[None], substrate=substrate)
            pattern.append(int(stats[0, HALVINGS]))
        return pattern

    value, grad_m, grad_x, _, grad_w = objective(moments, x0, lift)
    assert abs(value) > 1e-6
    pattern = halvings(moments, x0, lift)
    h = 1e-7
    for _ in range(2):
        dm, dx = rng.standard_normal(moments.shape), rng.standard_normal(x0.shape)
        dw = rng.standard_normal(lift.shape) * lift
        for sign in (1, -1):
            assert (
                halvings(moments + sign * h * dm, x0 + sign * h * dx, lift + sign * h * dw)
                == pattern
            )
        plus = objective(moments + h * dm, x0 + h * dx, lift + h * dw)[0]
        minus = objective(moments - h * dm, x0 - h * dx, lift - h * dw)[0]
        exact = (grad_m * dm).sum() + (grad_x * dx).sum() + (grad_w * dw).sum()
        assert abs((plus - minus) / (2 * h) - exact) <= 1e-6 * abs(exact)


@pytest.mark.parametrize(
    "substrate",
    [Substrate(surface=Washboard(0.03, 0.3, angle=math.pi / 2)), Substrate(surface=Cylinder(0.8))],
    ids=["washboard ridges along x", "cylinder axis along x"],
)
def test_gradient_is_zero_where_symmetry_keeps_the_displacement_zero(substrate):
    """Isotropic friction: the x centroid cannot move along the ridges nor the axis, for any
    moments from any start; nor can its gradient."""
    params = WormParams(n_segments=10, mu_t=0.7, mu_n=0.7)
    x0, moments = start_and_moments(params, substrate, 30, seed=3)
    value, grad_m, grad_x = displacement_and_grad(params, x0, moments, substrate=substrate)
    assert abs(value) < 1e-14
    assert np.abs(grad_m).max() < 1e-13 and np.abs(grad_x).max() < 1e-12


def test_displacement_on_real_ground_is_the_forward_solver_s():
    params = WormParams()
    substrate = SUBSTRATES["terrain and texture"]
    x0, moments = start_and_moments(params, substrate, 20, seed=4)
    value, _, _ = displacement_and_grad(params, x0, moments, substrate=substrate)
    x = x0[None]
    for m in moments:
        x, _ = step(params, x, m[None], substrate=substrate)
    assert value == (x[0, :, 0].mean() - x0[:, 0].mean()) / params.length
