"""Optimal open-loop gaits: the optimiser improves its starts, its speeds are the env's."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

from crawl_agents import optimize, optimum_cache
from crawl_agents.cli import main

SMALL = {"n_segments": 6}


@pytest.fixture(scope="module")
def small_worm():
    return optimize.worm_setup("crawl_env/Worm-v0", SMALL)[0]


def test_periodic_optimum_beats_its_sine_start_and_respects_the_bounds(small_worm):
    config = small_worm
    start = optimize.sine_start(config, 4, k=2.0 * np.pi)
    before = optimize.speed_of(config, optimize.tile(start, 40), transient=10)
    result = optimize.optimize_periodic(config, 4, start, transient=10, window=30, maxiter=30)
    assert result["speed"] > before + 0.05
    assert np.abs(result["theta"]).max() <= config.max_moment
    assert result["speed"] == pytest.approx(
        optimize.speed_of(config, optimize.tile(result["theta"], 40), transient=10), rel=1e-12
    )


def test_the_sine_start_moves_the_worm_as_the_wave_mode_s_constant_wave_does(small_worm):
    """The sine of a period and wave number, as moments, is the wave mode's constant wave
    of that frequency and wave number (both held over each step at its middle)."""
    config, k = small_worm, 2.0 * np.pi
    omega = 2.0 * np.pi / (4 * config.params.dt)
    wave = gym.make("crawl_env/Worm-v0", action_mode="wave", reset_noise_scale=0.0, **SMALL)
    moments = gym.make("crawl_env/Worm-v0", reset_noise_scale=0.0, **SMALL)
    for env in (wave, moments):
        env.reset(seed=0)
    limits = wave.unwrapped
    action = np.array([1.0, 2.0 * omega / limits.omega_max - 1.0, k / limits.k_max])
    for theta in optimize.tile(optimize.sine_start(config, 4, k), 12):
        wave.step(action)
        moments.step(config.actions_of(theta))
    np.testing.assert_allclose(
        wave.unwrapped.positions, moments.unwrapped.positions, rtol=0, atol=1e-10
    )


def test_optimal_moments_replayed_through_the_env_move_it_as_far(small_worm):
    """The optimiser's solver is the env's: the same moments as actions give the same speed."""
    config = small_worm
    theta = np.random.default_rng(0).uniform(-1, 1, (4, config.n_moments))
    moments = optimize.tile(config.moments_of(theta), 60)
    env = gym.make("crawl_env/Worm-v0", reset_noise_scale=0.0, **SMALL).unwrapped
    env.reset(seed=0)
    start = env.centroid[0]
    for m in moments:
        env.step(config.actions_of(m))
    env_speed = (env.centroid[0] - start) / (60 * config.params.dt)
    assert optimize.speed_of(config, moments) == pytest.approx(env_speed, rel=1e-12, abs=1e-15)


LIFTING = {**SMALL, "friction": "isotropic"}


def test_lifting_optimum_improves_the_inchworm_within_its_bounds_and_glide_symmetric():
    """Under isotropic friction only lifting moves the worm: the optimiser, with the
    multipliers' gradient, speeds the inchworm up; moments within +-max_moment, multipliers
    within [floor, 1], the second half of the period the first's mirror image."""
    config = optimize.worm_setup("crawl_env/WormLift-v0", LIFTING)[0]
    floor = config.lift_floor
    assert floor == 1e-3 and optimize.worm_setup("crawl_env/Worm-v0", LIFTING)[0].lift_floor is None
    start = optimize.inchworm_start(config, 4)
    before = optimize.speed_of(config, optimize.tile(start, 40), transient=10)
    result = optimize.optimize_periodic(config, 4, start, transient=10, window=30, maxiter=30)
    assert before > 0.1 and result["speed"] > 1.05 * before
    moments, friction = config.split(result["theta"])
    assert np.abs(moments).max() <= config.max_moment
    assert friction.min() >= floor and friction.max() <= 1.0
    assert np.array_equal(moments[2:], -moments[:2]) and np.array_equal(friction[2:], friction[:2])
    assert result["speed"] == pytest.approx(
        optimize.speed_of(config, optimize.tile(result["theta"], 40), transient=10), rel=1e-12
    )


