"""The worm's forces on a surface and with a friction field: they sum to zero, the elastic
ones are the energy's gradient, the moments twist the body as stated, and the Newton matrix
is the Jacobian of the stage residual; on the plane the surface kernels are the flat ones; a
residual from the measurement the last one made is the fresh one."""

from __future__ import annotations

import numpy as np
import pytest

from crawl_env.physics.substrate import (
    Cylinder,
    Gradient,
    Patches,
    Plane,
    Ratchet,
    Sphere,
    Stripes,
    Substrate,
    Terrain,
    Texture,
    Washboard,
)
from crawl_env.physics.worm.banded import BAND, band_width, from_band
from crawl_env.physics.worm.ground import (
    dense_stage,
    pack,
    stage_matrix,
    stage_residual,
    stage_scratch,
    surface_force_terms,
)
from crawl_env.physics.worm.step import WormParams, straight_positions
from crawl_env.physics.worm.surface import surface_residual, surface_scratch
from crawl_env.physics.worm.surface_matrix import surface_newton_matrix
from tests.physics.worm.test_worm_forces import numerical_jacobian

P = WormParams(n_segments=8)
L0 = P.rest_length
SURFACES = {
    "washboard": Washboard(amplitude=0.04, wavelength=0.3, angle=0.3),
    "ratchet": Ratchet(amplitude=0.03, wavelength=0.35, angle=-0.2, sharpness=0.8),
    "terrain": Terrain(seed=1, amplitude=0.03, wavelength=0.4),
    "cylinder": Cylinder(radius=0.6, angle=0.4),
    "sphere": Sphere(radius=0.7),
}
FIELDS = {
    "gradient": Gradient(slope=0.8, angle=0.3),
    "stripes": Stripes(period=0.3, contrast=0.5, angle=1.0),
    "patches": Patches(centres=((0.1, 0.05),), radii=(0.2,), multipliers=(0.3,)),
    "texture": Texture(seed=2, contrast=0.4, wavelength=0.4),
}


def on(surface) -> Substrate:
    return Substrate(surface=surface)


def bent_worm(seed: int, noise: float = 0.3) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return straight_positions(P) + noise * L0 * rng.standard_normal((P.n_nodes, 2))


def moments(seed: int, scale: float = 1.0) -> np.ndarray:
    m = np.zeros(P.n_nodes)
    m[1:-1] = scale * np.random.default_rng(seed).uniform(-1, 1, P.n_nodes - 2)
    return m


def geodesic_energy(q: np.ndarray, surface) -> float:
    """Springs on the 3-D chords and ``k_b (n_i . (a x b))^2 / (|a|^2 |b|^2)`` at each joint,
    in numpy from the surface's points and normals (no segment shorter than the blend)."""
    X, _, _ = surface.evaluate(q)
    n, _, _ = surface.normals(q)
    d = np.diff(X, axis=0)
    length = np.linalg.norm(d, axis=1)
    a, b = d[:-1], d[1:]
    sine = np.einsum("ij,ij->i", n[1:-1], np.cross(a, b)) / (length[:-1] * length[1:])
    return P.stretch_stiffness * ((length - L0) ** 2).sum() + P.bend_stiffness * (sine**2).sum()


@pytest.mark.parametrize("name", SURFACES)
def test_internal_forces_sum_to_zero_in_3d_on_every_surface(name):
    for seed in range(3):
        terms = surface_force_terms(P, bent_worm(seed, 0.5), moments(seed), on(SURFACES[name]))
        assert np.abs(terms["F"].sum(axis=0)).max() < 1e-13 * np.abs(terms["F"]).max()


@pytest.mark.parametrize("name", SURFACES)
def test_elastic_generalised_force_is_minus_the_geodesic_energy_gradient(name):
    surface = SURFACES[name]
    q = bent_worm(1)
    terms = surface_force_terms(P, q, np.zeros(P.n_nodes), on(surface))
    numeric = -numerical_jacobian(lambda y: np.array([geodesic_energy(y, surface)]), q, h=1e-6)
    np.testing.assert_allclose(terms["Q"].ravel(), numeric.ravel(), atol=1e-6)


@pytest.mark.parametrize("name", ["cylinder", "sphere"])
def test_elastic_forces_carry_no_torque_about_a_round_surface_s_centre(name):
    """The energy is invariant under rotations of the surface about its centre (line): the
    torque of the 3-D forces is that of the normal gradient, ``sum (X - C) x F = sum n x g``
    (about the axis only, on the cylinder)."""
    surface = SURFACES[name]
    terms = surface_force_terms(P, bent_worm(2, 0.5), np.zeros(P.n_nodes), on(surface))
    centre = np.array([0.0, 0.0, -surface.radius])
    n, _, _ = surface.normals(bent_worm(2, 0.5))
    torque = (np.cross(terms["X"] - centre, terms["F"]) - np.cross(n, terms["g"])).sum(axis=0)
    if name == "cylinder":
        torque = torque @ np.array([np.cos(surface.angle), np.sin(surface.angle), 0.0])
    assert np.abs(torque).max() < 1e-12 * np.abs(terms["F"]).max()


