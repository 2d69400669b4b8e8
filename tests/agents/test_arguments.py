"""Every numeric flag of ``crawl`` has a range; a flag out of it, an unknown flag or any
other bad argument is one line naming the subcommand, exit status 2, before any work."""

from __future__ import annotations

import pytest

from crawl_agents import optimize_jobs
from crawl_agents.cli import build_parser, leaf_parsers, main
from tests.agents.test_cli import one_line_error


def numeric_flags():
    """``(command, flag, type)`` of every option of every ``crawl`` command that reads a
    number."""
    for parser in leaf_parsers(build_parser()):
        for action in parser._actions:
            kind = action.type
            if kind in (int, float) or hasattr(kind, "bounds"):
                yield parser.prog, action.option_strings[0], kind


def test_every_numeric_flag_has_a_range():
    flags = list(numeric_flags())
    assert len(flags) > 15
    unbounded = [f"{prog} {flag}" for prog, flag, kind in flags if not hasattr(kind, "bounds")]
    assert unbounded == []


@pytest.mark.parametrize(
    "argv, message",
    [
        (["train", "worm_ppo", "--timesteps", "0"], "argument --timesteps: must be >= 1, got 0"),
        (["train", "worm_ppo", "--seed", "-1"], "argument --seed: must be >= 0, got -1"),
        (["train", "worm_ppo", "--threads", "-2"], "argument --threads: must be >= 0, got -2"),
        (["train", "worm_ppo", "--progress-every", "0"],
         "argument --progress-every: must be > 0.0, got 0.0"),
        (["train", "worm_ppo", "--timesteps", "lots"],
         "argument --timesteps: must be an integer, got 'lots'"),
        (["eval", "run", "--episodes", "0"], "argument --episodes: must be >= 1, got 0"),
        (["baseline", "worm-wave", "--seconds", "0"], "argument --seconds: must be > 0.0, got 0.0"),
        (["baseline", "worm-wave", "--seconds", "nan"], "argument --seconds: must be finite"),
        (["baseline", "sheet-two-band", "--seconds", "-1"],
         "argument --seconds: must be > 0.0, got -1.0"),
        (["baseline", "worm-goal", "--seed", "-5"], "argument --seed: must be >= 0, got -5"),
        (["optimize", "worm-periodic", "--periods", "4", "0"],
         "argument --periods: must be >= 1, got 0"),
        (["sweep", "s.yaml", "--num-cpus", "0"], "argument --num-cpus: must be >= 1, got 0"),
        (["paper", "example2", "--seconds", "0"], "argument --seconds: must be > 0.0, got 0.0"),
        (["paper", "turning", "--cycles", "0"], "argument --cycles: must be >= 1, got 0"),
        (["paper", "example1", "--contraction", "1"],
         "argument --contraction: must be < 1.0, got 1.0"),
    ],
)  # fmt: skip
def test_a_number_out_of_range_is_one_line_naming_the_subcommand(argv, message, capsys):
    command = " ".join(argv[:2] if argv[0] in ("baseline", "optimize", "paper") else argv[:1])
    assert one_line_error(argv, capsys).startswith(f"crawl {command}: {message}")


def test_a_rollout_shorter_than_a_control_step_is_refused_and_writes_nothing(tmp_path, capsys):
    argv = ["baseline", "worm-wave", "--seconds", "0.01", "--omegas", "1", "--ks", "1"]
    message = one_line_error([*argv, "--out", str(tmp_path / "out")], capsys)
    assert message == (
        "crawl baseline worm-wave: --seconds must be at least one control step (0.05 s), got 0.01"
    )
    assert not (tmp_path / "out").exists()


def test_an_unknown_flag_is_one_line_naming_its_subcommand(capsys):
    assert one_line_error(["baseline", "worm-wave", "--bogus"], capsys) == (
        "crawl baseline worm-wave: unrecognized arguments: --bogus "
        "(see crawl baseline worm-wave --help)"
    )


@pytest.mark.parametrize(
    "name", ["example1", "example2", "optimum", "theory", "turning", "curvature", "substrates"]
)
def test_a_paper_command_shows_its_own_usage(name, capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["paper", name, "--help"])
    assert exit_info.value.code == 0
    assert capsys.readouterr().out.startswith(f"usage: crawl paper {name} ")


@pytest.fixture
def no_optimisation(monkeypatch):
    """``crawl optimize`` may not start computing: its solver raises."""

    def refuse(*_args, **_kwargs):
        raise AssertionError("an optimisation started before the arguments were checked")

    for name in ("periodic_optimum", "episode_optimum"):
        monkeypatch.setattr(optimize_jobs, name, refuse)


@pytest.mark.parametrize("kind", ["worm-periodic", "worm-episode"])
@pytest.mark.parametrize(
    "argv, message",
    [
        (["--env-id", "crawl_env/Nope-v0"], "--env-id: env_id 'crawl_env/Nope-v0' is not a"),
        (["--env-id", "crawl_env/Sheet-v0"],
         "crawl_env/Sheet-v0: crawl optimize optimises a worm crawling forward "
         "(crawl_env/Worm-v0, crawl_env/WormWave-v1, crawl_env/WormLift-v0)"),
        (["--env-id", "crawl_env/WormTurn-v0"], "crawl_env/WormTurn-v0: crawl optimize optimises"),
        (["--env-kwargs", '{"n_segmnts": 3}'],
         "env_kwargs of crawl_env/Worm-v0: WormEnv got an unexpected keyword argument"),
        (["--env-kwargs", '{"n_segments": 1}'],
         "env_kwargs of crawl_env/Worm-v0: n_segments must be >= 2"),
        (["--env-kwargs", "[1]"], "argument --env-kwargs: not a JSON object: '[1]'"),
        (["--run", "nowhere"], "--run nowhere: not a run dir (it has no config.yaml)"),
        (["--config", "nowhere/c.yaml"], "nowhere/c.yaml: no such file: nowhere/c.yaml"),
        (["--periods", "-3"], "argument --periods: must be >= 1, got -3"),
        (["--maxiter", "-1"], "argument --maxiter: must be >= 1, got -1"),
        (["--random-starts", "-1"], "argument --random-starts: must be >= 0, got -1"),
    ],
)  # fmt: skip
def test_crawl_optimize_checks_every_argument_before_computing(
    kind, argv, message, no_optimisation, tmp_path, capsys
):
    line = one_line_error(["optimize", kind, *argv, "--out", str(tmp_path / "out")], capsys)
    assert line.startswith(f"crawl optimize {kind}: {message}")


@pytest.mark.parametrize("kind", ["worm-periodic", "worm-episode"])
def test_an_unwritable_out_fails_before_computing(kind, no_optimisation, tmp_path, capsys):
    (tmp_path / "file").write_text("")
    out = tmp_path / "file" / "out"  # under a file: not even root can write there
    line = one_line_error(["optimize", kind, "--out", str(out)], capsys)
    assert line.startswith(f"crawl optimize {kind}: --out {out}: cannot write there (")
