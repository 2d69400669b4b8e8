"""Train PPO (Stable-Baselines3) on a crawl_env id from an experiment config.

A run dir holds:

=====================  =====================================================================
config.yaml            the resolved config (every field, after command-line overrides)
model.zip              final policy; ``vecnormalize.pkl`` its observation/reward statistics
checkpoint/            latest model.zip + vecnormalize.pkl + progress.json (timesteps,
                       wall-clock so far): what ``--resume`` starts from
eval_history.csv       periodic deterministic evaluation (timesteps, speeds in L/s)
baseline.json          best open-loop travelling wave for this env config (agents.baseline)
metrics.json           final evaluation, wall-clock, timesteps, seed
tb/                    TensorBoard logs (when tensorboard is installed)
=====================  =====================================================================
"""

from __future__ import annotations

import csv
import dataclasses
import functools
import importlib.util
import json
import time
from pathlib import Path

import gymnasium as gym
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import (
    DummyVecEnv,
    SubprocVecEnv,
    VecEnv,
    VecMonitor,
    VecNormalize,
)

from agents import baseline
from agents.config import ExperimentConfig, load_config, save_config
from agents.evaluate import evaluate_policy
from agents.vec_env import SB3VecEnv

EVAL_FIELDS = (
    "timesteps",
    "wall_clock",
    "mean_displacement",
    "std_displacement",
    "mean_speed",
    "std_speed",
)


def make_env(env_id: str, env_kwargs: dict) -> gym.Env:
    """``gym.make`` by reference from this module, so subprocesses register crawl_env ids."""
    return gym.make(env_id, **env_kwargs)


def make_vec_env(cfg: ExperimentConfig) -> VecEnv:
    """``cfg.n_envs`` envs of ``env_id`` with ``env_kwargs``, monitored and seeded.

    The one place envs are built for training: by default the native batched vector env
    (one array computation steps every env), else SB3's Dummy/SubprocVecEnv of single envs.
    Both give the same trajectories for the same seed (``tests/envs/test_vector.py``).
    """
    if cfg.vectorization == "native":
        vector_env = gym.make_vec(
            cfg.env_id,
            num_envs=cfg.n_envs,
            vectorization_mode="vector_entry_point",
            **cfg.env_kwargs,
        )
        venv = VecMonitor(SB3VecEnv(vector_env))
    else:
        make_env_fn = functools.partial(make_env, cfg.env_id, cfg.env_kwargs)
        vec_cls = SubprocVecEnv if cfg.vectorization == "subprocess" else DummyVecEnv
        venv = VecMonitor(vec_cls([make_env_fn] * cfg.n_envs))
    venv.seed(cfg.seed)
    return venv


def save_checkpoint(model: PPO, directory: Path, wall_clock: float) -> None:
    """Write ``model.zip``, ``vecnormalize.pkl`` (if normalising) and ``progress.json``
    (timesteps, wall-clock seconds so far) into ``directory``."""
    directory.mkdir(parents=True, exist_ok=True)
    model.save(directory / "model.zip")
    progress = {"timesteps": model.num_timesteps, "wall_clock_seconds": round(wall_clock, 2)}
    (directory / "progress.json").write_text(json.dumps(progress))
    venv = model.get_env()
    if isinstance(venv, VecNormalize):
        venv.save(str(directory / "vecnormalize.pkl"))