def test_lifting_controls_replayed_through_the_env_move_it_as_far():
    """Moments and multipliers as the actions that set them (``min_friction=0``): the
    optimiser's solver is the lifting env's."""
    config = optimize.worm_setup("crawl_env/WormLift-v0", LIFTING)[0]
    rng = np.random.default_rng(1)
    controls = np.hstack([config.max_moment * rng.uniform(-1, 1, (4, config.n_moments)),
                          rng.uniform(1e-3, 1.0, (4, config.params.n_nodes))])  # fmt: skip
    controls = optimize.tile(controls, 60)
    env = gym.make("crawl_env/WormLift-v0", reset_noise_scale=0.0, **LIFTING).unwrapped
    env.reset(seed=0)
    for c in controls:
        env.step(config.actions_of(*config.split(c)))
    env_speed = env.centroid[0] / (60 * config.params.dt)
    assert abs(env_speed) > 1e-3
    assert optimize.speed_of(config, controls) == pytest.approx(env_speed, rel=1e-9)


def test_episode_optimum_improves_on_its_periodic_start(small_worm):
    config = small_worm
    start = optimize.tile(optimize.sine_start(config, 4, 2.0 * np.pi), 80)
    result = optimize.optimize_episode(config, start, maxiter=15)
    assert result["speed"] > optimize.speed_of(config, start)
    assert result["moments"].shape == start.shape


def test_optimize_command_writes_the_gait_and_verifies_it(tmp_path, capsys):
    main(["optimize", "worm-periodic", "--periods", "4", "--env-kwargs", json.dumps(SMALL),
          "--maxiter", "20", "--out", str(tmp_path)])  # fmt: skip
    result = json.loads((tmp_path / "worm_periodic.json").read_text())
    assert result["period"] == 4 and result["seconds"] == pytest.approx(50.0)
    assert result["verify_relative_change"] < 0.05
    for name in ("worm_periodic_gait.png", "worm_periodic_history.png"):
        assert (tmp_path / name).stat().st_size > 0
    assert "worm_periodic.json" in capsys.readouterr().out


def test_eval_reports_the_policy_against_the_optimal_gait(tmp_path, capsys):
    """``crawl eval`` reads the run dir's optimum and reports the policy's share of it."""
    from crawl_agents.config import config_from_dict
    from crawl_agents.train import train
    from tests.agents.helpers import OPTIMUM, TINY, new_run

    run_dir = new_run(tmp_path / "run")
    train(config_from_dict(TINY), run_dir, progress="none")
    main(["eval", str(run_dir), "--episodes", "1"])
    out = capsys.readouterr().out
    summary = json.loads((run_dir / "eval.json").read_text())
    assert summary["optimum_speed"] == OPTIMUM["speed"]  # over the same 50 s: read, not rerun
    assert summary["optimum_ratio"] == pytest.approx(summary["mean_speed"] / OPTIMUM["speed"])
    assert "of it" in out and "optimal periodic gait, period 4 steps" in out


def cached_optimum(env_id: str, env_kwargs: dict, **changes) -> dict:
    """A stored optimum of the worm of ``env_id`` and ``env_kwargs`` in the user cache."""
    record = {"kind": "worm-periodic", "env_id": env_id, "env_kwargs": env_kwargs,
              "lifting": False, "period": 6, "speed": 2.5, "seconds": 50.0,
              "theta": [[0.0] * 19] * 6, **changes}  # fmt: skip
    path = optimum_cache.cache_path(optimum_cache.optimum_key(env_id, env_kwargs))
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(record))
    return record


