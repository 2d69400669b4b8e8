"""Native batched vector envs: one array computation steps every env of the batch.

``gym.make_vec("crawl_env/Worm-v0", num_envs=N)`` returns a :class:`WormVectorEnv`,
``gym.make_vec("crawl_env/Sheet-v0", num_envs=N)`` a :class:`SheetVectorEnv`, and the worm's
other tasks :class:`WormTurnVectorEnv` and :class:`WormGoalVectorEnv` (the ids register
them as their ``vector_entry_point``): the worms, or the sheets, are stepped
together by the batched physics kernel (``advance`` for the worm, ``Sheet.step_batch`` for
the sheet: shared stiffness, per-sheet friction), with no Python loop over envs, and the
result is the same, to round-off, as ``SyncVectorEnv`` over single envs with the same seeds
and actions (``tests/envs/test_vector.py``). The time limit (``max_episode_steps``, from the
registration) is applied inside.

Autoreset follows ``autoreset_mode`` as ``SyncVectorEnv`` does (``tests/envs/
test_autoreset.py``): ``SAME_STEP``, the default, resets a finished env within the step that
ends it (the returned observation is the new episode's first, ``info["final_obs"]`` and
``info["final_info"]`` hold the last ones); ``NEXT_STEP`` (``SyncVectorEnv``'s default, which
Gymnasium's vector observation wrappers such as ``NormalizeObservation`` require) returns
the last observation and resets on the following step, ignoring that step's action and
returning reward 0; ``DISABLED`` leaves it to ``reset(options={"reset_mask": ...})``. The
default is ``SAME_STEP`` because every step then returns an observation of a live episode,
which is what Stable-Baselines3's ``VecEnv`` (and so ``SB3VecEnv`` and ``crawl train``)
expects, and what these envs have always done.

:class:`SB3VecEnv` presents any such vector env to Stable-Baselines3 as a ``VecEnv``
(``terminal_observation`` and ``TimeLimit.truncated`` in the infos), so PPO collects its
rollouts from the batched simulator; ``VecNormalize`` and ``VecMonitor`` stack on top.
"""

from __future__ import annotations

import os
from typing import Any

import numba
import numpy as np
from gymnasium.error import ResetNeeded
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from crawl_env.bodies.keywords import check_keyword_names
from crawl_env.envs.sheet import SheetForward
from crawl_env.envs.worm import WormForward
from crawl_env.envs.worm_goal import WormGoal
from crawl_env.envs.worm_turn import WormTurn
from crawl_env.physics.checks import check_int


def start_thread_pool() -> None:
    """Start numba's threads, which step batches of 4 bodies or more, sleeping between
    parallel regions; ``os.environ`` is left as it was.

    On its OpenMP threading layer, numba's threads spin for a while after each region by
    default, and a second process on the same cores then runs against them (measured: a
    batch of 16 worms stepped 6x slower beside another busy process, no slower than alone
    with the passive policy). OpenMP reads ``OMP_WAIT_POLICY`` once, when numba starts its
    threads, so it is set to ``PASSIVE`` for that moment only, unless the user chose a
    policy; torch's OpenMP, loaded as a library of its own, is not touched. Nothing
    changes once numba's threads run (started by the user's own parallel code, say)."""
    try:
        numba.threading_layer()  # raises until numba's threads are started
        return
    except ValueError:
        pass
    chosen = "OMP_WAIT_POLICY" in os.environ
    if not chosen:
        os.environ["OMP_WAIT_POLICY"] = "PASSIVE"
    try:
        numba.get_num_threads()  # starts the threads
    finally:
        if not chosen:
            del os.environ["OMP_WAIT_POLICY"]


