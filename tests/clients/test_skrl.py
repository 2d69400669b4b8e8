"""skrl's ``wrap_env`` takes the native vector env as a Gymnasium vector env
(``wrapper="gymnasium"``: its automatic choice reads only the class's direct bases) and
steps it as one: a batch of observations and rewards, autoresetting."""

from __future__ import annotations

import gymnasium as gym
import pytest

pytest.importorskip("skrl")
import torch  # noqa: E402
from skrl.envs.wrappers.torch import wrap_env  # noqa: E402


def test_skrl_wraps_the_native_vector_env_as_a_vectorized_gymnasium_env():
    env = wrap_env(gym.make_vec("crawl_env/Worm-v0", num_envs=4, max_episode_steps=5),
                   wrapper="gymnasium", verbose=False)  # fmt: skip
    assert env.num_envs == 4
    obs, _ = env.reset()
    assert obs.shape == (4, env.observation_space.shape[0])
    truncations = 0
    for _ in range(10):
        actions = torch.zeros(4, env.action_space.shape[0])
        obs, reward, terminated, truncated, _ = env.step(actions)
        assert obs.shape == (4, env.observation_space.shape[0]) and reward.shape == (4, 1)
        truncations += int(truncated.sum())
    assert truncations == 8