def test_the_optimum_is_cached_per_worm_across_run_dirs_and_ids(tmp_path, monkeypatch):
    """A run dir without ``optimum.json`` takes the cached optimum of the same worm (the wave
    mode's and the lifting's keywords, and an id that differs only by them, do not change
    the worm) and keeps a copy."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    cached_optimum("crawl_env/Worm-v0", {"friction": "agar"})
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    kwargs = {"friction": "agar", "action_mode": "wave", "wave_time_constant": 0.2}
    found = optimum_cache.optimum_over(run_dir, "crawl_env/WormWave-v1", kwargs, 50.0)
    assert found == {"optimum_gait": {"period": 6}, "optimum_speed": 2.5}
    assert json.loads((run_dir / "optimum.json").read_text())["period"] == 6
    lifting = optimum_cache.optimum_over(None, "crawl_env/WormLift-v0", {"friction": "agar"}, 50.0)
    assert lifting == found


def test_the_optimum_key_is_what_the_optimum_depends_on():
    """The worm's physics, its moment and the id's episode length; not the action mode, the
    lifting or the reset noise."""
    key = optimum_cache.optimum_key
    base = key("crawl_env/Worm-v0", {})
    assert key("crawl_env/WormLift-v0", {"action_mode": "wave", "reset_noise_scale": 0.0}) == base
    for kwargs in ({"n_segments": 10}, {"mu_t": 0.2}, {"max_moment": 2.0}, {"n_substeps": 2}):
        assert key("crawl_env/Worm-v0", kwargs) != base, kwargs
    assert base["episode_steps"] == 1000


def test_a_stored_lifting_optimum_or_another_worms_is_not_taken(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    for record in ({"lifting": True}, {"env_kwargs": {"friction": "water"}}):
        stored = {"kind": "worm-periodic", "env_id": "crawl_env/Worm-v0", "env_kwargs": {},
                  "lifting": False, **record}  # fmt: skip
        assert optimum_cache.record_key(stored) != optimum_cache.optimum_key(
            "crawl_env/Worm-v0", {}
        )


# -- on a substrate ------------------------------------------------------------------------

# isotropic friction on ridges along y: flat ground gives exactly zero, the washboard does not
# (its wavelength at least two of the 6 segments, which the worm resolves)
RIDGES = {"surface": {"kind": "washboard", "amplitude": 0.02, "wavelength": 0.4}}
BOARD = {**SMALL, "friction": "isotropic", "substrate": RIDGES}


@pytest.fixture(scope="module")
def board_worm():
    return optimize.worm_setup("crawl_env/Worm-v0", BOARD)[0]


def test_the_optimiser_steps_and_differentiates_the_worm_on_its_substrate(board_worm):
    """A periodic optimum on the washboard beats its sine start; its speed, replayed through
    the env on the same ground from the same reset, is the env's; flat ground gives 0."""
    config = board_worm
    start = optimize.sine_start(config, 4, k=2.0 * np.pi)
    flat = optimize.worm_setup("crawl_env/Worm-v0", {**SMALL, "friction": "isotropic"})[0]
    assert abs(optimize.speed_of(flat, optimize.tile(start, 40), transient=10)) < 1e-13
    before = optimize.speed_of(config, optimize.tile(start, 40), transient=10)
    result = optimize.optimize_periodic(config, 4, start, transient=10, window=30, maxiter=30)
    assert abs(result["speed"]) > abs(before) + 1e-3
    env = gym.make("crawl_env/Worm-v0", reset_noise_scale=0.0, **BOARD).unwrapped
    env.reset(seed=0)
    begin = env.centroid[0]
    moments = optimize.tile(result["theta"], 40)
    for m in moments:
        env.step(config.actions_of(m))
    env_speed = (env.centroid[0] - begin) / (40 * config.params.dt)
    assert optimize.speed_of(config, moments) == pytest.approx(env_speed, rel=1e-12, abs=1e-15)


def test_on_a_friction_field_the_optimiser_rates_the_centroid_the_env_rewards():
    """The field's contact centroid: moments replayed through the env move it as far."""
    kwargs = {**SMALL, "substrate": {"friction": {"kind": "gradient", "slope": 0.8}}}
    config = optimize.worm_setup("crawl_env/Worm-v0", kwargs)[0]
    theta = np.random.default_rng(1).uniform(-1, 1, (4, config.n_moments))
    moments = optimize.tile(config.moments_of(theta), 60)
    env = gym.make("crawl_env/Worm-v0", reset_noise_scale=0.0, **kwargs)
    env.reset(seed=0)
    total = sum(env.step(config.actions_of(m))[1] for m in moments)
    env_speed = total / (60 * config.params.dt)
    assert optimize.speed_of(config, moments) == pytest.approx(env_speed, rel=1e-9)