class BatchVectorEnv(VectorEnv):
    """A ``VectorEnv`` over a *batch core*: an object stepping ``N`` bodies at once.

    The core (``crawl_env.tasks.base.TaskCore``: a body and a task) provides
    ``single_action_space``, ``single_observation_space``, ``reset(index, rng)``,
    ``step(actions)``, the buffers ``obs (N, ...)``, ``reward (N,)``, ``terminated (N,)``
    (the task's: a goal reached) and ``failed (N,)`` (a body whose step failed kept its
    state), and ``info() -> dict`` of ``(N, ...)`` arrays; ``num`` is the batch size.
    Episodes end when the task terminates them, when a body's step failed (only that slot;
    ``info["solver_failed"]`` says why), and after ``max_episode_steps`` (truncated); a
    finished env is reset as ``autoreset_mode`` says (the module docstring).
    """

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": []}

    def __init__(
        self,
        core,
        max_episode_steps: int | None = None,
        autoreset_mode: AutoresetMode | str = AutoresetMode.SAME_STEP,
    ):
        start_thread_pool()
        self.metadata = {**type(self).metadata, "autoreset_mode": _autoreset_mode(autoreset_mode)}
        self.core = core
        self.num_envs = core.num
        if max_episode_steps is not None:
            max_episode_steps = check_int("max_episode_steps", max_episode_steps, 1)
        self.max_episode_steps = max_episode_steps
        self.single_action_space = core.single_action_space
        self.single_observation_space = core.single_observation_space
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self._elapsed = np.zeros(self.num_envs, dtype=np.int64)
        self._rngs: list[np.random.Generator | None] = [None] * self.num_envs
        self._needs_reset = np.ones(self.num_envs, dtype=bool)
        self._ended = np.zeros(self.num_envs, dtype=bool)  # NEXT_STEP: reset at the next step

    @property
    def autoreset_mode(self) -> AutoresetMode:
        return self.metadata["autoreset_mode"]

    def reset(self, *, seed: int | list[int | None] | None = None, options: dict | None = None):
        """Reset every env, or those of ``options["reset_mask"]``; env ``i`` is seeded with
        ``seed + i`` (an int) or ``seed[i]`` (a list), as ``SyncVectorEnv`` does."""
        super().reset(seed=seed if isinstance(seed, int) else None)
        n = self.num_envs
        if seed is None:
            seeds: list[int | None] = [None] * n
        elif isinstance(seed, int):
            seeds = [seed + i for i in range(n)]
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise ValueError(f"seed must be an int or a list of {n} seeds, got {len(seeds)}")
        mask = np.ones(n, dtype=bool)
        if options and "reset_mask" in options:
            mask = np.asarray(options["reset_mask"], dtype=bool)
            if mask.shape != (n,):
                raise ValueError(f"reset_mask must have shape ({n},), got {mask.shape}")
        for i in np.flatnonzero(mask):
            if seeds[i] is not None or self._rngs[i] is None:
                self._rngs[i], _ = seeding.np_random(seeds[i])
            self._restart(i)
        self._needs_reset[mask] = False
        self._ended[mask] = False
        return self.core.obs.copy(), self._with_masks(self.core.info())

    def step(self, actions):
        if self._needs_reset.any():
            raise ResetNeeded(
                f"{type(self).__name__}.step() before reset() of env(s) "
                f"{np.flatnonzero(self._needs_reset).tolist()}: call reset() first (or "
                "reset(options={'reset_mask': mask}) for those envs alone)"
            )
        self.core.step(actions)
        self._elapsed += 1
        for i in np.flatnonzero(self._ended):  # NEXT_STEP: the step that starts them again
            self._restart(i)
        terminated = self.core.terminated.copy()
        truncated = self.core.failed & ~terminated
        if self.max_episode_steps is not None:
            truncated |= self._elapsed >= self.max_episode_steps
        rewards = self.core.reward.copy()
        info = self.core.info()
        ended = terminated | truncated
        if self.autoreset_mode == AutoresetMode.NEXT_STEP:
            self._ended = ended
        elif self.autoreset_mode == AutoresetMode.DISABLED:
            self._needs_reset |= ended
        done = np.flatnonzero(ended) if self.autoreset_mode == AutoresetMode.SAME_STEP else []
        if len(done):
            final_obs = np.full(self.num_envs, None, dtype=object)
            for i in done:
                final_obs[i] = self.core.obs[i].copy()
            final_info = {key: value.copy() for key, value in info.items()}
            for i in done:
                self._restart(i)
            info = self.core.info()
            mask = np.zeros(self.num_envs, dtype=bool)
            mask[done] = True
            info = self._with_masks(info)
            info["final_obs"], info["_final_obs"] = final_obs, mask
            info["final_info"] = self._with_masks(final_info, mask)
            info["_final_info"] = mask.copy()
        else:
            info = self._with_masks(info)
        return self.core.obs.copy(), rewards, terminated, truncated, info

    def _restart(self, i: int) -> None:
        """Put env ``i`` at the start of a new episode, drawing from its own generator."""
        self.core.reset(int(i), self._rngs[i])
        self._elapsed[i] = 0

    def _with_masks(self, info: dict, mask: np.ndarray | None = None) -> dict[str, Any]:
        """Add Gymnasium's ``_key`` masks: every env reports every key (or those of mask)."""
        mask = np.ones(self.num_envs, dtype=bool) if mask is None else mask
        out: dict[str, Any] = {}
        for key, value in info.items():
            out[key] = value
            out[f"_{key}"] = mask.copy()
        return out


