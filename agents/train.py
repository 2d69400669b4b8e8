"""Train PPO (Stable-Baselines3) on a crawl_env id from an experiment config.

A run dir holds:

=====================  =====================================================================
config.yaml            the resolved config (every field, after command-line overrides)
model.zip              final policy; ``vecnormalize.npz`` its observation/reward statistics
checkpoint/            the latest checkpoint set: model.zip + vecnormalize.npz + progress.json
                       (timesteps, wall-clock, solver failures); ``checkpoint.prev/`` the
                       one before it. What ``--resume`` starts from (``crawl_agents.runfiles``)
eval_history.csv       periodic deterministic evaluation (timesteps, speeds in L/s)
baseline.json          best open-loop gait for this env config (crawl_agents.baseline), if a
                       gait family drives it
metrics.json           final evaluation, the best gait's speed over the same duration,
                       wall-clock, timesteps, seed, threads, solver failures
tb/                    TensorBoard logs (when tensorboard is installed)
=====================  =====================================================================

Checkpoints are written every ``checkpoint_freq`` timesteps and every
``checkpoint_seconds`` of wall-clock, atomically, as one consistent set; a run killed at
any moment resumes from its last complete set, and its logs are trimmed back to it, so
no TensorBoard step is logged twice.
"""

from __future__ import annotations

import csv
import dataclasses
import functools
import importlib.util
import itertools
import shutil
import time
from pathlib import Path

import gymnasium as gym
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.vec_env import (
    DummyVecEnv,
    SubprocVecEnv,
    VecEnv,
    VecMonitor,
    VecNormalize,
)

from crawl_agents import baseline, runfiles
from crawl_agents.config import (
    COMPILING,
    ExperimentConfig,
    check_env_kwargs,
    compile_kernels,
    find_config,
    load_config,
    make_env,
    save_config,
)
from crawl_agents.errors import UserError, user_errors
from crawl_agents.evaluate import evaluate_policy, reached
from crawl_agents.phases import phase
from crawl_agents.progress import ProgressCallback
from crawl_agents.tasks import measure_of
from crawl_agents.threads import resolve_threads, thread_policy
from crawl_agents.vec_env import SB3VecEnv

EVAL_FIELDS = (
    "timesteps",
    "wall_clock",
    "mean_displacement",
    "std_displacement",
    "mean_speed",
    "std_speed",
)


def make_vec_env(cfg: ExperimentConfig) -> VecEnv:
    """``cfg.n_envs`` envs of ``env_id`` with ``env_kwargs``, monitored and seeded.

    The one place envs are built for training: by default the native batched vector env
    (one array computation steps every env), else SB3's Dummy/SubprocVecEnv of single envs.
    Both give the same trajectories for the same seed (``tests/envs/test_vector.py``).
    """
    if cfg.vectorization == "native":
        vector_env = gym.make_vec(
            cfg.env_id,
            num_envs=cfg.n_envs,
            vectorization_mode="vector_entry_point",
            **cfg.env_kwargs,
        )
        venv = VecMonitor(SB3VecEnv(vector_env))
    else:
        make = functools.partial(make_env, cfg.env_id, cfg.env_kwargs)
        vec_cls = SubprocVecEnv if cfg.vectorization == "subprocess" else DummyVecEnv
        venv = VecMonitor(vec_cls([make] * cfg.n_envs))
    venv.seed(cfg.seed)
    return venv


def count_solver_failures(infos) -> int:
    """Steps of ``infos`` (one dict per env) whose worm solver failed (``solver_failed``,
    absent means no failure); such a step ends its episode with ``truncated=True``."""
    return sum(bool(info.get("solver_failed", False)) for info in infos)


