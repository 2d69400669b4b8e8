"""Stable-Baselines3 on crawl_env's native vector envs.

:class:`SB3VecEnv` presents a Gymnasium ``VectorEnv`` with ``SAME_STEP`` autoreset (such as
``gym.make_vec(env_id, num_envs=N)`` of a crawl_env id) as an SB3 ``VecEnv``: ``dones`` are
``terminated | truncated``, a finished env's info carries ``terminal_observation`` and
``TimeLimit.truncated`` and is its last step's info, exactly as ``DummyVecEnv`` reports
single envs. ``VecMonitor`` and ``VecNormalize`` stack on top.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env.base_vec_env import VecEnv


class SB3VecEnv(VecEnv):
    """An SB3 ``VecEnv`` over a Gymnasium ``VectorEnv`` with ``SAME_STEP`` autoreset."""

    def __init__(self, vector_env: gym.vector.VectorEnv):
        mode = vector_env.metadata.get("autoreset_mode")
        if mode != AutoresetMode.SAME_STEP:
            raise ValueError(
                f"vector_env must autoreset in SAME_STEP mode (the native vector envs' "
                f"default), got {mode!r}"
            )
        self.vector_env = vector_env
        super().__init__(
            vector_env.num_envs,
            vector_env.single_observation_space,
            vector_env.single_action_space,
        )
        self._actions: np.ndarray | None = None

    def reset(self):
        seeds = self._seeds if any(s is not None for s in self._seeds) else None
        obs, info = self.vector_env.reset(seed=seeds)
        self.reset_infos = self._split(info)
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self):
        obs, rewards, terminated, truncated, info = self.vector_env.step(self._actions)
        dones = terminated | truncated
        infos = self._split(info)
        if dones.any():
            final = self._split(info["final_info"])
            for i in np.flatnonzero(dones):
                infos[i] = final[i]
                infos[i]["terminal_observation"] = info["final_obs"][i]
                self.reset_infos[i] = self._split(info)[i]
        for i, item in enumerate(infos):
            item["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
        return obs, rewards.astype(np.float32), dones, infos

    def _split(self, info: dict[str, Any]) -> list[dict[str, Any]]:
        """Gymnasium's batched info (arrays with ``_key`` masks) to one dict per env."""
        keys = [k for k in info if not k.startswith("_") and k not in ("final_obs", "final_info")]
        out: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        for key in keys:
            mask = info.get(f"_{key}")
            for i in range(self.num_envs):
                if mask is None or mask[i]:
                    out[i][key] = info[key][i]
        return out

    def close(self) -> None:
        self.vector_env.close()

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        return [getattr(self.vector_env, attr_name)] * len(self._get_indices(indices))

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        setattr(self.vector_env, attr_name, value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs):
        method = getattr(self.vector_env, method_name)
        return [method(*method_args, **method_kwargs)] * len(self._get_indices(indices))

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False] * len(self._get_indices(indices))
