"""``crawl sweep`` on a local Ray: tiny train and baseline sweeps, failures, resume, validation."""

from __future__ import annotations

import contextlib
import csv
import ipaddress
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from crawl_agents.cli import main
from crawl_agents.config import build_dataclass
from crawl_agents.errors import UserError
from crawl_agents.sweep import SweepConfig, load_sweep, run_sweep, trial_threads, tune_config
from tests.agents.helpers import descendants
from tests.agents.test_checkpoints import interactive_signals

ray = pytest.importorskip("ray", reason="the sweep extra (ray[tune]) is not installed")

REPO = Path(__file__).resolve().parents[2]
TINY_TRAIN = {
    "kind": "train",
    "name": "tiny",
    "base": str(REPO / "configs/worm_ppo.yaml"),
    "fixed": {
        "n_envs": 2,
        "total_timesteps": 256,
        "eval_freq": 0,
        "checkpoint_freq": 0,
        "eval_episodes": 1,
        "ppo.n_steps": 64,
        "ppo.batch_size": 64,
        "ppo.n_epochs": 2,
        "ppo.net_arch": [16],
    },
    # bend_stiffness must be positive: the second grid point fails inside its trial
    "grid": {"env_kwargs.bend_stiffness": [1.0, -1.0]},
    "seeds": [0],
}


@pytest.fixture(scope="module")
def local_ray(tmp_path_factory):
    """A 2-CPU local Ray for this module; its auth token goes to a temporary HOME, not ~."""
    from crawl_agents.sweep import connect

    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("HOME", str(tmp_path_factory.mktemp("home")))
        connect(None, num_cpus=2)
        yield
        ray.shutdown()


@pytest.fixture(scope="module")
def train_sweep(local_ray, tmp_path_factory):
    out = tmp_path_factory.mktemp("sweeps") / "tiny"
    sweep = build_dataclass(SweepConfig, TINY_TRAIN)
    return sweep, out, run_sweep(sweep, out)


def read_rows(out: Path) -> list[dict]:
    return list(csv.DictReader(open(out / "results.csv")))


def test_train_sweep_writes_a_row_per_trial_and_the_best_run_dir(train_sweep):
    _, out, summary = train_sweep
    rows = read_rows(out)
    assert [row["env_kwargs.bend_stiffness"] for row in rows] == ["1.0", "-1.0"]
    ok = rows[0]
    assert ok["status"] == "ok" and ok["error"] == "" and float(ok["K"]) == pytest.approx(10.0)
    assert int(ok["timesteps"]) == 256 and float(ok["best_gait_speed"]) > 0
    assert Path(ok["run_dir"]).is_relative_to(out)
    metrics = json.loads((Path(ok["run_dir"]) / "metrics.json").read_text())
    assert float(ok["mean_speed"]) == pytest.approx(metrics["mean_speed"])
    assert json.loads((out / "best.json").read_text())["run_dir"] == ok["run_dir"]
    assert summary["best"]["run_dir"] == ok["run_dir"]
    assert (out / "speed_vs_K.png").exists()


def test_a_failing_trial_is_a_row_with_its_error(train_sweep):
    failed = read_rows(train_sweep[1])[1]
    assert failed["status"] == "error" and failed["mean_speed"] == ""
    assert failed["error"].startswith("ValueError: bend_stiffness must be finite")


def test_rerunning_a_finished_sweep_redoes_no_trial(train_sweep):
    sweep, out, _ = train_sweep
    metrics = Path(read_rows(out)[0]["run_dir"]) / "metrics.json"
    written = metrics.stat().st_mtime_ns
    rows = run_sweep(sweep, out)["rows"]
    assert [row["status"] for row in rows] == ["ok", "error"]
    assert metrics.stat().st_mtime_ns == written


def test_a_changed_sweep_does_not_resume_into_an_old_directory(train_sweep):
    sweep, out, _ = train_sweep
    with pytest.raises(UserError, match="different sweep"):
        run_sweep(build_dataclass(SweepConfig, {**TINY_TRAIN, "seeds": [1]}), out)


