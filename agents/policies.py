"""Policies and normalisation statistics read from run files without running code in them.

A run's files come from wherever the user got them, so evaluating one executes nothing it
holds:

* the policy is rebuilt from the run's ``config.yaml`` (``PPOConfig.policy_kwargs``) on the
  spaces of its env, and only its weights are read from the model's zip:
  ``policy.pth``, by ``torch.load(..., weights_only=True)``, which builds tensors and
  refuses any other object; the zip's ``data`` (SB3's saved attributes, some of them
  cloudpickled) is read as plain JSON, never unpickled (``model_data``);
* the VecNormalize statistics are plain arrays, ``vecnormalize.npz``, read with
  ``allow_pickle=False`` (``save_statistics``, ``load_statistics``).

Runs written before statistics were arrays have a ``vecnormalize.pkl`` instead, a pickle,
which can run any code when loaded: it is read only when the user says they trust it
(``crawl eval --trust-pickles``). Resuming training still loads SB3's zip whole
(``PPO.load``, which unpickles its ``data``): ``crawl train --resume`` trusts the run.
"""

from __future__ import annotations

import io
import json
import zipfile
from pathlib import Path

import numpy as np

from crawl_agents.errors import UserError, one_line

WEIGHTS = "policy.pth"  # the policy's state dict inside SB3's zip
STATISTICS_FIELDS = (
    *("obs_mean", "obs_var", "obs_count", "ret_mean", "ret_var", "ret_count"),
    *("clip_obs", "clip_reward", "gamma", "epsilon", "norm_obs", "norm_reward"),
)


class UnreadableFile(UserError):
    """A run file that is truncated or corrupted: ``path``, ``reason`` (one line)."""

    def __init__(self, path: Path, reason: str, what_to_do: str):
        self.path, self.reason = Path(path), reason
        super().__init__(
            f"{path} cannot be read ({reason}): it is truncated or corrupted; {what_to_do}"
        )


def model_data(path: Path, what_to_do: str) -> dict:
    """The saved attributes of an SB3 model file as plain JSON: ``crawl_env_id`` as saved,
    and for each cloudpickled attribute (the spaces) its readable fields (``_shape``,
    ``dtype``), never the pickle. A file that is not a zip and not named ``.zip`` is not a
    model (``UserError``); a ``.zip`` that cannot be read is ``UnreadableFile``."""
    path = Path(path)
    if not zipfile.is_zipfile(path):
        if path.suffix != ".zip":
            raise UserError(
                f"{path} is not a model file (a model is the .zip crawl train writes, such as "
                f"model.zip); pass a run dir or a model .zip"
            )
        raise UnreadableFile(path, "not a zip file", what_to_do)
    try:
        with zipfile.ZipFile(path) as archive:
            names = set(archive.namelist())
            if not {"data", WEIGHTS} <= names:
                raise UserError(f"{path} is a zip but not a model file (it has no data and "
                                f"{WEIGHTS}, as the model.zip crawl train writes has)")  # fmt: skip
            data = json.loads(archive.read("data").decode())
    except UserError:
        raise
    except Exception as error:  # a torn zip, bad JSON: unreadable
        raise UnreadableFile(path, one_line(error), what_to_do) from error
    if not isinstance(data, dict):
        raise UnreadableFile(path, "its data is not a mapping", what_to_do)
    return data


def space_text(shape, dtype) -> str:
    """A space in a few words: ``shape (12,), float32``."""
    return f"shape {tuple(shape)}, {dtype}"


def saved_space(data: dict, name: str) -> str | None:
    """The text of a space saved in ``data`` (its shape and dtype), None if not saved."""
    entry = data.get(name)
    if not isinstance(entry, dict) or "_shape" not in entry:
        return None
    return space_text(entry["_shape"], entry.get("dtype"))


