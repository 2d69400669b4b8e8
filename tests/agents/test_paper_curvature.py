"""The flatness condition, as facts about the finite sheet under isotropic friction with
fixed weights: on the plane and the cylinder nothing moves, to round-off; on the sphere a
non-reciprocal cycle does, by the Gaussian curvature times the flat cycle's shape moment."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from crawl_agents.paper import curvature
from crawl_agents.paper.curvature import (
    SurfaceCycle,
    curvature_prediction,
    cycle_displacement,
)
from crawl_agents.paper.cycles import fit_power
from crawl_env.physics.sheet.finite import build_sheet
from crawl_env.physics.sheet.linear import SheetParams
from crawl_env.physics.substrate import Cylinder, Substrate

ROUND_OFF = 1e-14  # body lengths
SPHERE = SurfaceCycle(cells=8, radius=4.0)  # e = 0.1, phi = pi/2, T = 2, fixed weights


def run(**changes) -> float:
    return cycle_displacement(dataclasses.replace(SPHERE, **changes))


def random_contractions(sheet, seed: int, n_steps: int):
    """Random contractions up to ``max_contraction`` under random fixed multipliers: the
    states ``(n_steps + 1, n_dofs)`` and the multipliers."""
    rng = np.random.default_rng(seed)
    friction = rng.uniform(0.1, 1.0, sheet.params.n_bands)
    u, states = np.zeros(sheet.n_dofs), []
    for _ in range(n_steps):
        states.append(u)
        u = sheet.step(
            u, rng.uniform(0, sheet.params.max_contraction, sheet.params.n_bands), friction
        )
    return np.array([*states, u]), friction


@pytest.mark.parametrize("contraction", ["isotropic", "isochoric"])
def test_on_the_plane_fixed_weights_give_zero_motion_for_any_contraction(contraction):
    params = SheetParams(
        kinematics="finite",
        contraction=contraction,
        max_contraction=0.5,
        friction_area="reference",
        newton_tol=1e-6,
    )
    sheet = build_sheet(params)
    states, friction = random_contractions(sheet, 1, 200)
    drift = sheet.contact_centroid(states, friction) - sheet.contact_centroid(states[0], friction)
    assert np.abs(drift).max() < ROUND_OFF, np.abs(drift).max()
    assert abs(run(surface="plane", contraction=contraction)) < ROUND_OFF


def axial_centroid_and_mean_angle(sheet, states, friction):
    """The friction-weighted axial centroid and mean angle about the axis, ``(steps, 2)``,
    from the 3-D positions (the axis through ``(L/2, L/2, -R)``)."""
    surface = sheet.surface
    axis = np.array([math.cos(surface.angle), math.sin(surface.angle), 0.0])
    across = np.array([-axis[1], axis[0], 0.0])
    x = sheet.surface_positions(states) - [0.5, 0.5, -surface.radius]
    angle = np.arctan2(x @ across, x[..., 2])
    w = sheet.contact_weights(states, friction)
    return np.stack([(w * (x @ axis)).sum(-1), (w * angle).sum(-1)], axis=-1) / w.sum(-1)[:, None]


@pytest.mark.parametrize("axis_angle", [0.0, math.pi / 2, 0.7])
@pytest.mark.parametrize("contraction", ["isotropic", "isochoric"])
def test_on_a_cylinder_fixed_weights_keep_the_axial_centroid_and_the_mean_angle(
    axis_angle, contraction
):
    """300 random contractions (up to 0.3) under random fixed multipliers: the reactions
    have no axial component and no torque about the axis."""
    substrate = Substrate(surface=Cylinder(radius=0.8, angle=axis_angle))
    params = SheetParams(
        kinematics="finite",
        contraction=contraction,
        max_contraction=0.3,
        substrate=substrate,
        friction_area="reference",
        newton_tol=1e-6,
    )
    sheet = build_sheet(params)
    states, friction = random_contractions(sheet, 2, 300)
    track = axial_centroid_and_mean_angle(sheet, states, friction)
    assert np.abs(track - track[0]).max() < 1e-12 * params.length, np.abs(track - track[0]).max()
    assert np.abs(sheet.positions(states[-1]) - sheet.positions(states[0])).max() > 1e-2


@pytest.mark.parametrize("axis_angle", [0.0, math.pi / 2])
def test_on_a_cylinder_two_band_cycles_move_nothing(axis_angle):
    for radius in (0.5, 2.0):
        d = run(surface="cylinder", radius=radius, axis_angle=axis_angle)
        assert abs(d) < ROUND_OFF, d


def test_with_current_area_friction_the_cylinder_moves_as_the_plane():
    """The same area-change mechanism: the cylinder is developable, and what differs is the
    chordal mesh's departure from it, of order (h / R)^2."""
    plane = run(surface="plane", friction_area="current")
    gaps = [
        run(surface="cylinder", radius=radius, axis_angle=math.pi / 2, friction_area="current")
        - plane
        for radius in (1.0, 2.0)
    ]
    assert plane > 1e-3
    assert abs(gaps[0]) < 1e-3 * plane
    assert 3.5 < gaps[0] / gaps[1] < 4.5, gaps


