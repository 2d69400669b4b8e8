"""The steering tasks' open-loop baselines and what crawl train/eval report for them."""

from __future__ import annotations

import json

import numpy as np
import pytest

from crawl_agents import baseline
from crawl_agents.cli import main
from crawl_agents.config import config_from_dict
from crawl_agents.families import worm_goal, worm_turn
from crawl_agents.train import train
from tests.agents.helpers import TINY, new_run

SMALL = {"n_segments": 8}  # a short worm: the searches take a second or two


def test_under_isotropic_friction_the_best_turner_is_a_shape_cycle_and_replays_at_its_rate(
    tmp_path,
):
    kwargs = {**SMALL, "friction": "isotropic"}
    main(["baseline", "worm-turn", "--seconds", "6", "--env-kwargs", json.dumps(kwargs),
          "--out", str(tmp_path)])  # fmt: skip
    best = json.loads((tmp_path / "worm_turn_best.json").read_text())
    rows = (tmp_path / "worm_turn_grid.csv").read_text().splitlines()
    cycles = len(worm_turn.AMPLITUDES) * len(worm_turn.PHASE_STEPS)
    assert len(rows) == 1 + cycles + len(worm_turn.CIRCLE_BIASES)
    assert best["kind"] == "worm-turn" and best["family"] == "cycle" and best["rate"] > 1e-3
    # the same cycle backwards (the opposite amplitude) turns the other way as fast
    mirrored = {**best, "amplitude": -best["amplitude"]}
    assert baseline.speed_for("crawl_env/WormTurn-v0", mirrored, 6.0, kwargs) == pytest.approx(
        -best["rate"], rel=1e-9
    )
    assert baseline.speed_for("crawl_env/WormTurn-v0", best, 6.0, kwargs) == pytest.approx(
        best["rate"], rel=1e-12
    )
    assert "two-mode cycle" in baseline.describe(best)


def test_under_anisotropic_friction_a_circling_wave_turns_faster_than_any_shape_cycle():
    wave = {"omega": 10 * np.pi, "k": 9.16}
    rows = worm_turn.turn_grid("crawl_env/WormTurn-v0", SMALL, wave, seconds=4.0)
    cycles = max(row["rate"] for row in rows if row["family"] == "cycle")
    circles = max(row["rate"] for row in rows if row["family"] == "circle")
    assert circles > 2 * cycles > 0


def test_a_goal_is_aimed_at_by_the_track_that_reaches_it_first_or_comes_closest():
    tracks = np.array([[[0, 0], [0, 0]], [[1, 0], [0, 1]], [[2, 0], [0, 2]]], dtype=float)
    goals = np.array([[2.0, 0.0], [0.0, 1.0], [5.0, 4.0], [0.6, 1.8]])  # the last: missed
    assert worm_goal.aim(tracks, goals, radius=0.5).tolist() == [0, 1, 0, 1]


def test_the_aimed_wave_reaches_near_goals_and_reports_each_episode():
    kwargs = {"goal_distance_min": 0.8, "goal_distance_max": 1.2, "goal_bearing_min": -1.0,
              "goal_bearing_max": 1.0}  # fmt: skip
    gait = {"kind": "worm-goal", "omega": 10 * np.pi, "k": 9.16, "biases": [-0.3, 0.0, 0.3]}
    episodes = worm_goal.goal_episodes(
        "crawl_env/WormGoal-v0", gait, kwargs, seeds=[0, 1, 2, 3], n_steps=300
    )
    assert [e["success"] for e in episodes] == [True] * 4
    for e in episodes:
        assert e["time"] == pytest.approx(e["steps"] * 0.05) and e["bias"] in gait["biases"]
        assert 0.5 < e["closed"] < 1.0  # from 0.8-1.2 L to within 0.25 L
    summary = worm_goal.goal_summary(episodes, 0.05)
    assert summary["success_rate"] == 1.0
    assert summary["median_time_to_goal"] == np.median([e["time"] for e in episodes])


TURN_GAIT = {"kind": "worm-turn", "family": "cycle", "amplitude": -1.0, "steps_per_phase": 15,
             "rate": 0.0141, "rotation": 0.7, "seconds": 50.0}  # fmt: skip
