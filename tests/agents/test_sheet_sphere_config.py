"""The shipped sphere config (``configs/sheet_sphere_ppo.yaml``): the sheet on a sphere under
fixed isotropic weights, driven by PPO and compared with the two-band cycle. A smoke run of
one rollout, not a training: the learned result is not produced by the test suite."""

from __future__ import annotations

import json
import math
from pathlib import Path

import yaml

from crawl_agents.config import config_from_dict, load_config
from crawl_agents.families import families_for
from crawl_agents.train import train

CONFIG = Path(__file__).parents[2] / "configs" / "sheet_sphere_ppo.yaml"
# precomputed, so that the run skips the grid search (the format of sheet-two-band's best)
GAIT = {"kind": "sheet-two-band", "period_steps": 12, "phase": -math.pi / 2, "amplitude": 1.0,
        "displacement": 1e-3, "speed": 1e-4}  # fmt: skip


def test_the_sphere_config_is_the_sheet_on_a_sphere_with_fixed_weights_and_no_lifting():
    cfg = load_config(CONFIG)
    assert cfg.env_kwargs["substrate"] == {"surface": {"kind": "sphere", "radius": 1.0}}
    assert cfg.env_kwargs["friction_area"] == "reference"
    assert [family.kind for family in families_for(cfg.env_id, cfg.env_kwargs)] == [
        "sheet-two-band"
    ]


def test_one_rollout_of_the_sphere_config_trains_evaluates_and_meets_the_two_band_cycle(
    tmp_path,
):
    settings = yaml.safe_load(CONFIG.read_text())
    cfg = config_from_dict({**settings, "total_timesteps": 2048})  # one rollout of 8 x 256
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    (run_dir / "baseline.json").write_text(json.dumps(GAIT))
    metrics = train(cfg, run_dir, progress="none")
    assert metrics["timesteps"] == 2048 and metrics["solver_failures"] == 0
    assert metrics["best_gait"]["kind"] == "sheet-two-band"
    assert math.isfinite(metrics["mean_speed"])
    assert metrics["best_gait_speed"] > 0  # the front band first: forward (measured 9.8e-5 L/t)