def check_model_matches(path: Path, data: dict, env_id: str, env, where: str) -> None:
    """Refuse a model trained on another env id, or whose spaces (shape, dtype) differ from
    ``env``'s, in one line."""
    trained_on = data.get("crawl_env_id")
    if trained_on is not None and trained_on != env_id:
        raise UserError(
            f"{path} is a policy for {trained_on}, but {where} is {env_id}: "
            f"use it with a run of {trained_on}"
        )
    for name in ("observation_space", "action_space"):
        space = getattr(env, name)
        expected = space_text(space.shape, space.dtype)
        saved = saved_space(data, name)
        if saved != expected:
            raise UserError(
                f"{path}: the policy's {name.replace('_', ' ')} ({saved or 'not saved'}) does "
                f"not match {env_id} as {where} configures it ({expected})"
            )


def load_policy(path: Path, cfg, env, what_to_do: str):
    """The PPO policy of ``cfg`` (an ``ExperimentConfig``) on ``env``'s spaces with the
    weights of the model file ``path`` (``torch.load(weights_only=True)``): the policy
    ``crawl eval`` runs, with ``predict`` as ``PPO.predict``."""
    import torch
    from stable_baselines3.common.policies import ActorCriticPolicy

    policy = ActorCriticPolicy(env.observation_space, env.action_space, lambda _: 0.0,
                               use_sde=cfg.ppo.use_sde, **cfg.ppo.policy_kwargs())  # fmt: skip
    try:
        with zipfile.ZipFile(path) as archive:
            weights = archive.read(WEIGHTS)
        state = torch.load(io.BytesIO(weights), map_location="cpu", weights_only=True)
    except Exception as error:
        raise UnreadableFile(path, one_line(error), what_to_do) from error
    try:
        policy.load_state_dict(state)
    except (RuntimeError, KeyError, TypeError) as error:
        raise UserError(
            f"{path}: its weights do not fit the policy of its run's config.yaml (ppo.net_arch "
            f"{cfg.ppo.net_arch}): {one_line(error)[:200]}"
        ) from error
    policy.set_training_mode(False)
    return policy


def save_statistics(venv, stream) -> None:
    """A VecNormalize's statistics and settings as plain arrays (``.npz``) to ``stream``."""
    obs, ret = venv.obs_rms, venv.ret_rms
    np.savez(stream, obs_mean=obs.mean, obs_var=obs.var, obs_count=obs.count,
             ret_mean=ret.mean, ret_var=ret.var, ret_count=ret.count, clip_obs=venv.clip_obs,
             clip_reward=venv.clip_reward, gamma=venv.gamma, epsilon=venv.epsilon,
             norm_obs=venv.norm_obs, norm_reward=venv.norm_reward)  # fmt: skip


def load_statistics(path: Path, venv, training: bool, what_to_do: str):
    """A VecNormalize over ``venv`` with the statistics of ``path`` (``save_statistics``),
    read with ``allow_pickle=False``; ``training``: whether they go on updating."""
    from stable_baselines3.common.vec_env import VecNormalize

    try:
        with np.load(path, allow_pickle=False) as saved:
            values = {name: saved[name] for name in STATISTICS_FIELDS}
        normalizer = VecNormalize(
            venv, training=training, norm_obs=bool(values["norm_obs"]),
            norm_reward=bool(values["norm_reward"]), clip_obs=float(values["clip_obs"]),
            clip_reward=float(values["clip_reward"]), gamma=float(values["gamma"]),
            epsilon=float(values["epsilon"]),
        )  # fmt: skip
        for prefix, stats in (("obs", normalizer.obs_rms), ("ret", normalizer.ret_rms)):
            mean = values[f"{prefix}_mean"]
            if mean.shape != stats.mean.shape:
                raise ValueError(f"{prefix}_mean has shape {mean.shape}, not {stats.mean.shape}")
            stats.mean, stats.var = mean.astype(np.float64), values[f"{prefix}_var"].astype(float)
            stats.count = float(values[f"{prefix}_count"])
    except Exception as error:
        raise UnreadableFile(path, one_line(error), what_to_do) from error
    return normalizer
