"""A Gymnasium ``Env`` over a batch core of one body: what every crawl_env env shares.

A batch core (``crawl_env.tasks.base.TaskCore``: a body and a task) steps ``N`` bodies at
once and owns the spaces, the action scaling, the observation, the reward and the episode
ends; ``crawl_env.vector`` runs it for ``N`` envs, this class for one. The two can
therefore not drift apart.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium.error import ResetNeeded

from crawl_env.bodies.keywords import check_keyword_names
from crawl_env.physics.checks import check_action


class SingleBodyEnv(gym.Env):
    """``gym.Env`` over ``core_class(1, **kwargs)``; subclasses set ``core_class`` and draw."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 20}
    core_class: type

    def __init__(self, render_mode: str | None = None, **kwargs):
        check_keyword_names(type(self).__name__, self.core_class, kwargs, ("render_mode",))
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.render_mode = render_mode
        self._batch = self.core_class(1, **kwargs)
        self._needs_reset = True
        self.params = self._batch.params
        self.action_space = self._batch.single_action_space
        self.observation_space = self._batch.single_observation_space
        self._track: list[np.ndarray] = []  # centroid history, kept when rendering

    @property
    def body(self):
        """The batch of one body (``crawl_env.bodies``) this env steps."""
        return self._batch.body

    @property
    def task(self):
        """The task (``crawl_env.tasks``) this env rewards."""
        return self._batch.task

    @property
    def n_substeps(self) -> int:
        """Implicit solver steps per control interval (the ``n_substeps`` keyword)."""
        return self._batch.body.n_substeps

    @property
    def centroid(self) -> np.ndarray:
        """A copy of the body centroid, ``(2,)``."""
        return self._batch.body.centroid[0].copy()

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self._batch.reset(0, self.np_random)
        self._needs_reset = False
        self._track = [self.centroid] if self.render_mode else []
        return self._batch.obs[0].copy(), self._info()

    def step(self, action):
        """A step; ``terminated`` comes from the task (a goal reached), ``truncated`` is True
        when the body's implicit step failed (its state is then the last valid one, and
        ``info["solver_failed"]`` is True); the time limit is the registration's."""
        if self._needs_reset:
            raise ResetNeeded(f"{type(self).__name__}.step() before reset(): call reset() first")
        self._batch.step(check_action(action, self.action_space.shape)[None], checked=True)
        if self.render_mode:
            self._track.append(self.centroid)
        return (
            self._batch.obs[0].copy(),
            float(self._batch.reward[0]),
            bool(self._batch.terminated[0]),
            bool(self._batch.failed[0]),
            self._info(),
        )

    def _caption(self, time_unit: str) -> str | None:
        """``t = ... travelled ... L`` since the reset, for ``render`` (None before it)."""
        if not self._track:
            return None
        elapsed = (len(self._track) - 1) * self.params.dt
        travelled = (self._track[-1][0] - self._track[0][0]) / self.params.length
        return f"t = {elapsed:.2f}{time_unit}   travelled {travelled:+.3f} L"

    def _info(self) -> dict:
        return self._batch.info(0)