@pytest.mark.parametrize("name", SURFACES)
def test_moments_twist_the_body_about_its_axis_by_the_normal_offsets_of_its_joints(name):
    """The three moment forces at joint ``i`` have torque ``(M/2)(a.n_i / l- - b.n_i / l+)
    t_i`` (long lever arms): zero on the plane, not on a curved surface."""
    surface = SURFACES[name]
    q, m = bent_worm(3, 0.2), moments(4)
    with_m = surface_force_terms(P, q, m, on(surface))
    without = surface_force_terms(P, q, np.zeros(P.n_nodes), on(surface))
    X, f = with_m["X"], with_m["F"] - without["F"]
    n, _, _ = surface.normals(q)
    expected = np.zeros(3)
    for i in range(1, P.n_nodes - 1):
        a, b = X[i] - X[i - 1], X[i + 1] - X[i]
        e = (X[i + 1] - X[i - 1]) - ((X[i + 1] - X[i - 1]) @ n[i]) * n[i]
        t = e / np.linalg.norm(e)
        expected += 0.5 * m[i] * (a @ n[i] / (a @ t) - b @ n[i] / (b @ t)) * t
    torque = np.cross(X, f).sum(axis=0)
    np.testing.assert_allclose(torque, expected, atol=1e-12)
    assert np.linalg.norm(expected) > 1e-4 * np.abs(m).max()


def test_on_washboard_ridges_along_y_the_forces_have_no_net_y_component():
    terms = surface_force_terms(P, bent_worm(5, 0.5), moments(6), on(Washboard(0.05, 0.3)))
    assert abs(terms["Q"][:, 1].sum()) < 1e-13 * np.abs(terms["Q"]).max()


CASES = [(s, None) for s in SURFACES] + [("plane", f) for f in FIELDS] + [("sphere", "texture")]


@pytest.mark.parametrize("surface, field", CASES)
@pytest.mark.parametrize("mu_t", [0.1, 1.0], ids=["anisotropic", "isotropic"])
def test_newton_matrix_is_the_jacobian_of_the_stage_residual(surface, field, mu_t):
    substrate = Substrate(FIELDS[field] if field else Gradient(slope=0.0),
                          SURFACES.get(surface, Plane()))  # fmt: skip
    params = WormParams(n_segments=8, mu_t=mu_t)
    q, m = bent_worm(7, 0.4), moments(8, 2.0)
    base = q + 0.2 * L0 * np.random.default_rng(9).standard_normal(q.shape)
    weights = np.random.default_rng(10).uniform(0.2, 1.0, P.n_nodes)
    c = 0.003
    _, jac = dense_stage(params, q, base, m, weights, c, substrate)
    numeric = numerical_jacobian(lambda y: dense_stage(params, y, base, m, weights, c,
                                                       substrate)[0], q)  # fmt: skip
    assert np.abs(jac - numeric).max() <= 1e-6 * np.abs(numeric).max()


def surface_kernels_on(substrate: Substrate, q, base, m, weights, c, params=P):
    """The surface path's residual and Newton matrix, whatever the substrate."""
    n = q.shape[0]
    work, gw = stage_scratch(n), surface_scratch(n)
    args = (params.rest_length, params.stretch_stiffness, params.bend_stiffness, params.mu_t,
            params.mu_n)  # fmt: skip
    ground = substrate.kernel_array()
    res = np.empty((n, 2))
    surface_residual(q, base, m, weights, c, *args, ground, res, work[1], gw)
    ab = np.empty((2 * n, band_width(BAND, BAND)))
    surface_newton_matrix(q, work[1], m, weights, c, *args, ground, gw, ab)
    return res, from_band(ab, BAND, BAND)


@pytest.mark.parametrize("field", [None, "gradient", "texture"])
def test_on_the_plane_the_surface_kernels_are_the_flat_ones(field):
    """The surface path on the plane: the flat path's residual and Newton matrix (with the
    field path's, for a field) to round-off."""
    substrate = Substrate(FIELDS[field]) if field else Substrate()
    q, m = bent_worm(11, 0.5), moments(12)
    base = q + 0.2 * L0 * np.random.default_rng(13).standard_normal(q.shape)
    weights = np.random.default_rng(14).uniform(0.2, 1.0, P.n_nodes)
    res, jac = dense_stage(P, q, base, m, weights, 0.003, substrate)
    res3, jac3 = surface_kernels_on(substrate, q, base, m, weights, 0.003)
    np.testing.assert_allclose(res3, res, atol=1e-14 * np.abs(res).max())
    np.testing.assert_allclose(jac3, jac, atol=1e-13 * np.abs(jac).max())


@pytest.mark.parametrize("surface, field", CASES)
def test_a_residual_from_the_last_measurement_is_the_fresh_one_bit_for_bit(surface, field):
    """The solver measures a substrate at a stage's guess only when its last residual did not
    (``stage_residual(..., measured=True)``): with another base and coefficient, the same
    residual and, after it, the same Newton matrix as a fresh measurement, to the last bit."""
    substrate = Substrate(FIELDS[field] if field else Gradient(slope=0.0),
                          SURFACES.get(surface, Plane()))  # fmt: skip
    path, ground = pack(substrate)
    q, m = bent_worm(15, 0.4), moments(16)
    rng = np.random.default_rng(17)
    bases = [q + 0.2 * L0 * rng.standard_normal(q.shape) for _ in range(2)]
    weights = rng.uniform(0.2, 1.0, P.n_nodes)
    args = (P.rest_length, P.stretch_stiffness, P.bend_stiffness, P.mu_t, P.mu_n)
    n = P.n_nodes
    results = []
    for measured in (False, True):
        work, gw = stage_scratch(n), surface_scratch(n)
        if measured:  # the last residual measured q, at another base and coefficient
            stage_residual(path, ground, q, bases[0], m, weights, 0.002, *args, work, gw, False)
        norm = stage_residual(path, ground, q, bases[1], m, weights, 0.003, *args, work, gw,
                              measured)  # fmt: skip
        ab = np.empty((2 * n, band_width(BAND, BAND)))
        stage_matrix(path, ground, q, m, weights, 0.003, *args, ab, work, gw)
        results.append((norm, work[0].copy(), ab))
    (norm, res, ab), (norm2, res2, ab2) = results
    assert norm2 == norm and np.array_equal(res2, res) and np.array_equal(ab2, ab)
