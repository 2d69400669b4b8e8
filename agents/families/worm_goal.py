"""``worm-goal``: the open-loop baseline of a worm steering to a goal (WormGoal-v0).

The best travelling wave plus a constant bias moment *aimed at each goal*: the wave with
every bias of a grid is run once from the straight start, and for each episode (its goal in
the start frame) the bias whose track reaches the goal first (or, if none does, comes
closest) is chosen and run in that episode. The gait never looks at the worm after the
reset: it is open loop, given the goal. Its speed is the mean speed of closing on the goals
of the evaluation's episodes, so it is computed over those episodes (``per_episode``).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import gymnasium as gym
import numpy as np

from crawl_agents.errors import json_mapping, number
from crawl_agents.families.base import GaitFamily
from crawl_agents.families.worm_turn import forward_wave
from crawl_agents.gaits import (
    biased_wave_action,
    body_kwargs,
    rollout_worm_batch,
    with_full_contact,
    worm_forward_id,
)
from crawl_agents.runfiles import write_csv
from crawl_env import entry_of
from crawl_env.bodies.worm import WormBody
from crawl_env.tasks.goal import Goal

BIASES = tuple(np.round(np.linspace(-0.5, 0.5, 41), 6))  # a goal's aim, action units


def start_frames(env, seeds) -> tuple[np.ndarray, np.ndarray]:
    """Each seeded episode of ``env`` (an unwrapped goal env): its goal in its start frame
    (centroid at the origin, heading along +x), ``(S, 2)`` in body lengths, and its distance
    at the reset ``(S,)``."""
    goals, distances = [], []
    for seed in seeds:
        _, info = env.reset(seed=int(seed))
        angle = env.task.frame.angle[0]
        offset = (info["goal"] - info["centroid"]) / env.params.length
        c, s = math.cos(angle), math.sin(angle)
        goals.append([c * offset[0] + s * offset[1], -s * offset[0] + c * offset[1]])
        distances.append(info["goal_distance"])
    return np.array(goals), np.array(distances)


def aim(tracks: np.ndarray, goals: np.ndarray, radius: float) -> np.ndarray:
    """For each goal ``(S, 2)``, the track ``(T + 1, B, 2)`` (start frame, body lengths) that
    comes within ``radius`` of it first, or else the one that comes closest: ``(S,)``."""
    distance = np.linalg.norm(tracks[:, :, None, :] - goals[None, None], axis=-1)  # T, B, S
    inside = distance < radius
    first = np.where(inside.any(axis=0), inside.argmax(axis=0), tracks.shape[0])  # B, S
    reached = first.min(axis=0) < tracks.shape[0]
    return np.where(reached, first.argmin(axis=0), distance.min(axis=0).argmin(axis=0))


def goal_episodes(env_id: str, gait: dict, env_kwargs: dict, seeds, n_steps: int) -> list[dict]:
    """Run the aimed circling wave in the seeded episodes of ``env_id`` (at most ``n_steps``
    steps): per episode ``success``, ``time`` (s, None if not reached), ``closed`` (the
    distance closed, L), ``steps`` and the chosen ``bias``."""
    kwargs = {**env_kwargs, "action_mode": "moments"}
    config = entry_of(env_id).configure(kwargs)
    params, n_act, max_moment = config.params, config.n_actions, config.max_moment
    biases = np.array(gait["biases"])
    wave = (max_moment, gait["omega"], gait["k"])

    def circling(bias):
        return lambda step: with_full_contact(
            biased_wave_action(step, params, max_moment, *wave, bias), n_act
        )

    straight = {**body_kwargs(env_id, kwargs), "reset_noise_scale": 0.0}
    run = rollout_worm_batch(worm_forward_id(), circling(biases), n_steps, len(biases), straight)
    tracks = (run["centroid"] - run["centroid"][0]) / params.length
    env = gym.make(env_id, **env_kwargs).unwrapped
    goals, start = start_frames(env, seeds)
    chosen = biases[aim(tracks, goals, env.task.goal_radius)]
    run = rollout_worm_batch(env_id, circling(chosen), n_steps, len(seeds), kwargs, list(seeds))
    episodes = []
    for i, done in enumerate(run["first_done"]):
        steps = int(done) if done else n_steps
        episodes.append({
            "success": bool(done),
            "time": done * params.dt if done else None,
            "closed": float(start[i] - run["done_info"]["goal_distance"][i]),
            "steps": steps,
            "bias": float(chosen[i]),
        })  # fmt: skip
    return episodes


def goal_summary(episodes: list[dict], dt: float) -> dict:
    """Success rate, median time to goal (s, None if no episode reached it) and the mean
    speed of closing on the goal (distance closed over the episode's time, L/s)."""
    times = [e["time"] for e in episodes if e["success"]]
    return {
        "success_rate": len(times) / len(episodes),
        "median_time_to_goal": float(np.median(times)) if times else None,
        "mean_speed": float(np.mean([e["closed"] / (e["steps"] * dt) for e in episodes])),
    }


class WormGoal(GaitFamily):
    kind = "worm-goal"
    help = (
        "WormGoal-v0's open-loop baseline: the best wave plus a bias aimed at each goal, "
        "over seeded episodes"
    )
    body, task = WormBody, Goal
    parameters = ("omega", "k", "biases")
    per_episode = True

    def search(self, env_id: str, env_kwargs: dict) -> dict:
        wave = forward_wave(env_id, env_kwargs)
        return {"kind": self.kind, "omega": wave["omega"], "k": wave["k"], "biases": list(BIASES)}

    def episodes(self, env_id, gait, seconds, env_kwargs, seeds) -> tuple[list[dict], float]:
        """The gait's episodes ``seeds`` (at most ``seconds`` long) and the control interval."""
        dt = entry_of(env_id).configure(env_kwargs).params.dt
        return goal_episodes(env_id, gait, env_kwargs, seeds, int(round(seconds / dt))), dt

    def speed(self, env_id, gait, seconds, env_kwargs, seeds=(0,)) -> float:
        return goal_summary(*self.episodes(env_id, gait, seconds, env_kwargs, seeds))["mean_speed"]

    def summary(self, env_id, gait, seconds, env_kwargs, seeds) -> dict:
        """Also ``best_gait_success_rate`` and ``best_gait_median_time_to_goal`` (s)."""
        goal = goal_summary(*self.episodes(env_id, gait, seconds, env_kwargs, seeds))
        return {
            "best_gait_speed": goal["mean_speed"],
            "best_gait_seconds": seconds,
            "best_gait_success_rate": goal["success_rate"],
            "best_gait_median_time_to_goal": goal["median_time_to_goal"],
        }

    def describe(self, gait: dict) -> str:
        biases = gait["biases"]
        return (
            f"wave omega={gait['omega']:.2f} rad/s, k={gait['k']:.2f} rad/L plus a constant bias "
            f"aimed at each goal, {len(biases)} biases in [{min(biases):g}, {max(biases):g}]"
        )

    def add_arguments(self, parser) -> None:
        parser.add_argument(
            "--episodes", type=number(int, minimum=1), default=100, help="episodes (default: 100)"
        )
        parser.add_argument(
            "--seed",
            type=number(int, minimum=0),
            default=10_000,
            help="the first episode's seed (default: 10000, crawl eval's for a run of seed 0)",
        )
        parser.add_argument(
            "--env-kwargs", type=json_mapping, default={}, help="env kwargs as JSON"
        )
        parser.add_argument(
            "--out", default="runs/baseline", help="output dir (default: runs/baseline)"
        )

    def run(self, args) -> list[Path]:
        """The aimed wave in the episodes ``seed, seed + 1, ...``, each a row of
        ``worm_goal_episodes.csv``; the gait and its success rate, median time and mean
        speed in ``worm_goal_best.json``."""
        self.check_env_kwargs(args.env_kwargs)
        env_id, kwargs, out = self.home_id(), args.env_kwargs, Path(args.out)
        gait = self.search(env_id, kwargs)
        steps, dt = entry_of(env_id).max_episode_steps, entry_of(env_id).configure(kwargs).params.dt
        seeds = list(range(args.seed, args.seed + args.episodes))
        rows = goal_episodes(env_id, gait, kwargs, seeds, steps)
        out.mkdir(parents=True, exist_ok=True)
        written = [out / "worm_goal_episodes.csv", out / "worm_goal_best.json"]
        write_csv(written[0], ({"seed": s, **row} for s, row in zip(seeds, rows, strict=True)))
        best = {**gait, **goal_summary(rows, dt), "episodes": args.episodes, "seed": args.seed,
                "seconds": steps * dt, "env_kwargs": kwargs}  # fmt: skip
        written[1].write_text(json.dumps(best, indent=2))
        median = best["median_time_to_goal"]
        print(
            f"{self.describe(best)}: reached {best['success_rate']:.0%} of "
            f"{args.episodes} goals, median time " + ("-" if median is None else f"{median:.2f} s")
        )
        return written
