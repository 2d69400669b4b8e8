"""crawl-env: Gymnasium environments for crawling on viscous substrates.

Importing the package registers its environment ids with Gymnasium (idempotently):

=============================  =========  =======  =======================================
id                             body       task     what it is
=============================  =========  =======  =======================================
``crawl_env/Worm-v0``          worm       forward  the overdamped worm driven by bending
                                                   moments (Example 2)
``crawl_env/WormWave-v1``      worm       forward  the same worm, actions are
                                                   travelling-wave parameters
``crawl_env/WormLift-v0``      worm       forward  the worm of ``Worm-v0`` that also sets
                                                   the friction of every node (lifting,
                                                   ``friction_control=True``)
``crawl_env/Sheet-v0``         sheet      forward  the contractile finite-element sheet
                                                   (Example 1)
``crawl_env/WormTurn-v0``      worm       turn     the worm rewarded for its rotation
``crawl_env/WormGoal-v0``      worm       goal     the worm steering to a goal point
=============================  =========  =======  =======================================

Each entry of the table (``ENV_SPECS``) derives its body and task from its env class's batch
core (``EnvEntry.core_class``); ``body_of(env_id)`` and ``task_of(env_id)`` name them,
``entry_of(env_id).configure(env_kwargs)`` resolves the body's configuration, and
``id_for(body_class, task_class)`` finds the id that puts a body to a task.

The physics follows J. J. Munoz, L. Condamin and D. Doste, *On the net displacement of
contact surface centroid in contractile bodies*: under homogeneous isotropic viscous
friction no actuation moves the contact centroid; propulsion needs anisotropic friction
or friction that changes in space or time. See ``crawl_env.physics`` for the conventions.
"""

from __future__ import annotations

import functools
import importlib
from typing import NamedTuple

import gymnasium as gym

from crawl_env.bodies.keywords import check_keyword_names
from crawl_env.tasks.base import body_keywords

__version__ = "0.3.0"


class EnvEntry(NamedTuple):
    """One registered id. Its body and task are those of its env class's batch core
    (``core_class``, a ``crawl_env.tasks.base.TaskCore``): the one place that says what the
    id simulates, for code that depends on it (``crawl_agents`` asks the body and the task for
    their time unit, their progress, their refinement, their configuration ...)."""

    id: str
    entry_point: str
    vector_entry_point: str | None
    kwargs: dict
    max_episode_steps: int

    @property
    def env_class(self) -> type:
        """The single env's class (imported from ``entry_point``)."""
        return _load(self.entry_point)

    @property
    def core_class(self) -> type:
        """The batch core of the id: its ``body_class`` and ``task_class``."""
        return self.env_class.core_class

    @property
    def body_class(self) -> type:
        return self.core_class.body_class

    @property
    def task_class(self) -> type:
        return self.core_class.task_class

    @property
    def body(self) -> str:
        """The body's name (``"worm"``, ``"sheet"``)."""
        return self.body_class.NAME

    @property
    def task(self) -> str:
        """The task's name (``"forward"``, ``"turn"``, ``"goal"``)."""
        return self.task_class.NAME

    def configure(self, env_kwargs: dict | None = None):
        """The body's resolved configuration (``crawl_env.bodies.base.BodyConfig``) of the id
        built with ``env_kwargs`` over its registration's kwargs, without building an env;
        ``TypeError`` for a keyword the id does not take, ``ValueError`` for a value out of
        its range."""
        keywords = {**self.kwargs, **(env_kwargs or {})}
        check_keyword_names(self.env_class.__name__, self.core_class, keywords, ("render_mode",))
        names = body_keywords(self.body_class)
        return self.body_class.configure(**{k: v for k, v in keywords.items() if k in names})


@functools.cache
def _load(entry_point: str) -> type:
    module, name = entry_point.split(":")
    return getattr(importlib.import_module(module), name)


