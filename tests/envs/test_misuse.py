"""Misuse of every registered id, single and native vector env: one clear error each."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.error import ResetNeeded

import crawl_env


def unwrapped(env_id: str):
    return gym.make(env_id).unwrapped


@pytest.mark.parametrize("env_id", crawl_env.ENV_IDS)
@pytest.mark.parametrize(
    "make_action",
    [
        lambda n: np.ones(n, dtype=bool),
        lambda n: [True] * n,
        lambda n: np.zeros(n, dtype=complex),
        lambda n: ["0.5"] * n,
        lambda n: np.zeros(n, dtype=object),
        lambda n: "up",
    ],
    ids=["bool-array", "bool-list", "complex", "strings", "object-array", "string"],
)
def test_actions_that_are_not_real_numbers_are_value_errors_naming_action(env_id, make_action):
    env = unwrapped(env_id)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="^action must be an array of real numbers, got dtype"):
        env.step(make_action(env.action_space.shape[0]))


@pytest.mark.parametrize("env_id", crawl_env.ENV_IDS)
def test_the_shape_message_uses_the_env_action_shape(env_id):
    env = unwrapped(env_id)
    env.reset(seed=0)
    n = env.action_space.shape[0]
    with pytest.raises(ValueError) as error:
        env.step(np.zeros(n + 1))
    assert str(error.value) == f"action must have shape ({n},), got ({n + 1},)"


@pytest.mark.parametrize("env_id", crawl_env.ENV_IDS)
def test_integer_actions_are_real_numbers(env_id):
    env = unwrapped(env_id)
    env.reset(seed=0)
    obs, *_ = env.step(np.zeros(env.action_space.shape, dtype=np.int64))
    assert np.isfinite(obs).all()


@pytest.mark.parametrize("env_id", crawl_env.ENV_IDS)
def test_stepping_before_reset_is_a_clear_error_in_the_env(env_id):
    env = unwrapped(env_id)
    name = type(env).__name__
    with pytest.raises(ResetNeeded, match=rf"^{name}\.step\(\) before reset\(\): call reset"):
        env.step(env.action_space.sample())


@pytest.mark.parametrize("env_id", crawl_env.ENV_IDS)
def test_stepping_before_reset_is_a_clear_error_in_the_native_vector_env(env_id):
    env = gym.make_vec(env_id, num_envs=3, vectorization_mode="vector_entry_point")
    actions = env.action_space.sample()
    with pytest.raises(ResetNeeded, match=r"step\(\) before reset\(\) of env\(s\) \[0, 1, 2\]"):
        env.step(actions)
    env.reset(seed=0, options={"reset_mask": np.array([True, False, True])})
    with pytest.raises(ResetNeeded, match=r"of env\(s\) \[1\]"):
        env.step(actions)
    env.reset(seed=0)
    env.step(actions)
