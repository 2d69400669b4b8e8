"""Evaluating a run executes nothing in its files: the policy is rebuilt from the run's
config and gets only weights from the model's zip, the normalisation statistics are plain
arrays; a run's old pickled statistics load only with --trust-pickles."""

from __future__ import annotations

import base64
import json
import pickle
import zipfile
from pathlib import Path

import pytest
from stable_baselines3.common.vec_env import DummyVecEnv

from crawl_agents import policies
from crawl_agents.cli import main
from crawl_agents.config import config_from_dict, make_env
from tests.agents.helpers import TINY


class Planted:
    """Unpickling this creates the file ``marker``: code that ran."""

    def __init__(self, marker: Path):
        self.marker = str(marker)

    def __reduce__(self):
        return (open, (self.marker, "w"))


def rewrite_zip(path: Path, replace: dict[str, bytes]) -> None:
    """``path`` with the members of ``replace`` swapped for the given bytes."""
    with zipfile.ZipFile(path) as archive:
        members = {name: archive.read(name) for name in archive.namelist()}
    with zipfile.ZipFile(path, "w") as archive:
        for name, data in {**members, **replace}.items():
            archive.writestr(name, data)


def evaluate(run_dir: Path, capsys, *flags: str) -> dict:
    main(["eval", str(run_dir), "--episodes", "1", "--no-optimum", "--json", *flags])
    return json.loads(capsys.readouterr().out)


def test_code_planted_in_the_model_data_does_not_run_and_the_run_evaluates(run_dir, capsys):
    reference = evaluate(run_dir, capsys)
    marker = run_dir.parent / "ran"
    with zipfile.ZipFile(run_dir / "model.zip") as archive:
        data = json.loads(archive.read("data"))
    for name in ("observation_space", "action_space", "lr_schedule"):
        data[name][":serialized:"] = base64.b64encode(pickle.dumps(Planted(marker))).decode()
    rewrite_zip(run_dir / "model.zip", {"data": json.dumps(data).encode()})
    assert evaluate(run_dir, capsys)["mean_speed"] == reference["mean_speed"]
    assert not marker.exists()


def test_planted_weights_are_refused_in_one_line_without_running(run_dir, capsys):
    marker = run_dir.parent / "ran"
    rewrite_zip(run_dir / "model.zip", {"policy.pth": pickle.dumps(Planted(marker), protocol=2)})
    with pytest.raises(SystemExit) as exit_info:
        main(["eval", str(run_dir), "--no-optimum"])
    err = capsys.readouterr().err
    assert exit_info.value.code == 2 and err.count("\n") == 1
    assert err.startswith(f"crawl eval: {run_dir}/model.zip cannot be read (")
    assert not marker.exists()


def legacy_statistics(run_dir: Path) -> Path:
    """The run as written before statistics were arrays: a pickled VecNormalize instead."""
    cfg = config_from_dict(TINY)
    venv = DummyVecEnv([lambda: make_env(cfg.env_id, cfg.env_kwargs)])
    normalizer = policies.load_statistics(run_dir / "vecnormalize.npz", venv, False, "")
    (run_dir / "vecnormalize.npz").unlink()
    path = run_dir / "vecnormalize.pkl"
    path.write_bytes(pickle.dumps(normalizer))
    return path


def test_old_pickled_statistics_load_only_when_trusted(run_dir, capsys):
    reference = evaluate(run_dir, capsys)
    legacy = legacy_statistics(run_dir)
    with pytest.raises(SystemExit) as exit_info:
        main(["eval", str(run_dir), "--no-optimum"])
    assert exit_info.value.code == 2
    assert capsys.readouterr().err == (
        f"crawl eval: {legacy} is a pickle, which runs any code it holds when loaded (this "
        f"run was written before statistics were stored as vecnormalize.npz); if you trust "
        f"its source, pass --trust-pickles\n"
    )
    assert evaluate(run_dir, capsys, "--trust-pickles")["mean_speed"] == reference["mean_speed"]


def test_a_planted_pickle_beside_the_arrays_is_never_opened(run_dir, capsys):
    marker = run_dir.parent / "ran"
    (run_dir / "vecnormalize.pkl").write_bytes(pickle.dumps(Planted(marker)))
    evaluate(run_dir, capsys, "--trust-pickles")
    assert not marker.exists()


def test_a_file_that_is_no_model_is_called_so(run_dir, capsys):
    with pytest.raises(SystemExit):
        main(["eval", str(run_dir / "metrics.json")])
    assert capsys.readouterr().err == (
        f"crawl eval: {run_dir}/metrics.json is not a model file (a model is the .zip crawl "
        f"train writes, such as model.zip); pass a run dir or a model .zip\n"
    )


def test_statistics_round_trip_as_plain_arrays(run_dir):
    cfg = config_from_dict(TINY)
    venv = DummyVecEnv([lambda: make_env(cfg.env_id, cfg.env_kwargs)])
    first = policies.load_statistics(run_dir / "vecnormalize.npz", venv, False, "")
    with open(run_dir / "again.npz", "wb") as stream:
        policies.save_statistics(first, stream)
    again = policies.load_statistics(run_dir / "again.npz", venv, False, "")
    assert (again.obs_rms.mean == first.obs_rms.mean).all() and again.obs_rms.count > 1
    assert again.ret_rms.var == first.ret_rms.var and again.gamma == first.gamma
