"""The files of a run dir, written so that a kill at any moment loses only the work since the
last checkpoint, and read back with one-line errors.

* Every file is written atomically: to a temporary file in the same directory, flushed to
  disk, then renamed over the old one (``atomic_write``).
* A checkpoint is a *set*: ``model.zip``, ``vecnormalize.npz`` (when normalising: plain
  arrays) and ``progress.json`` (timesteps, wall-clock, solver failures, the file sizes),
  written together into ``checkpoint.tmp/``; then the old ``checkpoint/`` becomes
  ``checkpoint.prev/`` and ``checkpoint.tmp/`` becomes ``checkpoint/``. Until the new set is
  complete the previous one is untouched, and one earlier set is always kept.
  ``checkpoint_sets`` lists the complete sets, newest first: ``--resume`` takes the first
  that loads; ``damaged_sets`` names the sets that are there but not complete, which
  ``--resume`` refuses rather than take the run for one with no checkpoint.
* On resume, ``trim_logs`` drops what the killed run logged after its checkpoint (TensorBoard
  events, ``eval_history.csv`` rows), so no step is logged twice.
* ``load_model`` / ``load_training_normalizer`` (resuming) and ``load_run`` (evaluating)
  check that the files are readable and match the env, and say in one line which file is
  wrong and what to do (``crawl_agents.errors.UserError``); ``load_run`` executes nothing
  in the run's files (``crawl_agents.policies``).
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import os
import shutil
import tempfile
from pathlib import Path

from crawl_agents.errors import UserError, one_line, user_errors
from crawl_agents.policies import (
    UnreadableFile,
    check_model_matches,
    load_policy,
    load_statistics,
    model_data,
    save_statistics,
)

CHECKPOINT = "checkpoint"
PREVIOUS = "checkpoint.prev"
PARTIAL = "checkpoint.tmp"
MODEL, STATS, PROGRESS = "model.zip", "vecnormalize.npz", "progress.json"


def atomic_write(path: Path, write) -> None:
    """``write(stream)`` into a binary temporary file next to ``path``, then rename it."""
    path = Path(path)
    partial = path.with_name(f".{path.name}.partial")
    try:
        with open(partial, "wb") as stream:
            write(stream)
            stream.flush()
            os.fsync(stream.fileno())
    except BaseException:  # a full disk, Ctrl-C: nothing torn is left behind
        partial.unlink(missing_ok=True)
        raise
    os.replace(partial, path)


def write_text(path: Path, text: str) -> None:
    atomic_write(path, lambda stream: stream.write(text.encode()))


def write_json(path: Path, data) -> None:
    write_text(path, json.dumps(data, indent=2) + "\n")


def write_csv(path: Path, rows, fields=None) -> None:
    """``rows`` (dicts) as a CSV table with a header, written atomically; the columns are
    ``fields``, by default every key of the rows in the order they first appear (a column
    a row does not have is left empty in it)."""
    rows = list(rows)
    if fields is None:
        fields = list(dict.fromkeys(key for row in rows for key in row))
    text = io.StringIO()
    writer = csv.DictWriter(text, fieldnames=fields)
    writer.writeheader()
    writer.writerows(rows)
    write_text(path, text.getvalue())


def check_writable(directory: Path, flag: str) -> None:
    """Make ``directory`` and write a file there, or one line naming ``flag``: so that a
    command fails before its work, not after it."""
    try:
        directory.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=directory):
            pass
    except OSError as error:
        raise UserError(f"{flag} {directory}: cannot write there ({one_line(error)})") from None


def wrote(paths) -> None:
    """The line every long command ends with: ``wrote DIR/: a, b, c`` (files of one
    directory) or ``wrote: DIR1/a, DIR2/b``."""
    paths = [Path(p) for p in paths]
    parents = {p.parent for p in paths}
    if len(parents) == 1:
        print(f"wrote {parents.pop()}/: " + ", ".join(p.name for p in paths), flush=True)
    else:
        print("wrote: " + ", ".join(str(p) for p in paths), flush=True)


def save_checkpoint(model, run_dir: Path, progress: dict) -> Path:
    """Write the checkpoint set of ``model`` (and its VecNormalize, if any) with ``progress``
    as ``run_dir/checkpoint/``, keeping the previous set as ``checkpoint.prev/``."""
    from stable_baselines3.common.vec_env import VecNormalize

    partial, current, previous = (run_dir / name for name in (PARTIAL, CHECKPOINT, PREVIOUS))
    shutil.rmtree(partial, ignore_errors=True)  # left by a run killed while writing
    partial.mkdir(parents=True)
    atomic_write(partial / MODEL, model.save)
    venv = model.get_env()
    if isinstance(venv, VecNormalize):  # plain arrays, never a pickle
        atomic_write(partial / STATS, lambda stream: save_statistics(venv, stream))
    sizes = {p.name: p.stat().st_size for p in partial.iterdir()}
    write_json(partial / PROGRESS, {**progress, "files": sizes})  # last: marks it complete
    if current.exists():
        shutil.rmtree(previous, ignore_errors=True)
        os.replace(current, previous)
    os.replace(partial, current)
    return current


def inspect_set(directory: Path) -> tuple[dict | None, str | None]:
    """``(progress, None)`` for a complete checkpoint set, ``(None, what is wrong)`` for
    another: its ``progress.json`` missing or unreadable, a file missing or of another size
    than ``progress.json`` records."""
    try:
        progress = json.loads((directory / PROGRESS).read_text())
        sizes = dict(progress["files"])
        int(progress["timesteps"])
    except FileNotFoundError:
        return None, f"no {PROGRESS}"
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return None, f"{PROGRESS} cannot be read"
    for name, size in sizes.items():
        path = directory / name
        if not path.is_file():
            return None, f"no {name}"
        if path.stat().st_size != size:
            return None, f"{name} has {path.stat().st_size:,} of its {size:,} bytes"
    return progress, None


def read_progress(directory: Path) -> dict | None:
    """``progress.json`` of a complete checkpoint set, or None if the set is incomplete."""
    return inspect_set(directory)[0]


def checkpoint_sets(run_dir: Path) -> list[tuple[Path, dict]]:
    """The complete checkpoint sets of a run, newest first, with their progress."""
    sets = []
    for name in (CHECKPOINT, PARTIAL, PREVIOUS):  # a kill between two renames leaves PARTIAL
        progress = read_progress(run_dir / name)
        if progress is not None:
            sets.append((run_dir / name, progress))
    return sorted(sets, key=lambda item: item[1]["timesteps"], reverse=True)


def damaged_sets(run_dir: Path) -> list[str]:
    """``checkpoint/`` and ``checkpoint.prev/`` when they exist but are not complete, each
    as ``name/ (what is wrong)``. Both are only ever renamed complete sets, so an
    incomplete one is damage (a disk, a copy, a hand), never a save in progress; an
    incomplete ``checkpoint.tmp/`` is one, and is not listed."""
    damaged = []
    for name in (CHECKPOINT, PREVIOUS):
        if (run_dir / name).exists():
            _, damage = inspect_set(run_dir / name)
            if damage is not None:
                damaged.append(f"{name}/ ({damage})")
    return damaged


def publish(run_dir: Path, checkpoint: Path) -> list[Path]:
    """Copy a checkpoint's model and statistics to the top of the run dir (atomically)."""
    written = []
    for name in (MODEL, STATS):
        if (checkpoint / name).exists():
            data = (checkpoint / name).read_bytes()
            atomic_write(run_dir / name, lambda stream, data=data: stream.write(data))
            written.append(run_dir / name)
    return written


