"""WormTerrain-v0: the ground drawn per episode from the reset's seed, what the worm feels in
its observation, and its vector env's slots against single envs."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from crawl_env.bodies.terrain import FAMILIES, MIN_SEGMENTS, draw_substrate
from crawl_env.physics.substrate import Gradient, Terrain, Texture, Washboard
from crawl_env.physics.worm.placement import felt
from crawl_env.vector import WormTerrainVectorEnv
from tests.envs.test_vector import actions_for, assert_steps_match, native_and_sync

ID = "crawl_env/WormTerrain-v0"
PARTS = {"texture": Texture, "gradient": Gradient, "washboard": Washboard, "hills": Terrain}


def part_of(substrate):
    return substrate.surface if substrate.friction.is_uniform else substrate.friction


def test_the_reset_seed_fixes_the_episodes_ground_and_other_seeds_draw_others():
    env = gym.make(ID)
    grounds = []
    for seed in (0, 1, 2, 0):
        env.reset(seed=seed)
        grounds.append(env.unwrapped.substrate)
    assert grounds[0] == grounds[3]
    assert len({repr(g) for g in grounds[:3]}) == 3


@pytest.mark.parametrize("family", FAMILIES)
def test_each_family_draws_its_own_kind_of_ground(family):
    env = gym.make(ID, terrain=family)
    for seed in range(3):
        env.reset(seed=seed)
        assert isinstance(part_of(env.unwrapped.substrate), PARTS[family])


def test_mixed_draws_every_family_and_info_names_the_one_drawn():
    env = gym.make(ID)
    kinds = set()
    for seed in range(30):
        _, info = env.reset(seed=seed)
        kind = type(part_of(env.unwrapped.substrate))
        assert kind is PARTS[info["terrain"]]
        _, _, _, _, info = env.step(env.action_space.sample())
        assert kind is PARTS[info["terrain"]]  # the episode's, at every step
        kinds.add(kind)
    assert kinds == set(PARTS.values())


def test_the_vector_envs_info_names_each_slots_family_as_a_single_env_does():
    vector = gym.make_vec(ID, num_envs=4, vectorization_mode="vector_entry_point")
    _, info = vector.reset(seed=7)
    singles = [gym.make(ID).reset(seed=7 + i)[1]["terrain"] for i in range(4)]
    assert info["terrain"].tolist() == singles
    assert set(singles) <= set(FAMILIES)


@pytest.mark.parametrize("kwargs", [{}, {"action_mode": "wave"}, {"friction_control": True}],
                         ids=str)  # fmt: skip
def test_the_observation_ends_with_what_each_node_feels(kwargs):
    env = gym.make(ID, **kwargs)
    n_nodes = env.unwrapped.params.n_nodes
    flat = gym.make("crawl_env/Worm-v0", **kwargs)
    assert env.observation_space.shape[0] == flat.observation_space.shape[0] + 3 * n_nodes
    for seed in (1, 4):  # a gradient, a washboard
        obs, _ = env.reset(seed=seed)
        for a in actions_for(env.action_space, 3, seed):
            obs, *_ = env.step(a)
        m, slope = felt(env.unwrapped.positions, env.unwrapped.substrate)
        expected = np.concatenate([m, slope[:, 0], slope[:, 1]]).astype(np.float32)
        assert np.array_equal(obs[-3 * n_nodes :], expected)


def test_isotropic_friction_on_a_washboard_feels_uniform_friction_and_a_slope():
    env = gym.make(ID, terrain="washboard", friction="isotropic")
    obs, _ = env.reset(seed=0)
    n_nodes = env.unwrapped.params.n_nodes
    assert np.all(obs[-3 * n_nodes : -2 * n_nodes] == 1.0)
    assert np.abs(obs[-2 * n_nodes :]).max() > 0.05


def test_make_vec_gives_the_native_env_whose_slots_are_single_envs_across_autoresets():
    vector = gym.make_vec(ID, num_envs=2)
    assert isinstance(vector.unwrapped, WormTerrainVectorEnv)
    native, sync = native_and_sync(ID, {"max_episode_steps": 4}, seed=3)
    assert assert_steps_match(ID, native, sync, actions_for(native.action_space, 9)) == (0, 6)
    grounds = [native.unwrapped.core.body.substrate_of(i) for i in range(3)]
    assert len({repr(g) for g in grounds}) == 3  # each slot on its own ground


def test_terrain_keywords_outside_their_range_are_value_errors_naming_them():
    with pytest.raises(ValueError, match="^terrain must be one of"):
        gym.make(ID, terrain="lava")
    with pytest.raises(ValueError, match=r"^terrain_strength must be finite and in \(0.0, 1.0\]"):
        gym.make(ID, terrain_strength=0.0)
    with pytest.raises(ValueError, match=r"^length must be finite and in \[5e-06, 1000000.0\]"):
        gym.make(ID, length=4e-6)
    with pytest.raises(TypeError, match="unexpected keyword argument 'substrate'"):
        gym.make(ID, substrate="flat")
    with pytest.raises(ValueError, match=r"^n_segments must be >= 10 and <= 200, got 9"):
        gym.make(ID, n_segments=9)
    assert gym.make(ID, terrain="Hills").unwrapped.body.config.terrain == "hills"


def test_every_family_drawn_is_resolved_by_the_coarsest_worm_it_takes():
    """``MIN_SEGMENTS`` is the fewest segments whose nodes resolve every ground a family
    draws (``Substrate.check_resolution``), at any strength; one fewer does not resolve all
    of them."""
    rng = np.random.default_rng(0)
    drawn = [
        draw_substrate(f, s, 1.0, rng) for f in FAMILIES for s in (0.1, 1.0) for _ in range(50)
    ]
    for substrate in drawn:
        substrate.check_resolution(1.0 / MIN_SEGMENTS, 1.0)
    failures = 0
    for substrate in drawn:
        try:
            substrate.check_resolution(1.0 / (MIN_SEGMENTS - 1), 1.0)
        except ValueError:
            failures += 1
    assert failures > 0


def test_the_manual_gives_the_narrower_ranges_of_n_segments_and_length():
    doc = gym.make(ID).unwrapped.__doc__
    assert "| n_segments         | 20          | 10 .. 200 " in doc
    assert "| length             | 1.0         | [5e-6, 1e6] " in doc
    assert doc.count("| n_segments ") == 1 and doc.count("| length ") == 1
