"""The worm ids on a substrate (``substrate=``): the keyword's errors, flat ground spelt any
way is the flat env bit for bit, the washboard's invariant and a gradient's drift through
the env, the checkers, the vector env's slots."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import crawl_env
from crawl_env.bodies.worm import WormBody
from crawl_env.physics.substrate import Substrate, Uniform, Washboard
from crawl_env.physics.worm.placement import contact_weights
from crawl_env.physics.worm.wave import held_wave
from tests.envs.test_copies import assert_same_step

# every id of the worm that sets its ground by the keyword (WormTerrain-v0 draws its own)
WORM_IDS = [e.id for e in crawl_env.ENV_SPECS if e.body_class is WormBody]
FLAT_SPELLINGS = [None, "flat", "uniform", "FLAT", {"surface": "flat"},
                  {"friction": "uniform", "surface": {"kind": "flat"}}, Substrate()]  # fmt: skip
RIDGES_ALONG_Y = {"surface": {"kind": "washboard", "amplitude": 0.02, "wavelength": 0.3}}


def random_actions(env, steps: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.uniform(-1.0, 1.0, (steps, *env.action_space.shape)).astype(np.float32)


@pytest.mark.parametrize(
    "value, message",
    [
        ("ice", "substrate must be a preset name"),
        (3, "substrate must be None, a preset name, a dict or a Substrate, got 3"),
        ({"ground": "flat"}, "substrate takes 'friction' and 'surface', got unknown ['ground']"),
        ({"surface": "moon"}, "substrate surface kind must be one of"),
        ({"friction": {"kind": "stripes", "contrast": 2.0}}, "substrate: contrast must be"),
        ({"surface": {"kind": "washboard", "amplitud": 0.1}}, "substrate surface 'washboard'"),
        ({"friction": {"kind": "patches", "radii": "x"}}, "substrate: patches radii must be"),
        ({"friction": {"kind": "patches", "centres": None}}, "substrate: patches centres must"),
        (
            {"friction": {"kind": "patches", "multipliers": (1e4,)}},
            "substrate: multipliers must be finite and in [0.001, 1000.0], got 10000.0",
        ),
        ({"friction": {"kind": "grid", "values": [[1, 2], [3]]}}, "substrate: grid values must"),
        ({"friction": {"kind": "grid", "values": np.full((2, 2), 1j)}}, "substrate: grid values"),
        (
            {"friction": {"kind": "grid", "values": np.full((2, 2), 1e300)}},
            "substrate: grid values must be finite and in [0.001, 1000]",
        ),
        ({"surface": {"kind": "sphere", "radius": 1e-4}}, "substrate: radius must be"),
        (
            {"surface": {"kind": "washboard", "amplitude": 1e6}},
            "substrate: washboard amplitude must be in [-39.7887, 39.7887]",
        ),
        # the nodes must resolve the ground (20 segments: 0.05 L apart)
        (
            {"surface": {"kind": "sphere", "radius": 0.16}},
            "substrate: sphere radius must be >= 0.31831",
        ),
        (
            {"surface": {"kind": "cylinder", "radius": 0.003}},
            "substrate: cylinder radius must be >= 0.05",
        ),
        (
            {"friction": {"kind": "stripes", "period": 1e-6}},
            "substrate: stripes period must be >= 0.1",
        ),
        ({"friction": {"kind": "texture", "wavelength": 0.09}}, "substrate: texture wavelength"),
        ({"surface": {"kind": "terrain", "wavelength": 0.09}}, "substrate: terrain wavelength"),
        ({"friction": {"kind": "patches", "radii": 0.01}}, "substrate: patches radii must be >="),
        (
            {"friction": {"kind": "grid", "values": np.ones((2, 2)), "spacing": (0.04, 1.0)}},
            "substrate: grid spacing must be >= 0.05",
        ),
        ({"surface": {"kind": "terrain", "amplitude": 8.0}}, "substrate: cannot lay a worm"),
    ],
)
def test_a_bad_substrate_is_a_one_line_value_error_naming_the_keyword(value, message):
    with pytest.raises(ValueError) as error:
        gym.make("crawl_env/Worm-v0", substrate=value)
    assert str(error.value).startswith(message)
    assert "\n" not in str(error.value)


def test_every_worm_id_takes_the_keyword():
    assert len(WORM_IDS) == 5
    assert all("substrate" in crawl_env.entry_of(i).core_class.keywords() for i in WORM_IDS)


@pytest.mark.parametrize("spelling", FLAT_SPELLINGS, ids=repr)
@pytest.mark.parametrize("env_id", WORM_IDS)
def test_flat_uniform_ground_spelt_any_way_is_the_flat_env_bit_for_bit(env_id, spelling):
    flat, spelt = gym.make(env_id), gym.make(env_id, substrate=spelling)
    assert np.array_equal(flat.reset(seed=3)[0], spelt.reset(seed=3)[0])
    for a in random_actions(flat, 6):
        assert_same_step(flat.step(a), spelt.step(a))


@pytest.mark.parametrize("env_id", ["crawl_env/Worm-v0", "crawl_env/WormTurn-v0"])
def test_on_ridges_along_y_the_y_centroid_is_still_under_isotropic_friction(env_id):
    # the surface pushes only in x-z: no policy moves the y centroid, while x moves
    env = gym.make(env_id, friction="isotropic", substrate=RIDGES_ALONG_Y)
    _, info = env.reset(seed=1)
    start = info["centroid"].copy()
    for a in random_actions(env, 40, seed=2):
        *_, info = env.step(a)
        assert not info["solver_failed"]
        assert abs(info["centroid"][1] - start[1]) < 1e-14
    assert abs(info["centroid"][0] - start[0]) > 1e-3


def wave_return(substrate, friction: str = "isotropic", steps: int = 60) -> tuple[float, dict]:
    """The return of a held travelling wave of moments on ``substrate``, and the last info."""
    env = gym.make("crawl_env/Worm-v0", friction=friction, substrate=substrate,
                   reset_noise_scale=0.0)  # fmt: skip
    env.reset(seed=0)
    params, total = env.unwrapped.params, 0.0
    for k in range(steps):
        _, reward, _, _, info = env.step(held_wave(params, k, 1.0, 2 * np.pi, 2 * np.pi))
        total += reward
    return total, info


def test_a_friction_gradient_moves_the_worm_under_isotropic_friction_and_flat_ground_does_not():
    flat, _ = wave_return(None)
    assert abs(flat) < 1e-13
    up, _ = wave_return({"friction": {"kind": "gradient", "slope": 0.5}})
    assert abs(up) > 1e-3


def test_the_reward_reads_the_contact_centroid_of_the_field_in_chart_coordinates():
    field = {"friction": {"kind": "gradient", "slope": 0.8}}
    env = gym.make("crawl_env/Worm-v0", substrate=field)
    _, info = env.reset(seed=0)
    start, total = info["centroid"][0], 0.0
    body = env.unwrapped.body
    for a in random_actions(env, 10, seed=4):
        _, reward, _, _, info = env.step(a)
        total += reward
    weights = contact_weights(None, body.positions, body.substrate)[0]
    expected = (weights[:, None] * body.positions[0]).sum(axis=0) / weights.sum()
    np.testing.assert_allclose(info["centroid"], expected, rtol=0, atol=1e-15)
    assert not np.allclose(info["centroid"], body.positions[0].mean(axis=0), atol=1e-6)
    assert total == pytest.approx(info["centroid"][0] - start, abs=1e-14)


SUBSTRATES = [
    "washboard",
    {"friction": "texture", "surface": "ratchet"},
    {"friction": {"kind": "gradient", "slope": -0.4}},
    Substrate(Uniform(), Washboard(amplitude=0.01, wavelength=0.4, angle=0.3)),
]


@pytest.mark.parametrize("substrate", SUBSTRATES, ids=str)
@pytest.mark.parametrize("env_id", ["crawl_env/Worm-v0", "crawl_env/WormLift-v0",
                                    "crawl_env/WormGoal-v0"])  # fmt: skip
def test_env_checkers_pass_on_a_substrate(env_id, substrate):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gym.make(env_id, substrate=substrate)
        gym_check_env(env.unwrapped, skip_render_check=True)
        sb3_check_env(env.unwrapped, warn=True)


@pytest.mark.parametrize("substrate", SUBSTRATES[:3], ids=str)
@pytest.mark.parametrize("env_id", ["crawl_env/Worm-v0", "crawl_env/WormLift-v0"])
def test_a_vector_slot_is_the_single_env_on_the_same_substrate_bit_for_bit(env_id, substrate):
    num = 4  # the parallel kernel
    vector = gym.make_vec(env_id, num_envs=num, substrate=substrate, max_episode_steps=None)
    singles = [gym.make(env_id, substrate=substrate) for _ in range(num)]
    obs, _ = vector.reset(seed=5)
    for i, single in enumerate(singles):
        assert np.array_equal(obs[i], single.reset(seed=5 + i)[0])
    for a in random_actions(vector, 5, seed=6):
        obs, reward, _, _, info = vector.step(a)
        for i, single in enumerate(singles):
            obs_i, reward_i, _, _, info_i = single.step(a[i])
            assert np.array_equal(obs[i], obs_i) and reward[i] == reward_i
            assert np.array_equal(info["centroid"][i], info_i["centroid"])
            assert np.array_equal(info["contact_centroid"][i], info_i["contact_centroid"])
