"""Training never loses more than it must: atomic checkpoint sets, kill -9 and Ctrl-C at any
moment, corrupted files and mismatched models answered in one line."""

from __future__ import annotations

import csv
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import threading
import time
from collections import Counter
from pathlib import Path

import pytest
import yaml

from crawl_agents import runfiles
from crawl_agents.cli import main
from crawl_agents.config import config_from_dict
from crawl_agents.train import build_model, train
from tests.agents.helpers import TINY, new_run

ENV = {**os.environ, "MPLBACKEND": "Agg", "PYTHONUNBUFFERED": "1"}


def test_a_checkpoint_is_a_complete_set_and_the_previous_set_is_kept(tmp_path):
    run_dir = new_run(tmp_path / "run")
    train(config_from_dict(TINY), run_dir, progress="none")
    sets = runfiles.checkpoint_sets(run_dir)
    assert [directory.name for directory, _ in sets] == ["checkpoint", "checkpoint.prev"]
    for directory, progress in sets:
        assert sorted(p.name for p in directory.iterdir()) == [
            "model.zip", "progress.json", "vecnormalize.npz",
        ]  # fmt: skip
        assert progress["env_id"] == TINY["env_id"]
    assert [progress["timesteps"] for _, progress in sets] == [512, 256]
    # a set torn by a kill (a file shorter than progress.json says) is not a checkpoint
    (run_dir / "checkpoint" / "model.zip").write_bytes(b"torn")
    assert [d.name for d, _ in runfiles.checkpoint_sets(run_dir)] == ["checkpoint.prev"]


def test_write_csv_takes_every_column_and_never_leaves_a_torn_table(tmp_path):
    path = tmp_path / "table.csv"
    runfiles.write_csv(path, [{"a": 1, "b": 2.5}, {"a": 3, "c": "x"}])
    with open(path, newline="") as stream:
        assert list(csv.reader(stream)) == [["a", "b", "c"], ["1", "2.5", ""], ["3", "", "x"]]
    assert path.read_bytes().endswith(b"\r\n")  # the csv module's dialect, as before

    def rows():
        yield {"a": 4}
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        runfiles.write_csv(path, rows())
    assert path.read_text().startswith("a,b,c")  # the old table, whole
    assert sorted(p.name for p in tmp_path.iterdir()) == ["table.csv"]
    runfiles.write_csv(path, [], fields=["a", "b"])
    assert path.read_bytes() == b"a,b\r\n"


@pytest.mark.parametrize("seconds, saves", [(0.0, [512]), (1e-6, [128, 256, 384, 512])])
def test_checkpoints_are_also_written_by_wall_clock(tmp_path, monkeypatch, seconds, saves):
    # with no step-based checkpoints, a wall-clock interval shorter than a rollout saves one
    # at every rollout boundary (64 steps x 2 envs); without it only the final one is saved
    written = []
    save = runfiles.save_checkpoint
    monkeypatch.setattr(
        runfiles,
        "save_checkpoint",
        lambda model, run_dir, progress: (
            written.append(progress["timesteps"]) or save(model, run_dir, progress)
        ),
    )
    cfg = {**TINY, "checkpoint_freq": 0, "eval_freq": 0, "checkpoint_seconds": seconds}
    train(config_from_dict(cfg), new_run(tmp_path / "run", **cfg), progress="none")
    assert written == saves