ENV_SPECS: tuple[EnvEntry, ...] = (
    EnvEntry("crawl_env/Worm-v0", "crawl_env.envs.worm:WormEnv", "crawl_env.vector:WormVectorEnv",
             {}, 1000),
    EnvEntry("crawl_env/WormWave-v1", "crawl_env.envs.worm:WormEnv",
             "crawl_env.vector:WormVectorEnv", {"action_mode": "wave"}, 1000),
    EnvEntry("crawl_env/WormLift-v0", "crawl_env.envs.worm:WormEnv",
             "crawl_env.vector:WormVectorEnv", {"friction_control": True}, 1000),
    EnvEntry("crawl_env/Sheet-v0", "crawl_env.envs.sheet:SheetEnv",
             "crawl_env.vector:SheetVectorEnv", {}, 200),
    EnvEntry("crawl_env/WormTurn-v0", "crawl_env.envs.worm_turn:WormTurnEnv",
             "crawl_env.vector:WormTurnVectorEnv", {}, 1000),
    EnvEntry("crawl_env/WormGoal-v0", "crawl_env.envs.worm_goal:WormGoalEnv",
             "crawl_env.vector:WormGoalVectorEnv", {}, 1000),
)  # fmt: skip


def register_envs() -> None:
    """Register every crawl_env id with Gymnasium; calling it again changes nothing."""
    for entry in ENV_SPECS:
        if entry.id not in gym.registry:
            gym.register(
                id=entry.id,
                entry_point=entry.entry_point,
                vector_entry_point=entry.vector_entry_point,
                kwargs=dict(entry.kwargs),
                max_episode_steps=entry.max_episode_steps,
            )


def entry_of(env_id: str) -> EnvEntry:
    """The entry of a crawl_env id, or of any id registered with Gymnasium whose env class
    has a batch core (``core_class``: a new task or body registered outside the table);
    ``ValueError`` for others."""
    for entry in ENV_SPECS:
        if entry.id == env_id:
            return entry
    spec = gym.registry.get(env_id)
    if spec is not None and isinstance(spec.entry_point, str):
        entry = EnvEntry(env_id, spec.entry_point, spec.vector_entry_point, dict(spec.kwargs),
                         spec.max_episode_steps)  # fmt: skip
        if hasattr(entry.env_class, "core_class"):
            return entry
    known = ", ".join(entry.id for entry in ENV_SPECS)
    raise ValueError(f"env_id {env_id!r} is not a crawl_env id; known: {known}")


def body_of(env_id: str) -> str:
    """The body's name (``"worm"`` or ``"sheet"``) of a crawl_env id; ``ValueError`` for
    others."""
    return entry_of(env_id).body


def task_of(env_id: str) -> str:
    """The task's name (``"forward"``, ``"turn"`` or ``"goal"``) of a crawl_env id;
    ``ValueError`` for others."""
    return entry_of(env_id).task


def id_for(body_class: type, task_class: type) -> str:
    """The id that puts ``body_class`` to ``task_class`` with no keywords of its own (the
    first such entry of ``ENV_SPECS``): e.g. the worm crawling forward is ``Worm-v0``."""
    for entry in ENV_SPECS:
        if not entry.kwargs and (entry.body_class, entry.task_class) == (body_class, task_class):
            return entry.id
    raise ValueError(f"no crawl_env id puts {body_class.__name__} to {task_class.__name__}")


def __getattr__(name: str):
    """``BODIES`` and ``TASKS``: the names of the bodies and tasks of the ids, derived from
    their cores on first use (importing every env module)."""
    if name == "BODIES":
        return tuple(dict.fromkeys(entry.body for entry in ENV_SPECS))
    if name == "TASKS":
        return tuple(dict.fromkeys(entry.task for entry in ENV_SPECS))
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


register_envs()

ENV_IDS: tuple[str, ...] = tuple(entry.id for entry in ENV_SPECS)

__all__ = [
    "BODIES",
    "ENV_IDS",
    "ENV_SPECS",
    "TASKS",
    "EnvEntry",
    "body_of",
    "entry_of",
    "id_for",
    "register_envs",
    "task_of",
    "__version__",
]
