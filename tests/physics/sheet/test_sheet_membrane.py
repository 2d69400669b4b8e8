"""The finite sheet as a membrane on a surface: rest state, energy, forces, friction, tangent,
the step against an independent root finder, the flat limit and the flat kernels."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from crawl_env.physics.sheet.finite import FiniteSheet, build_sheet
from crawl_env.physics.sheet.finite_solver import CHORD, NEWTON, _serial
from crawl_env.physics.sheet.linear import SheetParams
from crawl_env.physics.sheet.surface import SurfaceSheet
from crawl_env.physics.substrate import (
    Cylinder,
    Gradient,
    Plane,
    Sphere,
    Substrate,
    Terrain,
    Texture,
    Washboard,
    chart_at,
)
from tests.physics.sheet.test_sheet_finite import solve_independently

SURFACES = [
    Plane(),
    Cylinder(radius=0.8, angle=0.3),
    Sphere(radius=0.9),
    Washboard(amplitude=0.05, wavelength=0.6, angle=0.2),
    Terrain(seed=1, amplitude=0.03, wavelength=0.7),
]
SMALL = {"nx": 4, "ny": 4, "n_bands": 2}


def surface_sheet(surface, **kwargs) -> SurfaceSheet:
    kwargs = {**SMALL, "kinematics": "finite", "max_contraction": 0.3, **kwargs}
    return SurfaceSheet(SheetParams(substrate=Substrate(surface=surface), **kwargs))


def random_state(sheet, seed: int, scale: float = 0.02):
    rng = np.random.default_rng(seed)
    u = rng.normal(0.0, scale, sheet.n_dofs)
    u_old = u + rng.normal(0.0, scale, sheet.n_dofs)
    eps = rng.uniform(0.0, 0.2, sheet.params.n_bands)
    friction = rng.uniform(0.1, 1.0, sheet.params.n_bands)
    return u, u_old, eps, friction


def edges(x: np.ndarray) -> np.ndarray:
    """``(n_elements, d, 2)`` edge vectors ``x_1 - x_0``, ``x_2 - x_0`` of triangles ``x:
    (n_elements, 3, d)``."""
    return np.stack([x[:, 1] - x[:, 0], x[:, 2] - x[:, 0]], axis=-1)


def membrane_energy(sheet: SurfaceSheet, u: np.ndarray, contraction: np.ndarray) -> float:
    """``sum_e det(F_c) A_e W(F_e)``, written out independently: ``F`` maps the rest
    triangle's edges, in the frame of its plane whose first axis is the chart's x direction,
    onto the current 3-D edges."""
    mesh, (mu, lam) = sheet.mesh, sheet.lame
    zero = np.zeros(sheet.n_dofs)
    rest, now = (
        edges(sheet.surface_positions(zero)[mesh.triangles]),
        edges(sheet.surface_positions(u)[mesh.triangles]),
    )
    chart = edges(sheet.positions(zero)[mesh.triangles])
    along_x = np.einsum("eij,ej->ei", rest, np.linalg.inv(chart)[:, :, 0])
    normal = np.cross(rest[..., 0], rest[..., 1])
    area = 0.5 * np.linalg.norm(normal, axis=-1)
    e1 = along_x / np.linalg.norm(along_x, axis=-1, keepdims=True)
    e2 = np.cross(normal / (2 * area[:, None]), e1)
    frame = np.stack([np.einsum("eij,ei->ej", rest, e1), np.einsum("eij,ei->ej", rest, e2)], 1)
    f = now @ np.linalg.inv(frame)  # (n_elements, 3, 2)
    cx = 1.0 - contraction[mesh.element_band]
    cy = 1.0 / cx if sheet.params.contraction == "isochoric" else cx
    fe = f / np.stack([cx, cy], axis=-1)[:, None, :]
    c = np.einsum("eki,ekj->eij", fe, fe)
    log_j = 0.5 * np.log(np.linalg.det(c))
    w = 0.5 * mu * (np.trace(c, axis1=1, axis2=2) - 2) - mu * log_j + 0.5 * lam * log_j**2
    return float(np.sum(cx * cy * area * w))


def central_difference(f, u: np.ndarray, h: float = 1e-6) -> np.ndarray:
    return np.array([(f(u + h * e) - f(u - h * e)) / (2 * h) for e in np.eye(u.size)])


@pytest.mark.parametrize("surface", SURFACES, ids=lambda s: s.name)
def test_chart_at_gives_the_points_and_jacobians_of_surface_at_to_round_off(surface):
    """The same formulas, compiled apart (FMA contraction may differ in the last bit)."""
    q = np.random.default_rng(0).uniform(-0.9, 0.9, (30, 2))
    X, J, _ = surface.evaluate(q)
    point, jacobian = np.empty(3), np.empty((3, 2))
    for i in range(q.shape[0]):
        chart_at(*surface.packed(), q[i, 0], q[i, 1], point, jacobian)
        np.testing.assert_allclose(point, X[i], rtol=0, atol=1e-15)
        np.testing.assert_allclose(jacobian, J[i], rtol=0, atol=1e-15)


@pytest.mark.parametrize("surface", SURFACES, ids=lambda s: s.name)
def test_the_sheet_is_grown_stress_free_on_its_surface(surface):
    sheet = surface_sheet(surface, nx=8, ny=8)
    zero = np.zeros(sheet.n_dofs)
    assert np.abs(sheet.elastic_forces(zero, np.zeros(2))).max() < 1e-14
    np.testing.assert_allclose(sheet.rest_areas, 0.5 / 64, rtol=0.25)  # chords, near 1/64


def test_on_the_sphere_every_node_lies_at_its_reference_distance_from_the_centre():
    sheet = surface_sheet(Sphere(radius=0.7), nx=8, ny=8)
    x = sheet.surface_positions(np.zeros(sheet.n_dofs)) - [0.5, 0.5, -0.7]
    np.testing.assert_allclose(np.linalg.norm(x, axis=-1), 0.7, rtol=1e-15)
    arc = 0.7 * np.arccos(np.clip(x[:, 2] / 0.7, -1, 1))
    np.testing.assert_allclose(arc, np.linalg.norm(sheet.mesh.nodes - 0.5, axis=-1), atol=1e-14)


@pytest.mark.parametrize("contraction", ["isotropic", "isochoric"])
@pytest.mark.parametrize("surface", SURFACES, ids=lambda s: s.name)
def test_membrane_forces_are_the_gradient_of_the_membrane_energy(surface, contraction):
    sheet = surface_sheet(surface, poisson_ratio=0.4, contraction=contraction)
    u, _, eps, friction = random_state(sheet, 1)
    forces = sheet.residual(u, u, eps, friction)  # at u = u_old only elasticity remains
    gradient = central_difference(lambda v: membrane_energy(sheet, v, eps), u)
    np.testing.assert_allclose(forces, gradient, rtol=0, atol=1e-8 * np.abs(forces).max())


@pytest.mark.parametrize("surface", SURFACES, ids=lambda s: s.name)
def test_elastic_forces_have_zero_net_force_and_torque_in_3d(surface):
    sheet = surface_sheet(surface)
    u, _, eps, _ = random_state(sheet, 2)
    forces = sheet.elastic_forces(u, eps)
    x = sheet.surface_positions(u) - [0.3, -0.2, 0.7]  # about any point
    scale = np.abs(forces).max()
    assert np.abs(forces.sum(axis=0)).max() < 1e-14 * scale
    assert np.abs(np.cross(x, forces).sum(axis=0)).max() < 1e-14 * scale


@pytest.mark.parametrize("area", ["current", "reference"])
@pytest.mark.parametrize("surface", SURFACES, ids=lambda s: s.name)
def test_friction_is_the_weight_times_the_metric_times_the_chart_velocity(surface, area):
    """R(u, u_old) - R(u, u) = w_i G_i(u) (u - u_old)_i / dt, w_i = m(q_old,i) times the
    band multipliers times a third of the triangles' current or rest 3-D areas."""
    field = Gradient(slope=0.6, angle=0.5)
    sheet = SurfaceSheet(
        SheetParams(
            **SMALL,
            kinematics="finite",
            substrate=Substrate(friction=field, surface=surface),
            friction_area=area,
        )
    )
    u, u_old, eps, friction = random_state(sheet, 3)
    friction_term = sheet.residual(u, u_old, eps, friction) - sheet.residual(u, u, eps, friction)
    state = u if area == "current" else np.zeros(sheet.n_dofs)
    triangles = sheet.surface_positions(state)[sheet.mesh.triangles]
    e = edges(triangles)
    tri_area = 0.5 * np.linalg.norm(np.cross(e[..., 0], e[..., 1]), axis=-1)
    weights = np.zeros(sheet.mesh.n_nodes)
    band_friction = friction[sheet.mesh.element_band] * sheet.params.mu / 3
    np.add.at(weights, sheet.mesh.triangles, (band_friction * tri_area)[:, None])
    weights *= field.evaluate(sheet.positions(u_old) - 0.5)[0]
    _, J, _ = sheet.surface.evaluate(sheet.positions(u) - 0.5)
    metric = np.einsum("nai,naj->nij", J, J)
    velocity = (u - u_old).reshape(-1, 2) / sheet.params.dt
    expected = weights[:, None] * np.einsum("nij,nj->ni", metric, velocity)
    np.testing.assert_allclose(friction_term.reshape(-1, 2), expected, rtol=0, atol=1e-13)