LEGACY_STATS = "vecnormalize.pkl"  # the statistics of runs written before .npz: a pickle


def check_model_file(path: Path, env_id: str, env, where: str, what_to_do: str) -> None:
    """Refuse an unreadable model file, or one for another env id or other spaces."""
    check_model_matches(path, model_data(path, what_to_do), env_id, env, where)


def load_model(path: Path, env_id: str, venv, where: str, what_to_do: str, **kwargs):
    """``PPO.load(path)`` on the training envs ``venv`` once the file is readable and
    matches them: what ``--resume`` continues. It unpickles the zip's data (SB3's
    format): resuming a run trusts it."""
    from stable_baselines3 import PPO

    check_model_file(path, env_id, venv, where, what_to_do)
    with readable(path, what_to_do):
        model = PPO.load(path, env=venv, device="cpu", **kwargs)
    model.crawl_env_id = env_id
    return model


def load_training_normalizer(directory: Path, venv, what_to_do: str):
    """``venv`` wrapped in the VecNormalize of a checkpoint set (its ``vecnormalize.npz``,
    or for a run written before it, its pickle: resuming trusts the run), or ``venv`` if
    the set has none."""
    if (directory / STATS).exists():
        return load_statistics(directory / STATS, venv, True, what_to_do)
    if (directory / LEGACY_STATS).exists():
        from stable_baselines3.common.vec_env import VecNormalize

        with readable(directory / LEGACY_STATS, what_to_do):
            return VecNormalize.load(str(directory / LEGACY_STATS), venv)
    return venv


