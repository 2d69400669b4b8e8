"""Sheet-v0 on a substrate (``substrate=``, ``friction_area=``): the keywords' errors, flat
ground bit for bit today's sheet, the cylinder's exact stillness and the sphere's motion
through the env, the checkers and the vector env (copies: ``test_copies.py``)."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import crawl_env  # noqa: F401  (registers the ids)
from crawl_agents.paper.curvature import displacement
from crawl_env.envs.sheet import SheetEnv
from crawl_env.physics.substrate import Plane, Substrate, Uniform

ENV_ID = "crawl_env/Sheet-v0"
FIXED = {"kinematics": "finite", "friction_area": "reference", "friction_control": False}
SPHERE = {**FIXED, "substrate": {"surface": {"kind": "sphere", "radius": 1.0}}}
SUBSTRATES = [  # a friction field under the linear sheet, surfaces under the finite sheet
    {"substrate": "stripes"},
    {**SPHERE, "friction_control": True},
    {"kinematics": "finite", "substrate": {"surface": "cylinder", "friction": "gradient"}},
    {"kinematics": "finite", "substrate": "washboard", "friction_area": "reference"},
]


def case_id(kwargs: dict) -> str:
    return "-".join(f"{k}={v}" for k, v in kwargs.items())


def two_band_cycle(period: int = 12, n_bands: int = 6) -> np.ndarray:
    """One cycle ``(period, n_bands)``: the rear half and the front half contracting as
    ``(1 - cos) / 2``, the front lagging by a quarter period."""
    t = 2 * np.pi * (np.arange(period)[:, None] + 0.5) / period
    lag = np.where(np.arange(n_bands) < n_bands // 2, 0.0, np.pi / 2)
    return (-np.cos(t - lag)).astype(np.float32)


def track(kwargs: dict, actions: np.ndarray, seed: int = 3) -> np.ndarray:
    """Rows ``[obs, reward, centroid, contact centroid]``, reset first."""
    env = gym.make(ENV_ID, **kwargs)
    obs, info = env.reset(seed=seed)
    rows = [np.concatenate([obs, [0.0], info["centroid"], info["contact_centroid"]])]
    for action in actions:
        obs, reward, _, _, info = env.step(action)
        rows.append(np.concatenate([obs, [reward], info["centroid"], info["contact_centroid"]]))
    return np.asarray(rows)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"substrate": "moon"}, "substrate must be a preset name"),
        ({"substrate": 3}, "substrate must be None, a preset name"),
        ({"substrate": {"ground": "flat"}}, "substrate takes 'friction' and 'surface'"),
        ({"substrate": {"friction": {"kind": "stripes", "period": -1.0}}}, "substrate: period"),
        ({"substrate": {"surface": {"kind": "sphere", "rad": 1.0}}}, "substrate surface 'sphere'"),
        ({"substrate": "sphere"}, "substrate surface 'sphere' needs kinematics='finite'"),
        ({"substrate": "washboard"}, "substrate surface 'washboard' needs kinematics='finite'"),
        (
            {"kinematics": "finite", "substrate": {"surface": {"kind": "sphere", "radius": 0.4}}},
            "substrate sphere radius must be >= sqrt(2) length / pi = 0.450158",
        ),
        ({"friction_area": "both"}, "friction_area must be one of ['current', 'reference']"),
    ],
)
def test_bad_substrate_keywords_are_one_line_value_errors_naming_the_keyword(kwargs, message):
    with pytest.raises(ValueError) as error:
        SheetEnv(**kwargs)
    assert str(error.value).startswith(message)
    assert "\n" not in str(error.value)


@pytest.mark.parametrize("kinematics", ["linear", "finite"])
@pytest.mark.parametrize(
    "spelling",
    [
        {"substrate": None},
        {"substrate": "flat"},
        {"substrate": "uniform"},
        {"substrate": {"surface": "flat", "friction": {"kind": "uniform"}}},
        {"substrate": Substrate(Uniform(), Plane())},
        {"friction_area": "current"},
    ],
    ids=case_id,
)
def test_every_spelling_of_flat_uniform_ground_steps_bit_for_bit_as_the_default(
    kinematics, spelling
):
    actions = np.random.default_rng(0).uniform(-1, 1, (12, 12)).astype(np.float32)
    default = track({"kinematics": kinematics}, actions)
    np.testing.assert_array_equal(track({"kinematics": kinematics, **spelling}, actions), default)


def test_reference_area_friction_is_the_linear_sheet_s_own_bit_for_bit():
    # small strain: the areas never change, so the two friction areas are one
    actions = np.random.default_rng(1).uniform(-1, 1, (12, 12)).astype(np.float32)
    reference = track({"friction_area": "reference"}, actions)
    np.testing.assert_array_equal(reference, track({}, actions))


@pytest.mark.parametrize("contraction", ["isotropic", "isochoric"])
@pytest.mark.parametrize(
    "surface",
    [
        {"kind": "flat"},
        {"kind": "cylinder", "radius": 0.8, "angle": 0.0},
        {"kind": "cylinder", "radius": 0.8, "angle": np.pi / 2},
    ],
    ids=["plane", "cylinder-axis-x", "cylinder-axis-y"],
)
def test_fixed_weights_on_the_plane_and_a_cylinder_keep_the_reward_zero_to_round_off(
    contraction, surface
):
    """Along a cylinder's axis (x) the reward is the axial centroid's motion, around it
    (axis along y) R times the weighted mean angle's: both fixed under fixed isotropic
    weights, as the plane's centroid is."""
    env = gym.make(ENV_ID, **FIXED, contraction=contraction, substrate={"surface": surface})
    _, info = env.reset(seed=2)
    start = info["centroid"]
    rng = np.random.default_rng(5)
    rewards = [env.step(rng.uniform(-1, 1, 6))[1] for _ in range(60)]
    assert np.abs(rewards).max() < 1e-13 and abs(sum(rewards)) < 1e-12
    _, _, _, _, info = env.step(rng.uniform(-1, 1, 6))
    assert np.abs(info["centroid"] - start).max() < 1e-12
    np.testing.assert_allclose(info["contact_centroid"], info["centroid"], rtol=0, atol=1e-15)