@pytest.mark.parametrize(
    ("surface", "area", "contraction"),
    [
        (SURFACES[1], "current", "isotropic"),
        (SURFACES[2], "current", "isochoric"),
        (SURFACES[2], "reference", "isotropic"),
        (SURFACES[3], "current", "isotropic"),
        (SURFACES[4], "reference", "isochoric"),
    ],
    ids=lambda v: getattr(v, "name", v),
)
def test_consistent_tangent_matches_finite_differences_of_the_residual(surface, area, contraction):
    sheet = SurfaceSheet(
        SheetParams(
            nx=3,
            ny=3,
            n_bands=3,
            kinematics="finite",
            contraction=contraction,
            substrate=Substrate(friction=Texture(seed=2), surface=surface),
            friction_area=area,
        )
    )
    u, u_old, eps, friction = random_state(sheet, 4)
    tangent = sheet.tangent(u, u_old, eps, friction)
    columns = central_difference(lambda v: sheet.residual(v, u_old, eps, friction), u)
    np.testing.assert_allclose(tangent, columns.T, rtol=0, atol=1e-7)


@pytest.mark.parametrize("area", ["current", "reference"])
@pytest.mark.parametrize("surface", SURFACES[1:3], ids=lambda s: s.name)
def test_a_step_solves_the_discrete_balance_like_an_independent_root_finder(surface, area):
    sheet = surface_sheet(surface, newton_tol=1e-13, friction_area=area)
    u_old = sheet.hold(np.zeros(sheet.n_dofs), np.array([0.1, 0.0]), np.array([1.0, 0.5]), 3)
    eps, friction = np.array([0.02, 0.08]), np.array([0.2, 1.0])
    u_new = sheet.step(u_old, eps, friction)
    assert sheet.last_stats[0, CHORD] > 0 and sheet.last_stats[0, NEWTON] == 0
    np.testing.assert_allclose(u_new, solve_independently(sheet, u_old, eps, friction), atol=1e-12)