def test_the_optimiser_s_gradient_on_a_substrate_is_that_of_its_speed():
    # Newton to round-off: the gradient is then exact to round-off (crawl_env.physics.worm.adjoint)
    config = optimize.worm_setup("crawl_env/Worm-v0", {**BOARD, "newton_tol": 1e-12})[0]
    steps, transient = 12, 2
    weights = optimize.window_weights(steps, transient, config.params.dt, config.params.length)
    rows = np.random.default_rng(3).uniform(-0.8, 0.8, (steps, config.n_moments))
    f, _ = optimize._objective(config, optimize.start_positions(config), steps, weights,
                               lambda z: z.reshape(rows.shape), lambda g: g.ravel())  # fmt: skip
    value, grad = f(rows.ravel())
    assert value == pytest.approx(-optimize.speed_of(config, rows, transient), rel=1e-12)
    h = 1e-6
    for j in (0, 7, 31):
        e = np.zeros(rows.size)
        e[j] = h
        central = (f(rows.ravel() + e)[0] - f(rows.ravel() - e)[0]) / (2 * h)
        assert grad[j] == pytest.approx(central, rel=1e-5, abs=1e-10)


def test_optimize_command_runs_on_a_substrate(tmp_path):
    main(["optimize", "worm-periodic", "--periods", "4", "--env-kwargs", json.dumps(BOARD),
          "--maxiter", "10", "--out", str(tmp_path)])  # fmt: skip
    result = json.loads((tmp_path / "worm_periodic.json").read_text())
    assert result["env_kwargs"] == BOARD and abs(result["speed"]) > 1e-3


def test_the_optimum_key_holds_the_substrate_and_drawn_ground_has_no_optimum():
    key = optimum_cache.optimum_key
    assert key("crawl_env/Worm-v0", {"substrate": "flat"}) == key("crawl_env/Worm-v0", {})
    board = key("crawl_env/Worm-v0", {"substrate": "washboard"})
    assert board != key("crawl_env/Worm-v0", {})
    turned = {"surface": {"kind": "washboard", "angle": 0.1}}
    assert board != key("crawl_env/Worm-v0", {"substrate": turned})
    assert not optimum_cache.applies("crawl_env/WormTerrain-v0")
    with pytest.raises(ValueError, match="draws its ground per episode"):
        optimize.worm_setup("crawl_env/WormTerrain-v0", {})


@pytest.mark.parametrize(
    ("env_kwargs", "searched"),
    [({"friction": "isotropic"}, False),
     ({"friction": "isotropic", "substrate": "washboard"}, True),
     ({"friction": "isotropic", "substrate": "gradient"}, True)],
)  # fmt: skip
def test_the_isotropic_optimum_is_zero_only_on_flat_uniform_ground(
    tmp_path, monkeypatch, env_kwargs, searched
):
    """The theorem makes the isotropic worm's optimum 0 on flat, uniform ground only: on a
    washboard or a friction gradient the optimum is searched for (here: read from the
    cache)."""
    from crawl_agents.config import config_from_dict
    from crawl_agents.evaluate import optimum_summary

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    if searched:
        cached_optimum("crawl_env/Worm-v0", env_kwargs)
    cfg = config_from_dict({"env_id": "crawl_env/Worm-v0", "env_kwargs": env_kwargs})
    summary = optimum_summary(tmp_path, cfg, {"episode_seconds": 50.0, "mean_speed": 0.5})
    if searched:
        assert summary["optimum_speed"] == 2.5
        assert summary["optimum_ratio"] == pytest.approx(0.2)
    else:
        assert summary == {"lifts": False, "optimum_gait": None, "optimum_speed": 0.0}
