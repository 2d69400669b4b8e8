"""Substrates: every friction field and surface has the derivatives it claims, the charts
lie on their surfaces with the metrics they claim, and mirroring is the mirror image."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from crawl_env.physics.sheet.fields import node_multipliers
from crawl_env.physics.substrate import (
    FRICTION_FIELDS,
    SURFACES,
    Cylinder,
    Gradient,
    Grid,
    Patches,
    Plane,
    Ratchet,
    Sphere,
    Stripes,
    Substrate,
    Terrain,
    Texture,
    Uniform,
    Washboard,
    as_substrate,
    friction_at,
    friction_many,
)
from crawl_env.physics.worm.placement import resting_positions
from crawl_env.physics.worm.step import WormParams

FIELDS = [
    Uniform(),
    Stripes(period=0.3, contrast=0.6, angle=0.4),
    Gradient(slope=0.8, angle=-0.3),
    Gradient(slope=-3.0, floor=0.1),  # the points below reach its floor
    Patches(centres=((0.1, 0.0), (-0.3, 0.2)), radii=(0.15, 0.3), multipliers=(0.2, 3.0)),
    Texture(seed=3, contrast=0.5, wavelength=0.4),
    Texture(seed=3, contrast=0.5, wavelength=0.4, mirror=True),
    Grid(np.random.default_rng(0).uniform(0.2, 2.0, (7, 5)), (-0.6, -0.4), (0.2, 0.2)),
]
CHARTS = [
    Plane(),
    Washboard(amplitude=0.05, wavelength=0.3, angle=0.2),
    Ratchet(amplitude=0.04, wavelength=0.35, angle=-0.5, sharpness=0.8),
    Terrain(seed=2, amplitude=0.03, wavelength=0.5),
    Cylinder(radius=0.7, angle=0.3),
    Sphere(radius=0.8),
]
MIRROR = np.array([-1.0, 1.0])


def points(n: int = 40, seed: int = 1) -> np.ndarray:
    """Random points over a body's reach, and across a grid's edges."""
    return np.random.default_rng(seed).uniform(-0.9, 0.9, (n, 2))


def central_difference(f, q: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """``d f / d q`` at every point, stacked on a last axis of 2."""
    columns = []
    for b in range(2):
        step = np.zeros(2)
        step[b] = h
        columns.append((f(q + step) - f(q - step)) / (2 * h))
    return np.stack(columns, axis=-1)


def test_every_preset_is_covered():
    assert {type(f).name for f in FIELDS} == set(FRICTION_FIELDS)
    assert {type(s).name for s in CHARTS} == set(SURFACES)


@pytest.mark.parametrize("friction", FIELDS, ids=lambda f: f.name)
def test_friction_fields_are_positive_with_the_gradient_they_claim(friction):
    q = points()
    m, grad = friction.evaluate(q)
    assert np.all(m > 0) and np.all(np.isfinite(grad))
    numeric = central_difference(lambda p: friction.evaluate(p)[0], q)
    np.testing.assert_allclose(grad, numeric, rtol=1e-6, atol=1e-7 * np.abs(m).max())


@pytest.mark.parametrize("friction", FIELDS, ids=lambda f: f.name)
def test_a_field_over_many_points_is_the_field_at_each_point_to_the_last_bit(friction):
    kind, params, table = friction.packed()
    q = points()
    out, one = np.empty((q.shape[0], 3)), np.empty(3)
    friction_many(kind, params, table, q, out, np.empty((10, q.shape[0])))
    at_nodes = np.empty(q.shape[0])  # the sheets' nodes at q (rest positions q, no centre)
    node_multipliers((kind, params, table), q, np.zeros(2), np.zeros(q.size), at_nodes)
    for i in range(q.shape[0]):
        friction_at(kind, params, table, q[i, 0], q[i, 1], one)
        np.testing.assert_array_equal(out[i], one)
        assert at_nodes[i] == one[0]


@pytest.mark.parametrize("surface", CHARTS, ids=lambda s: s.name)
def test_charts_have_the_jacobian_and_second_derivatives_they_claim(surface):
    q = points()
    X, J, H = surface.evaluate(q)
    np.testing.assert_allclose(J, central_difference(lambda p: surface.evaluate(p)[0], q),
                               atol=1e-8)  # fmt: skip
    np.testing.assert_allclose(H, central_difference(lambda p: surface.evaluate(p)[1], q),
                               atol=1e-7)  # fmt: skip
    np.testing.assert_array_equal(H, np.swapaxes(H, -1, -2))
    assert np.array_equal(X[:, :2], q) or surface.name in ("cylinder", "sphere")


@pytest.mark.parametrize("friction", FIELDS, ids=lambda f: f.name)
def test_a_mirrored_field_is_the_field_at_the_mirrored_point(friction):
    q = points()
    np.testing.assert_allclose(
        friction.mirrored().evaluate(q)[0], friction.evaluate(q * MIRROR)[0], rtol=1e-13
    )


@pytest.mark.parametrize("surface", CHARTS, ids=lambda s: s.name)
def test_a_mirrored_surface_is_the_mirror_image(surface):
    q = points()
    mirrored = surface.mirrored().evaluate(q)[0]
    image = surface.evaluate(q * MIRROR)[0] * np.array([-1.0, 1.0, 1.0])
    np.testing.assert_allclose(mirrored, image, atol=1e-14)


def test_the_cylinder_chart_is_arc_length_on_the_cylinder():
    cylinder = Cylinder(radius=0.7, angle=0.3)
    X, J, _ = cylinder.evaluate(points())
    axis = np.array([np.cos(0.3), np.sin(0.3), 0.0])
    from_axis = X - np.array([0.0, 0.0, -0.7])
    radial = from_axis - (from_axis @ axis)[:, None] * axis
    np.testing.assert_allclose(np.linalg.norm(radial, axis=1), 0.7, rtol=1e-14)
    np.testing.assert_allclose(np.swapaxes(J, 1, 2) @ J, np.broadcast_to(np.eye(2), (40, 2, 2)),
                               atol=1e-14)  # fmt: skip


def test_the_sphere_chart_is_conformal_on_the_sphere():
    q = points()
    X, J, _ = Sphere(radius=0.8).evaluate(q)
    np.testing.assert_allclose(np.linalg.norm(X - [0.0, 0.0, -0.8], axis=1), 0.8, rtol=1e-14)
    sigma = 1.0 / (1.0 + (q**2).sum(axis=1) / (4 * 0.8**2))
    metric = np.swapaxes(J, 1, 2) @ J
    np.testing.assert_allclose(metric, sigma[:, None, None] ** 2 * np.eye(2), atol=1e-14)


def test_both_round_surfaces_become_the_plane_as_the_radius_grows():
    q = points()
    for surface in (Cylinder(radius=1e5), Sphere(radius=1e5)):
        X, J, H = surface.evaluate(q)
        np.testing.assert_allclose(X[:, :2], q, atol=1e-5)
        assert np.abs(X[:, 2]).max() < 1e-5 and np.abs(H).max() < 1e-4


def test_washboard_ridges_along_y_leave_the_y_metric_alone():
    _, J, _ = Washboard(amplitude=0.05, wavelength=0.3).evaluate(points())
    metric = np.swapaxes(J, 1, 2) @ J
    assert np.all(metric[:, 1, 1] == 1.0) and np.all(metric[:, 0, 1] == 0.0)


def test_the_ratchet_rises_steeply_and_falls_gently():
    r, ratchet = 0.8, Ratchet(amplitude=0.04, wavelength=0.35, sharpness=0.8)
    x = np.linspace(0.0, 0.35, 20001)
    X, J, _ = ratchet.evaluate(np.stack([x, np.zeros_like(x)], axis=1))
    slope = J[:, 2, 0]
    assert np.isclose(X[:, 2].max(), 0.04, rtol=1e-6)
    assert np.isclose(slope.max() / -slope.min(), (1 + r) / (1 - r), rtol=1e-6)


def test_the_gradient_is_linear_above_one_and_held_above_its_floor():
    m, _ = Gradient(slope=2.0, floor=0.05).evaluate([[0.0, 0.0], [0.3, 0.7], [-5.0, 0.0]])
    assert m[0] == 1.0 and abs(m[1] - 1.6) < 1e-15 and 0.05 <= m[2] < 0.05 + 1e-12


@pytest.mark.parametrize("floor", [1e-3, 0.05, 0.5])
def test_the_gradient_is_its_line_to_the_last_bit_well_above_its_floor(floor):
    # u = 1 + g s at (floor + eps z - 1) / g along x, z = 25 .. 60 in units of eps = floor / 4
    slope, eps = 0.7, 0.25 * floor
    z = np.linspace(25.0, 60.0, 4001)
    q = np.stack([(floor + eps * z - 1.0) / slope, np.full_like(z, 0.3)], axis=1)
    m, grad = Gradient(slope=slope, floor=floor).evaluate(q)
    u = 1.0 + slope * (1.0 * q[:, 0] + 0.0 * q[:, 1])
    above = (u - floor) / eps
    line = above > 40.0  # eps (softplus(z) - z) = eps log1p(exp(-z)) is below half an ulp
    np.testing.assert_array_equal(m[line], u[line])
    np.testing.assert_array_equal(grad[line], np.tile([slope, 0.0], (int(line.sum()), 1)))
    bend = eps * np.log1p(np.exp(-above[~line]))  # below: the floor's bend, to round-off
    assert np.all(np.abs(m[~line] - (u[~line] + bend)) <= np.spacing(u[~line]))
    assert np.any(m[~line] > u[~line])  # and felt


def test_a_patch_has_its_multiplier_at_its_centre_and_one_far_away():
    m, _ = Patches(centres=((0.2, 0.1),), radii=(0.1,), multipliers=(0.3,)).evaluate(
        [[0.2, 0.1], [5.0, 5.0]]
    )
    np.testing.assert_allclose(m, [0.3, 1.0], rtol=1e-14)


def test_a_grid_interpolates_its_values_with_a_continuous_gradient():
    values = np.random.default_rng(4).uniform(0.3, 3.0, (5, 4))
    grid = Grid(values, origin=(-0.4, -0.3), spacing=(0.2, 0.2))
    nodes = np.stack(np.meshgrid(-0.4 + 0.2 * np.arange(5), -0.3 + 0.2 * np.arange(4),
                                 indexing="ij"), axis=-1)  # fmt: skip
    np.testing.assert_allclose(grid.evaluate(nodes)[0], values, rtol=1e-13)
    across = np.array([[-0.2 - 1e-9, 0.05], [-0.2 + 1e-9, 0.05]])  # a cell boundary in x
    left, right = grid.evaluate(across)[1]
    np.testing.assert_allclose(left, right, rtol=1e-6)


def test_a_texture_varies_by_its_contrast():
    q = np.random.default_rng(5).uniform(-20, 20, (20000, 2))
    log_m = np.log(Texture(seed=1, contrast=0.4, wavelength=0.5, n_modes=64).evaluate(q)[0])
    assert abs(log_m.std() - 0.4) < 0.04 and abs(log_m.mean()) < 0.04


def test_the_substrate_keyword_reads_names_dicts_and_objects():
    assert as_substrate(None) == Substrate() and as_substrate(None).is_trivial
    assert as_substrate("flat").is_trivial and as_substrate("uniform").is_trivial
    assert as_substrate("washboard") == Substrate(surface=Washboard())
    assert as_substrate("Stripes") == Substrate(friction=Stripes())
    given = {"friction": {"kind": "gradient", "slope": 0.2}, "surface": "cylinder"}
    assert as_substrate(given) == Substrate(Gradient(slope=0.2), Cylinder())
    substrate = Substrate(surface=Sphere(radius=2.0))
    assert as_substrate(substrate) is substrate
    assert not substrate.is_trivial and substrate.mirrored() == substrate


@pytest.mark.parametrize(
    "value, words",
    [
        ("mud", "substrate must be a preset name"),
        ({"ground": "flat"}, "got unknown ['ground']"),
        ({"surface": {"kind": "torus"}}, "surface kind must be one of"),
        ({"surface": {"kind": "sphere", "R": 1.0}}, "'sphere' takes ['radius'], got unknown"),
        ({"surface": {"kind": "sphere", "radius": 0.0}}, "radius must be"),
        ({"friction": {"kind": "stripes", "contrast": 1.0}}, "contrast must be"),
        ({"friction": {"kind": "grid", "values": [[1.0, -1.0], [1.0, 1.0]]}}, "values must be"),
        ({"friction": 3}, "substrate friction must be one of"),
        (4.0, "substrate must be None"),
    ],
)
def test_a_bad_substrate_is_a_value_error_naming_what_is_wrong(value, words):
    with pytest.raises(ValueError, match=None) as error:
        as_substrate(value)
    assert words in str(error.value)


# -- what a chain of nodes resolves ----------------------------------------------------------

# (a part with its shortest length set to ``v``, the least ``v`` a chain of nodes ``l0``
# apart and 1 long resolves)
RESOLUTION_BOUNDS = {
    "stripes period": (lambda v: Stripes(period=v), lambda l0: 2.0 * l0),
    "texture wavelength": (lambda v: Texture(wavelength=v), lambda l0: 2.0 * l0),
    "patches radii": (lambda v: Patches(((0, 0), (1, 0)), (0.3, v), (2, 2)), lambda l0: l0 / np.pi),
    "grid spacing": (lambda v: Grid(np.ones((3, 3)), spacing=(1.0, v)), lambda l0: l0),
    "washboard wavelength": (lambda v: Washboard(wavelength=v), lambda l0: 2.0 * l0),
    "ratchet wavelength": (lambda v: Ratchet(wavelength=v), lambda l0: 2.0 * l0),
    "terrain wavelength": (lambda v: Terrain(wavelength=v), lambda l0: 2.0 * l0),
    "cylinder radius": (lambda v: Cylinder(radius=v), lambda l0: l0),
    "sphere radius": (lambda v: Sphere(radius=v), lambda l0: max(1.0 / np.pi, l0)),
}


@pytest.mark.parametrize("what", RESOLUTION_BOUNDS)
@pytest.mark.parametrize("l0", [0.05, 0.125, 0.5])
def test_a_chain_resolves_a_part_down_to_its_bound_and_names_the_parameter_below(what, l0):
    make, bound = RESOLUTION_BOUNDS[what]
    low = bound(l0)
    make(low).check_resolution(l0, 1.0)
    with pytest.raises(ValueError, match=f"^{what} must be >= {low:.6g} "):
        make(0.99 * low).check_resolution(l0, 1.0)


def test_every_preset_is_resolved_by_the_default_worm_and_the_laying_checks_it():
    for name in {*FRICTION_FIELDS, *SURFACES}:
        as_substrate(name).check_resolution(0.05, 1.0)
    with pytest.raises(ValueError, match="^washboard wavelength must be >= 0.5 "):
        resting_positions(WormParams(n_segments=4), "washboard")


# the amplitude of a slope of 1e3 at the defaults: 2 pi a / wavelength on the washboard,
# r / (1 - r) 2 pi a / (wavelength asin r) on the ratchet's steep face (r = 0.7), and
# sqrt(2 n_modes) 2 pi a / wavelength bounding the terrain's (16 modes)
STEEPEST = [
    (Washboard, 1e3 * 0.25 / (2 * np.pi)),
    (Ratchet, 1e3 * 0.25 * np.arcsin(0.7) * 0.3 / (0.7 * 2 * np.pi)),
    (Terrain, 1e3 * 0.5 / (np.sqrt(32.0) * 2 * np.pi)),
]


@pytest.mark.parametrize("surface, amplitude", STEEPEST)
def test_a_surface_s_slopes_are_bounded_by_a_thousand(surface, amplitude):
    """The steepest slope (a ratchet's steep face; a bound on a terrain's, the modes' slopes
    added up) at the defaults' wavelength: up to 1e3 is accepted, beyond is a ValueError."""
    surface(amplitude=0.9999 * amplitude)
    with pytest.raises(ValueError, match=f"^{surface.name} amplitude must be in"):
        surface(amplitude=1.0001 * amplitude)