class WormVectorEnv(BatchVectorEnv):
    """``num_envs`` worms of ``crawl_env/Worm-v0`` stepped as one batch.

    Accepts every keyword argument of ``WormEnv`` (except ``render_mode``),
    ``max_episode_steps`` and ``autoreset_mode``; each env's reset noise comes from its own
    seeded generator.
    """

    core_class = WormForward

    def __init__(
        self,
        num_envs: int = 1,
        max_episode_steps: int | None = 1000,
        autoreset_mode: AutoresetMode | str = AutoresetMode.SAME_STEP,
        **kwargs,
    ):
        super().__init__(
            _build_core(type(self).__name__, self.core_class, num_envs, kwargs),
            max_episode_steps,
            autoreset_mode,
        )


class WormTurnVectorEnv(WormVectorEnv):
    """``num_envs`` worms of ``crawl_env/WormTurn-v0`` stepped as one batch; accepts every
    keyword argument of ``WormTurnEnv`` (except ``render_mode``), ``max_episode_steps`` and
    ``autoreset_mode``."""

    core_class = WormTurn


class WormGoalVectorEnv(WormVectorEnv):
    """``num_envs`` worms of ``crawl_env/WormGoal-v0`` stepped as one batch; accepts every
    keyword argument of ``WormGoalEnv`` (except ``render_mode``), ``max_episode_steps`` and
    ``autoreset_mode``.
    Each env draws its goals from its own seeded generator (after the reset noise), so a
    slot's goals are those of a single env reset with the same seed; a slot that reaches
    its goal is terminated and, ``SAME_STEP``, reset with a new goal."""

    core_class = WormGoal


class SheetVectorEnv(BatchVectorEnv):
    """``num_envs`` sheets of ``crawl_env/Sheet-v0`` stepped as one batch.

    Accepts every keyword argument of ``SheetEnv`` (except ``render_mode``),
    ``max_episode_steps`` and ``autoreset_mode``; each env's reset noise comes from its own
    seeded generator. All sheets share one stiffness matrix; each step is one
    ``Sheet.step_batch`` call, which refactors the system only for a sheet whose band
    friction differs from the previous sheet's.
    """

    def __init__(
        self,
        num_envs: int = 1,
        max_episode_steps: int | None = 200,
        autoreset_mode: AutoresetMode | str = AutoresetMode.SAME_STEP,
        **kwargs,
    ):
        super().__init__(
            _build_core(type(self).__name__, SheetForward, num_envs, kwargs),
            max_episode_steps,
            autoreset_mode,
        )


def _autoreset_mode(mode) -> AutoresetMode:
    """``mode`` as an ``AutoresetMode`` (given as one or by its value, ``"NextStep"``...)."""
    try:
        return AutoresetMode(mode)
    except ValueError:
        valid = ", ".join(f"{m.name} ({m.value!r})" for m in AutoresetMode)
        raise ValueError(f"autoreset_mode must be one of {valid}, got {mode!r}") from None


def _build_core(owner: str, core_class, num_envs: int, kwargs: dict):
    """``core_class(num_envs, **kwargs)`` once the keywords are checked against ``owner``'s."""
    extra = ("num_envs", "max_episode_steps", "autoreset_mode", "render_mode")
    check_keyword_names(owner, core_class, kwargs, extra)
    if kwargs.pop("render_mode", None) is not None:
        raise ValueError("render_mode is not supported by the vector env; use gym.make")
    return core_class(num_envs, **kwargs)
