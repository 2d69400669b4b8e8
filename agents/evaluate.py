"""Evaluate a trained policy: deterministic episodes, plots, GIF and a solver-accuracy check.

Each env's progress is measured as its task says (``crawl_agents.tasks``: forward, the
displacement along +x; turning, the rotation; a goal, the distance closed), its rate as
``progress / (steps * dt)`` per unit of the body's time, and the summary adds the
statistics the task names. Every number is printed next to the best open-loop gait of the
families that drive the env (``crawl_agents.baseline``) run for the same duration (for a goal,
over the same episodes) and, for a worm crawling forward, its optimal periodic gait
(``crawl_agents.optimum_cache``).
"""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env import VecNormalize

from crawl_agents import baseline, optimum_cache, runfiles
from crawl_agents.config import COMPILING, ExperimentConfig, compile_kernels, make_env
from crawl_agents.families import family_of
from crawl_agents.phases import phase
from crawl_agents.plots import plot_actions, plot_track, write_gif
from crawl_agents.tasks import measure_of, statistics
from crawl_env import entry_of

SNAPSHOT_EVERY = 100  # steps between body snapshots in the track plot
GIF_FRAMES = 200  # one frame per control step for the first 200 steps (10 s at dt=0.05)


def run_episode(model, obs_normalizer: VecNormalize | None, env: gym.Env, seed: int) -> dict:
    """One deterministic episode; returns actions ``(steps, n_act)``, the task's progress
    (``displacement``: along +x, the rotation or the distance closed) and its rate
    (``speed``), and whether it ended at its goal (``success``).

    An episode ends when the env terminates it (a goal reached) or truncates it: at its
    time limit, or at a step whose solver failed (``info["solver_failed"]``, counted as
    ``solver_failures``). ``obs_normalizer`` (frozen VecNormalize stats, or None) maps raw
    observations to the policy's input. ``snapshots`` are node positions ``(m, n_nodes,
    2)`` every ``SNAPSHOT_EVERY`` steps and at the end; ``frames`` are rgb arrays when
    ``env`` renders; ``wave`` is the worm's wave in force ``(steps, 3)`` (A, omega, k) in
    wave mode, else None.
    """
    obs, _ = env.reset(seed=seed)
    unwrapped = env.unwrapped
    measure = measure_of(env.spec.id)
    start = measure.start(unwrapped)
    actions, track, snapshots, frames = [], [unwrapped.centroid], [unwrapped.positions], []
    waves = []  # wave mode: the wave in force after each step
    done, failures, terminated = False, 0, False
    while not done:
        policy_obs = obs_normalizer.normalize_obs(obs) if obs_normalizer is not None else obs
        action, _ = model.predict(policy_obs, deterministic=True)
        actions.append(action)
        obs, _, terminated, truncated, info = env.step(action)
        failures += bool(info.get("solver_failed", False))  # such a step truncates
        done = terminated or truncated
        track.append(unwrapped.centroid)
        wave = getattr(unwrapped, "wave_parameters", None)
        if wave is not None:
            waves.append(wave)
        if len(actions) % SNAPSHOT_EVERY == 0:
            snapshots.append(unwrapped.positions)
        if env.render_mode == "rgb_array" and len(actions) <= GIF_FRAMES:
            frames.append(env.render())
    if len(actions) % SNAPSHOT_EVERY:  # an episode ended early (a goal reached): its last body
        snapshots.append(unwrapped.positions)
    return {
        **episode_stats(unwrapped, measure, start, len(actions)),
        "success": bool(terminated),
        "goal": getattr(unwrapped, "goal", None),
        "actions": np.asarray(actions),
        "track": np.asarray(track),
        "snapshots": np.asarray(snapshots),
        "frames": frames,
        "wave": np.asarray(waves) if waves else None,
        "solver_failures": failures,
    }


def episode_stats(unwrapped, measure, start: float, steps: int) -> dict:
    """The task's progress since ``start`` (``measure.start`` at the reset) and its mean
    rate (per unit of the body's time)."""
    displacement = measure.progress(unwrapped, start)
    return {
        "displacement": float(displacement),
        "speed": float(displacement / (steps * unwrapped.params.dt)),
        "steps": steps,
    }


def replay(actions: np.ndarray, cfg: ExperimentConfig, seed: int, env_kwargs: dict) -> dict:
    """Apply a recorded action sequence open loop in a fresh env built with ``env_kwargs``
    (every action, also past a goal the refined worm reaches sooner)."""
    env = make_env(cfg.env_id, env_kwargs)
    env.reset(seed=seed)
    measure = measure_of(cfg.env_id)
    start = measure.start(env.unwrapped)
    for action in actions:
        env.step(action)
    return episode_stats(env.unwrapped, measure, start, len(actions))


def refined_kwargs(cfg: ExperimentConfig) -> dict:
    """The config's env kwargs with the body's refined solver (``refined_keywords``: 4x
    the substeps and, for a body solved by Newton, a 100x tighter tolerance)."""
    config = entry_of(cfg.env_id).configure(cfg.env_kwargs)
    return {**cfg.env_kwargs, **config.refined_keywords()}


