"""Worm-v0 and WormWave-v1 through the Gymnasium API."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from scipy.integrate import solve_ivp
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import crawl_env
from crawl_agents.gaits import worm_inchworm_action
from crawl_env.envs.worm import WormEnv
from tests.conftest import _velocity

WORM_IDS = [e.id for e in crawl_env.ENV_SPECS if e.body == "worm"]
# the ids whose reward is a change of the centroid (along +x, towards a goal): zero under
# isotropic friction (turning is not: tests/envs/test_worm_turn.py) on flat, uniform ground
# (WormTerrain-v0 draws other ground: tests/envs/test_worm_terrain.py)
CENTROID_REWARD_IDS = [e.id for e in crawl_env.ENV_SPECS if e.body == "worm" and e.task != "turn"
                       and not e.configure().ground_is_drawn]  # fmt: skip


@pytest.mark.parametrize("env_id", crawl_env.ENV_IDS)
def test_env_checkers_pass_without_warnings(env_id):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gym.make(env_id)
        gym_check_env(env.unwrapped, skip_render_check=True)
        sb3_check_env(env.unwrapped, warn=True)
        env.close()


def test_registration_is_idempotent():
    before = {i: gym.spec(i) for i in crawl_env.ENV_IDS}
    crawl_env.register_envs()
    assert all(gym.spec(i) is before[i] for i in crawl_env.ENV_IDS)
    assert gym.spec("crawl_env/Worm-v0").max_episode_steps == 1000


@pytest.mark.parametrize("env_id", WORM_IDS)
def test_same_seed_gives_identical_trajectories(env_id):
    def rollout():
        env = gym.make(env_id, reset_noise_scale=0.004)
        env.action_space.seed(3)
        obs, _ = env.reset(seed=7)
        out = [obs]
        for _ in range(20):
            obs, reward, *_ = env.step(env.action_space.sample())
            out.append(np.append(obs, reward))
        return np.concatenate(out)

    assert np.array_equal(rollout(), rollout())


@pytest.mark.parametrize("env_id", CENTROID_REWARD_IDS)
def test_return_is_zero_under_isotropic_friction_for_random_policies(env_id):
    """The theorem's condition is friction homogeneous and fixed: an id that lifts gets
    random moments with every node's friction action held at one common value."""
    env = gym.make(env_id, friction="isotropic", reset_noise_scale=0.005)
    env.action_space.seed(0)
    env.reset(seed=0)
    lifting = env.unwrapped.body.friction_control
    n_nodes = env.unwrapped.params.n_nodes
    start = env.unwrapped.centroid.copy()
    total = 0.0
    for _ in range(1000):
        action = env.action_space.sample()
        if lifting:
            action[-n_nodes:] = -0.3
        _, reward, *_ = env.step(action)
        total += reward
    assert abs(total) < 1e-12
    assert np.abs(env.unwrapped.centroid - start).max() < 1e-12


def test_reset_is_straight_head_along_x_with_centroid_at_origin():
    env = WormEnv(reset_noise_scale=0.0)
    obs, info = env.reset(seed=0)
    x = env.positions
    assert np.allclose(x[:, 1], 0.0) and np.all(np.diff(x[:, 0]) < 0)  # node 0 leads
    assert np.allclose(info["centroid"], 0.0) and np.allclose(obs, [0] * 38 + [1, 0, 0, 0])


def test_info_carries_the_reward_terms():
    env = WormEnv()
    env.reset(seed=0)
    _, reward, terminated, truncated, info = env.step(np.ones(19))
    assert not terminated and not truncated
    assert info["reward_forward"] == reward
    assert info["centroid"].shape == (2,) and info["contact_centroid"].shape == (2,)
    assert np.array_equal(info["centroid"], info["contact_centroid"])
    assert {"x_velocity", "x_position"} <= info.keys()


def test_positions_is_a_copy():
    env = WormEnv()
    env.reset(seed=0)
    env.positions[:] = 99.0
    assert np.abs(env.positions).max() < 1.0


def test_observation_holds_joint_angles_and_heading():
    env = WormEnv()
    env.reset(seed=1)
    obs, *_ = env.step(np.full(19, 0.5))
    seg = np.diff(env.positions, axis=0)
    turn = np.arctan2(
        np.cross(np.c_[seg[:-1], 0 * seg[:-1, :1]], np.c_[seg[1:], 0 * seg[1:, :1]])[:, 2],
        (seg[:-1] * seg[1:]).sum(axis=1),
    )
    assert np.allclose(obs[:19], turn, atol=1e-6)
    assert np.hypot(obs[38], obs[39]) == pytest.approx(1.0, abs=1e-6)


def test_out_of_range_actions_are_clipped():
    a, b = WormEnv(), WormEnv()
    a.reset(seed=0)
    b.reset(seed=0)
    a.step(np.full(19, 5.0))
    b.step(np.full(19, 1.0))
    assert np.array_equal(a.positions, b.positions)