class RunCallback(BaseCallback):
    """Every ``eval_freq`` steps before the last evaluate (a row of ``eval_history.csv``);
    at the first rollout boundary after every ``checkpoint_freq`` steps or
    ``checkpoint_seconds`` save the checkpoint set; count solver failures. Steps are total
    (all-env) timesteps; ``progress`` is the checkpoint's ``progress.json`` a resumed run
    continues from. ``on_evaluation(summary, timesteps)`` is called after each periodic
    evaluation (a sweep reports it)."""

    def __init__(self, cfg: ExperimentConfig, run_dir: Path, progress: dict, on_evaluation=None):
        super().__init__()
        self.cfg, self.run_dir, self.on_evaluation = cfg, run_dir, on_evaluation
        self.wall_clock_offset = progress.get("wall_clock_seconds", 0.0)
        self.solver_failures = progress.get("solver_failures", 0)
        self.last_eval_speed = progress.get("last_eval_speed")
        self.started = self.last_checkpoint = time.monotonic()
        self.checkpointed_at = progress.get("timesteps", 0)
        self.next_eval = self.next_checkpoint = 0

    def _on_training_start(self) -> None:
        self.next_eval = self._next_multiple(self.cfg.eval_freq)
        self.next_checkpoint = self._next_multiple(self.cfg.checkpoint_freq)

    def _next_multiple(self, freq: int) -> float:
        return (self.num_timesteps // freq + 1) * freq if freq > 0 else float("inf")

    def wall_clock(self) -> float:
        return self.wall_clock_offset + time.monotonic() - self.started

    def last_eval_text(self) -> str:
        unit = measure_of(self.cfg.env_id).rate_unit
        return "-" if self.last_eval_speed is None else f"{self.last_eval_speed:.3f} {unit}"

    def _on_step(self) -> bool:
        self.solver_failures += count_solver_failures(self.locals.get("infos", ()))
        # the last step's evaluation is the final one, after the last update (train())
        if self.next_eval <= self.num_timesteps < self.cfg.total_timesteps:
            self.next_eval = self._next_multiple(self.cfg.eval_freq)
            summary = record_evaluation(self.model, self.cfg, self.run_dir, self.wall_clock())
            self.last_eval_speed = summary["mean_speed"]
            self.logger.record("eval/mean_speed", summary["mean_speed"])
            self.logger.record("eval/mean_displacement", summary["mean_displacement"])
            if self.on_evaluation is not None:
                self.on_evaluation(summary, self.num_timesteps)
        return True

    def _on_rollout_start(self) -> None:
        """Checkpoint here, between an update and the next rollout: the weights have learnt
        from every step counted, so a resumed run repeats nothing and skips nothing."""
        seconds = self.cfg.checkpoint_seconds
        overdue = seconds > 0 and time.monotonic() - self.last_checkpoint >= seconds
        due = self.num_timesteps >= self.next_checkpoint or overdue
        if due and self.num_timesteps > self.checkpointed_at:
            self.next_checkpoint = self._next_multiple(self.cfg.checkpoint_freq)
            self.checkpoint()

    def progress(self) -> dict:
        """What ``progress.json`` records of the run so far."""
        return {
            "timesteps": self.model.num_timesteps,
            "wall_clock_seconds": round(self.wall_clock(), 2),
            "solver_failures": self.solver_failures,
            "last_eval_speed": self.last_eval_speed,
            "env_id": self.cfg.env_id,
        }

    def checkpoint(self) -> Path:
        self.last_checkpoint, self.checkpointed_at = time.monotonic(), self.model.num_timesteps
        return runfiles.save_checkpoint(self.model, self.run_dir, self.progress())


def record_evaluation(model: PPO, cfg: ExperimentConfig, run_dir: Path, wall_clock: float) -> dict:
    """Evaluate deterministically and append a row to ``run_dir/eval_history.csv``; returns
    the summary, with the task's statistics in ``statistics`` too."""
    venv = model.get_env()
    obs_normalizer = venv if isinstance(venv, VecNormalize) else None
    result = evaluate_policy(model, obs_normalizer, cfg, cfg.eval_episodes, cfg.eval_seed)
    summary = {**result["summary"], "statistics": result["statistics"]}
    row = {
        "timesteps": model.num_timesteps,
        "wall_clock": round(wall_clock, 2),
        **{name: summary[name] for name in EVAL_FIELDS[2:]},
    }
    path = run_dir / "eval_history.csv"
    new_file = not path.exists()
    with open(path, "a", newline="") as stream:
        writer = csv.DictWriter(stream, fieldnames=EVAL_FIELDS)
        if new_file:
            writer.writeheader()
        writer.writerow(row)
    return summary


def build_model(cfg: ExperimentConfig, run_dir: Path) -> PPO:
    """A fresh PPO on ``make_vec_env(cfg)``, wrapped in VecNormalize when configured."""
    venv = make_vec_env(cfg)
    if cfg.normalize_obs or cfg.normalize_reward:
        venv = VecNormalize(
            venv, norm_obs=cfg.normalize_obs, norm_reward=cfg.normalize_reward, gamma=cfg.ppo.gamma
        )
    model = PPO(
        "MlpPolicy",
        venv,
        policy_kwargs=cfg.ppo.policy_kwargs(),
        seed=cfg.seed,
        device="cpu",
        tensorboard_log=tensorboard_dir(run_dir),
        verbose=0,
        **cfg.ppo.algorithm_kwargs(),
    )
    model.crawl_env_id = cfg.env_id  # saved in model.zip: eval and --resume check it
    return model


def load_checkpoint(cfg: ExperimentConfig, run_dir: Path) -> tuple[PPO | None, dict]:
    """PPO and VecNormalize stats from the newest complete checkpoint set that loads, on
    fresh training envs, and its progress; ``(None, {})`` if the run has none yet.

    A run whose sets are all damaged or unreadable, or that has a model but no set, is
    refused (``UserError``) before anything in it changes: it is never taken for a run
    with no checkpoint, which would start again from 0 and overwrite its logs."""
    damaged = runfiles.damaged_sets(run_dir)
    failures = []
    for directory, progress in runfiles.checkpoint_sets(run_dir):
        venv = make_vec_env(cfg)
        what_to_do = "resuming from an earlier checkpoint set"
        where = f"run {run_dir}"
        try:
            runfiles.check_model_file(
                directory / runfiles.MODEL, cfg.env_id, venv, where, what_to_do
            )
            venv = runfiles.load_training_normalizer(directory, venv, what_to_do)
            model = runfiles.load_model(
                directory / runfiles.MODEL, cfg.env_id, venv, where, what_to_do,
                tensorboard_log=tensorboard_dir(run_dir),
            )  # fmt: skip
        except runfiles.UnreadableFile as error:
            venv.close()
            failures.append(f"{directory.name}/ ({error.path.name}: {error.reason})")
            continue
        for damage in [*damaged, *failures]:
            print(f"{run_dir}: checkpoint set {damage} is damaged: not resuming from it")
        print(
            f"resuming {run_dir} from {directory.name}/ at {progress['timesteps']} timesteps",
            flush=True,
        )
        return model, progress
    if damaged or failures:
        raise UserError(
            f"--resume {run_dir}: no checkpoint set can be read: "
            f"{', '.join([*damaged, *failures])}; nothing in the run was changed. Start a new "
            f"run with crawl train {run_dir / 'config.yaml'}"
        )
    if (run_dir / runfiles.MODEL).exists():
        raise UserError(
            f"--resume {run_dir}: the run has a model but no checkpoint set to resume from; "
            f"nothing in it was changed. Start a new run with crawl train {run_dir / 'config.yaml'}"
        )
    print(f"{run_dir} has no checkpoint yet: starting it from timestep 0", flush=True)
    return None, {}


def tensorboard_dir(run_dir: Path) -> str | None:
    return str(run_dir / "tb") if importlib.util.find_spec("tensorboard") else None


def new_run_dir(cfg: ExperimentConfig, out: Path) -> Path:
    """Create ``out/<env>-seed<S>-<time>/`` with its ``config.yaml``; when a run started in
    the same second has that name, ``...-<time>-2/``, ``-3/`` ... (each ``mkdir`` claims
    its name atomically, so runs started at once never share a dir)."""
    name = f"{cfg.env_id.split('/')[-1]}-seed{cfg.seed}-{time.strftime('%Y%m%d-%H%M%S')}"
    out.mkdir(parents=True, exist_ok=True)
    for attempt in itertools.count(1):
        run_dir = out / (name if attempt == 1 else f"{name}-{attempt}")
        try:
            run_dir.mkdir()
        except FileExistsError:
            continue
        save_config(cfg, run_dir / "config.yaml")
        return run_dir


def train(
    cfg: ExperimentConfig,
    run_dir: Path,
    resume: bool = False,
    progress: str = "auto",
    progress_every: float = 30.0,
    on_evaluation=None,
) -> dict:
    """Train to ``cfg.total_timesteps`` (continuing the last checkpoint if ``resume``) and
    return the metrics written to ``metrics.json``.

    ``progress``: ``auto``, ``bar``, ``lines`` (every ``progress_every`` seconds) or
    ``none`` (``crawl_agents.progress``). Ctrl-C saves a checkpoint, prints the resume command
    last and re-raises ``KeyboardInterrupt``.
    """
    threads = resolve_threads(cfg.threads)
    with thread_policy(threads):
        model, previous = load_checkpoint(cfg, run_dir) if resume else (None, {})
        if resume:
            runfiles.trim_logs(run_dir, previous.get("timesteps", 0))
        with phase(COMPILING):
            compile_kernels(cfg.env_id, cfg.env_kwargs)
        model = model or build_model(cfg, run_dir)
        save_config(cfg, run_dir / "config.yaml")
        run = RunCallback(cfg, run_dir, previous, on_evaluation)
        shown = ProgressCallback(run, cfg.total_timesteps, progress, progress_every)
        try:
            if cfg.total_timesteps > model.num_timesteps:
                model.learn(
                    cfg.total_timesteps - model.num_timesteps,
                    callback=CallbackList([run, shown]),
                    reset_num_timesteps=False,
                    tb_log_name="ppo",
                )
            else:  # a resumed run killed after its last step: nothing left to learn, and
                run.init_callback(model)  # the final evaluation is made again: drop its row
                total = model.num_timesteps
                runfiles.keep_eval_rows(run_dir, lambda steps: steps < total)
        except KeyboardInterrupt:
            shown.close()
            run.checkpoint()
            print(
                f"\ninterrupted at {model.num_timesteps} timesteps; checkpoint saved. Resume "
                f"with: crawl train --resume {run_dir}",
                flush=True,
            )
            raise
        checkpoint = run.checkpoint()
        written = runfiles.publish(run_dir, checkpoint)
        final = record_evaluation(model, cfg, run_dir, run.wall_clock())
    seconds = final["episode_seconds"]
    seeds = [cfg.eval_seed + i for i in range(cfg.eval_episodes)]  # record_evaluation's
    best = baseline.best_gait_over(run_dir, cfg.env_id, cfg.env_kwargs, seconds, seeds)
    metrics = {
        **{name: final[name] for name in EVAL_FIELDS[2:]},
        **final["statistics"],
        "episode_seconds": seconds,
        **best,
        **({"speed_ratio": final["mean_speed"] / best["best_gait_speed"]} if best else {}),
        "timesteps": model.num_timesteps,
        "wall_clock_seconds": round(run.wall_clock(), 2),
        "seed": cfg.seed,
        "env_id": cfg.env_id,
        "threads": threads,
        "solver_failures": run.solver_failures,
        "eval_solver_failures": final["solver_failures"],
    }
    runfiles.write_json(run_dir / "metrics.json", metrics)
    names = ("metrics.json", "eval_history.csv", "baseline.json")
    written += [run_dir / name for name in names if (run_dir / name).exists()]
    return {**metrics, "written": [str(path) for path in written]}


def main(args) -> dict:
    """The ``crawl train`` command; ``args`` from ``crawl_agents.cli``. Returns metrics + run_dir.

    The config and its ``env_kwargs`` are validated (the env is built once) before a run
    dir exists; a start that fails before its first checkpoint leaves no run dir behind.
    """
    run_dir = Path(args.resume) if args.resume else None
    if run_dir is not None and args.config:
        raise UserError(
            f"give a CONFIG file or --resume RUN_DIR, not both: a resumed run keeps its own "
            f"config ({run_dir / 'config.yaml'}); --timesteps sets the new total"
        )
    if run_dir is not None:
        if not (run_dir / "config.yaml").is_file():
            raise UserError(f"--resume {run_dir}: not a run dir (it has no config.yaml)")
        with user_errors(str(run_dir / "config.yaml")):
            cfg = load_config(run_dir / "config.yaml")
    elif args.config:
        with user_errors(args.config):
            cfg = load_config(find_config(args.config))
    else:
        raise UserError("give a CONFIG file or --resume RUN_DIR")
    overrides = {"total_timesteps": args.timesteps, "seed": args.seed, "threads": args.threads}
    with user_errors("command line"):
        cfg = dataclasses.replace(cfg, **{k: v for k, v in overrides.items() if v is not None})
    with user_errors(f"env_kwargs of {cfg.env_id}"):
        check_env_kwargs(cfg)
    created = run_dir is None
    if created:
        run_dir = new_run_dir(cfg, Path(args.out))
    print(f"run dir: {run_dir}", flush=True)
    progress = "none" if args.no_progress else "auto"
    try:
        metrics = train(cfg, run_dir, bool(args.resume), progress, args.progress_every)
    except BaseException:
        if created and not runfiles.checkpoint_sets(run_dir):
            shutil.rmtree(run_dir, ignore_errors=True)
        raise
    print_summary(metrics)
    runfiles.wrote(metrics.pop("written"))
    return {**metrics, "run_dir": str(run_dir)}


def print_summary(metrics: dict) -> None:
    """The run in four lines: budget, policy, the best open-loop gait, their ratio (and
    for a goal, the goals each reached)."""
    env_id = metrics["env_id"]
    measure = measure_of(env_id)
    print(
        f"{env_id}  {metrics['timesteps']:,} timesteps in {metrics['wall_clock_seconds']:.1f} s "
        f"(threads {metrics['threads']}), solver failures {metrics['solver_failures']}"
    )
    print(
        f"  policy      {measure.rate} {metrics['mean_speed']:.4f} +- "
        f"{metrics['std_speed']:.4f} {measure.rate_unit} over {metrics['episode_seconds']:g} "
        f"{measure.time_unit} (deterministic)"
    )
    if "success_rate" in metrics:
        print(f"  reached     {reached(metrics, '')} (the policy)")
        if "best_gait_success_rate" in metrics:
            print(f"              {reached(metrics, 'best_gait_')} (the best gait)")
    print(f"  {baseline.describe_best(metrics, env_id)}")
    if "speed_ratio" in metrics:
        print(f"  ratio       {metrics['speed_ratio']:.3f}")