PRESETS_PAGE = Path(__file__).resolve().parents[2] / "docs" / "physics" / "substrates.md"


def documented_presets() -> dict[str, dict[str, str]]:
    """``{preset: {parameter: default cell}}`` of the page's table of presets."""
    text = PRESETS_PAGE.read_text().split("## The presets", 1)[1].split("\n## ", 1)[0]
    presets, current = {}, None
    for line in text.splitlines():
        cells = [cell.strip() for cell in line.strip().strip("|").split("|")]
        if not line.startswith("|") or cells[0] == "Preset" or set("".join(cells)) <= {"-"}:
            continue
        if cells[0]:
            current = cells[0].strip("`")
            presets[current] = {}
        if cells[1]:
            presets[current][cells[1].strip("`")] = cells[2]
    return presets


def test_the_page_s_table_of_presets_gives_every_parameter_with_its_default():
    documented = documented_presets()
    classes = {**FRICTION_FIELDS, **SURFACES}
    assert set(documented) == set(classes)
    for name, cls in classes.items():
        defaults = {f.name: f.default for f in dataclasses.fields(cls)}
        for f in dataclasses.fields(cls):
            if f.default_factory is not dataclasses.MISSING:
                defaults[f.name] = f.default_factory()
        assert set(documented[name]) == set(defaults), name
        for parameter, default in defaults.items():
            cell = documented[name][parameter]
            if isinstance(default, np.ndarray):
                assert cell == f"ones {default.shape}" and np.all(default == 1.0), name
            else:
                assert cell == repr(default), (name, parameter, cell)
