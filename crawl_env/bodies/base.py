"""The body contract: what a task and the envs may ask of a batch of bodies.

A *body* is ``N`` simulated bodies stepped together: its parameters, its state, how an
action drives it (scaling, clipping done by the caller), one batched step of its physics,
and what can be measured of it (centroids, for the worm its heading and nodes). It knows
nothing of rewards or goals: a *task* (``crawl_env.tasks``) reads the measurements, and the
two together make the envs (``crawl_env.tasks.base.TaskCore``).

The body's observation is its proprioception: a *head* that comes first in the env's
observation (the worm's joint angles and rates; the sheet's band strains, contractions and
frictions) and a *tail* after the task's entries (the worm's wave and friction multipliers,
the sheet's contact-centroid offset). The split keeps the layout of the ids that existed
before the layer, entry for entry.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np
from gymnasium import spaces


@runtime_checkable
class Body(Protocol):
    """``N`` bodies of one kind; every array has a leading ``(N,)`` axis.

    Attributes
    ----------
    num : the batch size ``N``.
    params : the frozen physical parameters (``length`` and ``dt`` among them).
    action_space : one body's ``Box(-1, 1)`` action space.
    head_bounds, tail_bounds : ``(low, high)`` float arrays of the head and tail entries.
    centroid, previous_centroid : ``(N, 2)`` body centroid after and before the last step
        (equal after a reset).
    contact_centroid : ``(N, 2)`` friction-weighted centroid after the last step.
    heading : ``(N, 2)`` tail-to-head unit vector, or None for a body without one.
    failed : ``(N,)`` bool: the last step could not be taken and the body kept its state.
    KEYWORD_RANGES : the range of every keyword of ``__init__`` (``crawl_env.bodies.keywords``).
    """

    num: int
    params: object
    action_space: spaces.Box
    head_bounds: tuple[np.ndarray, np.ndarray]
    tail_bounds: tuple[np.ndarray, np.ndarray]
    centroid: np.ndarray
    previous_centroid: np.ndarray
    contact_centroid: np.ndarray
    heading: np.ndarray | None
    failed: np.ndarray
    KEYWORD_RANGES: dict

    def reset(self, index: int, rng: np.random.Generator) -> None:
        """Put body ``index`` at its start state (noise from ``rng``)."""

    def step(self, actions: np.ndarray) -> None:
        """Advance every body one control interval under checked, clipped ``actions``."""

    def observe(self, head: np.ndarray, tail: np.ndarray, rows: slice, moving: bool) -> None:
        """Write the head and tail entries of bodies ``rows`` (``moving``: after a step;
        otherwise after a reset, with no rates)."""

    def info(self, index: int | None = None) -> dict:
        """The body's diagnostics: ``(N, ...)`` arrays, or body ``index``'s values."""