def test_baseline_sweep_finds_the_faster_wave(local_ray, tmp_path):
    sweep = build_dataclass(
        SweepConfig,
        {
            "kind": "baseline",
            "fixed": {"seconds": 2.0},
            "grid": {"omega": [6.2832, 25.133], "k": [6.2832]},
        },
    )
    best = run_sweep(sweep, tmp_path / "waves")["best"]
    assert best["omega"] == 25.133 and best["speed"] > 0.1


@pytest.mark.parametrize(
    "change, message",
    [
        ({"grid": {"ppo.n_stepz": [64]}}, "'ppo.n_stepz'"),
        ({"sweeps": 2}, "'sweeps'"),
        ({"fixed": {"ppo.n_steps": "many"}}, "ppo.n_steps must be a number"),
        ({"grid": {"seed": [0, 1]}}, "seeds go in 'seeds'"),
        ({"grid": {"env_kwargs.mu_t": []}}, "grid.env_kwargs.mu_t must be a non-empty list"),
        ({"random": {"ppo.learning_rate": {"normal": [0, 1]}}}, "random.ppo.learning_rate"),
        ({"base": "configs/missing.yaml"}, "base must name an experiment YAML"),
        ({"kind": "baseline"}, "base is only for kind 'train'"),
        ({"search": "bayes"}, "search must be one of"),
        ({"search": "optuna", "seeds": [0, 1]}, "search 'optuna' needs one seed"),
        ({"scheduler": "asha"}, "scheduler 'asha' stops train trials at their periodic"),
        ({"scheduler": "hyperband"}, "scheduler must be one of"),
    ],
)
def test_invalid_sweep_files_are_errors_naming_the_key(tmp_path, change, message):
    import yaml

    path = tmp_path / "sweep.yaml"
    path.write_text(yaml.safe_dump({**TINY_TRAIN, **change}))
    with pytest.raises((ValueError, TypeError), match=message):
        load_sweep(path)


@pytest.mark.parametrize("path", sorted((REPO / "configs/sweeps").glob("*.yaml")))
def test_shipped_sweep_files_load(path, monkeypatch):
    monkeypatch.chdir(REPO)  # their base paths are relative to the repository root
    assert load_sweep(path).seeds


def test_sweep_help_lists_its_options(capsys):
    with pytest.raises(SystemExit):
        main(["sweep", "--help"])
    help_text = capsys.readouterr().out
    for option in ("--address", "--num-samples", "--cpus-per-trial", "--out"):
        assert option in help_text


