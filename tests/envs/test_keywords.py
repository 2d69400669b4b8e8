"""Env keywords: names checked against the signature, values against their ranges, and a
property test drawing every keyword of every signature across and beyond its range."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

import crawl_env
from crawl_env.bodies.keywords import Choice, Flag, Int, Real, keyword_names
from crawl_env.envs.worm import WormEnv
from tests.envs.test_docs import env_class

ENV_CLASSES = tuple(dict.fromkeys(env_class(env_id) for env_id in crawl_env.ENV_IDS))


def ranges_of(env_class) -> dict:
    return env_class.core_class.KEYWORD_RANGES


@pytest.mark.parametrize("env_class", ENV_CLASSES, ids=lambda c: c.__name__)
def test_every_keyword_of_the_signature_has_a_declared_range(env_class):
    # a keyword without a range would escape the property test below
    assert set(keyword_names(env_class.core_class)) == set(ranges_of(env_class))


def test_a_mistyped_keyword_names_the_env_class_suggests_the_closest_and_lists_them():
    with pytest.raises(TypeError) as error:
        WormEnv(n_segmnts=3)
    assert str(error.value) == (
        "WormEnv got an unexpected keyword argument 'n_segmnts' (did you mean "
        "'n_segments'?); valid keywords: action_mode, bend_stiffness, ctrl_cost_weight, dt, "
        "friction, friction_control, k_max, length, max_moment, min_friction, mu_n, mu_t, "
        "n_segments, n_substeps, newton_tol, omega_max, render_mode, reset_noise_scale, "
        "stretch_stiffness, wave_time_constant"
    )


def test_the_vector_env_names_itself_and_a_keyword_with_no_close_match_gets_no_guess():
    expected = (
        r"^SheetVectorEnv got an unexpected keyword argument 'colour'; valid keywords: "
        r"autoreset_mode, contraction, ctrl_cost_weight, dt, "
    )
    with pytest.raises(TypeError, match=expected):
        gym.make_vec("crawl_env/Sheet-v0", num_envs=2, colour="red")


@pytest.mark.parametrize("name", ["Agar", "AGAR", "agar"])
def test_friction_presets_are_case_insensitive(name):
    assert WormEnv(friction=name).params.mu_t == WormEnv(friction="agar").params.mu_t


@pytest.mark.parametrize("n_segments, length", [(200, 1e-3), (200, 1.0), (2, 1e6)])
def test_the_default_reset_noise_accepts_every_valid_body_and_is_in_body_lengths(
    n_segments, length
):
    env = WormEnv(n_segments=n_segments, length=length)
    scale = env.unwrapped.body.reset_noise_scale
    assert scale == min(1e-3, 0.1 / n_segments)
    env.reset(seed=0)
    straight = WormEnv(n_segments=n_segments, length=length, reset_noise_scale=0.0)
    straight.reset(seed=0)
    noise = np.abs(env.positions - straight.positions).max() / length
    assert 0.5 * scale < noise <= scale


def test_reset_noise_beyond_a_tenth_of_a_segment_is_refused():
    with pytest.raises(ValueError, match=r"reset_noise_scale must be finite and in \[0.0, 0.005"):
        WormEnv(n_segments=20, reset_noise_scale=0.006)


def test_a_sheet_step_far_beyond_its_viscous_time_is_refused_not_a_zero_division():
    with pytest.raises(ValueError, match="^dt must be <= 10000 viscous times"):
        gym.make("crawl_env/Sheet-v0", youngs_modulus=1e6, mu=1e-6, dt=1e3)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"dt": 0.1, "omega_max": 40.0}, "omega_max must be finite and in (0.0, 31.4159"),
        ({"k_max": 100.0}, "k_max must be finite and in (0.0, 62.83"),
        ({"mu_t": 1e7}, "mu_t must be finite and in [1e-06, 1000000.0]"),
        ({"n_substeps": 65}, "n_substeps must be >= 1 and <= 64, got 65"),
        ({"friction": "ice"}, "friction must be one of ['isotropic', 'paper', 'agar', 'water']"),
    ],
)
def test_worm_keywords_outside_their_range_are_value_errors_naming_them(kwargs, message):
    with pytest.raises(ValueError) as error:
        WormEnv(**kwargs)
    assert str(error.value).startswith(message)


# -- the property: a ValueError naming a keyword, or finite steps --------------------------


def log_uniform(low: float, high: float):
    return st.floats(math.log(low), math.log(high)).map(lambda v: min(high, max(low, math.exp(v))))


def inside(valid):
    """Values in the range, spread over every decade of it."""
    if isinstance(valid, Real):
        low = math.nextafter(valid.low, math.inf) if valid.low_open else valid.low
        high = math.nextafter(valid.high, -math.inf) if valid.high_open else valid.high
        uniform = st.floats(low, high)
        if high <= 0:
            return uniform
        return st.one_of(uniform, log_uniform(max(low, high * 1e-12), high))
    if isinstance(valid, Int):
        return st.integers(valid.low, valid.high)
    if isinstance(valid, Choice):
        cased = [st.just(o) for o in valid.options]
        if valid.ignore_case:
            cased += [st.just(o.upper()) for o in valid.options]
        return st.one_of(cased)
    assert isinstance(valid, Flag)
    return st.booleans()


def beyond(valid):
    """Values outside the range, and values of the wrong type."""
    wrong_type = [st.just("1"), st.just([1.0])]
    if isinstance(valid, Real):
        below = st.floats(max_value=valid.low, exclude_max=not valid.low_open)
        above = st.floats(min_value=valid.high, exclude_min=not valid.high_open)
        cases = [below, above, st.just(math.nan), st.just(True), *wrong_type]
        return st.one_of(cases if valid.optional else [*cases, st.none()])
    if isinstance(valid, Int):
        below, above = st.integers(max_value=valid.low - 1), st.integers(min_value=valid.high + 1)
        return st.one_of(below, above, st.just(2.5), st.just(True), st.none(), *wrong_type)
    if isinstance(valid, Choice):
        options = {o.lower() for o in valid.options}
        other = st.text(max_size=8).filter(lambda s: s.lower() not in options)
        return st.one_of(other, st.just(3), st.none())
    return st.one_of(st.just("yes"), st.just(1), st.none())


@st.composite
def keyword_draws(draw, env_class):
    """Some keywords of the signature in range and at most one beyond it."""
    ranges = ranges_of(env_class)
    names = draw(st.lists(st.sampled_from(keyword_names(env_class.core_class)), unique=True))
    invalid = draw(st.one_of(st.none(), st.sampled_from(names))) if names else None
    kwargs = {n: draw(beyond(ranges[n]) if n == invalid else inside(ranges[n])) for n in names}
    return kwargs, invalid


def finite_steps_or_a_reported_solver_failure(env, rng) -> None:
    n = env.action_space.shape[0]
    for action in (rng.uniform(-1, 1, n), np.sign(rng.uniform(-1, 1, n)), np.full(n, -10.0)):
        obs, reward, _, truncated, info = env.step(action)
        assert np.isfinite(obs).all() and np.isfinite(reward)
        if info.get("solver_failed"):
            assert truncated
            event("stepped until a reported solver failure")
            return
    event("stepped, finite")


@pytest.mark.parametrize("env_class", ENV_CLASSES, ids=lambda c: c.__name__)
@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_any_keywords_give_a_value_error_naming_one_or_finite_steps(env_class, data):
    kwargs, invalid = data.draw(keyword_draws(env_class))
    try:
        env = env_class(**kwargs)
    except ValueError as error:
        names = keyword_names(env_class.core_class)
        if invalid is not None:
            assert invalid in str(error), (invalid, kwargs[invalid], str(error))
        assert any(name in str(error) for name in names), str(error)
        event("refused at construction")
        return
    assert invalid is None, f"{invalid}={kwargs[invalid]!r} was accepted"
    env.reset(seed=0)
    finite_steps_or_a_reported_solver_failure(env, np.random.default_rng(0))
