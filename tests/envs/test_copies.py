"""A copied env is the env: ``copy.deepcopy``, ``pickle`` and ``cloudpickle`` (and so a live
env sent to a subprocess) give an env that steps exactly as the original, mid-episode, for
every id, single and vector.

Copies do not keep numpy views linked to their base (each array is copied on its own), so
an env whose state held two arrays sharing memory (an observation's parts as views into
the observation, reward terms as columns of one table) would step its copy with the links
cut: the copy's observation would never change again. The test of the state itself says
that no two arrays of an env share memory.
"""

from __future__ import annotations

import copy
import pickle

import cloudpickle
import gymnasium as gym
import numpy as np
import pytest

import crawl_env
from tests.recorded import ATOL, FLOAT32_RTOL, FLOAT64_RTOL

COPIES = {
    "deepcopy": copy.deepcopy,
    "pickle": lambda env: pickle.loads(pickle.dumps(env)),
    "cloudpickle": lambda env: cloudpickle.loads(cloudpickle.dumps(env)),
}
# every id, and the keywords that add state of their own (lifting, finite strain, waves)
CASES = [(env_id, {}) for env_id in crawl_env.ENV_IDS] + [
    ("crawl_env/Sheet-v0", {"kinematics": "finite"}),
    ("crawl_env/Sheet-v0", {"friction_control": False}),
    ("crawl_env/WormTurn-v0", {"friction_control": True}),
    ("crawl_env/WormGoal-v0", {"action_mode": "wave", "goal_distance_min": 0.3}),
]
NUM_ENVS = 4  # the vector env's parallel kernels start at 4 bodies
STEPS = 5


def case_id(case) -> str:
    env_id, kwargs = case
    return env_id.split("/")[1] + "".join(f"-{k}={v}" for k, v in kwargs.items())


def actions(space: gym.spaces.Box, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.uniform(-1.0, 1.0, (2 * STEPS, *space.shape)).astype(np.float32)


def assert_same_step(one, other) -> None:
    """Two ``step`` results (single or vector) are identical bit for bit, info included."""
    for a, b in zip(one[:4], other[:4], strict=True):
        assert np.array_equal(a, b)
    assert one[4].keys() == other[4].keys()
    for key, value in one[4].items():
        if key in ("final_obs", "final_info"):
            continue
        assert np.array_equal(value, other[4][key]), key


def make(env_id: str, kwargs: dict, vector: bool):
    if vector:
        return gym.make_vec(env_id, num_envs=NUM_ENVS, max_episode_steps=2 * STEPS, **kwargs)
    return gym.make(env_id, **kwargs)


@pytest.mark.parametrize("vector", [False, True], ids=["single", "vector"])
@pytest.mark.parametrize("how", COPIES)
@pytest.mark.parametrize("case", CASES, ids=case_id)
def test_a_copy_steps_exactly_as_the_original(case, how, vector):
    env_id, kwargs = case
    env = make(env_id, kwargs, vector)
    env.reset(seed=7)
    moves = actions(env.action_space, seed=1)
    for a in moves[:STEPS]:  # mid-episode
        env.step(a)
    twin = COPIES[how](env)
    for a in moves[STEPS:]:  # the vector envs autoreset at the last step
        assert_same_step(env.step(a), twin.step(a))


def arrays_of(obj, path: str, seen: set, out: list) -> None:
    """Every numpy array reachable from ``obj`` through attributes and containers, with the
    attribute path that reaches it, each array once."""
    if id(obj) in seen or isinstance(obj, (str, bytes, int, float, type)):
        return
    seen.add(id(obj))
    if isinstance(obj, np.ndarray):
        out.append((path, obj))
        return
    if isinstance(obj, dict):
        items = obj.items()
    elif isinstance(obj, (list, tuple)):
        items = enumerate(obj)
    else:
        items = getattr(obj, "__dict__", {}).items()
    for key, value in items:
        arrays_of(value, f"{path}.{key}", seen, out)


@pytest.mark.parametrize("vector", [False, True], ids=["single", "vector"])
@pytest.mark.parametrize("case", CASES, ids=case_id)
def test_no_two_arrays_of_an_env_share_memory(case, vector):
    env = make(*case, vector)
    env.reset(seed=0)
    found: list = []
    arrays_of(env.unwrapped, "env", set(), found)
    assert len(found) > 10  # the walk reaches the buffers of the body and the task
    shared = [
        (p, q)
        for i, (p, a) in enumerate(found)
        for q, b in found[i + 1 :]
        if a.size and b.size and np.shares_memory(a, b)
    ]
    assert not shared


def test_a_live_env_sent_to_a_spawned_subprocess_steps_as_the_original():
    """``AsyncVectorEnv([lambda: env], context="spawn")`` pickles the live env (mid-episode)
    into a new process; there it steps as the original does here (to round-off: another
    process, see ``tests/recorded.py``)."""
    env = gym.make("crawl_env/Worm-v0")
    env.reset(seed=3)
    moves = actions(env.action_space, seed=2)
    for a in moves[:STEPS]:
        env.step(a)
    remote = gym.vector.AsyncVectorEnv([lambda: env], context="spawn")
    try:
        for a in moves[STEPS:]:
            obs, reward, *_ = env.step(a)
            obs_remote, reward_remote, *_ = remote.step(a[None])
            np.testing.assert_allclose(obs_remote[0], obs, rtol=FLOAT32_RTOL, atol=ATOL)
            np.testing.assert_allclose(reward_remote[0], reward, rtol=FLOAT64_RTOL, atol=ATOL)
    finally:
        remote.close()