GOAL_GAIT = {"kind": "worm-goal", "omega": 31.4, "k": 9.2, "biases": [-0.2, 0.0, 0.2]}


def steering_run(directory, env_id, gait, **env_kwargs):
    run_dir = new_run(directory, env_id=env_id, env_kwargs=env_kwargs)
    (run_dir / "baseline.json").write_text(json.dumps(gait))  # skips the search
    train(config_from_dict({**TINY, "env_id": env_id, "env_kwargs": env_kwargs}), run_dir,
          progress="none")  # fmt: skip
    return run_dir


def test_eval_of_a_turning_policy_reports_its_rotation_rate_and_the_centroid_drift(
    tmp_path, capsys
):
    run_dir = steering_run(tmp_path, "crawl_env/WormTurn-v0", TURN_GAIT, friction="isotropic")
    capsys.readouterr()
    main(["eval", str(run_dir), "--episodes", "1", "--verify"])
    out = capsys.readouterr().out
    summary = json.loads((run_dir / "eval.json").read_text())
    assert summary["max_centroid_drift"] < 1e-12  # isotropic: the policy only turns
    assert summary["best_gait_speed"] == pytest.approx(0.0141, rel=0.02)  # re-run over 50 s
    assert summary["speed_ratio"] == summary["mean_speed"] / summary["best_gait_speed"]
    assert "optimum_speed" not in summary  # the forward optimum means nothing here
    assert "policy      rotation " in out and " rad   rate " in out and "rad/s" in out
    assert "best gait   0.0141 rad/s over 50 s (two-mode cycle: amplitude -1" in out
    assert "centroid    at most " in out and "verify      4x substeps" in out


def test_eval_of_a_goal_policy_reports_goals_reached_next_to_the_aimed_wave(tmp_path, capsys):
    near = {
        "goal_distance_min": 0.8,
        "goal_distance_max": 1.2,
        "goal_bearing_min": -0.3,
        "goal_bearing_max": 0.3,
    }  # fmt: skip  (goals ahead: the straight wave reaches them)
    run_dir = steering_run(tmp_path, "crawl_env/WormGoal-v0", GOAL_GAIT, **near)
    capsys.readouterr()
    main(["eval", str(run_dir), "--episodes", "2", "--json"])
    summary = json.loads(capsys.readouterr().out)
    for key in ("success_rate", "median_time_to_goal", "best_gait_success_rate",
                "best_gait_median_time_to_goal"):  # fmt: skip
        assert key in summary
    assert summary["episode_seconds"] == 50.0 and summary["best_gait_success_rate"] == 1.0
    metrics = json.loads((run_dir / "metrics.json").read_text())
    assert {"success_rate", "best_gait_success_rate"} <= metrics.keys()


def test_crawl_paper_turning_prints_the_cube_law_and_the_exact_reversal(capsys):
    main(["paper", "turning", "--cycles", "2"])
    out = capsys.readouterr().out
    exponent = float(out.split(" a^")[1].split()[0])
    assert 2.9 < exponent < 3.1
    sums = [float(line.split("|")[4]) for line in out.splitlines() if line.startswith("| 0.")]
    assert len(sums) == 5 and max(abs(s) for s in sums) < 1e-14


@pytest.mark.parametrize(
    "argv, message",
    [
        (["worm-goal", "--episodes", "0"], "argument --episodes: must be >= 1, got 0"),
        (["worm-goal", "--env-kwargs", '{"goal_radius": 5}'],
         "--env-kwargs: goal_radius must be < goal_distance_min"),
        (["worm-turn", "--env-kwargs", '{"n_segmnts": 5}'],
         "--env-kwargs: WormTurnEnv got an unexpected keyword argument 'n_segmnts'"),
    ],
)  # fmt: skip
def test_baseline_mistakes_are_one_line(argv, message, capsys):
    from tests.agents.test_cli import one_line_error

    prefix = f"crawl baseline {argv[0]}: {message}"
    assert one_line_error(["baseline", *argv], capsys).startswith(prefix)