def test_render_returns_an_rgb_array():
    env = gym.make("crawl_env/Worm-v0", render_mode="rgb_array")
    env.reset(seed=0)
    env.step(env.action_space.sample())
    img = env.render()
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 3


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"n_segments": 1}, "n_segments"),
        ({"n_segments": 2.5}, "n_segments"),
        ({"stretch_stiffness": 0.0}, "stretch_stiffness"),
        ({"bend_stiffness": -1.0}, "bend_stiffness"),
        ({"mu_t": 0.0}, "mu_t"),
        ({"mu_n": float("nan")}, "mu_n"),
        ({"dt": 0.0}, "dt"),
        ({"friction": "ice"}, "friction"),
        ({"max_moment": 0.0}, "max_moment"),
        ({"action_mode": "torques"}, "action_mode"),
        ({"reset_noise_scale": -1.0}, "reset_noise_scale"),
        ({"wave_time_constant": -0.1}, "wave_time_constant"),
        ({"wave_time_constant": float("nan")}, "wave_time_constant"),
        ({"n_substeps": 0}, "n_substeps"),
        ({"render_mode": "human"}, "render_mode"),
    ],
)
def test_bad_parameters_raise_value_error_naming_them(kwargs, name):
    with pytest.raises(ValueError, match=name):
        WormEnv(**kwargs)


@pytest.mark.parametrize(
    "action", [np.full(19, np.nan), np.full(19, np.inf), np.zeros(18), np.zeros((19, 1))]
)
def test_bad_actions_raise_value_error(action):
    env = WormEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(action)


@pytest.mark.parametrize(
    "kwargs",
    [
        {},
        {"n_segments": 2},
        {"n_segments": 40, "friction": "agar"},
        {"n_segments": 50, "bend_stiffness": 0.1},
        {"stretch_stiffness": 1e5, "bend_stiffness": 10.0, "dt": 0.2},
        {"bend_stiffness": 0.2, "friction": "water"},
        {"action_mode": "wave", "max_moment": 3.0},
    ],
)
def test_thousands_of_random_and_extreme_actions_keep_the_state_finite(kwargs):
    env = WormEnv(**kwargs)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    n = env.action_space.shape[0]
    for k in range(1500):
        kind = (k // 100) % 3
        a = rng.uniform(-1, 1, n) if kind == 0 else np.sign(rng.uniform(-1, 1, n)) * 10**kind
        obs, reward, *_ = env.step(a)
        assert np.isfinite(obs).all() and np.isfinite(reward)
    assert np.isfinite(env.positions).all()


# -- solver failures end the episode instead of raising --------------------------------------


def test_a_failed_step_truncates_the_episode_and_keeps_the_state():
    """Moments 100x the bending stiffness crumple the worm beyond the solver's cap."""
    env = gym.make("crawl_env/Worm-v0", max_moment=100.0)
    obs, _ = env.reset(seed=0)
    start = env.unwrapped.positions
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert truncated and not terminated
    assert info["solver_failed"]
    assert reward == 0.0 and info["x_velocity"] == 0.0
    assert np.array_equal(env.unwrapped.positions, start)
    assert np.isfinite(obs).all() and env.observation_space.contains(obs)


def test_a_successful_step_reports_no_failure():
    env = gym.make("crawl_env/Worm-v0")
    env.reset(seed=0)
    *_, truncated, info = env.step(env.action_space.sample())
    assert not truncated and not info["solver_failed"]


# -- a worm that lifts -----------------------------------------------------------------------


def test_worm_lift_is_worm_v0_that_lifts():
    plain, lifting = gym.make("crawl_env/Worm-v0"), gym.make("crawl_env/WormLift-v0")
    same = gym.make("crawl_env/Worm-v0", friction_control=True)
    assert lifting.unwrapped.body.friction_control and not plain.unwrapped.body.friction_control
    assert lifting.action_space == same.action_space != plain.action_space
    assert lifting.observation_space == same.observation_space
    actions = np.random.default_rng(0).uniform(-1, 1, (20, *same.action_space.shape))
    for env in (lifting, same):
        env.reset(seed=3)
    for action in actions.astype(np.float32):
        assert np.array_equal(lifting.step(action)[0], same.step(action)[0])


def test_the_inchworm_crawls_under_isotropic_friction_as_a_converged_solve_ivp_does():
    """The open-loop inchworm (``crawl_agents.gaits.worm_inchworm_action``: 3 of 11 nodes grip, one
    step bending into an S, one straightening) moves the worm head first on an isotropic
    substrate, more than 1 L in 1 s; its displacement is within 0.5% of a BDF solution of
    the same ODE, ``m_i D_i v_i = G_i``, with the moments and multipliers the env held each
    step (0.03% measured)."""
    env = gym.make(
        "crawl_env/WormLift-v0", friction="isotropic", n_segments=10, reset_noise_scale=0.0
    )
    env.reset(seed=0)
    params, unwrapped = env.unwrapped.params, env.unwrapped
    reference = unwrapped.positions.ravel()
    for k in range(20):
        action = worm_inchworm_action(k, params.n_segments, 1.0, 3, 1, 1)
        env.step(action)
        moments = np.zeros(params.n_nodes)
        moments[1:-1] = unwrapped.max_moment * action[: params.n_segments - 1]
        rhs = _velocity(params, moments, unwrapped.body.friction[0].copy())
        sol = solve_ivp(rhs, (0.0, params.dt), reference, method="BDF", rtol=1e-7, atol=1e-10)
        reference = sol.y[:, -1]
    reference = reference.reshape(params.n_nodes, 2)[:, 0].mean() / params.length
    assert reference > 1.0
    assert abs(unwrapped.centroid[0] / params.length - reference) < 0.005 * reference