def listening_addresses(pids: set[int]) -> set:
    """The local IP addresses on which the processes ``pids`` accept TCP connections."""
    inodes = set()
    for pid in pids:
        for fd in Path(f"/proc/{pid}/fd").glob("*"):
            with contextlib.suppress(OSError):
                target = os.readlink(fd)
                if target.startswith("socket:["):
                    inodes.add(target[8:-1])
    addresses = set()
    for table, width in (("tcp", 8), ("tcp6", 32)):
        for line in Path(f"/proc/net/{table}").read_text().splitlines()[1:]:
            fields = line.split()
            if fields[3] == "0A" and fields[9] in inodes:  # LISTEN
                raw = bytes.fromhex(fields[1].split(":")[0])
                words = [raw[i : i + 4][::-1] for i in range(0, len(raw), 4)]
                address = ipaddress.ip_address(b"".join(words)[-width // 2 :])
                addresses.add(getattr(address, "ipv4_mapped", None) or address)
    return addresses


@pytest.mark.skipif(not Path("/proc/net/tcp").exists(), reason="reads Linux's /proc")
def test_the_local_ray_of_a_sweep_listens_on_127_0_0_1_only(local_ray):
    assert ray.get_runtime_context().gcs_address.startswith("127.0.0.1:")
    addresses = listening_addresses(descendants(os.getpid()) | {os.getpid()})
    assert addresses and all(address.is_loopback for address in addresses), addresses


def test_each_trial_gets_the_cores_over_the_concurrent_trials():
    sweep = build_dataclass(SweepConfig, TINY_TRAIN)  # 2 trials, 1 cpu each
    assert trial_threads(sweep, cluster_cpus=8) == 4
    assert trial_threads(sweep, cluster_cpus=1) == 1
    wide = build_dataclass(SweepConfig, {**TINY_TRAIN, "cpus_per_trial": 4})
    assert trial_threads(wide, cluster_cpus=8) == 4


def test_optuna_and_asha_are_configured_from_the_sweep(monkeypatch):
    from ray.tune.schedulers import ASHAScheduler
    from ray.tune.search.optuna import OptunaSearch

    monkeypatch.chdir(REPO)
    sweep = load_sweep(REPO / "configs/sweeps/ci_search.yaml")
    config = tune_config(sweep, sweep_base(sweep))
    assert isinstance(config.search_alg, OptunaSearch) and config.num_samples == 4
    assert isinstance(config.scheduler, ASHAScheduler)
    assert (config.metric, config.mode) == ("mean_speed", "max")
    assert config.scheduler._time_attr == "timesteps" and config.scheduler._max_t == 1024
    assert config.scheduler._reduction_factor == 2


def sweep_base(sweep):
    from crawl_agents.sweep_config import base_data

    return base_data(sweep)


@pytest.mark.slow
def test_the_ci_search_runs_optuna_trials_that_report_every_evaluation(local_ray, tmp_path,
                                                                       monkeypatch):  # fmt: skip
    monkeypatch.chdir(REPO)
    sweep = load_sweep(REPO / "configs/sweeps/ci_search.yaml")
    summary = run_sweep(sweep, tmp_path / "ci_search")
    rows = summary["rows"]
    assert len(rows) == 4 and {row["status"] for row in rows} <= {"ok", "stopped"}
    assert len({row["ppo.learning_rate"] for row in rows}) == 4  # Optuna's proposals
    assert any(row["status"] == "ok" for row in rows) and summary["best"] is not None
    for row in rows:  # ASHA saw each evaluation; a stopped trial ended before the last
        progress = list(
            csv.DictReader(open(tmp_path / "ci_search" / row["trial"] / "progress.csv"))
        )
        reported = [int(float(p["timesteps"])) for p in progress]
        assert reported[0] == 256 and reported == sorted(reported)
        assert (reported[-1] == 1024) == (row["status"] == "ok")


def test_ctrl_c_ends_a_sweep_with_status_130_and_says_how_to_resume(tmp_path):
    """Ctrl-C while a trial runs: Ray Tune saves the sweep and returns; crawl sweep prints
    its table and the resume hint, and exits 130 as crawl train does."""
    long_trials = {**TINY_TRAIN, "fixed": {**TINY_TRAIN["fixed"], "total_timesteps": 10**6},
                   "grid": {"env_kwargs.bend_stiffness": [1.0]}}  # fmt: skip
    (tmp_path / "sweep.yaml").write_text(json.dumps(long_trials))
    out = tmp_path / "out"
    env = {**os.environ, "HOME": str(tmp_path), "PYTHONUNBUFFERED": "1", "MPLBACKEND": "Agg"}
    argv = ["sweep", str(tmp_path / "sweep.yaml"), "--num-cpus", "1", "--out", str(out)]
    process = subprocess.Popen([sys.executable, "-m", "crawl_agents.cli", *argv], env=env,
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                               preexec_fn=interactive_signals)  # fmt: skip
    try:
        while process.poll() is None and not list(out.glob("run_trial*/params.json")):
            time.sleep(0.1)  # no clock decides: until the trial has started
        process.send_signal(signal.SIGINT)
        output, _ = process.communicate(timeout=600)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 130, output
    assert "the sweep was interrupted: run the same command again to resume it" in output
    assert "Traceback" not in output
