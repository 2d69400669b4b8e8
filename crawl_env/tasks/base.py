"""The task contract, and the core that puts a body and a task together.

A *task* turns a body's measurements into what an agent is asked to do: its own
observation entries (between the body's head and tail, see ``crawl_env.bodies.base``), the
reward of each step (with its terms in ``info``), termination, and its own reset state (a
goal). It also says what its progress is (``PROGRESS`` and ``progress_reading``: what
``crawl eval`` measures) and which summary statistics describe an evaluation of it
(``EVAL_STATISTICS``). ``TaskCore`` composes a body class and a task class into the *batch
core* that both the single env (a batch of one) and the native vector env step: one code
path.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
from gymnasium import spaces

from crawl_env.bodies.base import Body
from crawl_env.bodies.keywords import check_ranges
from crawl_env.physics.checks import check_action


@dataclass(frozen=True)
class Progress:
    """What a task's progress is called: ``crawl eval`` measures it as the change of the
    task's ``progress_reading`` over an episode (the return without bonus and cost terms)
    and its rate as that change per unit of the body's time (``TimeUnit``)."""

    quantity: str  # "displacement"
    unit: str  # "L"
    rate: str  # "speed": what progress per unit time is called


@runtime_checkable
class Task(Protocol):
    """What a body is asked to do, for ``N`` bodies at once.

    Class attributes
    ----------------
    NAME : the task's name (``"forward"``), for tables and messages; code never branches on it.
    KEYWORD_RANGES : the range of every keyword of ``__init__`` after ``body``.
    PROGRESS : what its progress is called (``Progress``).
    EVAL_STATISTICS : the summary statistics of an evaluation beyond progress and rate,
        named as ``crawl_agents.tasks.STATISTICS`` computes them (e.g. ``"goals"``: the
        success rate and median time to the goal); ``()`` for none.

    Attributes
    ----------
    obs_bounds : ``(low, high)`` of the task's observation entries.
    reward, terminated : ``(N,)`` of the last step (0 and False after a reset).
    """

    NAME: str
    KEYWORD_RANGES: dict
    PROGRESS: Progress
    EVAL_STATISTICS: tuple[str, ...]
    obs_bounds: tuple[np.ndarray, np.ndarray]
    reward: np.ndarray
    terminated: np.ndarray

    def progress_reading(self, index: int) -> float:
        """Body ``index``'s progress coordinate, in ``PROGRESS.unit``: its change over an
        episode is the progress (the displacement along +x: the centroid's x in body
        lengths)."""

    def reset(self, index: int, rng: np.random.Generator) -> None:
        """Reset the task's state of body ``index`` (the body is reset and measured)."""

    def observe(self, actions, obs: np.ndarray, rows: slice, moving: bool) -> None:
        """After the body has been measured: reward terms and termination of bodies
        ``rows`` (``moving``: after a step of ``actions``, clipped; otherwise after a reset)
        and their task entries into ``obs``."""

    def info(self, index: int | None = None) -> dict:
        """The reward terms and task state: ``(N, ...)`` arrays or body ``index``'s values."""


def parameters(cls, skip: int) -> dict[str, inspect.Parameter]:
    """The keyword parameters of ``cls.__init__`` after its first ``skip`` ones."""
    return dict(list(inspect.signature(cls.__init__).parameters.items())[skip:])


def body_keywords(body_class) -> dict[str, inspect.Parameter]:
    """A body's keywords with their defaults: the signature of ``body_class.configure``."""
    return dict(inspect.signature(body_class.configure).parameters)


def keyword_parameters(core_class) -> dict[str, inspect.Parameter]:
    """A batch core's keywords with their defaults: the body's, then the task's (its
    ``__init__`` after ``body``)."""
    return {**body_keywords(core_class.body_class), **parameters(core_class.task_class, 2)}


class TaskCore:
    """``body_class`` and ``task_class`` composed into a batch core of ``num`` envs.

    The keywords are the body's (``body_class(num, **...)``, those of its ``configure``) and
    the task's (``task_class(body, **...)``). Buffers (read them, do not keep references across
    steps): ``obs: (N, n_obs) float32`` (body head, task entries, body tail), ``reward``,
    ``terminated`` and ``failed: (N,)``. The parts of ``obs`` are taken by their column
    slices at each use, never kept as views: a copy of the core (``copy.deepcopy``,
    ``pickle``) would cut a view from the array it copies (``tests/envs/test_copies.py``).
    """

    body_class: type
    task_class: type
    KEYWORD_RANGES: dict  # the body's and the task's, set for each subclass

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        cls.KEYWORD_RANGES = {**cls.body_class.KEYWORD_RANGES, **cls.task_class.KEYWORD_RANGES}

    @classmethod
    def keywords(cls) -> list[str]:
        """Every keyword, the body's then the task's."""
        return list(keyword_parameters(cls))

    def __init__(self, num: int = 1, **kwargs):
        check_ranges(self.KEYWORD_RANGES, kwargs)  # every range before any check across them
        task_names = parameters(self.task_class, 2)
        task_kwargs = {k: kwargs.pop(k) for k in list(kwargs) if k in task_names}
        self.body: Body = self.body_class(num, **kwargs)
        self.task: Task = self.task_class(self.body, **task_kwargs)
        self.params = self.body.params
        self.num = self.body.num
        self.single_action_space = self.body.action_space
        parts = (self.body.head_bounds, self.task.obs_bounds, self.body.tail_bounds)
        low = np.concatenate([part[0] for part in parts]).astype(np.float32)
        high = np.concatenate([part[1] for part in parts]).astype(np.float32)
        self.single_observation_space = spaces.Box(low, high, dtype=np.float32)
        self.obs = np.zeros((self.num, low.size), dtype=np.float32)
        n_head, n_task = self.body.head_bounds[0].size, self.task.obs_bounds[0].size
        self._head = slice(0, n_head)  # the columns of each part of obs
        self._task = slice(n_head, n_head + n_task)
        self._tail = slice(n_head + n_task, low.size)
        self._observe(slice(None), None, moving=False)

    @property
    def reward(self) -> np.ndarray:
        return self.task.reward

    @property
    def terminated(self) -> np.ndarray:
        return self.task.terminated

    @property
    def failed(self) -> np.ndarray:
        return self.body.failed

    def reset(self, index: int, rng: np.random.Generator) -> None:
        """Put env ``index`` at its start state (the body's noise, then the task's draws,
        from ``rng``)."""
        self.body.reset(index, rng)
        row = slice(index, index + 1)
        self.body.observe(self.obs[row, self._head], self.obs[row, self._tail], row, moving=False)
        self.task.reset(index, rng)
        self.task.observe(None, self.obs[row, self._task], row, moving=False)

    def step(self, actions, checked: bool = False) -> None:
        """Advance every env one step under ``actions: (N, n_act)``: checked and clipped
        here unless ``checked`` (the caller ran ``check_action`` already)."""
        a = (
            actions
            if checked
            else check_action(actions, (self.num, *self.single_action_space.shape))
        )
        self.body.step(a)
        self._observe(slice(None), a, moving=True)

    def info(self, index: int | None = None) -> dict:
        """The task's reward terms and the body's diagnostics, ``(N, ...)`` or env
        ``index``'s."""
        return {**self.task.info(index), **self.body.info(index)}

    def _observe(self, rows: slice, actions, moving: bool) -> None:
        self.body.observe(self.obs[rows, self._head], self.obs[rows, self._tail], rows, moving)
        self.task.observe(actions, self.obs[rows, self._task], rows, moving)