@contextlib.contextmanager
def readable(path: Path, what_to_do: str):
    """Turn any failure to read ``path`` into one line naming it and ``what_to_do``."""
    try:
        yield
    except UserError:
        raise
    except Exception as error:  # a torn zip, a bad pickle, a wrong JSON: all unreadable
        raise UnreadableFile(path, one_line(error), what_to_do) from error


def read_record(path: Path, what_to_do: str) -> dict:
    """A run file's JSON object (``baseline.json``, ``optimum.json``, ``eval.json``); one
    line naming the file and ``what_to_do`` if it is torn or not an object."""
    with readable(path, what_to_do):
        record = json.loads(Path(path).read_text())
        if not isinstance(record, dict):
            raise ValueError(f"a JSON {type(record).__name__}, not an object")
    return record


def trim_logs(run_dir: Path, timesteps: int) -> None:
    """Drop what was logged after ``timesteps``: TensorBoard events of later steps and
    ``eval_history.csv`` rows, so that a resumed run logs no step twice."""
    for events in sorted((run_dir / "tb").rglob("events.out.tfevents.*")):
        _trim_events(events, timesteps)
    keep_eval_rows(run_dir, lambda steps: steps <= timesteps)


def keep_eval_rows(run_dir: Path, keep) -> None:
    """Rewrite ``eval_history.csv`` with the rows whose timesteps ``keep(steps)`` accepts."""
    history = run_dir / "eval_history.csv"
    if history.exists():
        with open(history, newline="") as stream:
            reader = csv.DictReader(stream)
            rows = [row for row in reader if keep(int(row["timesteps"]))]
            fields = reader.fieldnames
        write_csv(history, rows, fields)


def _trim_events(path: Path, timesteps: int) -> None:
    """Rewrite one TensorBoard event file without the events after ``timesteps`` (and
    without a record torn by a kill); remove it if no summary is left."""
    from tensorboard.backend.event_processing.event_file_loader import RawEventFileLoader
    from tensorboard.compat.proto.event_pb2 import Event
    from tensorboard.summary.writer.record_writer import RecordWriter

    kept, summaries = [], 0
    for record in RawEventFileLoader(str(path)).Load():
        event = Event.FromString(record)
        if event.step <= timesteps:
            kept.append(record)
            summaries += event.HasField("summary")
    if summaries == 0:
        path.unlink()
        return
    buffer = io.BytesIO()
    writer = RecordWriter(buffer)
    for record in kept:
        writer.write(record)
    atomic_write(path, lambda stream: stream.write(buffer.getvalue()))


def load_run(path: Path, trust_pickles: bool = False):
    """Load a policy, its normalisation statistics (those next to it, if any) and the run's
    ``config.yaml``: ``(policy, obs_normalizer or None, config, run dir)``. ``path`` is a
    run dir (its ``model.zip``) or a model file in a run dir or in one of its checkpoint
    sets. The policy must be for the run's env id and spaces. Nothing in the files is
    executed (``crawl_agents.policies``); the pickled statistics of a run written before
    ``vecnormalize.npz`` are read only with ``trust_pickles``."""
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from crawl_agents.config import load_config, make_env  # the train extra (yaml)

    model_path = path / MODEL if path.is_dir() else path
    run_dir = next((d for d in model_path.parents if (d / "config.yaml").is_file()), None)
    if not model_path.is_file():
        raise UserError(f"no model at {model_path}; pass a run dir or a model .zip")
    if run_dir is None:
        raise UserError(f"no config.yaml next to {model_path} or above it: not in a run dir")
    with user_errors(str(run_dir / "config.yaml")):
        cfg = load_config(run_dir / "config.yaml")
    env = make_env(cfg.env_id, cfg.env_kwargs)
    what_to_do = (
        f"evaluate another copy ({run_dir}/model.zip, or the model.zip of its checkpoint/ or "
        f"checkpoint.prev/), or resume the run: crawl train --resume {run_dir}"
    )
    check_model_file(model_path, cfg.env_id, env, f"run {run_dir}", what_to_do)
    policy = load_policy(model_path, cfg, env, what_to_do)
    stats, legacy = model_path.parent / STATS, model_path.parent / LEGACY_STATS
    venv = DummyVecEnv([lambda: env])
    obs_normalizer = None
    if stats.exists():
        obs_normalizer = load_statistics(stats, venv, False, what_to_do)
    elif legacy.exists():
        if not trust_pickles:
            raise UserError(
                f"{legacy} is a pickle, which runs any code it holds when loaded (this run "
                f"was written before statistics were stored as {STATS}); if you trust its "
                f"source, pass --trust-pickles"
            )
        with readable(legacy, what_to_do):
            obs_normalizer = VecNormalize.load(str(legacy), venv)
        obs_normalizer.training = False
    return policy, obs_normalizer, cfg, run_dir
