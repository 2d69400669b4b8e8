"""Each body's keywords resolve, once and without an env, into the configuration the body
steps: one range table per body shared with its physics, the action layout, the maps
between actions and physical controls, and the refinement rule."""

from __future__ import annotations

import dataclasses
import math

import gymnasium as gym
import numpy as np
import pytest

import crawl_env
from crawl_env.bodies.base import REFINED_SUBSTEPS, REFINED_TOLERANCE_DIVISOR
from crawl_env.bodies.sheet_config import SHEET_RANGES, sheet_config
from crawl_env.bodies.worm import WormBody
from crawl_env.bodies.worm_config import FRICTION_FLOOR, WORM_RANGES, worm_config
from crawl_env.physics.sheet.linear import SheetParams
from crawl_env.physics.sheet.params import PARAM_RANGES as SHEET_PARAM_RANGES
from crawl_env.physics.worm.step import PARAM_RANGES as WORM_PARAM_RANGES
from crawl_env.physics.worm.step import WormParams

CASES = [
    ("crawl_env/Worm-v0", {}),
    ("crawl_env/WormWave-v1", {"n_segments": 7}),
    ("crawl_env/WormLift-v0", {"min_friction": 0.2, "dt": 0.02}),
    ("crawl_env/Sheet-v0", {"nx": 6, "ny": 4, "n_bands": 3}),
    ("crawl_env/Sheet-v0", {"friction_control": False, "n_substeps": 2}),
    ("crawl_env/WormTurn-v0", {"friction": "agar"}),
    ("crawl_env/WormGoal-v0", {"goal_radius": 0.3}),
]


@pytest.mark.parametrize(("env_id", "kwargs"), CASES)
def test_an_id_resolves_the_configuration_its_env_builds_without_building_it(env_id, kwargs):
    config = crawl_env.entry_of(env_id).configure(kwargs)
    body = gym.make(env_id, **kwargs).unwrapped.body
    assert config == body.config
    assert config.n_actions == body.action_space.shape[0]


@pytest.mark.parametrize(("env_id", "kwargs"), CASES)
def test_the_action_layout_covers_the_action_block_after_block(env_id, kwargs):
    layout = crawl_env.entry_of(env_id).configure(kwargs).action_layout
    assert layout[0].start == 0
    assert all(a.stop == b.start for a, b in zip(layout, layout[1:], strict=False))
    assert layout[-1].stop == crawl_env.entry_of(env_id).configure(kwargs).n_actions


@pytest.mark.parametrize(
    ("body_ranges", "param_ranges"),
    [(WORM_RANGES, WORM_PARAM_RANGES), (SHEET_RANGES, SHEET_PARAM_RANGES)],
    ids=["worm", "sheet"],
)
def test_a_body_keyword_that_is_a_physical_parameter_has_the_parameter_s_own_range(
    body_ranges, param_ranges
):
    shared = set(body_ranges) & set(param_ranges)
    assert len(shared) >= 8
    for name in shared - {"mu_t", "mu_n"}:
        assert body_ranges[name] == param_ranges[name], name
    for name in shared & {"mu_t", "mu_n"}:  # as keywords they also take None: the preset's
        assert body_ranges[name] == dataclasses.replace(param_ranges[name], optional=True)


@pytest.mark.parametrize(
    ("physics", "configure", "name", "value"),
    [
        (WormParams, worm_config, "n_segments", 201),
        (WormParams, worm_config, "newton_tol", 5e-3),
        (WormParams, worm_config, "length", 2e6),
        (SheetParams, sheet_config, "nx", 65),
        (SheetParams, sheet_config, "poisson_ratio", -0.995),
    ],
)
def test_the_physics_and_the_keywords_refuse_the_same_values(physics, configure, name, value):
    for build in (physics, configure):
        with pytest.raises(ValueError, match=name):
            build(**{name: value})


def test_the_worm_configuration_resolves_the_defaults():
    config = worm_config(n_segments=10, friction="agar", dt=0.1)
    assert config.params == WormParams(n_segments=10, mu_t=1.0 / 40.0, mu_n=1.0, dt=0.1)
    assert config.omega_max == math.pi / 0.1 and config.k_max == math.pi * 10
    assert config.reset_noise_scale == 1e-3 and config.anisotropy == 40.0
    assert config.lift_floor is None and worm_config(friction_control=True).lift_floor == 1e-3
    assert WormBody(2, n_segments=10, friction="agar", dt=0.1).config == config


@pytest.mark.parametrize("min_friction", [0.0, 0.3])
def test_worm_actions_map_to_moments_and_multipliers_and_back(min_friction):
    config = worm_config(n_segments=8, max_moment=2.5, friction_control=True,
                         min_friction=min_friction)  # fmt: skip
    actions = np.random.default_rng(0).uniform(-1, 1, (5, config.n_actions))
    moments, friction = config.moments_of(actions), config.friction_of(actions)
    assert moments.shape == (5, 7) and friction.shape == (5, 9)
    assert np.abs(moments).max() <= 2.5 and friction.min() >= max(min_friction, FRICTION_FLOOR)
    np.testing.assert_allclose(config.actions_of(moments, friction), actions, rtol=0, atol=1e-12)
    drive, lift = config.split(actions)
    assert np.array_equal(drive, actions[:, :7]) and np.array_equal(lift, actions[:, 7:])
    bounds = config.control_bounds()
    assert np.array_equal(bounds[:7], [[-2.5, 2.5]] * 7)
    assert np.array_equal(bounds[7:], [[max(min_friction, FRICTION_FLOOR), 1.0]] * 9)


def test_a_lifting_step_sets_the_multipliers_its_configuration_maps_the_actions_to():
    body = WormBody(1, n_segments=8, friction_control=True, min_friction=0.3)
    body.reset(0, np.random.default_rng(0))
    actions = np.random.default_rng(1).uniform(-1, 1, (1, body.config.n_actions))
    body.step(actions)
    assert np.array_equal(body.friction, body.config.friction_of(actions))


@pytest.mark.parametrize(("env_id", "kwargs"), CASES)
def test_the_refined_body_has_4x_the_substeps_and_a_100x_tighter_newton_tolerance(env_id, kwargs):
    config = crawl_env.entry_of(env_id).configure(kwargs)
    refined = config.refined_keywords()
    assert refined["n_substeps"] == REFINED_SUBSTEPS * config.n_substeps == 4 * config.n_substeps
    if "newton_tol" in refined:  # the worm, solved by Newton; the linear sheet is one solve
        assert refined["newton_tol"] == config.params.newton_tol / REFINED_TOLERANCE_DIVISOR
    fine = crawl_env.entry_of(env_id).configure({**kwargs, **refined})
    assert fine.n_substeps == 4 * config.n_substeps
