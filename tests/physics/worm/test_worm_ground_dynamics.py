"""The worm on real ground: flat, uniform ground is the flat solver; what symmetry keeps
still on a washboard and a cylinder; mirror images; a reciprocal cycle and the paper's wave
on the ratchet; the sphere's bottom pole; the stress-free reset; a friction field's
invariant; convergence to solve_ivp; round surfaces become the plane."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numba import types

from crawl_env.physics.substrate import (
    FRICTION_FIELDS,
    SURFACES,
    Cylinder,
    Gradient,
    Plane,
    Ratchet,
    Sphere,
    Stripes,
    Substrate,
    Terrain,
    Uniform,
    Washboard,
    as_substrate,
)
from crawl_env.physics.worm.ground import FLAT, converged_trajectory, pack, surface_force_terms
from crawl_env.physics.worm.placement import resting_positions
from crawl_env.physics.worm.step import FAILED, WormParams, _advance_serial, step
from crawl_env.physics.worm.wave import held_wave
from tests.conftest import PAPER_GAIT

SMALL = WormParams(n_segments=10)
ISOTROPIC = WormParams(n_segments=10, mu_t=0.7, mu_n=0.7)
MIRROR = np.array([-1.0, 1.0])


def trajectory(params, substrate, moments, x0=None) -> np.ndarray:
    """Positions ``(T + 1, n_nodes, 2)`` under ``moments: (T, n_segments - 1)`` from ``x0``
    (default the substrate's reset); every step must succeed."""
    x = (resting_positions(params, substrate) if x0 is None else x0)[None]
    track = [x[0]]
    for m in moments:
        x, stats = step(params, x, m[None], substrate=substrate)
        assert not stats[0, FAILED]
        track.append(x[0])
    return np.asarray(track)


def wave(params, seconds: float, **gait) -> np.ndarray:
    gait = gait or PAPER_GAIT
    return np.array([held_wave(params, k, **gait) for k in range(int(round(seconds / params.dt)))])


def random_moments(params, steps: int, seed: int) -> np.ndarray:
    """Random moments, bang-bang in every other block of 25 steps."""
    m = np.random.default_rng(seed).uniform(-1, 1, (steps, params.n_segments - 1))
    blocks = (np.arange(steps) // 25) % 2 == 1
    m[blocks] = np.sign(m[blocks])
    return m


SPELLINGS = [None, "flat", "uniform", Substrate(), {"surface": "flat"},
             Substrate(Uniform(), Plane())]  # fmt: skip


@pytest.mark.parametrize("spelling", SPELLINGS)
def test_flat_uniform_ground_in_any_spelling_is_the_flat_solver_bit_for_bit(spelling):
    params = WormParams()
    rng = np.random.default_rng(0)
    x = resting_positions(params)[None] + rng.uniform(-1e-3, 1e-3, (2, params.n_nodes, 2))
    m = rng.uniform(-1, 1, (2, params.n_segments - 1))
    lift = rng.uniform(0.1, 1, (2, params.n_nodes))
    alone = step(params, x, m, lift)[0]
    assert np.array_equal(step(params, x, m, lift, substrate=spelling)[0], alone)


@pytest.mark.parametrize("spelling", SPELLINGS)
def test_flat_uniform_ground_in_any_spelling_compiles_the_flat_kernels_only(spelling):
    """Flat ground packs to ``ground=None``: numba compiles the kernels for that type and
    drops every branch on ``ground is None`` before typing it, so no field or surface code
    is compiled for a flat worm (the cold start); any other ground keeps its array."""
    assert pack(spelling) == (FLAT, None)
    params = WormParams(n_segments=4)
    x = resting_positions(params)[None]
    step(params, x, np.zeros((1, 3)), substrate=spelling)
    ground_types = {signature[4] for signature in _advance_serial.signatures}
    assert types.none in ground_types
    step(params, x, np.zeros((1, 3)), substrate="washboard")
    ground_types = {signature[4] for signature in _advance_serial.signatures}
    assert any(isinstance(t, types.Array) for t in ground_types)


# -- what symmetry keeps still, to round-off ---------------------------------------------


def test_on_a_washboard_the_y_centroid_is_still_under_isotropic_friction_for_any_actions():
    """Ridges along ``y``: the surface pushes only in ``x - z``."""
    washboard = Substrate(surface=Washboard(0.03, 0.3))
    track = trajectory(ISOTROPIC, washboard, random_moments(ISOTROPIC, 200, 1))
    assert np.abs(track[:, :, 1].mean(axis=1) - track[0, :, 1].mean()).max() < 1e-13


def test_on_a_washboard_a_gait_moves_the_worm_along_x_under_isotropic_friction():
    track = trajectory(ISOTROPIC, Substrate(surface=Washboard(0.03, 0.3)), wave(ISOTROPIC, 3.0))
    assert abs(track[-1, :, 0].mean() - track[0, :, 0].mean()) > 0.02


@pytest.mark.parametrize("heading", [0.0, 0.6])
def test_on_a_cylinder_the_axial_centroid_is_still_under_isotropic_friction_for_any_actions(
    heading,
):
    substrate = Substrate(surface=Cylinder(radius=0.8))  # axis along x
    x0 = resting_positions(ISOTROPIC, substrate, heading)
    track = trajectory(ISOTROPIC, substrate, random_moments(ISOTROPIC, 200, 2), x0)
    assert np.abs(track[:, :, 0].mean(axis=1) - x0[:, 0].mean()).max() < 1e-13


def test_on_a_cylinder_elastic_forces_keep_the_mean_angle_and_the_moments_twist_it():
    """Around the axis (arc length ``y``): relaxing from a bent shape without moments keeps
    the mean angle to round-off (the elastic forces carry no torque about the axis); the
    moments' twist about the body axis turns the worm about the cylinder's, more slowly on a
    wider cylinder."""
    rng = np.random.default_rng(3)
    turn = []
    for radius in (0.5, 1.0, 2.0):
        substrate = Substrate(surface=Cylinder(radius=radius))
        x0 = resting_positions(ISOTROPIC, substrate, 0.6)
        bent = x0 + 0.2 * ISOTROPIC.rest_length * rng.standard_normal(x0.shape)
        relaxed = trajectory(ISOTROPIC, substrate, np.zeros((40, ISOTROPIC.n_segments - 1)), bent)
        assert abs(relaxed[-1, :, 1].mean() - bent[:, 1].mean()) < 1e-13
        driven = trajectory(ISOTROPIC, substrate, wave(ISOTROPIC, 2.0), x0)
        turn.append(abs(driven[-1, :, 1].mean() - x0[:, 1].mean()) / radius)
    assert turn[0] > 1e-5 and turn[0] > turn[1] > turn[2]


MIRRORED = {
    "gradient": Substrate(friction=Gradient(slope=0.6, angle=0.3)),
    "stripes": Substrate(friction=Stripes(period=0.3, contrast=0.5)),
    "washboard": Substrate(surface=Washboard(0.03, 0.3, angle=0.2)),
    "ratchet": Substrate(surface=Ratchet(0.03, 0.3)),
    "terrain": Substrate(Gradient(0.3), Terrain(seed=4, amplitude=0.02)),
}


@pytest.mark.parametrize("name", MIRRORED)
@pytest.mark.parametrize("mu_t", [0.7, 0.1], ids=["isotropic", "anisotropic"])
def test_a_mirrored_worm_on_the_mirrored_substrate_moves_as_the_mirror_image(name, mu_t):
    """``x -> -x`` of field, surface and body (whose moments change sign): the same motion
    mirrored, to round-off."""
    params = WormParams(n_segments=10, mu_t=mu_t, mu_n=0.7)
    substrate = MIRRORED[name]
    moments = random_moments(params, 40, 4)
    track = trajectory(params, substrate, moments)
    image = trajectory(params, substrate.mirrored(), -moments,
                       resting_positions(params, substrate) * MIRROR)  # fmt: skip
    np.testing.assert_allclose(image, track * MIRROR, atol=1e-12)
    assert np.abs(track[-1, :, 0].mean() - track[0, :, 0].mean()) > 1e-6


def test_the_mirrored_ratchet_moves_a_worm_as_the_ratchet_does():
    """A sawtooth flipped upside down is its mirror image, and the worm cannot tell up from
    down (no gravity; friction does not depend on the normal load): mirroring the ratchet
    alone changes nothing, so its asymmetry sets no direction of motion."""
    ratchet = Substrate(surface=Ratchet(0.03, 0.3))
    s = SMALL.arc_length[1:-1]
    reciprocal = np.array([0.3 * (s < 0.5) * math.sin(2 * math.pi * (k + 0.5) * SMALL.dt)
                           for k in range(60)])  # fmt: skip
    track = trajectory(SMALL, ratchet, reciprocal)
    mirrored = trajectory(SMALL, ratchet.mirrored(), reciprocal, track[0])
    np.testing.assert_allclose(mirrored[:, :, 0], track[:, :, 0], atol=1e-12)
    assert abs(track[-1, :, 0].mean() - track[0, :, 0].mean()) > 1e-6


@pytest.mark.parametrize("omega, sign", [(math.pi / 4, -1.0), (math.pi, 1.0)],
                         ids=["slow-backward", "fast-forward"])  # fmt: skip
def test_a_reciprocal_cycle_moves_the_worm_on_the_ratchet_as_the_converged_ode_does(omega, sign):
    """The page's reciprocal cycle (the paper's worm, the front half bent back and forth,
    isotropic friction, the third cycle): its displacements are small (1e-5 to 1e-4 L) and
    change sign with the frequency; they are the ODE's, not the solver's, for a Newton
    tolerance of 1e-10 and four times the substeps agree to within 1%."""
    ratchet = Substrate(surface=Ratchet())
    shifts = []
    for params in (WormParams(mu_t=1.0, mu_n=1.0),
                   WormParams(mu_t=1.0, mu_n=1.0, newton_tol=1e-10, n_substeps=16)):  # fmt: skip
        front = params.arc_length[1:-1] < 0.5 * params.length
        per = int(round(2 * math.pi / omega / params.dt))
        t = (np.arange(3 * per) + 0.5) * params.dt
        x = trajectory(params, ratchet, 0.3 * np.sin(omega * t)[:, None] * front)[:, :, 0]
        shifts.append(x[-1].mean() - x[-1 - per].mean())
    default, refined = shifts
    assert np.sign(refined) == sign and 1e-6 < abs(refined) < 1e-3
    assert abs(default - refined) <= 0.01 * abs(refined)


def test_the_paper_wave_on_the_ratchet_converges_as_the_substeps_grow():
    """The paper's worm and wave on the default ratchet slip over its teeth in events whose
    timing the step moves (the default's centroid lags a converged one by up to a tenth of
    L, the page's ``ratchet_wave.csv``); with 32 and 64 substeps the trajectories agree."""
    ratchet = Substrate(surface=Ratchet())
    centroids = []
    for n in (32, 64):
        params = WormParams(n_substeps=n, newton_tol=1e-10)
        centroids.append(trajectory(params, ratchet, wave(params, 4.0))[:, :, 0].mean(axis=1))
    assert abs(centroids[1][-1] - centroids[1][0]) > 0.3  # it crawls
    assert np.abs(centroids[0] - centroids[1]).max() < 2e-3


def test_a_worm_that_crawls_to_the_sphere_s_bottom_pole_fails_there_and_keeps_its_state():
    """The stereographic chart covers the sphere but its bottom pole (``|q| -> inf``): the
    paper's wave takes the worm over the smallest sphere it may lie on (radius L / pi) to
    it, and there the step fails (flagged, the state kept and finite) instead of returning
    a wrong or NaN state."""
    radius = SMALL.length / math.pi
    sphere = Substrate(surface=Sphere(radius=radius))
    x = resting_positions(SMALL, sphere)[None]
    for m in wave(SMALL, 10.0):
        new, stats = step(SMALL, x, m[None], substrate=sphere)
        if stats[0, FAILED]:
            break
        x = new
    assert stats[0, FAILED] and np.array_equal(new, x) and np.isfinite(new).all()
    polar = 2.0 * np.arctan(np.linalg.norm(x[0], axis=1).max() / (2.0 * radius))
    assert polar > 0.9 * math.pi  # it failed at the pole, not on the way


def test_a_held_bend_slides_the_worm_along_a_washboard_but_not_on_flat_ground():
    """Constant moments under isotropic friction. The paper's three forces are not the
    gradient of any energy: on the plane their zero net force and torque keep the centroid
    still, but over ridges they do net work as the body slides, and a held bend keeps the
    worm sliding."""
    front = (SMALL.arc_length[1:-1] < 0.5 * SMALL.length).astype(float)
    held = np.tile(0.3 * front, (120, 1))
    on_ridges = trajectory(ISOTROPIC, Substrate(surface=Washboard()), held)[:, :, 0].mean(axis=1)
    flat = trajectory(ISOTROPIC, None, held)[:, :, 0].mean(axis=1)
    assert np.abs(flat - flat[0]).max() < 1e-13
    speeds = np.diff(on_ridges[::40]) / 2.0  # over each 2 s
    assert np.all(np.abs(speeds) > 0.005) and np.all(np.sign(speeds) == np.sign(speeds[0]))


def test_the_displacement_is_zero_to_round_off_at_zero_gradient():
    track = trajectory(ISOTROPIC, Substrate(friction=Gradient(slope=0.0)), wave(ISOTROPIC, 3.0))
    assert np.abs(track[:, :, :].mean(axis=1) - track[0].mean(axis=0)).max() < 1e-13


# -- the reset ---------------------------------------------------------------------------

RESET = {
    "washboard": Substrate(surface=Washboard()),
    "ratchet": Substrate(surface=Ratchet()),
    "terrain": Substrate(surface=Terrain()),
    "cylinder along": Substrate(surface=Cylinder(0.7)),
    "cylinder across": Substrate(surface=Cylinder(0.7, math.pi / 2)),
    "sphere": Substrate(surface=Sphere(0.8)),
}


@pytest.mark.parametrize("name", RESET)
@pytest.mark.parametrize("heading", [0.0, 2.0])
def test_the_reset_is_stress_free_and_stays_put_without_moments(name, heading):
    params = WormParams()
    substrate = RESET[name]
    q = resting_positions(params, substrate, heading)
    X, _, _ = substrate.surface.evaluate(q)
    lengths = np.linalg.norm(np.diff(X, axis=0), axis=1)
    np.testing.assert_allclose(lengths, params.rest_length, rtol=1e-12)
    terms = surface_force_terms(params, q, np.zeros(params.n_nodes), substrate)
    assert np.abs(terms["Q"]).max() < 1e-9
    rest = trajectory(params, substrate, np.zeros((5, params.n_segments - 1)), q)
    assert np.abs(rest[-1] - q).max() < 1e-12
    head = q[0] - q[params.n_segments // 2]
    assert head @ [math.cos(heading), math.sin(heading)] > 0.4 * params.length


@pytest.mark.parametrize("length", [1e-5, 1e5])
def test_the_reset_scales_with_the_body_and_its_ground(length):
    """The model is scale-free: a worm ``length`` times longer on ground ``length`` times
    larger lies in the same shape, ``length`` times larger (the reset's tolerances are in
    rest lengths)."""
    params = WormParams()
    ground = Substrate(surface=Terrain(seed=3, amplitude=0.006, wavelength=0.4))
    scaled = Substrate(surface=Terrain(seed=3, amplitude=0.006 * length, wavelength=0.4 * length))
    q = resting_positions(WormParams(length=length), scaled)
    np.testing.assert_allclose(q / length, resting_positions(params, ground), rtol=0, atol=1e-12)


# -- a friction field: an invariant, and the order of the scheme --------------------------


def field_trajectory(params, substrate, seconds: float) -> np.ndarray:
    """The converged Radau solution under the paper's held wave, from the reset."""
    x0 = resting_positions(params, substrate)
    return converged_trajectory(params, wave(params, seconds), x0, substrate)


def test_a_field_along_x_keeps_the_sum_of_its_antiderivative_at_the_nodes_fixed():
    """Isotropic friction ``m(x)``: ``sum_i m(x_i) v_i = 0`` makes ``sum_i F(x_i)``, ``F' = m``,
    a constant of the motion (``F = x + g x^2 / 2`` for a linear gradient): the worm's
    centroid moves as its shape changes but cannot drift along the field over shape cycles.
    In the converged ODE to the solver's tolerance; in the implicit step (Newton to 1e-12)
    to its second order."""
    g = 0.5
    substrate = Substrate(friction=Gradient(slope=g))

    def invariant(track):
        x = track[:, :, 0]
        return (x + 0.5 * g * x**2).sum(axis=1)

    reference = field_trajectory(ISOTROPIC, substrate, 1.0)
    assert np.ptp(invariant(reference)) < 1e-8
    assert abs(reference[-1, :, 0].mean() - reference[0, :, 0].mean()) > 1e-4
    drift = []
    for n in (8, 16):
        params = WormParams(n_segments=10, mu_t=0.7, mu_n=0.7, n_substeps=n, newton_tol=1e-12)
        drift.append(np.ptp(invariant(trajectory(params, substrate, wave(params, 1.0)))))
    assert drift[1] < 0.35 * drift[0]


@pytest.mark.slow
@pytest.mark.parametrize(
    "substrate",
    [Substrate(surface=Washboard(0.03, 0.3)), Substrate(friction=Gradient(slope=0.8))],
    ids=["washboard", "gradient"],
)
def test_the_step_converges_to_solve_ivp_at_second_order(substrate):
    """Doubling the graded substeps divides the error by about four (paper friction), from
    4 substeps on (2 to 4 is still short of the asymptotic regime on the washboard: the
    error falls by 5.9; docs/results/substrates/convergence.csv)."""
    reference = field_trajectory(SMALL, substrate, 1.0)[-1]
    errors = np.array([
        np.abs(trajectory(WormParams(n_segments=10, n_substeps=n, newton_tol=1e-12), substrate,
                          wave(SMALL, 1.0))[-1]
               - reference).max()
        for n in (4, 8, 16)
    ])  # fmt: skip
    orders = np.log2(errors[:-1] / errors[1:])
    assert np.all((orders > 1.7) & (orders < 2.4)), (errors, orders)


# every preset with its defaults that is not flat ground, but the ratchet (above): the
# Grid preset is a uniform 2 x 2 array
SMOOTH_PRESETS = sorted({*FRICTION_FIELDS, *SURFACES} - {"uniform", "grid", "flat", "ratchet"})


@pytest.mark.parametrize("name", SMOOTH_PRESETS)
def test_on_every_smooth_preset_the_step_is_second_order_and_the_default_is_close(name):
    """The paper's wave for 2 s (paper friction): the final centroids with 4 to 32 substeps
    (Newton to 1e-10) differ by about four times less at each doubling, and the default
    solver's is within 0.3% of the displacement of the 32-substep one (about 0.1% on each;
    the full worm for 5 s: docs/results/substrates/accuracy.csv)."""
    substrate = as_substrate(name)
    final = {}
    for n in (4, 8, 16, 32):
        params = WormParams(n_segments=10, n_substeps=n, newton_tol=1e-10)
        final[n] = trajectory(params, substrate, wave(params, 2.0))[-1].mean(axis=0)
    gaps = np.array([np.linalg.norm(final[n] - final[2 * n]) for n in (4, 8, 16)])
    orders = np.log2(gaps[:-1] / gaps[1:])
    assert np.all((orders > 1.7) & (orders < 2.3)), (gaps, orders)
    default = trajectory(SMALL, substrate, wave(SMALL, 2.0)).mean(axis=1)
    assert np.linalg.norm(default[-1] - final[32]) < 3e-3 * np.linalg.norm(default[-1] - default[0])


# -- round surfaces become the plane -------------------------------------------------------


@pytest.mark.parametrize(
    "surface",
    [lambda R: Cylinder(R), lambda R: Cylinder(R, math.pi / 2), lambda R: Sphere(R)],
    ids=["cylinder along", "cylinder across", "sphere"],
)
def test_a_round_surface_moves_the_worm_as_the_plane_does_as_its_radius_grows(surface):
    """The paper's gait for 2 s: the difference from the flat worm shrinks like ``1 / R^2``."""
    flat = trajectory(SMALL, None, wave(SMALL, 2.0))[-1]
    errors = [np.abs(trajectory(SMALL, Substrate(surface=surface(R)), wave(SMALL, 2.0))[-1]
                     - flat).max() for R in (4.0, 16.0)]  # fmt: skip
    assert errors[0] < 0.05 * SMALL.length
    assert errors[1] < errors[0] / 8.0, errors
