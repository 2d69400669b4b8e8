"""The contractile FEM sheet: assembly and conservation laws (the paper's Example 1 as the
figure script runs it: ``tests/agents/test_paper_example1.py``)."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
import skfem
from hypothesis import example, given, settings
from hypothesis import strategies as st
from skfem.models.elasticity import linear_elasticity

from crawl_env.physics.sheet.linear import FRICTION_FLOOR, Sheet, SheetParams
from crawl_env.physics.sheet.mesh import mirror_basis, mirror_nodes

ROUND_OFF = 1e-14  # body lengths: hundreds of steps of float64 rounding (measured: 5e-16)


@pytest.fixture(scope="module")
def sheet() -> Sheet:
    return Sheet(SheetParams())


def rigid_modes(sheet: Sheet) -> dict[str, np.ndarray]:
    """Translations along x and y and the linearised rotation about the centre, ``(n_dofs,)``."""
    x = sheet.reference_positions - 0.5 * sheet.params.length
    modes = {"x": np.zeros_like(x), "y": np.zeros_like(x)}
    modes["x"][:, 0] = 1.0
    modes["y"][:, 1] = 1.0
    modes["rotation"] = np.stack([-x[:, 1], x[:, 0]], axis=1)
    return {name: mode.ravel() for name, mode in modes.items()}


@pytest.mark.parametrize("ny", [12, 7])
def test_stiffness_matrix_matches_scikit_fem_assembly(ny):
    sheet = Sheet(SheetParams(nx=9, ny=ny, n_bands=3, youngs_modulus=2.5, poisson_ratio=0.3))
    mesh = skfem.MeshTri(sheet.mesh.nodes.T.copy(), sheet.mesh.triangles.T.copy())
    basis = skfem.Basis(mesh, skfem.ElementVector(skfem.ElementTriP1()))
    e, nu = 2.5, 0.3
    # Plane stress is plane strain with lambda replaced by E nu / (1 - nu^2).
    k_ref = linear_elasticity(Lambda=e * nu / (1 - nu**2), Mu=e / (2 * (1 + nu))).assemble(basis)
    order = basis.nodal_dofs.T.ravel()  # skfem dof of (node 0 x, node 0 y, node 1 x, ...)
    k_ref = k_ref.toarray()[np.ix_(order, order)]
    np.testing.assert_allclose(
        sheet.stiffness.toarray(), k_ref, rtol=0, atol=1e-12 * np.abs(k_ref).max()
    )


def test_rigid_translations_and_rotation_carry_no_energy(sheet):
    k = sheet.stiffness
    for name, mode in rigid_modes(sheet).items():
        assert np.abs(k @ mode).max() < 1e-13, name


def test_band_contraction_forces_have_zero_net_force_and_torque(sheet):
    for force in sheet.band_forces:
        for name, mode in rigid_modes(sheet).items():
            assert abs(force @ mode) < 1e-14, name


def test_mesh_is_mirror_symmetric_so_the_mirror_basis_block_diagonalises_k(sheet):
    q = mirror_basis(sheet.params.nx, sheet.params.ny)
    np.testing.assert_allclose((q.T @ q).toarray(), np.eye(sheet.n_dofs), atol=1e-15)
    image = sheet.mesh.nodes[mirror_nodes(sheet.params.nx, sheet.params.ny)]
    mirrored_y = sheet.params.length - sheet.mesh.nodes[:, 1]
    np.testing.assert_allclose(image[:, 1], mirrored_y, atol=1e-15)
    reduced = (q.T @ sheet.stiffness @ q).toarray()
    half = sheet.n_dofs // 2
    assert np.abs(reduced[:half, half:]).max() < 1e-14 * np.abs(reduced).max()


@pytest.mark.parametrize("ny", [12, 11])
def test_step_solves_the_backward_euler_system(ny):
    sheet = Sheet(SheetParams(ny=ny))
    rng = np.random.default_rng(ny)
    u, eps, m = rng.normal(0, 1e-2, sheet.n_dofs), rng.uniform(0, 0.1, 6), rng.uniform(0, 1, 6)
    w = np.repeat(sheet.friction_weights(m), 2) / sheet.params.dt
    matrix = sheet.stiffness.toarray() + np.diag(w)
    expected = np.linalg.solve(matrix, w * u + eps @ sheet.band_forces)
    np.testing.assert_allclose(sheet.step(u, eps, m), expected, rtol=0, atol=1e-13)


def test_batched_step_matches_single_steps_and_cached_factors_change_nothing(sheet):
    rng = np.random.default_rng(1)
    u = rng.normal(0, 1e-2, (5, sheet.n_dofs))
    eps = rng.uniform(0, 0.1, (5, 6))
    m = rng.uniform(0, 1, (5, 6))
    m[2] = m[1]  # consecutive sheets sharing friction reuse the factor
    batched = sheet.step_batch(u, eps, m)
    for i in range(5):
        np.testing.assert_array_equal(batched[i], Sheet(sheet.params).step(u[i], eps[i], m[i]))


@settings(max_examples=30, deadline=None)
@given(
    log10_viscous_steps=st.floats(-4.0, 4.0),
    max_contraction=st.floats(0.0, 0.99),
    poisson_ratio=st.floats(-0.99, 0.499),
    seed=st.integers(0, 2**32 - 1),
)
@example(4.0, 0.5, -0.9, 0)  # issue 19: 3.7e-9 L before the step kept the balance exactly
@example(2.0, 0.5, -0.9, 0)  # 1.2e-10 L
@example(math.log10(0.05), 0.5, -0.9, 0)  # the default dt: 7.1e-14 L
def test_contact_centroid_is_still_at_every_setting(
    log10_viscous_steps, max_contraction, poisson_ratio, seed
):
    """Fixed friction, 200 random contractions: the contact centroid stays put to round-off
    whatever the step (1e-4 to 1e4 viscous times), the contraction and the Poisson ratio,
    however ill-conditioned the step's matrix."""
    params = SheetParams(dt=10.0**log10_viscous_steps, poisson_ratio=poisson_ratio)
    sheet = Sheet(params)
    rng = np.random.default_rng(seed)
    friction = rng.uniform(0.0, 1.0, params.n_bands)
    u = np.zeros(sheet.n_dofs)
    start = sheet.contact_centroid(u, friction)
    for _ in range(200):
        u = sheet.step(u, rng.uniform(0.0, max_contraction, params.n_bands), friction)
    drift = np.abs(sheet.contact_centroid(u, friction) - start).max()
    assert drift < ROUND_OFF * params.length, drift


