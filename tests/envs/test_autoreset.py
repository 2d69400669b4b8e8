"""The native vector envs autoreset as ``SyncVectorEnv`` does in the same mode: ``SAME_STEP``
(the default), ``NEXT_STEP`` (``SyncVectorEnv``'s default, which Gymnasium's vector
observation wrappers require) and ``DISABLED``."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.error import ResetNeeded
from gymnasium.vector import AutoresetMode
from gymnasium.wrappers import vector as vector_wrappers

import crawl_env

VECTOR_IDS = [i for i in crawl_env.ENV_IDS if gym.spec(i).vector_entry_point]
KWARGS = {"reset_noise_scale": 0.003, "max_episode_steps": 5}
NUM_ENVS = 3
INFO_KEYS = ("centroid", "solver_failed", "heading")


def actions_for(space: gym.spaces.Box, steps: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.uniform(-1.2, 1.2, (steps, *space.shape)).astype(np.float32)


def native_and_sync(env_id: str, mode: AutoresetMode, kwargs: dict = KWARGS):
    native = gym.make_vec(env_id, num_envs=NUM_ENVS, autoreset_mode=mode, **kwargs)
    sync = gym.vector.SyncVectorEnv(
        [lambda: gym.make(env_id, **kwargs)] * NUM_ENVS, autoreset_mode=mode
    )
    return native, sync


def assert_same(native_step, sync_step) -> None:
    """The same observations, rewards, episode ends and info (to round-off: a batch against
    single envs), and the same final observations where ``SAME_STEP`` gives them."""
    obs_n, rew_n, term_n, trunc_n, info_n = native_step
    obs_s, rew_s, term_s, trunc_s, info_s = sync_step
    assert np.allclose(obs_n, obs_s, rtol=0, atol=1e-12)
    assert np.allclose(rew_n, rew_s, rtol=0, atol=1e-15)
    assert np.array_equal(term_n, term_s) and np.array_equal(trunc_n, trunc_s)
    assert ("final_obs" in info_n) == ("final_obs" in info_s)
    for key in INFO_KEYS:
        if key in info_s:
            same = np.asarray(info_n[key], float), np.asarray(info_s[key], float)
            assert np.allclose(*same, rtol=0, atol=1e-15), key
    if "final_obs" in info_s:
        assert np.array_equal(info_n["_final_obs"], info_s["_final_obs"])
        for i in np.flatnonzero(info_s["_final_obs"]):
            assert np.allclose(info_n["final_obs"][i], info_s["final_obs"][i], atol=1e-12)


def test_the_default_is_same_step():
    env = gym.make_vec("crawl_env/Worm-v0", num_envs=2)
    assert env.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP


@pytest.mark.parametrize("mode", [AutoresetMode.SAME_STEP, AutoresetMode.NEXT_STEP])
@pytest.mark.parametrize("env_id", VECTOR_IDS)
def test_native_vector_env_autoresets_as_sync_vector_env(env_id, mode):
    native, sync = native_and_sync(env_id, mode)
    assert native.metadata["autoreset_mode"] == mode
    assert np.array_equal(native.reset(seed=11)[0], sync.reset(seed=11)[0])
    ends = 0
    for a in actions_for(native.action_space, 13):
        step = native.step(a)
        assert_same(step, sync.step(a))
        ends += int(step[3].sum())
    assert ends == 2 * NUM_ENVS  # every env at steps 5 and 10 (NEXT_STEP: and 11 resets)


def test_next_step_resets_a_finished_env_on_the_following_step():
    env = gym.make_vec("crawl_env/Worm-v0", num_envs=2, autoreset_mode="NextStep", **KWARGS)
    first, _ = env.reset(seed=[1, 2])
    moves = actions_for(env.action_space, 6)
    for a in moves[:5]:
        _, _, _, truncated, info = env.step(a)
    assert truncated.all() and "final_obs" not in info
    obs, reward, terminated, truncated, _ = env.step(moves[5])  # its actions are ignored
    assert np.array_equal(reward, [0.0, 0.0]) and not (terminated | truncated).any()
    assert not np.array_equal(obs, first)  # a new episode: new reset noise
    assert np.all(env.step(moves[0])[1] != 0.0)  # and it steps again


def test_disabled_waits_for_the_user_to_reset_a_finished_env():
    env = gym.make_vec("crawl_env/Worm-v0", num_envs=2, autoreset_mode="Disabled", **KWARGS)
    env.reset(seed=0)
    moves = actions_for(env.action_space, 6)
    for a in moves[:5]:
        env.step(a)
    with pytest.raises(ResetNeeded, match=r"reset_mask"):
        env.step(moves[5])
    env.reset(options={"reset_mask": np.array([True, True])})
    assert not env.step(moves[5])[3].any()


def test_an_unknown_autoreset_mode_is_a_value_error():
    with pytest.raises(ValueError, match="autoreset_mode must be one of"):
        gym.make_vec("crawl_env/Worm-v0", num_envs=2, autoreset_mode="sometimes")


OBSERVATION_WRAPPERS = {
    "NormalizeObservation": vector_wrappers.NormalizeObservation,
    "TransformObservation": lambda env: vector_wrappers.TransformObservation(
        env, lambda obs: 2.0 * obs
    ),
    "DtypeObservation": lambda env: vector_wrappers.DtypeObservation(env, np.float64),
    "FlattenObservation": vector_wrappers.FlattenObservation,
}


# Gymnasium's Box warns on a float32 bound it casts to float64 for the comparison with the
# new dtype's range (as for Pendulum-v1's), when DtypeObservation builds its space
@pytest.mark.filterwarnings("ignore:overflow encountered in cast:RuntimeWarning")
@pytest.mark.parametrize("wrapper", OBSERVATION_WRAPPERS)
@pytest.mark.parametrize("env_id", ["crawl_env/Worm-v0", "crawl_env/Sheet-v0"])
def test_gymnasium_vector_observation_wrappers_work_in_next_step_mode(env_id, wrapper):
    wrap = OBSERVATION_WRAPPERS[wrapper]
    native, sync = native_and_sync(env_id, AutoresetMode.NEXT_STEP)
    native, sync = wrap(native), wrap(sync)
    assert np.allclose(native.reset(seed=3)[0], sync.reset(seed=3)[0], atol=1e-12)
    for a in actions_for(native.action_space, 8):
        assert_same(native.step(a), sync.step(a))
