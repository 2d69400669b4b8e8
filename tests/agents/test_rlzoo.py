"""configs/rlzoo_ppo.yml: RL Zoo trains the registered ids with it, and it mirrors configs/."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from crawl_agents.config import load_config

ROOT = Path(__file__).resolve().parents[2]
ZOO_FILE = ROOT / "configs" / "rlzoo_ppo.yml"
MIRRORS = {
    "crawl_env/Worm-v0": "worm_ppo.yaml",
    "crawl_env/WormWave-v1": "worm_wave_ppo.yaml",
    "crawl_env/WormLift-v0": "worm_lift_ppo.yaml",
    "crawl_env/Sheet-v0": "sheet_ppo.yaml",
    "crawl_env/WormTurn-v0": "worm_turn_ppo.yaml",
    "crawl_env/WormGoal-v0": "worm_goal_ppo.yaml",
}


def zoo_hyperparameters() -> dict:
    return yaml.safe_load(ZOO_FILE.read_text())


def test_every_zoo_entry_mirrors_its_crawl_config():
    zoo = zoo_hyperparameters()
    assert set(zoo) == set(MIRRORS)
    for env_id, name in MIRRORS.items():
        entry, cfg = zoo[env_id], load_config(ROOT / "configs" / name)
        assert cfg.env_id == env_id and cfg.env_kwargs == {}  # the zoo cannot pass kwargs
        assert entry["n_envs"] == cfg.n_envs
        assert entry["n_timesteps"] == cfg.total_timesteps
        assert entry["normalize"] == (
            f"dict(norm_obs={cfg.normalize_obs}, norm_reward={cfg.normalize_reward})"
        )
        policy_kwargs = eval(entry["policy_kwargs"], {"dict": dict})  # the zoo evals it too
        assert policy_kwargs == {
            "log_std_init": cfg.ppo.log_std_init,
            "net_arch": {"pi": cfg.ppo.net_arch, "vf": cfg.ppo.net_arch},
        }
        for key in (
            "n_steps",
            "batch_size",
            "n_epochs",
            "gamma",
            "gae_lambda",
            "clip_range",
            "ent_coef",
            "learning_rate",
        ):
            assert entry[key] == getattr(cfg.ppo, key), (env_id, key)


def zoo_train(env_id: str, folder: Path, *extra: str, cwd: Path | None = None) -> None:
    """``python -m rl_zoo3.train`` as docs/guide/rlzoo.md shows it, 2048 steps; errors fail."""
    pytest.importorskip("rl_zoo3", reason="RL Zoo is the 'zoo' extra, which CI installs")
    command = [
        sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", env_id,
        "--gym-packages", "crawl_env", "--conf-file", str(ZOO_FILE),
        "-n", "2048", "--seed", "0", "-f", str(folder), "--no-optim-plots", *extra,
    ]  # fmt: skip
    env = {**os.environ, "MPLBACKEND": "Agg"}
    result = subprocess.run(command, capture_output=True, text=True, env=env, timeout=600, cwd=cwd)
    assert result.returncode == 0, result.stderr[-3000:]


@pytest.mark.slow
@pytest.mark.parametrize("env_id", sorted(MIRRORS))
def test_rl_zoo_trains_and_saves_with_the_readme_command(env_id, tmp_path):
    zoo_train(env_id, tmp_path, "--eval-freq", "1024", "--eval-episodes", "1")
    runs = list((tmp_path / "ppo").glob(f"{env_id.replace('/', '-')}_*"))
    assert len(runs) == 1
    assert (runs[0] / f"{env_id.replace('/', '-')}.zip").exists()
    assert (runs[0] / "evaluations.npz").exists()  # the zoo's eval env ran on the same id


@pytest.mark.slow
def test_two_rl_zoo_optuna_processes_share_one_study(tmp_path):
    # the RL Zoo page's multi-process search: each process adds its trials to the shared storage
    optuna = pytest.importorskip("optuna", reason="installed with rl_zoo3")
    storage = f"sqlite:///{tmp_path / 'study.db'}"
    for _ in range(2):
        zoo_train(
            "crawl_env/Worm-v0", tmp_path / "logs", "-optimize", "--n-trials", "1",
            "--n-jobs", "1", "--storage", storage, "--study-name", "worm",
            cwd=tmp_path,
        )  # fmt: skip
    study = optuna.load_study(study_name="worm", storage=storage)
    states = [trial.state for trial in study.trials]
    assert states == [optuna.trial.TrialState.COMPLETE] * 2
