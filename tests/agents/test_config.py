"""Experiment configs load strictly from YAML and name the key that is wrong."""

from __future__ import annotations

import dataclasses

import pytest

from crawl_agents.config import ExperimentConfig, config_from_dict, load_config, save_config


def write(tmp_path, text: str):
    path = tmp_path / "config.yaml"
    path.write_text(text)
    return path


def test_yaml_scientific_string_is_coerced_by_field_type(tmp_path):
    cfg = load_config(write(tmp_path, "total_timesteps: 1e5\nppo:\n  learning_rate: 6e-4\n"))
    assert cfg.ppo.learning_rate == pytest.approx(6e-4)
    assert isinstance(cfg.ppo.learning_rate, float)
    assert cfg.total_timesteps == 100_000 and isinstance(cfg.total_timesteps, int)


def test_unknown_key_is_an_error_naming_it(tmp_path):
    with pytest.raises(ValueError, match="'n_env'"):
        load_config(write(tmp_path, "n_env: 4\n"))


def test_unknown_nested_key_is_an_error_naming_it():
    with pytest.raises(ValueError, match=r"'ppo\.lr'"):
        config_from_dict({"ppo": {"lr": 1e-3}})


@pytest.mark.parametrize(
    "data, key",
    [
        ({"n_envs": "four"}, "n_envs"),
        ({"n_envs": 2.5}, "n_envs"),
        ({"normalize_obs": "yes"}, "normalize_obs"),
        ({"env_kwargs": [1, 2]}, "env_kwargs"),
        ({"ppo": {"net_arch": 64}}, "ppo.net_arch"),
        ({"ppo": {"gamma": True}}, "ppo.gamma"),
    ],
)
def test_wrong_type_is_an_error_naming_the_key(data, key):
    with pytest.raises(TypeError, match=key.replace(".", r"\.")):
        config_from_dict(data)


def test_unregistered_env_id_is_an_error_naming_it():
    with pytest.raises(ValueError, match="crawl_env/Nope-v0"):
        config_from_dict({"env_id": "crawl_env/Nope-v0"})


def test_missing_keys_take_the_defaults(tmp_path):
    assert load_config(write(tmp_path, "")) == ExperimentConfig()


def test_saved_config_loads_back_equal(tmp_path):
    cfg = dataclasses.replace(ExperimentConfig(), env_kwargs={"friction": "agar"}, seed=3)
    save_config(cfg, tmp_path / "resolved.yaml")
    assert load_config(tmp_path / "resolved.yaml") == cfg


@pytest.mark.parametrize("name", ["worm_ppo.yaml", "worm_wave_ppo.yaml", "worm_washboard_ppo.yaml",
                                  "worm_terrain_ppo.yaml"])  # fmt: skip
def test_shipped_configs_load(name):
    from pathlib import Path

    load_config(Path(__file__).parents[2] / "configs" / name)