def test_when_the_chord_iteration_gives_up_newton_solves_the_step_on_a_sphere():
    sheet = surface_sheet(Sphere(radius=0.9), newton_tol=1e-13)
    u_old, eps, lifted = np.zeros(sheet.n_dofs), np.full(2, 0.3), np.zeros(2)
    u_new = sheet.step(u_old, eps, lifted)
    assert sheet.last_stats[0, NEWTON] > 0
    np.testing.assert_allclose(u_new, solve_independently(sheet, u_old, eps, lifted), atol=1e-12)


def test_on_the_plane_the_membrane_steps_as_the_flat_sheet():
    """The same physics through the membrane's kernels (3-D triangles on the plane) and the
    flat sheet's: equal to round-off over many steps, lifted bands included."""
    params = SheetParams(kinematics="finite", newton_tol=1e-13, max_contraction=0.3)
    flat, membrane = FiniteSheet(params), SurfaceSheet(params)
    rng = np.random.default_rng(5)
    u_flat = u_membrane = np.zeros(flat.n_dofs)
    for _ in range(20):
        eps, friction = rng.uniform(0, 0.3, 6), rng.integers(0, 2, 6) * 1.0
        u_flat = flat.step(u_flat, eps, friction)
        u_membrane = membrane.step(u_membrane, eps, friction)
    np.testing.assert_allclose(u_membrane, u_flat, rtol=0, atol=1e-12)
    np.testing.assert_allclose(
        membrane.contact_centroid(u_membrane, friction),
        flat.contact_centroid(u_flat, friction),
        rtol=0,
        atol=1e-13,
    )


