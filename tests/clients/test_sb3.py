"""Stable-Baselines3's other algorithms train on the ids (a few hundred steps each): SAC and
TD3 on a single env, A2C on the native vector env through ``SB3VecEnv``."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3 import A2C, SAC, TD3

from crawl_agents.vec_env import SB3VecEnv

STEPS = 300
SMALL = {"net_arch": [32, 32]}  # copied for each model: SB3 adds its own keys to it


@pytest.mark.parametrize("algorithm", [SAC, TD3], ids=["SAC", "TD3"])
@pytest.mark.parametrize("env_id", ["crawl_env/Worm-v0", "crawl_env/Sheet-v0"])
def test_off_policy_algorithms_train_on_a_single_env(env_id, algorithm):
    env = gym.make(env_id, max_episode_steps=100)
    model = algorithm("MlpPolicy", env, learning_starts=100, batch_size=64, seed=0,
                      policy_kwargs=dict(SMALL), device="cpu")  # fmt: skip
    model.learn(STEPS)
    assert model.num_timesteps == STEPS
    action, _ = model.predict(env.reset(seed=1)[0], deterministic=True)
    assert env.action_space.contains(action)


def test_a2c_trains_on_the_native_vector_env():
    venv = SB3VecEnv(gym.make_vec("crawl_env/WormGoal-v0", num_envs=4, max_episode_steps=50))
    model = A2C("MlpPolicy", venv, n_steps=8, seed=0, policy_kwargs=dict(SMALL), device="cpu")
    model.learn(STEPS)
    assert model.num_timesteps >= STEPS
    assert np.isfinite(model.policy.log_std.detach().numpy()).all()
