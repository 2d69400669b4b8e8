"""The loop of CleanRL's ``ppo_continuous_action.py``: ``SyncVectorEnv`` over single envs
with the wrappers CleanRL stacks, a Gaussian policy in torch, a few hundred steps and a
policy-gradient update. Under isotropic friction the episode returns that
``RecordEpisodeStatistics`` reports (before the reward normalisation) are zero to round-off:
the physics holds through the whole stack."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import torch

ENV_ID = "crawl_env:crawl_env/Worm-v0"  # as a CleanRL script names it: --env-id
NUM_ENVS, STEPS, GAMMA = 4, 82, 0.99  # two episodes of 40 steps, and a reset step


def make_env(env_id: str, **kwargs):
    """CleanRL's ``make_env`` (``ppo_continuous_action.py``) on Gymnasium 1.x."""

    def thunk():
        env = gym.make(env_id, max_episode_steps=40, **kwargs)
        env = gym.wrappers.FlattenObservation(env)
        env = gym.wrappers.RecordEpisodeStatistics(env)
        env = gym.wrappers.ClipAction(env)
        env = gym.wrappers.NormalizeObservation(env)
        env = gym.wrappers.TransformObservation(env, lambda obs: np.clip(obs, -10, 10), None)
        env = gym.wrappers.NormalizeReward(env, gamma=GAMMA)
        return gym.wrappers.TransformReward(env, lambda reward: np.clip(reward, -10, 10))

    return thunk


def test_cleanrl_loop_trains_and_the_centroid_stays_under_isotropic_friction():
    envs = gym.vector.SyncVectorEnv([make_env(ENV_ID, friction="isotropic")] * NUM_ENVS)
    n_obs, n_act = envs.single_observation_space.shape[0], envs.single_action_space.shape[0]
    torch.manual_seed(0)
    actor = torch.nn.Sequential(torch.nn.Linear(n_obs, 32), torch.nn.Tanh(),
                                torch.nn.Linear(32, n_act))  # fmt: skip
    log_std = torch.zeros(n_act, requires_grad=True)
    optimizer = torch.optim.Adam([*actor.parameters(), log_std], lr=3e-4)
    obs, _ = envs.reset(seed=1)
    log_probs, rewards, returns = [], [], []
    for _ in range(STEPS):
        dist = torch.distributions.Normal(actor(torch.as_tensor(obs)), log_std.exp())
        action = dist.sample()
        log_probs.append(dist.log_prob(action).sum(-1))
        obs, reward, terminated, truncated, info = envs.step(action.numpy())
        rewards.append(torch.as_tensor(reward, dtype=torch.float32))
        if "episode" in info:
            returns += list(info["episode"]["r"][info["_episode"]])
    loss = -(torch.stack(log_probs) * torch.stack(rewards)).mean()
    optimizer.zero_grad()
    loss.backward()
    optimizer.step()
    assert all(torch.isfinite(p).all() for p in actor.parameters())
    assert len(returns) == 2 * NUM_ENVS
    assert np.abs(returns).max() < 1e-12
