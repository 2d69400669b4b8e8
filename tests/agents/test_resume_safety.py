"""A run dir is never lost: a resume refuses damaged checkpoint sets and changes nothing,
a config given with --resume is refused, and runs started at once get dirs of their own."""

from __future__ import annotations

import hashlib
import shutil
import threading
from pathlib import Path

import pytest

from crawl_agents import train as train_module
from crawl_agents.cli import main
from crawl_agents.config import config_from_dict
from crawl_agents.train import new_run_dir
from tests.agents.helpers import TINY


def contents(directory: Path) -> dict[str, str]:
    """Every file below ``directory`` and a hash of its bytes."""
    return {str(p.relative_to(directory)): hashlib.sha1(p.read_bytes()).hexdigest()
            for p in sorted(directory.rglob("*")) if p.is_file()}  # fmt: skip


def refusal(argv, capsys) -> str:
    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    return err.rstrip("\n")


def truncate(path: Path) -> None:
    path.write_bytes(path.read_bytes()[:1000])


def test_a_resume_whose_every_checkpoint_set_is_truncated_is_refused_and_changes_nothing(
    run_dir, capsys
):
    truncate(run_dir / "checkpoint" / "model.zip")
    truncate(run_dir / "checkpoint.prev" / "model.zip")
    before = contents(run_dir)
    assert any(name.startswith("tb/") for name in before)  # the logs a retraining would trim
    err = refusal(["train", "--resume", str(run_dir), "--no-progress"], capsys)
    size = (run_dir / "checkpoint" / "model.zip").stat().st_size
    assert err.startswith(
        f"crawl train: --resume {run_dir}: no checkpoint set can be read: checkpoint/ "
        f"(model.zip has 1,000 of its "
    )
    assert "checkpoint.prev/ (model.zip has 1,000 of its " in err
    assert err.endswith(
        f"nothing in the run was changed. Start a new run with crawl train {run_dir}/config.yaml"
    )
    assert size == 1000 and contents(run_dir) == before


def test_a_run_with_a_model_but_no_checkpoint_set_is_refused(run_dir, capsys):
    shutil.rmtree(run_dir / "checkpoint")
    shutil.rmtree(run_dir / "checkpoint.prev")
    before = contents(run_dir)
    err = refusal(["train", "--resume", str(run_dir), "--no-progress"], capsys)
    assert err == (
        f"crawl train: --resume {run_dir}: the run has a model but no checkpoint set to "
        f"resume from; nothing in it was changed. Start a new run with crawl train "
        f"{run_dir}/config.yaml"
    )
    assert contents(run_dir) == before


def test_a_truncated_newest_set_is_named_and_the_previous_one_resumed(run_dir, capsys):
    truncate(run_dir / "checkpoint" / "model.zip")
    main(["train", "--resume", str(run_dir), "--timesteps", "768", "--no-progress"])
    out = capsys.readouterr().out
    assert (
        f"{run_dir}: checkpoint set checkpoint/ (model.zip has 1,000 of its " in out
        and "is damaged: not resuming from it" in out
    )
    assert f"resuming {run_dir} from checkpoint.prev/ at 256 timesteps" in out


def test_a_config_given_with_resume_is_refused(run_dir, tmp_path, capsys):
    other = tmp_path / "other.yaml"
    other.write_text("total_timesteps: 4096\n")
    before = contents(run_dir)
    err = refusal(["train", str(other), "--resume", str(run_dir)], capsys)
    assert err == (
        f"crawl train: give a CONFIG file or --resume RUN_DIR, not both: a resumed run keeps "
        f"its own config ({run_dir}/config.yaml); --timesteps sets the new total"
    )
    assert contents(run_dir) == before


def test_runs_started_in_the_same_second_get_dirs_of_their_own(tmp_path, monkeypatch):
    monkeypatch.setattr(train_module.time, "strftime", lambda _: "20250101-120000")
    cfg = config_from_dict(TINY)
    made: list[Path] = []
    threads = [threading.Thread(target=lambda: made.append(new_run_dir(cfg, tmp_path)))
               for _ in range(6)]  # fmt: skip
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    base = "Worm-v0-seed0-20250101-120000"
    assert sorted(p.name for p in made) == sorted([base] + [f"{base}-{i}" for i in range(2, 7)])
    assert all((p / "config.yaml").is_file() for p in made)
