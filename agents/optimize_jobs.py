"""The ``crawl optimize`` commands: run the solver (``crawl_agents.optimize``) on a worm env,
write its record and figures, print the report.

``crawl optimize worm-periodic`` writes ``worm_periodic.json``, ``worm_periodic_gait.png``
(a kymograph of the last 2 s of the gait, beside the policy's when ``--run`` gives one) and
``worm_periodic_history.png`` (the objective at each evaluation); ``worm-episode`` the same
files named ``worm_episode``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

import crawl_env
from crawl_agents.config import find_config, load_config
from crawl_agents.errors import UserError, user_errors
from crawl_agents.evaluate import evaluate_policy
from crawl_agents.optimize import episode_optimum, periodic_optimum, speed_of, tile, worm_setup
from crawl_agents.optimum_cache import applies
from crawl_agents.plots import Kymograph, draw_kymographs, plot_history
from crawl_agents.runfiles import check_writable, load_run, wrote
from crawl_env import entry_of

GAIT_WINDOW = 40  # the gait figure shows the last 40 control steps (2 s at dt = 0.05)


def env_of(args) -> tuple[str, dict]:
    """``(env_id, env_kwargs)`` from ``--run`` (its config), ``--config`` or ``--env-id`` /
    ``--env-kwargs``."""
    if args.run:
        if not (Path(args.run) / "config.yaml").is_file():
            raise UserError(f"--run {args.run}: not a run dir (it has no config.yaml)")
        with user_errors(str(Path(args.run) / "config.yaml")):
            cfg = load_config(Path(args.run) / "config.yaml")
        return cfg.env_id, cfg.env_kwargs
    if args.config:
        with user_errors(args.config):
            cfg = load_config(find_config(args.config))
        return cfg.env_id, cfg.env_kwargs
    return args.env_id, args.env_kwargs


def checked_setup(args) -> tuple[str, dict, object, int]:
    """``(env_id, env_kwargs, worm config, episode steps)`` of the command, once every
    argument is checked (before anything is computed): the env a worm crawling forward
    (the optimiser's body and objective), its keywords valid, ``--out`` writable."""
    env_id, env_kwargs = env_of(args)
    with user_errors("--env-id"):
        entry_of(env_id)
    if not applies(env_id):
        ids = ", ".join(i for i in crawl_env.ENV_IDS if applies(i))
        raise UserError(f"{env_id}: crawl optimize optimises a worm crawling forward ({ids})")
    with user_errors(f"env_kwargs of {env_id}"):
        config, steps = worm_setup(env_id, env_kwargs)
    check_writable(Path(args.out), "--out")
    return env_id, env_kwargs, config, steps


def policy_actions(run_dir: str | None, trust_pickles: bool = False) -> np.ndarray | None:
    """The actions of one deterministic episode of the run's policy (a worm in moments mode
    that does not lift only: its actions are moments)."""
    if not run_dir:
        return None
    model, obs_normalizer, cfg, _ = load_run(Path(run_dir), trust_pickles)
    config = entry_of(cfg.env_id).configure(cfg.env_kwargs)
    if config.action_mode != "moments" or config.friction_control:
        return None
    result = evaluate_policy(model, obs_normalizer, cfg, episodes=1, seed=cfg.eval_seed)
    return np.clip(np.asarray(result["episodes"][0]["actions"]), -1.0, 1.0)


def gait_panels(config, controls: np.ndarray, title: str, policy=None) -> list[Kymograph]:
    """The last ``GAIT_WINDOW`` steps of ``controls`` as kymographs: the moments (one
    colour scale, +-max_moment), the friction multipliers of a worm that lifts (0 to 1),
    and the policy's moments (``policy``: its actions) with its open-loop speed."""
    moments, friction = config.split(controls[-GAIT_WINDOW:])
    limit = (-config.max_moment, config.max_moment)
    moment_rows = "interior node (head at the top)"
    panels = [Kymograph(title, moments, moment_rows, "bending moment", limit, "coolwarm", 1)]
    if friction is not None:
        panels.append(Kymograph("its node friction multipliers (1: full contact)", friction,
                                "node (head at the top)", "friction multiplier", (0.0, 1.0),
                                "viridis"))  # fmt: skip
    if policy is not None:
        speed = speed_of(config, config.moments_of(policy))
        panels.append(Kymograph(f"the policy (open loop): {speed:.3f} L/s",
                                config.moments_of(policy[-GAIT_WINDOW:]), moment_rows,
                                "bending moment", limit, "coolwarm", 1))  # fmt: skip
    return panels


def write_result(out: Path, name: str, result: dict, config, controls: np.ndarray, title: str,
                 policy=None) -> list[Path]:  # fmt: skip
    """``name.json``, ``name_gait.png`` (``gait_panels``) and ``name_history.png`` in
    ``out``; returns their paths."""
    out.mkdir(parents=True, exist_ok=True)
    written = [out / f"{name}.json", out / f"{name}_gait.png", out / f"{name}_history.png"]
    time_axis = entry_of(result["env_id"]).body_class.TIME_UNIT.axis
    draw_kymographs(gait_panels(config, controls, title, policy), config.params.dt, time_axis,
                    written[1])  # fmt: skip
    plot_history(result["history"], written[2], f"{title}: convergence")
    written[0].write_text(json.dumps(result, indent=2))
    return written


def main_periodic(args) -> dict:
    """``crawl optimize worm-periodic``."""
    env_id, env_kwargs, config, steps = checked_setup(args)
    print(f"{env_id} {env_kwargs or ''}: periodic gaits of {list(args.periods)} steps")
    policy = policy_actions(args.run, args.trust_pickles)
    result = periodic_optimum(env_id, env_kwargs, policy, args.periods, args.random_starts,
                              args.seed, args.maxiter)  # fmt: skip
    controls = tile(np.asarray(result["theta"]), steps)
    lifting = " with lifting" if result["lifting"] else ""
    title = (f"optimal periodic gait{lifting}: {result['speed']:.3f} L/s, period "
             f"{result['period']}")  # fmt: skip
    written = write_result(Path(args.out), "worm_periodic", result, config, controls, title,
                           policy)  # fmt: skip
    print(
        f"best: period {result['period']} (from {result['start']}), {result['speed']:.4f} L/s "
        f"over {result['seconds']:g} s from the straight start; verify (4x substeps): "
        f"{100 * result['verify_relative_change']:.2f}%"
    )
    wrote(written)
    return result


def main_episode(args) -> dict:
    """``crawl optimize worm-episode``."""
    env_id, env_kwargs, config, steps = checked_setup(args)
    actions = policy_actions(args.run, args.trust_pickles)
    if actions is not None:
        start, origin = config.moments_of(actions), "policy"
    else:
        print("the start: the best periodic gait")
        periodic = periodic_optimum(env_id, env_kwargs, None, args.periods, 1, args.seed,
                                    args.maxiter)  # fmt: skip
        start, origin = tile(np.asarray(periodic["theta"]), steps), "periodic"
    print(f"{env_id}: the whole {steps}-step episode from the {origin} gait")
    result = episode_optimum(env_id, env_kwargs, start, origin, args.maxiter)
    controls = np.asarray(result["moments"])
    title = f"optimal episode: {result['speed']:.3f} L/s over {result['seconds']:g} s"
    written = write_result(Path(args.out), "worm_episode", result, config, controls, title)
    print(
        f"episode optimum: {result['speed']:.4f} L/s (start {result['start_speed']:.4f}), "
        f"{result['iterations']} iterations; verify (4x substeps): "
        f"{100 * result['verify_relative_change']:.2f}%"
    )
    wrote(written)
    return result