def test_flat_uniform_ground_with_current_area_friction_keeps_the_flat_kernels():
    for substrate in (None, "flat", Substrate(), {"surface": "flat", "friction": "uniform"}):
        params = SheetParams(kinematics="finite", substrate=substrate)
        assert type(build_sheet(params)) is FiniteSheet
    for changes in (
        {"substrate": "sphere"},
        {"substrate": "stripes"},
        {"friction_area": "reference"},
    ):
        params = SheetParams(kinematics="finite", **changes)
        assert type(build_sheet(params)) is SurfaceSheet
        with pytest.raises(ValueError, match="build_sheet"):
            FiniteSheet(params)


def test_the_flat_sheet_compiles_the_flat_kernels_only():
    """The flat sheet passes ``membrane=None``: numba compiles the step for that type and
    drops every branch on ``membrane is None`` / ``geo is None`` before typing it, so none
    of the membrane's kernels is compiled for it (the cold start); the membrane passes
    True."""
    from numba import types

    for params in (SheetParams(kinematics="finite"),
                   SheetParams(kinematics="finite", substrate="sphere")):  # fmt: skip
        sheet = build_sheet(params)
        u = np.zeros((1, sheet.mesh.n_dofs))
        sheet.step_batch(u, np.full((1, params.n_bands), 0.05), np.ones((1, params.n_bands)))
    flags = {signature[0] for signature in _serial.signatures}
    assert types.none in flags
    assert any(isinstance(flag, types.Boolean) for flag in flags)


def test_on_a_growing_sphere_the_steps_approach_the_flat_sheets_as_one_over_r_squared():
    rng = np.random.default_rng(6)
    actions = [(rng.uniform(0, 0.1, 2), rng.uniform(0.2, 1.0, 2)) for _ in range(10)]

    def final(sheet):
        u = np.zeros(sheet.n_dofs)
        for eps, friction in actions:
            u = sheet.step(u, eps, friction)
        return u

    params = SheetParams(**SMALL, kinematics="finite", newton_tol=1e-14)
    flat = final(FiniteSheet(params))
    gaps = [
        np.abs(final(surface_sheet(Sphere(radius=r), newton_tol=1e-14)) - flat).max()
        for r in (10.0, 100.0)
    ]
    assert gaps[1] < 1e-6
    assert 80 < gaps[0] / gaps[1] < 120, gaps