def test_all_bands_lifted_keeps_the_state_finite_without_warnings(sheet):
    u = np.zeros(sheet.n_dofs)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        u = sheet.hold(u, np.full(6, 0.1), np.zeros(6), 50)
        centroid = sheet.contact_centroid(u, np.zeros(6))
    assert np.isfinite(u).all() and np.isfinite(centroid).all()
    assert np.all(sheet.floored_friction(np.zeros(6)) == FRICTION_FLOOR)


@pytest.mark.parametrize(
    ("name", "value"),
    [
        ("nx", 0),
        ("ny", 0),
        ("nx", 2.5),
        ("n_bands", 0),
        ("n_bands", 13),
        ("length", 0.0),
        ("youngs_modulus", -1.0),
        ("poisson_ratio", 0.5),
        ("poisson_ratio", -1.0),
        ("mu", 0.0),
        ("dt", 0.0),
        ("dt", float("nan")),
        ("max_contraction", -0.1),
        ("max_contraction", 1.0),
        ("min_friction", -0.1),
        ("min_friction", 1.5),
    ],
)
def test_bad_sheet_parameters_raise_value_error_naming_the_parameter(name, value):
    with pytest.raises(ValueError, match=name):
        SheetParams(**{name: value})


def test_measure_agrees_with_the_strain_and_centroid_operators(sheet):
    rng = np.random.default_rng(3)
    u, m = rng.normal(0, 1e-2, sheet.n_dofs), rng.uniform(0, 1, 6)
    strains, centroid, contact = sheet.measure(u, m)
    np.testing.assert_allclose(strains, sheet.band_strain_operator() @ u, rtol=0, atol=1e-14)
    np.testing.assert_allclose(centroid, sheet.body_centroid(u), rtol=0, atol=1e-15)
    np.testing.assert_allclose(contact, sheet.contact_centroid(u, m), rtol=0, atol=1e-15)