def interactive_signals() -> None:
    """In the child, before it starts: Ctrl-C as at a terminal. A suite run as a background
    job of a script inherits SIGINT ignored, and Python then installs no handler for it."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def crawl(*argv: str, **popen) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "crawl_agents.cli", *argv],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env=ENV,
        preexec_fn=interactive_signals,
        **popen,
    )


def wait_for_line(process: subprocess.Popen, prefix: str) -> str:
    for line in process.stdout:
        if line.startswith(prefix):
            return line
    raise AssertionError(f"the process ended before printing {prefix!r}")


def tensorboard_steps(run_dir: Path) -> Counter:
    """(tag, step) of every scalar in every TensorBoard event file of the run."""
    from tensorboard.backend.event_processing.event_file_loader import EventFileLoader

    seen = Counter()
    for path in sorted((run_dir / "tb").rglob("events.out.tfevents.*")):
        for event in EventFileLoader(str(path)).Load():
            for value in event.summary.value:
                seen[value.tag, event.step] += 1
    return seen


def wait_for_new_checkpoint(process: subprocess.Popen, run_dir: Path, after: int) -> bool:
    """Poll until the run has a complete checkpoint set beyond ``after`` timesteps (True) or
    the process has ended (False). No clock decides: a loaded machine only waits longer."""
    while process.poll() is None:
        sets = runfiles.checkpoint_sets(run_dir)
        if sets and sets[0][1]["timesteps"] > after:
            return True
        time.sleep(0.02)
    return False


@pytest.mark.slow
def test_kill_9_at_random_moments_then_resume_always_resumes_from_the_last_checkpoint(tmp_path):
    """Each attempt is killed at a random moment after it wrote a new checkpoint set (during
    training, an evaluation or the next save), so every resume has work to keep."""
    cfg = {**TINY, "total_timesteps": 4096, "checkpoint_freq": 256, "checkpoint_seconds": 0.3}
    run_dir = new_run(tmp_path / "run", **cfg)
    rng = random.Random(0)
    resumed_at = []
    for attempt in range(5):
        sets = runfiles.checkpoint_sets(run_dir)
        expected = sets[0][1]["timesteps"] if sets else 0
        newest = sets[0][0].name if sets else None  # checkpoint.tmp after a kill between renames
        process = crawl("train", "--resume", str(run_dir), "--no-progress")
        wait_for_line(process, "run dir: ")
        start = process.stdout.readline()
        if sets:
            assert start == f"resuming {run_dir} from {newest}/ at {expected} timesteps\n"
        else:
            assert start == f"{run_dir} has no checkpoint yet: starting it from timestep 0\n"
        resumed_at.append(expected)
        if attempt == 4:
            break
        # stdout goes to a thread, so the process never blocks on a full pipe while we poll
        output: list[str] = []
        drain = threading.Thread(target=lambda out=output, p=process: out.append(p.stdout.read()))
        drain.start()
        if wait_for_new_checkpoint(process, run_dir, expected):
            time.sleep(rng.uniform(0.0, 0.3))
            process.send_signal(signal.SIGKILL)
        process.wait(timeout=300)
        drain.join(timeout=60)
        process.stdout.close()
        assert process.returncode in (0, -signal.SIGKILL), output
        if process.returncode == 0:  # it finished before the kill: nothing left to resume
            break
    if process.returncode is None:
        output = process.communicate(timeout=300)[0]
        assert process.returncode == 0, output
    assert process.returncode == 0
    assert json.loads((run_dir / "metrics.json").read_text())["timesteps"] == 4096
    assert resumed_at == sorted(resumed_at) and resumed_at[-1] > 0  # work was kept
    assert len(set(resumed_at)) == len(resumed_at)  # every kill came after a new checkpoint
    steps = tensorboard_steps(run_dir)
    assert steps and max(steps.values()) == 1, [k for k, n in steps.items() if n > 1]
    with open(run_dir / "eval_history.csv") as stream:
        rows = [int(row["timesteps"]) for row in csv.DictReader(stream)]
    assert rows == sorted(set(rows)) and rows[-1] == 4096


@pytest.mark.slow
@pytest.mark.parametrize("vectorization", ["native", "subprocess"])
def test_ctrl_c_saves_a_checkpoint_and_prints_the_resume_line_last(tmp_path, vectorization):
    cfg = {
        **TINY,
        "total_timesteps": 200_000,
        "eval_freq": 0,
        "checkpoint_freq": 1024,
        "vectorization": vectorization,
    }  # subprocess: the workers print nothing either
    (tmp_path / "long.yaml").write_text(yaml.safe_dump(cfg))
    process = crawl("train", str(tmp_path / "long.yaml"), "--out", str(tmp_path / "runs"),
                    "--progress-every", "0.2", start_new_session=True)  # fmt: skip
    run_dir = Path(wait_for_line(process, "run dir: ").split(": ", 1)[1].strip())
    wait_for_line(process, "progress ")
    os.killpg(process.pid, signal.SIGINT)  # as Ctrl-C: the whole process group
    output = process.communicate(timeout=120)[0]
    assert process.returncode == 130
    assert "Traceback" not in output
    last = output.rstrip().splitlines()[-1]
    assert last.startswith("interrupted at ") and last.endswith(
        f"checkpoint saved. Resume with: crawl train --resume {run_dir}"
    )
    progress = runfiles.read_progress(run_dir / "checkpoint")
    assert progress["timesteps"] == int(last.split()[2])


def trained_run(tmp_path: Path) -> Path:
    run_dir = new_run(tmp_path / "run")
    train(config_from_dict(TINY), run_dir, progress="none")
    return run_dir


def test_a_truncated_model_is_one_line_naming_the_file_and_what_to_do(tmp_path, capsys):
    run_dir = trained_run(tmp_path)
    model = run_dir / "model.zip"
    model.write_bytes(model.read_bytes()[:1000])
    with pytest.raises(SystemExit) as exit_info:
        main(["eval", str(run_dir)])
    assert exit_info.value.code == 2
    assert capsys.readouterr().err == (
        f"crawl eval: {model} cannot be read (not a zip file): it is truncated or "
        f"corrupted; evaluate another copy ({run_dir}/model.zip, or the model.zip of its "
        f"checkpoint/ or checkpoint.prev/), or resume the run: crawl train --resume "
        f"{run_dir}\n"
    )


def test_corrupted_statistics_are_one_line_naming_the_file(tmp_path, capsys):
    run_dir = trained_run(tmp_path)
    stats = run_dir / "vecnormalize.npz"
    stats.write_bytes(b"not an npz")
    with pytest.raises(SystemExit):
        main(["eval", str(run_dir)])
    err = capsys.readouterr().err
    assert err.startswith(f"crawl eval: {stats} cannot be read (") and err.count("\n") == 1
    assert "it is truncated or corrupted; evaluate another copy" in err


def test_resume_falls_back_to_the_previous_set_when_the_latest_is_corrupted(tmp_path, capsys):
    run_dir = trained_run(tmp_path)
    latest = run_dir / "checkpoint" / "vecnormalize.npz"
    size = latest.stat().st_size
    latest.write_bytes(b"x" * size)  # same size, so the set looks complete: a bad disk
    main(["train", "--resume", str(run_dir), "--timesteps", "768", "--no-progress"])
    out = capsys.readouterr().out
    assert "checkpoint set checkpoint/ (vecnormalize.npz: " in out
    assert f"resuming {run_dir} from checkpoint.prev/ at 256 timesteps" in out
    assert json.loads((run_dir / "metrics.json").read_text())["timesteps"] == 768


def test_a_sheet_policy_in_a_worm_run_is_refused_naming_both_ids(tmp_path, capsys):
    # shapes equal on purpose: Sheet-v0 with 2 bands and Worm-v0 with 5 segments both have
    # 12 observations and 4 actions
    sheet = config_from_dict({**TINY, "env_id": "crawl_env/Sheet-v0",
                              "env_kwargs": {"n_bands": 2, "nx": 4, "ny": 4}})  # fmt: skip
    worm = new_run(tmp_path / "run", env_kwargs={"n_segments": 5})
    model = build_model(sheet, tmp_path)
    assert model.observation_space.shape == (12,) and model.action_space.shape == (4,)
    model.save(worm / "model.zip")
    with pytest.raises(SystemExit):
        main(["eval", str(worm)])
    assert capsys.readouterr().err == (
        f"crawl eval: {worm}/model.zip is a policy for crawl_env/Sheet-v0, but run {worm} is "
        "crawl_env/Worm-v0: use it with a run of crawl_env/Sheet-v0\n"
    )
    shutil.copytree(worm, tmp_path / "resume")
    runfiles.save_checkpoint(model, tmp_path / "resume", {"timesteps": 0})
    with pytest.raises(SystemExit):
        main(["train", "--resume", str(tmp_path / "resume"), "--no-progress"])
    assert "is a policy for crawl_env/Sheet-v0, but run" in capsys.readouterr().err


def test_a_policy_whose_spaces_differ_is_refused_even_without_an_env_id(tmp_path, capsys):
    worm = new_run(tmp_path / "run", env_kwargs={"n_segments": 6})
    model = build_model(config_from_dict(TINY), tmp_path)  # 20 segments
    del model.crawl_env_id  # as saved before the id was recorded
    model.save(worm / "model.zip")
    with pytest.raises(SystemExit):
        main(["eval", str(worm)])
    assert capsys.readouterr().err == (
        f"crawl eval: {worm}/model.zip: the policy's observation space (shape (42,), float32) "
        f"does not match crawl_env/Worm-v0 as run {worm} configures it (shape (14,), float32)\n"
    )  # one line, not the spaces' bounds as numpy arrays


def test_resuming_a_run_killed_after_its_last_step_publishes_it(tmp_path, capsys):
    """Its newest checkpoint already holds every step: nothing is learnt, the final
    evaluation is made again (its row once in eval_history.csv), the run finishes."""
    run_dir = trained_run(tmp_path)
    (run_dir / "metrics.json").unlink()
    total = runfiles.checkpoint_sets(run_dir)[0][1]["timesteps"]
    main(["train", "--resume", str(run_dir), "--timesteps", str(total), "--no-progress"])
    assert json.loads((run_dir / "metrics.json").read_text())["timesteps"] == total
    with open(run_dir / "eval_history.csv") as stream:
        rows = [int(row["timesteps"]) for row in csv.DictReader(stream)]
    assert rows == sorted(set(rows)) and rows[-1] == total
    assert f"resuming {run_dir} from checkpoint/ at {total} timesteps" in capsys.readouterr().out