def evaluate_policy(
    model, obs_normalizer, cfg: ExperimentConfig, episodes: int, seed: int, render: bool = False
) -> dict:
    """Run ``episodes`` deterministic episodes (seeds ``seed, seed+1, ...``); returns the
    summary, the task's ``statistics`` (also in the summary), the episodes and the
    unwrapped env they ran in.

    ``mean_displacement`` and ``mean_speed`` are the task's progress and rate
    (``crawl_agents.tasks``); the statistics are those the task names, e.g. for turning
    ``max_centroid_drift`` (L; round-off under isotropic friction) and ``anisotropy``, for
    a goal ``success_rate``, ``median_time_to_goal`` and ``episode_seconds`` as the time
    limit, not the first episode's length."""
    env = make_env(cfg.env_id, cfg.env_kwargs, render_mode="rgb_array" if render else None)
    results = [run_episode(model, obs_normalizer, env, seed + i) for i in range(episodes)]
    displacement = np.array([r["displacement"] for r in results])
    speed = np.array([r["speed"] for r in results])
    summary = {
        "mean_displacement": float(displacement.mean()),
        "std_displacement": float(displacement.std()),
        "mean_speed": float(speed.mean()),
        "std_speed": float(speed.std()),
        "episode_steps": results[0]["steps"],
        "episode_seconds": results[0]["steps"] * env.unwrapped.params.dt,
        "solver_failures": sum(r["solver_failures"] for r in results),
    }
    task_statistics = statistics(cfg.env_id, results, env)
    return {"summary": {**summary, **task_statistics}, "statistics": task_statistics,
            "episodes": results, "env": env.unwrapped}  # fmt: skip


def main(args) -> dict:
    """The ``crawl eval`` command; ``args`` from ``crawl_agents.cli``."""
    model, obs_normalizer, cfg, run_dir = runfiles.load_run(Path(args.run), args.trust_pickles)
    with phase(COMPILING):
        compile_kernels(cfg.env_id, cfg.env_kwargs)
    seed = cfg.eval_seed
    result = evaluate_policy(model, obs_normalizer, cfg, args.episodes, seed, render=args.video)
    summary = {"env_id": cfg.env_id, "episodes": args.episodes, **result["summary"]}
    seeds = [seed + i for i in range(args.episodes)]
    summary.update(
        baseline.best_gait_over(
            run_dir, cfg.env_id, cfg.env_kwargs, summary["episode_seconds"], seeds
        )
    )
    if "best_gait_speed" in summary:
        summary["speed_ratio"] = summary["mean_speed"] / summary["best_gait_speed"]
    if optimum_cache.applies(cfg.env_id) and not getattr(args, "no_optimum", False):
        summary.update(optimum_summary(run_dir, cfg, summary))
    first = result["episodes"][0]
    if args.verify:
        summary.update(verify(first, cfg, summary, model, obs_normalizer))
    measure = measure_of(cfg.env_id)
    written = [run_dir / "eval_track.png", run_dir / "eval_actions.png"]
    plot_track(first, written[0], f"{cfg.env_id}: {first['speed']:.3f} {measure.rate_unit}")
    unwrapped = result["env"]
    plot_actions(first, written[1], unwrapped, summary.get("best_gait"))
    if args.video:
        written.append(run_dir / "eval.gif")
        write_gif(first["frames"], written[-1], unwrapped.metadata["render_fps"])
    written.append(record_path(run_dir, summary))
    runfiles.write_json(written[-1], summary)
    if not args.json:  # with --json the command line prints the summary, alone on stdout
        print_summary(summary)
    runfiles.wrote(written)
    return summary


def record_path(run_dir: Path, summary: dict) -> Path:
    """Where the evaluation is recorded: ``eval.json``, unless that holds a verified
    evaluation (``--verify``) and this one is not: then ``eval_unverified.json``, and a
    line says so. A verified record is replaced only by another verified one."""
    path = run_dir / "eval.json"
    if "verify_relative_change" in summary or not path.exists():
        return path
    try:
        verified = "verify_relative_change" in json.loads(path.read_text())
    except (OSError, ValueError, TypeError):
        verified = False
    if not verified:
        return path
    print(f"{path} holds a verified evaluation: kept; this one is in eval_unverified.json "
          f"(crawl eval --verify replaces eval.json)")  # fmt: skip
    return run_dir / "eval_unverified.json"


def optimum_summary(run_dir: Path, cfg: ExperimentConfig, summary: dict) -> dict:
    """The optimal periodic gait without lifting (``crawl_agents.optimum_cache``) over the
    episode's duration and the policy's share of it; ``lifts``: whether the policy may lift
    (and so beat it). Under isotropic friction on flat, uniform ground that optimum is 0, by
    the theorem: not computed (a friction field or a curved surface breaks the theorem, and
    the optimum is searched for there)."""
    config = entry_of(cfg.env_id).configure(cfg.env_kwargs)
    out = {"lifts": config.friction_control}
    if config.params.mu_t == config.params.mu_n and config.substrate.is_trivial:
        return {**out, "optimum_gait": None, "optimum_speed": 0.0}
    seconds = summary["episode_seconds"]
    out.update(optimum_cache.optimum_over(run_dir, cfg.env_id, cfg.env_kwargs, seconds))
    out["optimum_ratio"] = summary["mean_speed"] / out["optimum_speed"]
    return out


