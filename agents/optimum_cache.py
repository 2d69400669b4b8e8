"""The optimal periodic gait ``crawl eval`` compares a worm's policy with, computed once per
worm (about a minute on 2 cores) and kept.

The optimum is the worm's without lifting, in moment space: every node in full contact, so
it bounds the policies of every action mode (a lifting worm can beat it). It depends on
what the env id and its keywords resolve to (``crawl_env.EnvEntry.configure``): the worm's
physics (``WormParams``, the solver's settings included), its substrate (every number the
kernels read of it, hashed; absent on flat, uniform ground), ``max_moment``, and the id's
episode length, which the search ranks its gaits over. That is its key (``optimum_key``):
the wave mode's and the lifting's keywords do not change it, the id's registration
keywords do. A record is found in the run dir (``optimum.json``) or in the user cache
(``$XDG_CACHE_HOME/crawl-env/optimum/<hash of the key>.json``) when it is an optimum
without lifting of the same key; otherwise computed and stored in both.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
from pathlib import Path

import numpy as np

from crawl_agents.optimize import periodic_optimum, speed_of, tile, worm_setup
from crawl_agents.phases import phase
from crawl_agents.runfiles import read_record, write_json
from crawl_env import entry_of
from crawl_env.bodies.worm import WormBody
from crawl_env.tasks.forward import Forward

NO_LIFTING = {"action_mode": "moments", "friction_control": False}  # the optimum's worm


def applies(env_id: str) -> bool:
    """Whether the env has this optimum: a worm (the adjoint's body) crawling forward on one
    ground (not one drawn per episode)."""
    entry = entry_of(env_id)
    if not (issubclass(entry.body_class, WormBody) and issubclass(entry.task_class, Forward)):
        return False
    return not entry.configure().ground_is_drawn


def optimum_key(env_id: str, env_kwargs: dict) -> dict:
    """What the optimum of ``env_id`` built with ``env_kwargs`` depends on."""
    config, steps = worm_setup(env_id, {**env_kwargs, **NO_LIFTING})
    key = {"params": dataclasses.asdict(config.params), "max_moment": config.max_moment,
           "episode_steps": steps}  # fmt: skip
    if not config.substrate.is_trivial:  # flat ground keeps the keys stored before substrates
        packed = config.substrate.kernel_array().tobytes()
        key["substrate"] = hashlib.sha1(packed).hexdigest()
    return key


def cache_dir() -> Path:
    """Where optima are kept across run dirs: ``$XDG_CACHE_HOME/crawl-env/optimum``."""
    root = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(root) / "crawl-env" / "optimum"


def cache_path(key: dict) -> Path:
    """The user-cache file of the optimum of ``key`` (``optimum_key``)."""
    text = json.dumps(key, sort_keys=True)
    return cache_dir() / f"{hashlib.sha1(text.encode()).hexdigest()[:16]}.json"


def record_key(record: dict) -> dict | None:
    """The key of a stored optimum (from its own ``env_id`` and ``env_kwargs``), or None
    for a record that is not an optimum without lifting of a registered worm."""
    if record.get("kind") != "worm-periodic" or record.get("lifting"):
        return None
    try:
        return optimum_key(record["env_id"], record.get("env_kwargs", {}))
    except (KeyError, TypeError, ValueError):
        return None


def load_or_compute_optimum(run_dir: Path | None, env_id: str, env_kwargs: dict) -> dict:
    """The periodic optimum of the env's worm: ``run_dir/optimum.json`` when it is this
    worm's, else the user cache, else computed and stored in both."""
    key = optimum_key(env_id, env_kwargs)
    cached = cache_path(key)
    local = run_dir / "optimum.json" if run_dir is not None else None
    for path in (local, cached):
        if path is not None and path.exists():
            record = read_record(path, "delete it to compute the optimum again")
            if record_key(record) == key:
                break
    else:
        with phase("computing the optimal periodic gait of this worm (once per worm; about a "
                   "minute on 2 cores)", announce_after=0.0):  # fmt: skip
            record = periodic_optimum(env_id, {**env_kwargs, **NO_LIFTING}, log=lambda *_: None)
        cached.parent.mkdir(parents=True, exist_ok=True)
        write_json(cached, record)  # atomically, as every run file
    if local is not None and not local.exists():
        write_json(local, record)
    return record


def optimum_over(run_dir: Path | None, env_id: str, env_kwargs: dict, seconds: float) -> dict:
    """The optimal periodic gait's speed over ``seconds`` from the straight start, as
    ``crawl eval`` reports it: ``optimum_gait`` (period), ``optimum_speed``."""
    record = load_or_compute_optimum(run_dir, env_id, env_kwargs)
    speed = record["speed"]
    if abs(seconds - record["seconds"]) > 1e-9:
        config, _ = worm_setup(env_id, {**env_kwargs, **NO_LIFTING})
        steps = int(round(seconds / config.params.dt))
        speed = speed_of(config, tile(np.asarray(record["theta"]), steps))
    return {"optimum_gait": {"period": record["period"]}, "optimum_speed": speed}