class EvalCheckpointCallback(BaseCallback):
    """Every ``eval_freq`` steps evaluate and append a row to ``eval_history.csv``; every
    ``checkpoint_freq`` steps save ``checkpoint/``. Both count total (all-env) timesteps."""

    def __init__(self, cfg: ExperimentConfig, run_dir: Path, wall_clock_offset: float):
        super().__init__()
        self.cfg = cfg
        self.run_dir = run_dir
        self.wall_clock_offset = wall_clock_offset
        self.started = time.time()
        self.next_eval = self.next_checkpoint = 0

    def _on_training_start(self) -> None:
        self.next_eval = self._next_multiple(self.cfg.eval_freq)
        self.next_checkpoint = self._next_multiple(self.cfg.checkpoint_freq)

    def _next_multiple(self, freq: int) -> float:
        return (self.num_timesteps // freq + 1) * freq if freq > 0 else float("inf")

    def wall_clock(self) -> float:
        return self.wall_clock_offset + time.time() - self.started

    def _on_step(self) -> bool:
        if self.num_timesteps >= self.next_eval:
            self.next_eval = self._next_multiple(self.cfg.eval_freq)
            summary = record_evaluation(self.model, self.cfg, self.run_dir, self.wall_clock())
            self.logger.record("eval/mean_speed", summary["mean_speed"])
            self.logger.record("eval/mean_displacement", summary["mean_displacement"])
        if self.num_timesteps >= self.next_checkpoint:
            self.next_checkpoint = self._next_multiple(self.cfg.checkpoint_freq)
            save_checkpoint(self.model, self.run_dir / "checkpoint", self.wall_clock())
        return True


def record_evaluation(model: PPO, cfg: ExperimentConfig, run_dir: Path, wall_clock: float) -> dict:
    """Evaluate deterministically and append a row to ``run_dir/eval_history.csv``."""
    venv = model.get_env()
    obs_normalizer = venv if isinstance(venv, VecNormalize) else None
    summary = evaluate_policy(model, obs_normalizer, cfg, cfg.eval_episodes, cfg.seed + 10_000)[
        "summary"
    ]
    row = {
        "timesteps": model.num_timesteps,
        "wall_clock": round(wall_clock, 2),
        **{name: summary[name] for name in EVAL_FIELDS[2:]},
    }
    path = run_dir / "eval_history.csv"
    new_file = not path.exists()
    with open(path, "a", newline="") as stream:
        writer = csv.DictWriter(stream, fieldnames=EVAL_FIELDS)
        if new_file:
            writer.writeheader()
        writer.writerow(row)
    return summary


def build_model(cfg: ExperimentConfig, run_dir: Path) -> PPO:
    """A fresh PPO on ``make_vec_env(cfg)``, wrapped in VecNormalize when configured."""
    venv = make_vec_env(cfg)
    if cfg.normalize_obs or cfg.normalize_reward:
        venv = VecNormalize(
            venv, norm_obs=cfg.normalize_obs, norm_reward=cfg.normalize_reward, gamma=cfg.ppo.gamma
        )
    hyper = dataclasses.asdict(cfg.ppo)
    policy_kwargs = {
        "net_arch": {"pi": hyper.pop("net_arch"), "vf": list(cfg.ppo.net_arch)},
        "log_std_init": hyper.pop("log_std_init"),
    }
    return PPO(
        "MlpPolicy",
        venv,
        policy_kwargs=policy_kwargs,
        seed=cfg.seed,
        device="cpu",
        tensorboard_log=tensorboard_dir(run_dir),
        verbose=0,
        **hyper,
    )


def load_checkpoint(cfg: ExperimentConfig, run_dir: Path) -> PPO:
    """PPO and VecNormalize stats from ``run_dir/checkpoint``, on fresh training envs."""
    directory = run_dir / "checkpoint"
    if not (directory / "model.zip").exists():
        raise FileNotFoundError(f"nothing to resume: no {directory / 'model.zip'}")
    venv = make_vec_env(cfg)
    stats = directory / "vecnormalize.pkl"
    if stats.exists():
        venv = VecNormalize.load(str(stats), venv)
    return PPO.load(
        directory / "model.zip", env=venv, device="cpu", tensorboard_log=tensorboard_dir(run_dir)
    )


def tensorboard_dir(run_dir: Path) -> str | None:
    return str(run_dir / "tb") if importlib.util.find_spec("tensorboard") else None


def new_run_dir(cfg: ExperimentConfig, out: Path) -> Path:
    name = cfg.env_id.split("/")[-1]
    run_dir = out / f"{name}-seed{cfg.seed}-{time.strftime('%Y%m%d-%H%M%S')}"
    run_dir.mkdir(parents=True, exist_ok=False)
    return run_dir


def train(
    cfg: ExperimentConfig, run_dir: Path, resume: bool = False, progress_bar: bool = True
) -> dict:
    """Train to ``cfg.total_timesteps`` (continuing a checkpoint if ``resume``); metrics."""
    torch.set_num_threads(1)  # for these small MLPs extra threads cost more than they give
    progress = run_dir / "checkpoint" / "progress.json"
    previous = json.loads(progress.read_text()) if resume and progress.exists() else {}
    model = load_checkpoint(cfg, run_dir) if resume else build_model(cfg, run_dir)
    save_config(cfg, run_dir / "config.yaml")
    callback = EvalCheckpointCallback(cfg, run_dir, previous.get("wall_clock_seconds", 0.0))
    remaining = cfg.total_timesteps - model.num_timesteps
    try:
        if remaining > 0:
            model.learn(
                remaining,
                callback=callback,
                progress_bar=progress_bar,
                reset_num_timesteps=False,
                tb_log_name="ppo",
            )
    except KeyboardInterrupt:
        save_checkpoint(model, run_dir / "checkpoint", callback.wall_clock())
        print(
            f"\ninterrupted at {model.num_timesteps} timesteps; checkpoint saved. Resume "
            f"with: crawl train --resume {run_dir}"
        )
        raise
    for directory in (run_dir, run_dir / "checkpoint"):
        save_checkpoint(model, directory, callback.wall_clock())
    final = record_evaluation(model, cfg, run_dir, callback.wall_clock())
    gait = baseline.load_or_compute_best(run_dir, cfg.env_id, cfg.env_kwargs)
    baseline_speed = baseline.speed_for(cfg.env_id, gait, final["episode_seconds"], cfg.env_kwargs)
    metrics = {
        **{name: final[name] for name in EVAL_FIELDS[2:]},
        "episode_seconds": final["episode_seconds"],
        "timesteps": model.num_timesteps,
        "wall_clock_seconds": round(callback.wall_clock(), 2),
        "seed": cfg.seed,
        "env_id": cfg.env_id,
        "baseline_gait": gait,
        "baseline_speed": baseline_speed,
        "speed_ratio": final["mean_speed"] / baseline_speed,
    }
    (run_dir / "metrics.json").write_text(json.dumps(metrics, indent=2))
    return metrics


def main(args) -> dict:
    """The ``crawl train`` command; ``args`` from ``agents.cli``. Returns metrics + run_dir."""
    if args.resume:
        run_dir = Path(args.resume)
        cfg = load_config(run_dir / "config.yaml")
    elif args.config:
        cfg = load_config(args.config)
        run_dir = None
    else:
        raise SystemExit("crawl train: give a CONFIG file or --resume RUN_DIR")
    overrides = {"total_timesteps": args.timesteps, "seed": args.seed}
    cfg = dataclasses.replace(cfg, **{k: v for k, v in overrides.items() if v is not None})
    if run_dir is None:
        run_dir = new_run_dir(cfg, Path(args.out))
    print(f"run dir: {run_dir}")
    metrics = train(cfg, run_dir, resume=bool(args.resume), progress_bar=not args.no_progress)
    print(json.dumps(metrics, indent=2))
    return {**metrics, "run_dir": str(run_dir)}