def verify(first: dict, cfg: ExperimentConfig, summary: dict, model, obs_normalizer) -> dict:
    """Replay the first episode's actions on the refined solver (``refined_kwargs``): the
    relative change of its progress (displacement, rotation, distance closed), and of the
    best gait's speed (for a gait whose speed depends on the episodes, a goal's: in the
    first episode); and run the policy itself, closed loop, in the refined env: the
    relative change of its progress (an open-loop replay also tests the gait's stability:
    a gait that steers by feedback can drift off its course without it, which the
    closed-loop run tells apart)."""
    fine_kwargs = refined_kwargs(cfg)
    seed = cfg.eval_seed
    progress = first["displacement"]
    fine = replay(first["actions"], cfg, seed, fine_kwargs)["displacement"]
    closed = run_episode(model, obs_normalizer, make_env(cfg.env_id, fine_kwargs), seed)
    checks = {
        "verify_relative_change": relative_change(fine, progress),
        "verify_closed_loop_relative_change": relative_change(closed["displacement"], progress),
    }
    if "best_gait" not in summary:
        return checks
    gait, seconds = summary["best_gait"], summary["episode_seconds"]
    family = family_of(gait, cfg.env_id, cfg.env_kwargs)
    fine_best = family.speed(cfg.env_id, gait, seconds, fine_kwargs, seeds=[seed])
    best = summary["best_gait_speed"]
    if family.per_episode:
        best = family.speed(cfg.env_id, gait, seconds, cfg.env_kwargs, seeds=[seed])
    return {**checks, "verify_best_gait_relative_change": relative_change(fine_best, best)}


def relative_change(new: float, old: float) -> float:
    """``|new - old| / |old|``."""
    return abs(new - old) / abs(old)


def print_summary(summary: dict) -> None:
    """Human-readable lines: policy vs the best open-loop gait over the same duration."""
    env_id = summary["env_id"]
    measure = measure_of(env_id)
    speed_unit = measure.rate_unit
    seconds = f"{summary['episode_seconds']:g} {measure.time_unit}"
    goal = "success_rate" in summary
    print(f"{env_id}  {summary['episodes']} episodes x {'at most ' if goal else ''}{seconds}")
    print(
        f"  policy      {measure.quantity} {summary['mean_displacement']:.3f} "
        f"+- {summary['std_displacement']:.3f} {measure.unit}   {measure.rate} "
        f"{summary['mean_speed']:.4f} +- {summary['std_speed']:.4f} {speed_unit}"
    )
    if goal:
        print(f"  reached     {reached(summary, '')} (the policy)")
        if "best_gait_success_rate" in summary:
            print(f"              {reached(summary, 'best_gait_')} (the best gait)")
    print(f"  {baseline.describe_best(summary, env_id)}")
    if "speed_ratio" in summary:
        print(f"  ratio       {summary['speed_ratio']:.3f}")
    if "max_centroid_drift" in summary:
        isotropic = summary.get("anisotropy") == 1.0
        print(
            f"  centroid    at most {summary['max_centroid_drift']:.3g} L from its start"
            + (" (isotropic friction: it cannot move, this is round-off)" if isotropic else "")
        )
    without = " without lifting" if summary.get("lifts") else ""
    if "optimum_ratio" in summary:
        print(
            f"  optimum     {summary['optimum_speed']:.4f} {speed_unit} over {seconds} (the "
            f"optimal periodic gait{without}, period {summary['optimum_gait']['period']} "
            f"steps): the policy reaches {summary['optimum_ratio']:.1%} of it"
        )
    elif "optimum_speed" in summary:  # isotropic friction
        print(f"  optimum     0 {speed_unit}{without}: under isotropic friction no moments move it")
    print(f"  solver      {summary['solver_failures']} failed steps (each ends its episode)")
    if "verify_relative_change" in summary:
        print_verify(summary, measure.quantity)


def print_verify(summary: dict, quantity: str) -> None:
    """The ``verify`` line: the relative changes on the refined solver."""
    change = summary["verify_relative_change"]
    verdict = "ok" if change < 0.05 else "TOO LARGE (target < 5%)"
    best = summary.get("verify_best_gait_relative_change")
    best_text = "" if best is None else f"; the best gait's speed by {100 * best:.3f}%"
    print(
        f"  verify      4x substeps (newton_tol/100): {quantity} changes by "
        f"{100 * change:.3f}% ({verdict}){best_text}; the policy run in "
        f"the refined env by {100 * summary['verify_closed_loop_relative_change']:.3f}%"
    )


def reached(summary: dict, prefix: str) -> str:
    """``87% of the goals, median time 12.35 s`` from a goal summary's ``prefix`` keys."""
    median = summary[f"{prefix}median_time_to_goal"]
    time = "no goal reached" if median is None else f"median time {median:.2f} s"
    return f"{summary[f'{prefix}success_rate']:.0%} of the goals, {time}"
