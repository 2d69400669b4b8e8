"""Friction fields under both sheets: the multiplier where each node is at the step's start;
the step's balance exact with those weights; a gradient moves a cycling sheet, its mirror
image moves it back exactly, a zero gradient not at all."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from crawl_agents.paper.curvature import SurfaceCycle, cycle_displacement
from crawl_env.physics.sheet.finite import build_sheet
from crawl_env.physics.sheet.linear import Sheet, SheetParams
from crawl_env.physics.sheet.mesh import structured_mesh
from crawl_env.physics.substrate import Gradient, Substrate, Texture

KINEMATICS = ["linear", "finite"]
FLAT_GRADIENT = SurfaceCycle(surface="plane", gradient=0.5, cells=8)


def field_sheet(kinematics: str, field, **kwargs):
    return build_sheet(
        SheetParams(kinematics=kinematics, substrate=Substrate(friction=field), **kwargs)
    )


def test_the_quadrants_mesh_is_its_own_mirror_image_about_both_midlines():
    mesh = structured_mesh(6, 4, 1.0, 2, "quadrants")

    def triangles_of(nodes):
        return {frozenset(map(tuple, np.round(nodes[t], 12))) for t in mesh.triangles}

    for axis in (0, 1):
        image = mesh.nodes.copy()
        image[:, axis] = 1.0 - image[:, axis]
        assert triangles_of(image) == triangles_of(mesh.nodes)


def test_the_linear_step_over_a_field_solves_its_linear_system():
    """(W(q_old) / dt + K) u_new = W(q_old) u_old / dt + sum_j eps_j F_j, W the band
    weights times the field where the nodes are at the step's start."""
    field = Texture(seed=4, contrast=0.5)
    sheet = field_sheet("linear", field, ny=11)
    rng = np.random.default_rng(1)
    u, eps, m = rng.normal(0, 1e-2, sheet.n_dofs), rng.uniform(0, 0.1, 6), rng.uniform(0, 1, 6)
    weights = sheet.friction_weights(m) * field.evaluate(sheet.positions(u) - 0.5)[0]
    w = np.repeat(weights, 2) / sheet.params.dt
    expected = np.linalg.solve(
        sheet.stiffness.toarray() + np.diag(w), w * u + eps @ sheet.band_forces
    )
    np.testing.assert_allclose(sheet.step(u, eps, m), expected, rtol=0, atol=1e-13)
    np.testing.assert_allclose(sheet.contact_weights(u, m), weights, rtol=1e-15)


@pytest.mark.parametrize("area", ["current", "reference"])
@pytest.mark.parametrize("kinematics", KINEMATICS)
def test_each_step_balances_the_friction_of_its_start_to_round_off(kinematics, area):
    """sum_i w_i (u_new - u_old)_i = 0 with w_i the weights at the step's end but the
    field where the nodes were at its start: the discrete sum_i m(x_i) w_i v_i = 0."""
    field = Texture(seed=5, contrast=0.8, wavelength=0.4)
    sheet = field_sheet(kinematics, field, friction_area=area, newton_tol=1e-6)
    rng = np.random.default_rng(2)
    u = np.zeros(sheet.n_dofs)
    for _ in range(20):
        friction = rng.uniform(0.0, 1.0, 6)
        u_new = sheet.step(u, rng.uniform(0.0, 0.1, 6), friction)
        at_end = sheet.contact_weights(u_new, friction) / sheet.field_multipliers(u_new)
        w = at_end * sheet.field_multipliers(u)
        imbalance = w @ (u_new - u).reshape(-1, 2) / w.sum()
        assert np.abs(imbalance).max() < 1e-16, imbalance
        u = u_new


@pytest.mark.parametrize("kinematics", KINEMATICS)
def test_a_zero_gradient_moves_nothing_and_changes_nothing(kinematics):
    """m = 1 + 0 x through the field's path: the contact centroid stays put to round-off,
    and the steps are those of uniform ground to round-off."""
    params = {"kinematics": kinematics, "friction_area": "reference", "max_contraction": 0.3}
    flat = build_sheet(SheetParams(**params))
    level = field_sheet(field=Gradient(slope=0.0), **params)
    rng = np.random.default_rng(3)
    friction = rng.uniform(0.0, 1.0, 6)
    u_flat = u_level = np.zeros(flat.n_dofs)
    start = level.contact_centroid(u_level, friction)
    for _ in range(100):
        eps = rng.uniform(0.0, 0.3, 6)
        u_flat, u_level = flat.step(u_flat, eps, friction), level.step(u_level, eps, friction)
    assert np.abs(level.contact_centroid(u_level, friction) - start).max() < 1e-14
    np.testing.assert_allclose(u_level, u_flat, rtol=0, atol=1e-12)


@pytest.mark.parametrize("kinematics", KINEMATICS)
def test_a_friction_gradient_moves_a_cycling_sheet_and_its_mirror_image_moves_it_back(
    kinematics,
):
    cycle = dataclasses.replace(FLAT_GRADIENT, kinematics=kinematics)
    d = cycle_displacement(cycle)
    mirrored = cycle_displacement(dataclasses.replace(cycle, gradient=-0.5, mirrored=True))
    assert d > 1e-5  # measured: 2e-5 L per cycle, up the gradient (rear band first)
    assert mirrored == pytest.approx(-d, rel=1e-12)
    assert abs(cycle_displacement(dataclasses.replace(cycle, gradient=0.0))) < 1e-15


def test_the_linear_and_finite_sheets_agree_on_a_gradient_at_small_strain():
    cycle = dataclasses.replace(FLAT_GRADIENT, amplitude=0.01)
    linear = cycle_displacement(dataclasses.replace(cycle, kinematics="linear"))
    finite = cycle_displacement(dataclasses.replace(cycle, friction_area="reference"))
    assert finite == pytest.approx(linear, rel=0.02)


def test_the_field_at_the_step_start_is_a_first_order_lag():
    """The displacement per cycle converges at first order in dt (backward Euler's own)."""
    d = [
        cycle_displacement(dataclasses.replace(FLAT_GRADIENT, kinematics="linear", dt=dt))
        for dt in (0.05, 0.025, 0.0125)
    ]
    assert 1.7 < (d[0] - d[1]) / (d[1] - d[2]) < 2.3, d


def test_a_linear_sheet_over_a_field_reports_its_contact_centroid_with_the_field():
    field = Gradient(slope=1.0, angle=0.4)
    sheet = field_sheet("linear", field)
    assert isinstance(sheet, Sheet)
    rng = np.random.default_rng(4)
    u, m = rng.normal(0, 1e-2, sheet.n_dofs), rng.uniform(0, 1, 6)
    w = sheet.contact_weights(u, m)
    expected = w @ sheet.positions(u) / w.sum()
    np.testing.assert_allclose(sheet.contact_centroid(u, m), expected, rtol=0, atol=1e-15)
    np.testing.assert_allclose(sheet.measure(u, m)[2], expected, rtol=0, atol=1e-15)
