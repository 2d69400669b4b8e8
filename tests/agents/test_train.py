"""PPO training end to end on a tiny budget: save, reload, evaluate, resume."""

from __future__ import annotations

import csv
import json

import pytest

from crawl_agents.cli import main
from crawl_agents.config import config_from_dict
from crawl_agents.evaluate import evaluate_policy
from crawl_agents.runfiles import load_run
from crawl_agents.train import train
from tests.agents.helpers import TINY, new_run


@pytest.fixture
def run_dir(tmp_path):
    return new_run(tmp_path)


def eval_rows(run_dir):
    return list(csv.DictReader(open(run_dir / "eval_history.csv")))


def test_trained_model_saves_reloads_and_evaluates(run_dir):
    metrics = train(config_from_dict(TINY), run_dir, progress="none")
    assert metrics["timesteps"] == 512
    for name in ("config.yaml", "model.zip", "vecnormalize.npz", "metrics.json"):
        assert (run_dir / name).exists(), name
    assert metrics["best_gait_seconds"] == metrics["episode_seconds"] == 50.0
    model, obs_normalizer, cfg, _ = load_run(run_dir)
    summary = evaluate_policy(model, obs_normalizer, cfg, episodes=1, seed=cfg.seed + 10_000)
    assert summary["summary"]["mean_speed"] == pytest.approx(metrics["mean_speed"])
    assert summary["summary"]["episode_steps"] == 1000


def test_resume_continues_the_timestep_count(run_dir):
    first = train(config_from_dict(TINY), run_dir, progress="none")
    main(["train", "--resume", str(run_dir), "--timesteps", "1024", "--no-progress"])
    metrics = json.loads((run_dir / "metrics.json").read_text())
    assert metrics["timesteps"] == 1024
    assert metrics["wall_clock_seconds"] > first["wall_clock_seconds"]
    timesteps = [int(row["timesteps"]) for row in eval_rows(run_dir)]
    assert timesteps == sorted(timesteps) and timesteps[-1] == 1024 and 768 in timesteps


def test_eval_command_verifies_solver_accuracy(run_dir, capsys):
    train(config_from_dict(TINY), run_dir, progress="none")
    main(["eval", str(run_dir / "model.zip"), "--episodes", "1", "--verify", "--json"])
    summary = json.loads(capsys.readouterr().out)
    # a 512-step policy barely moves, so its relative change says little; the baseline gait
    # crawls about 1 L/s, and the refinement must move it by less than 5%
    assert 0.0 <= summary["verify_relative_change"] < float("inf")
    assert summary["verify_best_gait_relative_change"] < 0.05
    assert 0.0 <= summary["verify_closed_loop_relative_change"] < float("inf")
    assert summary["best_gait"] == {"omega": 31.4, "k": 9.2}  # read from the run dir
    assert (run_dir / "eval_track.png").exists()
    assert (run_dir / "eval_actions.png").stat().st_size > 0


def test_a_trained_policy_returns_zero_under_isotropic_friction(run_dir):
    """The theorem for a learned policy: trained under the paper's friction, it moves the
    worm, but under isotropic friction its return is zero to round-off."""
    import dataclasses

    train(config_from_dict(TINY), run_dir, progress="none")
    model, obs_normalizer, cfg, _ = load_run(run_dir)
    iso = dataclasses.replace(cfg, env_kwargs={**cfg.env_kwargs, "friction": "isotropic"})
    paper = evaluate_policy(model, obs_normalizer, cfg, episodes=1, seed=1)["summary"]
    summary = evaluate_policy(model, obs_normalizer, iso, episodes=1, seed=1)["summary"]
    assert abs(paper["mean_displacement"]) > 1e-9  # it moves, if only a little, after 512 steps
    assert abs(summary["mean_displacement"]) < 1e-12


@pytest.mark.parametrize("name", ["worm_washboard_ppo.yaml", "worm_terrain_ppo.yaml"])
def test_the_substrate_configs_train_and_evaluate_on_a_tiny_budget(tmp_path, name):
    """The shipped configs on real ground (a washboard under isotropic friction, the ground
    drawn per episode), with TINY's budget: a smoke test, not a training."""
    from pathlib import Path

    from crawl_agents.config import load_config

    shipped = load_config(Path(__file__).parents[2] / "configs" / name)
    changes = {"env_id": shipped.env_id, "env_kwargs": shipped.env_kwargs}
    run_dir = new_run(tmp_path, **changes)
    metrics = train(config_from_dict({**TINY, **changes}), run_dir, progress="none")
    assert metrics["timesteps"] == 512
    model, obs_normalizer, cfg, _ = load_run(run_dir)
    assert cfg.env_kwargs == shipped.env_kwargs
    summary = evaluate_policy(model, obs_normalizer, cfg, episodes=1, seed=3)["summary"]
    assert summary["episode_steps"] == 1000 and abs(summary["mean_displacement"]) < 10.0