def test_on_a_sphere_a_two_band_cycle_moves_the_sheet_and_its_mirror_image_moves_it_back():
    d = run(radius=2.0)
    assert d < -1e-5  # measured: -4.6e-5 L per cycle at R = 2 (rear band first: backwards)
    assert run(radius=2.0, mirrored=True) == pytest.approx(-d, rel=1e-9)


def test_on_a_sphere_the_cycle_moves_the_sheet_by_the_curvature_times_the_shape_moment():
    """d -> K M as R grows (K = 1 / R^2, M of the same cycle on the plane), within the
    first-order time error of the step (0.7% at dt = 0.05), and d falls as 1 / R^2."""
    radii = (4.0, 8.0, 16.0)
    d = [run(radius=r) for r in radii]
    predicted = [curvature_prediction(dataclasses.replace(SPHERE, radius=r)) for r in radii]
    for value, prediction in zip(d, predicted, strict=True):
        assert value == pytest.approx(prediction, rel=0.015)
    power, _ = fit_power([1 / r for r in radii], d)
    assert 1.98 < power < 2.02, power


def test_on_a_sphere_the_displacement_grows_as_the_amplitude_squared():
    amplitudes = (0.0125, 0.025, 0.05)
    d = [run(amplitude=e) for e in amplitudes]
    power, _ = fit_power(amplitudes, d)
    assert 1.95 < power < 2.02, power
    for e, value in zip(amplitudes, d, strict=True):
        assert value == pytest.approx(
            curvature_prediction(dataclasses.replace(SPHERE, amplitude=e)), rel=0.015
        )


def test_on_a_sphere_the_discrete_sheet_converges_to_the_prediction_at_first_order_in_dt():
    errors = []
    for dt in (0.05, 0.025, 0.0125):
        cycle = dataclasses.replace(SPHERE, radius=16.0, dt=dt)
        errors.append(cycle_displacement(cycle) / curvature_prediction(cycle) - 1.0)
    assert abs(errors[-1]) < 3e-3
    assert 1.7 < errors[0] / errors[1] < 2.3 and 1.7 < errors[1] / errors[2] < 2.3, errors


def test_on_a_sphere_a_reciprocal_cycle_moves_it_less_the_slower_it_goes():
    """One band contracted and relaxed along the same path: d ~ 1 / T in the quasi-static
    limit, where a reciprocal shape change returns the body."""
    d = [run(radius=2.0, reciprocal=True, period=period) for period in (4.0, 8.0, 16.0)]
    assert abs(d[0]) < 0.1 * abs(run(radius=2.0, period=4.0))
    for fast, slow in zip(d, d[1:], strict=False):
        assert 1.7 < fast / slow < 2.3, d


def test_on_a_sphere_current_area_friction_adds_a_curvature_correction_of_order_r_squared():
    """Both mechanisms at once: d -> the plane's area-change displacement as R grows, the
    difference falling as 1 / R^2."""
    plane = run(surface="plane", friction_area="current")
    gaps = [run(radius=r, friction_area="current") - plane for r in (4.0, 8.0)]
    assert abs(gaps[0]) < 0.01 * plane
    assert 3.5 < gaps[0] / gaps[1] < 4.5, gaps


def test_isochoric_contraction_leaves_the_curvature_alone_once_area_change_is_gone():
    """Isochoric contraction keeps the bands' rest areas: the plane under current-area
    friction barely moves, and on the sphere the curvature's part is its fixed-weight part."""
    slow = {"radius": 2.0, "period": 8.0, "contraction": "isochoric", "poisson_ratio": 0.45}
    plane = run(surface="plane", friction_area="current", **slow)
    curved = run(friction_area="current", **slow) - plane
    fixed = run(**slow)
    assert abs(plane) < 0.02 * abs(run(surface="plane", friction_area="current", period=8.0))
    assert curved == pytest.approx(fixed, rel=0.05)


def test_the_curvature_script_writes_its_table_its_csv_and_its_figure(tmp_path):
    rows = curvature.main(["--out", str(tmp_path), "--quick"])
    assert {row["sweep"] for row in rows} == {
        "radius", "amplitude", "period", "mechanisms", "dt", "gradient", "mesh"
    }  # fmt: skip
    for name in ("curvature.csv", "tables.md", "curvature.png"):
        assert (tmp_path / name).stat().st_size > 0