def test_a_two_band_cycle_moves_the_sheet_on_the_sphere_by_the_arc_its_centre_turns():
    """The return is the arc the centre of mass turns through about the sphere's centre
    (``curvature.displacement`` of the states); the same cycle on the plane returns zero."""
    cycle = two_band_cycle()
    env = gym.make(ENV_ID, **SPHERE, reset_noise_scale=0.0)
    env.reset(seed=0)
    sheet, body = env.unwrapped.sheet, env.unwrapped.body
    start = body.u[0].copy()
    returns = [sum(env.step(a)[1] for a in cycle) for _ in range(4)]
    assert returns[-1] < -1e-5  # measured: -7.6e-5 L a cycle once started, rear band first
    assert sum(returns) == pytest.approx(displacement(sheet, start, body.u[0]), abs=1e-15)
    flat = gym.make(ENV_ID, **FIXED, reset_noise_scale=0.0)
    flat.reset(seed=0)
    assert abs(sum(flat.step(a)[1] for a in np.tile(cycle, (4, 1)))) < 1e-14


@pytest.mark.parametrize("kwargs", SUBSTRATES, ids=case_id)
def test_a_sheet_on_a_substrate_passes_gymnasium_and_sb3_checkers_without_warnings(kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(gym.make(ENV_ID, **kwargs).unwrapped)
        sb3_check_env(gym.make(ENV_ID, **kwargs).unwrapped)


@pytest.mark.parametrize("kwargs", SUBSTRATES, ids=case_id)
def test_a_vector_slot_steps_bit_for_bit_as_a_single_env(kwargs):
    kwargs = {**kwargs, "reset_noise_scale": 0.003, "max_episode_steps": 5}
    native = gym.make_vec(ENV_ID, num_envs=4, vectorization_mode="vector_entry_point", **kwargs)
    sync = gym.vector.SyncVectorEnv(
        [lambda: gym.make(ENV_ID, **kwargs)] * 4, autoreset_mode=gym.vector.AutoresetMode.SAME_STEP
    )
    np.testing.assert_array_equal(native.reset(seed=3)[0], sync.reset(seed=3)[0])
    rng = np.random.default_rng(0)
    for _ in range(8):  # across an autoreset
        a = rng.uniform(-1.2, 1.2, native.action_space.shape).astype(np.float32)
        one, other = native.step(a), sync.step(a)
        names = ("obs", "reward", "terminated", "truncated")
        for name, x, y in zip(names, one[:4], other[:4], strict=True):
            np.testing.assert_array_equal(x, y, err_msg=name)
        for key in ("centroid", "contact_centroid"):
            np.testing.assert_array_equal(one[4][key], other[4][key], err_msg=key)
