"""``crawl``: every subcommand answers --help; every mistake is one line with exit status 2."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

import crawl_env
from crawl_agents.cli import main
from crawl_agents.config import find_config, load_config
from crawl_agents.errors import UserError

WORM_KEYWORDS = (
    "action_mode, bend_stiffness, ctrl_cost_weight, dt, friction, friction_control, k_max, "
    "length, max_moment, min_friction, mu_n, mu_t, n_segments, n_substeps, newton_tol, "
    "omega_max, render_mode, reset_noise_scale, stretch_stiffness, substrate, "
    "wave_time_constant"
)


@pytest.mark.parametrize(
    "argv",
    [[], ["train"], ["eval"], ["baseline"], ["baseline", "worm-wave"], ["paper"], ["sweep"]],
)
def test_help_exits_cleanly(argv, capsys):
    with pytest.raises(SystemExit) as exit_info:
        main([*argv, "--help"])
    assert exit_info.value.code == 0
    assert "usage: crawl" in capsys.readouterr().out


def test_console_entry_point_runs():
    result = subprocess.run(
        [sys.executable, "-m", "crawl_agents.cli", "--help"], capture_output=True, text=True
    )
    assert result.returncode == 0
    assert "train" in result.stdout and "baseline" in result.stdout


def one_line_error(argv, capsys) -> str:
    """Run ``crawl argv``; assert exit status 2 and nothing but one line on stderr."""
    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert err.endswith("\n") and err.count("\n") == 1, err
    return err.rstrip("\n")


@pytest.fixture
def write(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)

    def write(name: str, text: str) -> str:
        (tmp_path / name).write_text(text)
        return name

    return write


def test_a_missing_config_file(write, capsys):
    assert one_line_error(["train", "nowhere/missing.yaml"], capsys) == (
        "crawl train: nowhere/missing.yaml: no such file: nowhere/missing.yaml"
    )


def test_an_unknown_config_name_lists_the_shipped_ones(write, capsys):
    """Every experiment file of the repository's configs/ is shipped and listed (RL Zoo's
    hyperparameter file ``rlzoo_ppo.yml`` is no experiment, so not)."""
    folder = Path(__file__).resolve().parents[2] / "configs"
    shipped = ", ".join(sorted(path.stem for path in folder.glob("*.yaml")))
    assert "worm_ppo" in shipped and "rlzoo" not in shipped
    assert one_line_error(["train", "worm_ppx"], capsys) == (
        f"crawl train: worm_ppx: no such file, and no shipped config of that name; shipped: "
        f"{shipped}"
    )


@pytest.mark.parametrize("name", ["worm_ppo", "worm_ppo.yaml"])
def test_a_shipped_config_is_found_by_name_from_any_directory(name, write):
    shipped = Path(__file__).parents[2] / "configs" / "worm_ppo.yaml"
    assert find_config(name).read_text() == shipped.read_text()
    assert load_config(find_config(name)) == load_config(shipped)


def test_a_file_of_the_name_of_a_shipped_config_is_taken_first(write):
    write("worm_ppo.yaml", "env_id: crawl_env/WormWave-v1\n")
    assert load_config(find_config("worm_ppo.yaml")).env_id == "crawl_env/WormWave-v1"


def test_version_prints_the_package_version(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["--version"])
    assert exit_info.value.code == 0
    assert capsys.readouterr().out == f"crawl-env {crawl_env.__version__}\n"


@pytest.mark.parametrize(
    "text, message",
    [
        (
            "n_env: 4\n",
            "unknown config key 'n_env'; allowed here: checkpoint_freq, checkpoint_seconds, "
            "env_id, env_kwargs, eval_episodes, eval_freq, n_envs, normalize_obs, "
            "normalize_reward, ppo, seed, threads, total_timesteps, vectorization",
        ),
        (
            "env_id: crawl_env/Nope-v0\n",
            "env_id 'crawl_env/Nope-v0' is not registered; known: crawl_env/Sheet-v0, "
            "crawl_env/Worm-v0, crawl_env/WormGoal-v0, crawl_env/WormLift-v0, "
            "crawl_env/WormTerrain-v0, crawl_env/WormTurn-v0, crawl_env/WormWave-v1",
        ),
        (
            "ppo: [\n",
            "while parsing a flow node; expected the node content, but found '<stream end>'; "
            'in "bad.yaml", line 2, column 1',
        ),
        ("n_envs: four\n", "n_envs must be a number, got 'four'"),
    ],
    ids=["unknown-key", "unknown-env-id", "not-yaml", "wrong-type"],
)
def test_a_bad_config_file_names_the_file_and_the_mistake(write, capsys, text, message):
    assert one_line_error(["train", write("bad.yaml", text)], capsys) == (
        f"crawl train: bad.yaml: {message}"
    )


def test_a_mistyped_env_keyword_fails_before_any_run_dir_exists(write, tmp_path, capsys):
    path = write("bad.yaml", "env_kwargs: {n_segmnts: 10}\n")
    assert one_line_error(["train", path, "--out", "runs"], capsys) == (
        "crawl train: env_kwargs of crawl_env/Worm-v0: WormEnv got an unexpected keyword "
        f"argument 'n_segmnts' (did you mean 'n_segments'?); valid keywords: {WORM_KEYWORDS}"
    )
    assert not (tmp_path / "runs").exists()


def test_an_env_keyword_out_of_range_fails_before_any_run_dir_exists(write, tmp_path, capsys):
    path = write("bad.yaml", "env_kwargs: {dt: -1}\n")
    assert one_line_error(["train", path, "--out", "runs"], capsys) == (
        "crawl train: env_kwargs of crawl_env/Worm-v0: dt must be finite and in "
        "[1e-06, 1000000.0], got -1.0"
    )
    assert not (tmp_path / "runs").exists()


def test_train_without_config_or_resume(capsys):
    assert one_line_error(["train"], capsys) == (
        "crawl train: give a CONFIG file or --resume RUN_DIR"
    )


def test_resume_of_a_directory_that_is_no_run(tmp_path, capsys):
    assert one_line_error(["train", "--resume", str(tmp_path)], capsys) == (
        f"crawl train: --resume {tmp_path}: not a run dir (it has no config.yaml)"
    )


def test_eval_of_a_missing_run(capsys):
    assert one_line_error(["eval", "nowhere"], capsys) == (
        "crawl eval: no model at nowhere; pass a run dir or a model .zip"
    )


def test_baseline_with_a_mistyped_env_keyword(capsys):
    argv = ["baseline", "worm-wave", "--env-kwargs", '{"frictio": "agar"}']
    assert one_line_error(argv, capsys) == (
        "crawl baseline worm-wave: --env-kwargs: WormEnv got an unexpected keyword argument "
        f"'frictio' (did you mean 'friction'?); valid keywords: {WORM_KEYWORDS}"
    )


def test_a_missing_sweep_file(capsys):
    assert one_line_error(["sweep", "missing.yaml"], capsys) == (
        "crawl sweep: missing.yaml: no such file: missing.yaml"
    )


@pytest.mark.parametrize(
    "argv, module, extra",
    [
        (["train", "x.yaml"], "stable_baselines3", "train"),
        (["eval", "run"], "torch", "train"),
        (["baseline", "worm-wave"], "matplotlib", "train"),
        (["sweep", "x.yaml"], "ray", "sweep"),
    ],
)
def test_a_missing_extra_names_the_pip_command(argv, module, extra, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, module, None)  # as if it were not installed
    command = " ".join(argv[:2] if argv[0] == "baseline" else argv[:1])
    assert one_line_error(argv, capsys) == (
        f"crawl {command}: this needs the '{extra}' extra, which is not installed (no "
        f'{module}): pip install "crawl-env[{extra}]"'
    )


def test_debug_shows_the_traceback_instead(capsys):
    with pytest.raises(UserError, match="give a CONFIG file"):
        main(["train", "--debug"])


def test_the_installed_command_prints_no_traceback(tmp_path):
    result = subprocess.run(
        [sys.executable, "-m", "crawl_agents.cli", "train", str(tmp_path / "missing.yaml")],
        capture_output=True,
        text=True,
    )
    assert result.returncode == 2
    missing = tmp_path / "missing.yaml"
    assert result.stderr == f"crawl train: {missing}: no such file: {missing}\n"
