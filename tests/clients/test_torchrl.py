"""TorchRL reads every id: ``GymEnv`` builds its specs and ``check_env_specs`` finds a
rollout that keeps to them; the native vector env, in its default ``SAME_STEP`` mode (the
one TorchRL's ``GymWrapper`` accepts), rolls out across its autoresets."""

from __future__ import annotations

import gymnasium as gym
import pytest

import crawl_env

pytest.importorskip("torchrl")
from torchrl.envs import GymEnv, GymWrapper  # noqa: E402
from torchrl.envs.utils import check_env_specs  # noqa: E402


@pytest.mark.parametrize("env_id", crawl_env.ENV_IDS)
def test_torchrl_gym_env_keeps_to_its_specs(env_id):
    check_env_specs(GymEnv(env_id), seed=0)


def test_torchrl_rolls_out_the_native_vector_env_across_autoresets():
    env = GymWrapper(gym.make_vec("crawl_env/Worm-v0", num_envs=4, max_episode_steps=7))
    check_env_specs(env, seed=0)
    rollout = env.rollout(20, break_when_any_done=False)
    assert tuple(rollout.batch_size) == (4, 20)
    assert rollout["next", "truncated"].sum().item() == 4 * 2  # steps 7 and 14