def test_batched_and_parallel_steps_equal_single_steps_on_a_surface():
    params = SheetParams(
        kinematics="finite",
        substrate={"surface": {"kind": "sphere", "radius": 1.5}, "friction": "texture"},
    )
    sheet = build_sheet(params)
    rng = np.random.default_rng(7)
    u = rng.normal(0, 1e-2, (5, sheet.n_dofs))
    eps, m = rng.uniform(0, 0.1, (5, 6)), rng.uniform(0, 1, (5, 6))
    m[2] = 0.0  # a lifted sheet takes the Newton path
    batched = sheet.step_batch(u, eps, m)
    for i in range(5):
        np.testing.assert_array_equal(batched[i], build_sheet(params).step(u[i], eps[i], m[i]))


def test_large_contractions_and_lifted_bands_stay_finite_on_a_sphere_without_warnings():
    sheet = surface_sheet(Sphere(radius=0.6), nx=6, ny=6, n_bands=3, max_contraction=0.5)
    rng = np.random.default_rng(8)
    u = np.zeros(sheet.n_dofs)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for _ in range(40):
            u = sheet.step(u, 0.5 * rng.integers(0, 2, 3), rng.integers(0, 2, 3) * 1.0)
            assert np.isfinite(u).all()


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"substrate": "sphere"}, "kinematics"),
        ({"substrate": "bogus"}, "substrate"),
        (
            {"kinematics": "finite", "substrate": {"surface": {"kind": "sphere", "radius": 0.3}}},
            "radius",
        ),
        (
            {"kinematics": "finite", "substrate": {"surface": {"kind": "cylinder", "radius": 0.4}}},
            "radius",
        ),
        ({"friction_area": "deformed"}, "friction_area"),
        ({"diagonals": "crossed"}, "diagonals"),
    ],
)
def test_bad_substrate_parameters_raise_value_error_naming_the_parameter(kwargs, name):
    with pytest.raises(ValueError, match=name):
        SheetParams(**kwargs)


def stereographic(sheet: SurfaceSheet, points: np.ndarray) -> np.ndarray:
    """Chart positions ``(n, 2)`` (the sheet's frame) of 3-D points ``(n, 3)`` on its
    sphere: the projection from the bottom pole onto the tangent plane at the top."""
    radius, centre = sheet.surface.radius, np.array(sheet.params.centre)
    p = points - np.array([*centre, -radius])
    return centre + 2.0 * radius * p[:, :2] / (radius + p[:, 2:])


@pytest.mark.parametrize("alpha", [0.3, -0.05])
def test_on_the_sphere_the_ground_centroid_moves_by_the_arc_of_a_rigid_rotation(alpha):
    # the sheet turned rigidly by alpha about the sphere's centre, about the y axis
    sheet = surface_sheet(Sphere(radius=0.9))
    radius, centre = 0.9, np.array([*sheet.params.centre, -0.9])
    rotation = np.array(
        [[np.cos(alpha), 0, np.sin(alpha)], [0, 1, 0], [-np.sin(alpha), 0, np.cos(alpha)]]
    )
    turned = (sheet.surface_positions(np.zeros(sheet.n_dofs)) - centre) @ rotation.T + centre
    u = (stereographic(sheet, turned) - sheet.rest_positions).ravel()
    np.testing.assert_allclose(sheet.surface_positions(u), turned, rtol=0, atol=1e-14)
    moved = sheet.ground_centroid(u) - sheet.ground_centroid(np.zeros(sheet.n_dofs))
    np.testing.assert_allclose(moved, [radius * alpha, 0.0], rtol=0, atol=1e-14)


@pytest.mark.parametrize("surface", [Plane(), Cylinder(radius=0.8, angle=0.3)], ids=repr)
def test_off_the_sphere_the_ground_centroid_is_the_chart_mean(surface):
    sheet = surface_sheet(surface)
    u, _, _, friction = random_state(sheet, seed=4)
    np.testing.assert_array_equal(
        sheet.ground_centroid(u, sheet.contact_weights(u, friction)),
        sheet.contact_centroid(u, friction),
    )
    np.testing.assert_allclose(sheet.ground_centroid(u), sheet.body_centroid(u), atol=1e-15)
