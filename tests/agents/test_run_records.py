"""The JSON records of a run dir (``baseline.json``, ``optimum.json``, ``eval.json``): a torn
one is one line naming it, the optimum cache is never left torn, ``crawl eval --json``
prints one document on stdout, and a verified evaluation is not replaced by an unverified
one."""

from __future__ import annotations

import builtins
import errno
import io
import json
from pathlib import Path

import pytest

from crawl_agents import optimum_cache
from crawl_agents.cli import main
from tests.agents.helpers import OPTIMUM, TINY
from tests.agents.test_cli import one_line_error


@pytest.mark.parametrize("name", ["baseline.json", "optimum.json"])
def test_a_truncated_record_is_one_line_naming_it(run_dir, name, capsys):
    path = run_dir / name
    path.write_text(path.read_text()[:20])
    message = one_line_error(["eval", str(run_dir), "--episodes", "1"], capsys)
    assert str(path) in message and "delete it" in message


def test_a_record_that_is_no_object_is_one_line_naming_it(run_dir, capsys):
    (run_dir / "baseline.json").write_text("[1, 2]")
    message = one_line_error(["eval", str(run_dir), "--episodes", "1"], capsys)
    assert f"{run_dir / 'baseline.json'}" in message and "not an object" in message


def test_a_full_disk_leaves_no_torn_optimum_in_the_cache(tmp_path, monkeypatch):
    """The disk fills up half-way through writing the computed optimum: the cache holds no
    file that a later ``crawl eval`` would read as a torn optimum."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    real_open, cache = builtins.open, tmp_path / "cache"

    class FullDisk(io.BytesIO):
        def write(self, data):
            raise OSError(errno.ENOSPC, "No space left on device")

    def filling_open(path, mode="r", *args, **kwargs):
        if "w" in mode and Path(path).is_relative_to(cache):
            real_open(path, mode, *args, **kwargs).write(b'{"kind": "worm-peri')  # half
            return FullDisk()
        return real_open(path, mode, *args, **kwargs)

    def optimum(*_args, **_kwargs):
        monkeypatch.setattr(builtins, "open", filling_open)
        monkeypatch.setattr(io, "open", filling_open)
        return dict(OPTIMUM)

    monkeypatch.setattr(optimum_cache, "periodic_optimum", optimum)
    with pytest.raises(OSError, match="No space left"):
        optimum_cache.load_or_compute_optimum(None, TINY["env_id"], {})
    monkeypatch.undo()
    assert [p.name for p in cache.rglob("*") if p.is_file()] == []


def test_eval_json_prints_one_document_on_stdout_and_its_messages_on_stderr(
    run_dir, tmp_path, monkeypatch, capsys
):
    """The optimum is not cached: computing it is said on stderr, not before the JSON."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "empty-cache"))
    (run_dir / "optimum.json").unlink()
    monkeypatch.setattr(optimum_cache, "periodic_optimum", lambda *a, **k: dict(OPTIMUM))
    main(["eval", str(run_dir), "--episodes", "1", "--json"])
    out, err = capsys.readouterr()
    assert json.loads(out)["env_id"] == TINY["env_id"]
    assert "computing the optimal periodic gait" in err and "wrote" in err


def test_a_verified_evaluation_is_not_replaced_by_an_unverified_one(run_dir, capsys):
    main(["eval", str(run_dir), "--episodes", "1", "--no-optimum", "--verify"])
    verified = (run_dir / "eval.json").read_text()
    main(["eval", str(run_dir), "--episodes", "1", "--no-optimum"])
    out = capsys.readouterr().out
    assert (run_dir / "eval.json").read_text() == verified
    assert "verify_relative_change" not in json.loads(
        (run_dir / "eval_unverified.json").read_text()
    )
    assert "holds a verified evaluation: kept" in out
    main(["eval", str(run_dir), "--episodes", "2", "--no-optimum", "--verify"])
    assert json.loads((run_dir / "eval.json").read_text())["episodes"] == 2  # verified: replaced
