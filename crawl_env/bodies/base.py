"""The body contract: what a task, the envs and the agents may ask of a batch of bodies.

A *body* is ``N`` simulated bodies stepped together: its parameters, its state, how an
action drives it (scaling, clipping done by the caller), one batched step of its physics,
and what can be measured of it (centroids, for the worm its heading and nodes). It knows
nothing of rewards or goals: a *task* (``crawl_env.tasks``) reads the measurements, and the
two together make the envs (``crawl_env.tasks.base.TaskCore``).

Its keywords are resolved once, by a pure function (``Body.configure``: ``worm_config``,
``sheet_config``), into a frozen *configuration* (``BodyConfig``): the physical parameters,
the actuation, the layout of the actions and the maps between actions and physical
controls. The body steps that configuration; code above the envs (``crawl_agents``) reads it
without building an env (``crawl_env.EnvEntry.configure``).

The body's observation is its proprioception: a *head* that comes first in the env's
observation (the worm's joint angles and rates; the sheet's band strains, contractions and
frictions) and a *tail* after the task's entries (the worm's wave and friction multipliers,
the sheet's contact-centroid offset). The split keeps the layout of the ids that existed
before the layer, entry for entry.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
from gymnasium import spaces

# The refinement that checks a result against the solver's accuracy (``crawl eval
# --verify``, the optimiser's report): this many times the substeps of a control interval,
# and, for a body whose step is solved by Newton's method, a tolerance this many times tighter.
REFINED_SUBSTEPS = 4
REFINED_TOLERANCE_DIVISOR = 100.0


def refined(n_substeps: int, newton_tol: float | None = None) -> dict:
    """The refinement rule, written once: the keywords ``n_substeps`` (times
    ``REFINED_SUBSTEPS``) and, if given, ``newton_tol`` (over ``REFINED_TOLERANCE_DIVISOR``)
    of the refined body."""
    keywords = {"n_substeps": REFINED_SUBSTEPS * n_substeps}
    if newton_tol is not None:
        keywords["newton_tol"] = newton_tol / REFINED_TOLERANCE_DIVISOR
    return keywords


@dataclass(frozen=True)
class TimeUnit:
    """How a body's time is written: after a duration (``over 50 s``), after a quantity per
    unit time (``L/s``) and on a plot's time axis (``t (s)``)."""

    name: str  # "s"
    per: str  # "/s"
    axis: str  # "t (s)"

    def rate(self, unit: str) -> str:
        """``unit`` per unit time: ``rate("L") == "L/s"``."""
        return f"{unit}{self.per}"


SECONDS = TimeUnit("s", "/s", "t (s)")


@dataclass(frozen=True)
class ActionBlock:
    """Entries ``[start, stop)`` of a body's action vector: each sets ``quantity`` of one
    ``element``, the first entry that of element number ``first`` (the worm's moments act at
    interior nodes ``1 .. n - 1``: ``first = 1``)."""

    quantity: str  # "moment", "friction", "contraction", "wave"
    element: str  # "interior node", "node", "band", "wave parameter"
    start: int
    stop: int
    first: int = 0

    @property
    def columns(self) -> slice:
        """The block's entries of an action, ``action[..., block.columns]``."""
        return slice(self.start, self.stop)

    @property
    def size(self) -> int:
        return self.stop - self.start


@runtime_checkable
class BodyConfig(Protocol):
    """A body's keywords resolved and validated once (what ``Body.configure`` returns).

    Attributes
    ----------
    params : the frozen physical parameters (``length`` and ``dt`` among them).
    n_substeps : solver steps per control interval.
    n_actions : the length of one body's action.
    action_layout : the ``ActionBlock``s of an action, in order, covering it.
    anisotropy : ``K = mu_n / mu_t`` of the friction law (NaN for a body without one).
    """

    params: object
    n_substeps: int
    n_actions: int
    action_layout: tuple[ActionBlock, ...]
    anisotropy: float

    def refined_keywords(self) -> dict:
        """The keywords that make the refined body (``refined``): merged over the body's
        keywords, they build the same body with a finer solver."""


@runtime_checkable
class Body(Protocol):
    """``N`` bodies of one kind; every array has a leading ``(N,)`` axis.

    Class attributes
    ----------------
    NAME : the body's name (``"worm"``), for tables and messages; code never branches on it.
    TIME_UNIT : how its time is written (``TimeUnit``; the worm's ``dt`` is in seconds).
    KEYWORD_RANGES : the range of every keyword of ``configure`` (``crawl_env.bodies.keywords``).
    configure : the pure function ``(**keywords) -> BodyConfig``; its signature *is* the
        body's list of keywords.

    Attributes
    ----------
    num : the batch size ``N``.
    config : the resolved configuration the body was built from.
    params : ``config.params``.
    action_space : one body's ``Box(-1, 1)`` action space.
    head_bounds, tail_bounds : ``(low, high)`` float arrays of the head and tail entries.
    centroid, previous_centroid : ``(N, 2)`` body centroid after and before the last step
        (equal after a reset); on a substrate with a friction field, the worm's is the
        field's contact centroid in chart coordinates (``bodies.worm``).
    contact_centroid : ``(N, 2)`` friction-weighted centroid after the last step.
    heading : ``(N, 2)`` tail-to-head unit vector, or None for a body without one.
    failed : ``(N,)`` bool: the last step could not be taken and the body kept its state.
    """

    NAME: str
    TIME_UNIT: TimeUnit
    KEYWORD_RANGES: dict
    num: int
    config: BodyConfig
    params: object
    action_space: spaces.Box
    head_bounds: tuple[np.ndarray, np.ndarray]
    tail_bounds: tuple[np.ndarray, np.ndarray]
    centroid: np.ndarray
    previous_centroid: np.ndarray
    contact_centroid: np.ndarray
    heading: np.ndarray | None
    failed: np.ndarray

    @staticmethod
    def configure(**keywords) -> BodyConfig:
        """Resolve and validate the body's keywords (``ValueError`` naming a bad one)."""

    def reset(self, index: int, rng: np.random.Generator) -> None:
        """Put body ``index`` at its start state (noise from ``rng``)."""

    def step(self, actions: np.ndarray) -> None:
        """Advance every body one control interval under checked, clipped ``actions``."""

    def observe(self, head: np.ndarray, tail: np.ndarray, rows: slice, moving: bool) -> None:
        """Write the head and tail entries of bodies ``rows`` (``moving``: after a step;
        otherwise after a reset, with no rates)."""

    def info(self, index: int | None = None) -> dict:
        """The body's diagnostics: ``(N, ...)`` arrays, or body ``index``'s values."""
