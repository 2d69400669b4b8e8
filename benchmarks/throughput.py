"""Env steps per second of crawl_env against MuJoCo's Swimmer-v5, measured in the same run.

    python benchmarks/throughput.py [--steps 3000] [--skip-sb3]

Prints five tables:

1. single envs through ``gym.make`` (the wrappers a user gets), Worm-v0 under three kinds
   of actions: a fresh random action every step, the best grid wave (moments that flip sign
   every two steps, the hardest gait for the solver) and random bang-bang moments;
2. batches: crawl_env's native vector envs at 1 / 16 / 64 / 256 envs under the same three
   kinds of actions, against Swimmer-v5 in Gymnasium's ``SyncVectorEnv`` (the only
   batching MuJoCo's Swimmer has);
3. SB3 rollout collection (PPO ``collect_rollouts``) through ``crawl_agents.vec_env.SB3VecEnv``
   against ``DummyVecEnv`` over single envs, 16 envs each;
4. where a Worm-v0 step goes: microseconds per step in each phase of the solver (residuals,
   Newton matrices, factorisations, solves) from the counts the kernel reports and the cost
   of each piece, the rest of the kernel, the env around it, and the flops each piece does
   against the machine's scalar and vector peaks;
5. the distribution of step times (median, 99th percentile, max) of a native vector env of
   16 worms at the defaults and at two extreme settings (``max_moment=100``; ``mu_t=1,
   mu_n=1e-6``), with the fraction of worm steps that failed within the solver's caps;
6. the cost of an exact gradient (``crawl_env.physics.worm.adjoint``) of a 1000-step displacement
   against the forward pass alone.

Swimmer needs ``pip install "gymnasium[mujoco]"`` (``make bench`` installs it). Each row
is timed after a warm-up (compiled kernels, caches); rates are env steps per second, all
envs of a batch together. The machine's load (``os.getloadavg``) is printed first: on a
shared machine, compare rows as ratios within one run.
"""

from __future__ import annotations

import argparse
import math
import os
import time

import gymnasium as gym
import numpy as np

import crawl_env

BEST_WAVE = (10.0 * math.pi, 9.163)  # omega (rad/s), k (rad/L): worm_wave.best_gait
ACTION_KINDS = ("random", "wave", "bang-bang")
SHEET = "crawl_env/Sheet-v0"  # its finite-strain rows use kinematics="finite"


def timed(step, n: int) -> float:
    """Seconds for ``n`` calls of ``step(i)`` after ``max(20, n // 20)`` warm-up calls."""
    for i in range(max(20, n // 20)):
        step(i)
    start = time.perf_counter()
    for i in range(n):
        step(i)
    return time.perf_counter() - start


def worm_actions(kind: str, n_actions: int, dt: float, batch: int | None = None):
    """``actions(i)`` for control step ``i``: moments-mode actions of one kind, ``(n_act,)``
    or ``(batch, n_act)``."""
    rng = np.random.default_rng(0)
    shape = (256, n_actions) if batch is None else (256, batch, n_actions)
    if kind == "random":
        table = rng.uniform(-1, 1, shape).astype(np.float32)
    elif kind == "bang-bang":
        table = np.sign(rng.uniform(-1, 1, shape)).astype(np.float32)
    else:
        omega, k = BEST_WAVE
        s = np.arange(1, n_actions + 1) / (n_actions + 1)  # interior arc lengths, L = 1
        t = (np.arange(256) + 0.5) * dt
        wave = np.sin(omega * t[:, None] - k * s[None, :]).astype(np.float32)
        table = wave if batch is None else np.repeat(wave[:, None], batch, axis=1)
    return lambda i: table[i % 256]


def single_rate(env_id: str, steps: int, kind: str = "random", **kwargs) -> float:
    env = gym.make(env_id, **kwargs)
    env.reset(seed=0)
    env.action_space.seed(0)
    if kind == "random":
        samples = [env.action_space.sample() for _ in range(64)]

        def action(i):
            return samples[i % 64]
    else:
        action = worm_actions(kind, env.action_space.shape[0], env.unwrapped.params.dt)

    def step(i):
        *_, terminated, truncated, _ = env.step(action(i))
        if terminated or truncated:
            env.reset()

    return steps / timed(step, steps)


def vector_rate(env, steps: int, kind: str = "random") -> float:
    """Env steps per second of a Gymnasium vector env (autoresetting itself)."""
    env.reset(seed=0)
    env.action_space.seed(0)
    if kind == "random":
        samples = [env.action_space.sample() for _ in range(16)]

        def action(i):
            return samples[i % 16]
    else:
        n_act = env.single_action_space.shape[0]
        action = worm_actions(kind, n_act, env.unwrapped.core.params.dt, env.num_envs)
    calls = max(4, steps // env.num_envs)
    return calls * env.num_envs / timed(lambda i: env.step(action(i)), calls)


def sb3_rollout_rate(venv, n_steps: int = 128) -> float:
    """Env steps per second of PPO's rollout collection (policy inference included)."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import CallbackList

    model = PPO("MlpPolicy", venv, n_steps=n_steps, batch_size=64, seed=0, device="cpu")
    model.learn(n_steps * venv.num_envs)  # warm-up: one rollout and one update
    callback = CallbackList([])
    callback.init_callback(model)
    start = time.perf_counter()
    model.collect_rollouts(model.env, callback, model.rollout_buffer, n_steps)
    return n_steps * venv.num_envs / (time.perf_counter() - start)


def print_table(title: str, rows: list[tuple[str, float]], reference: float | None) -> None:
    print(f"\n{title}")
    print(f"{'':52s} {'env steps/s':>12s} {'x Swimmer-v5':>13s}")
    for name, rate in rows:
        ratio = f"{rate / reference:13.2f}" if reference else f"{'-':>13s}"
        print(f"{name:52s} {rate:12,.0f} {ratio}")


def profile_worm(steps: int) -> None:
    """Where a Worm-v0 step goes: phases of the solver, the env around it, flops."""
    from worm_pieces import piece_costs  # beside this script

    from crawl_env.physics.worm.step import (
        FACTORIZATIONS,
        ITERATIONS,
        N_STATS,
        RESIDUALS,
        advance,
    )

    env = gym.make("crawl_env/Worm-v0").unwrapped
    env.reset(seed=0)
    action = worm_actions("random", 19, env.params.dt)
    counts = []

    def env_step(i):
        env.step(action(i))
        counts.append(env.body.stats[0].copy())

    env_seconds = timed(env_step, steps) / steps
    batch = env.body
    p = batch.params
    x, out = batch.positions.copy(), np.empty_like(batch.positions)
    moments, friction = np.zeros((1, p.n_nodes)), np.ones((1, p.n_nodes))
    stats = np.zeros((1, N_STATS), dtype=np.int64)

    def kernel_step(i):
        moments[0, 1:-1] = action(i)
        advance(p, x, moments, friction, out, stats)
        x[:] = out

    kernel_seconds = timed(kernel_step, steps) / steps
    per_step = np.mean(np.array(counts), axis=0)
    updates = per_step[ITERATIONS]
    n_fac = per_step[FACTORIZATIONS]
    n_res = per_step[RESIDUALS]
    costs = piece_costs(p, x[0], moments[0])
    phases = [
        ("residuals (geometry, forces, friction)", n_res, "residual"),
        ("Newton matrices (analytic Jacobian)", n_fac, "matrix"),
        ("banded LU factorisations", n_fac, "factor"),
        ("banded solves", updates, "solve"),
    ]
    ghz = cpu_ghz()
    print(
        f"\nWhere a Worm-v0 step goes (defaults, random actions; {p.n_substeps} graded SDIRK2 "
        f"substeps x 2 stages: {updates:.1f} Newton updates, {n_fac:.1f} factorisations, "
        f"{n_res:.1f} residuals per step)"
    )
    print(f"{'':42s} {'us/step':>8s} {'share':>6s} {'us each':>8s} {'flops':>7s} {'Gflop/s':>8s}")
    attributed = 0.0
    for name, count, key in phases:
        each, flops = costs[key]  # microseconds, flops of one call
        total = count * each
        attributed += total
        print(
            f"  {name:40s} {total:8.1f} {total / (env_seconds * 1e6):6.0%} {each:8.2f} "
            f"{flops:7,d} {flops / each / 1e3:8.2f}"
        )
    other = kernel_seconds * 1e6 - attributed
    print(f"  {'rest of the kernel (stages, copies, call)':40s} {other:8.1f} "
          f"{other / (env_seconds * 1e6):6.0%}")  # fmt: skip
    overhead = (env_seconds - kernel_seconds) * 1e6
    print(f"  {'env around the kernel (actions, obs, info)':40s} {overhead:8.1f} "
          f"{overhead / (env_seconds * 1e6):6.0%}")  # fmt: skip
    print(f"  {'env.step (unwrapped)':40s} {env_seconds * 1e6:8.1f}")
    flops = sum(costs[key][1] * count for _, count, key in phases)
    achieved = flops / (kernel_seconds * 1e9)
    scalar, vector = 4.0 * ghz, 32.0 * ghz  # 2 FMA ports: 2 x 2 flops scalar, x 8 lanes
    print(
        f"  {flops:,.0f} flops per step in {kernel_seconds * 1e6:.1f} us: {achieved:.2f} Gflop/s, "
        f"{achieved / scalar:.0%} of the scalar peak ({scalar:.1f} Gflop/s at {ghz:.1f} GHz), "
        f"{achieved / vector:.1%} of the AVX-512 peak ({vector:.0f})"
    )


def cpu_ghz() -> float:
    """Nominal clock from /proc/cpuinfo (2.6 GHz if unknown)."""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("cpu MHz"):
                    return float(line.split(":")[1]) / 1e3
    except OSError:
        pass
    return 2.6


def step_time_distribution(steps: int) -> None:
    """Median, 99th percentile and max of env.step for 16 worms, three settings."""
    settings = [
        ("defaults", {}),
        ("max_moment=100", {"max_moment": 100.0}),
        ("mu_t=1, mu_n=1e-6", {"mu_t": 1.0, "mu_n": 1e-6}),
    ]
    print("\nStep times of a native vector env of 16 worms, random actions")
    print(f"{'':24s} {'median ms':>10s} {'p99 ms':>8s} {'max ms':>8s} {'failed':>8s}")
    for name, kwargs in settings:
        env = gym.make_vec("crawl_env/Worm-v0", num_envs=16, **kwargs)
        env.reset(seed=0)
        env.action_space.seed(0)
        times, failed = [], 0
        for i in range(steps + 10):
            start = time.perf_counter()
            *_, truncated, _ = env.step(env.action_space.sample())
            if i >= 10:
                times.append(time.perf_counter() - start)
                failed += int(truncated.sum())  # episodes of 1000 steps: only failures
        t = np.array(times) * 1e3
        share = failed / (16 * steps)
        print(
            f"{name:24s} {np.median(t):10.2f} {np.percentile(t, 99):8.2f} {t.max():8.2f} "
            f"{share:8.1%}"
        )


def gradient_cost() -> None:
    """One displacement gradient over 1000 random steps against the forward pass alone."""
    from crawl_env.physics.worm.adjoint import displacement_and_grad
    from crawl_env.physics.worm.step import (
        N_STATS,
        WormParams,
        advance,
        pad_moments,
        straight_positions,
    )

    params = WormParams()
    x0 = straight_positions(params)
    moments = np.random.default_rng(0).uniform(-1, 1, (1000, params.n_segments - 1))
    full = pad_moments(moments, params.n_nodes)
    friction = np.ones((1, params.n_nodes))
    stats = np.zeros((1, N_STATS), dtype=np.int64)

    def forward():
        x, out = x0[None].copy(), np.empty((1, params.n_nodes, 2))
        for m in full:
            advance(params, x, m[None], friction, out, stats)
            x, out = out, x

    forward()
    displacement_and_grad(params, x0, moments[:10])
    start = time.perf_counter()
    forward()
    seconds_forward = time.perf_counter() - start
    start = time.perf_counter()
    displacement_and_grad(params, x0, moments)
    seconds_gradient = time.perf_counter() - start
    print("\nExact gradient of a 1000-step displacement (forward recorded + adjoint)")
    print(f"  forward pass alone   {seconds_forward * 1e3:8.1f} ms")
    print(
        f"  value and gradient   {seconds_gradient * 1e3:8.1f} ms "
        f"({seconds_gradient / seconds_forward:.2f}x the forward pass)"
    )


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=3000, help="timed steps per row")
    parser.add_argument("--skip-sb3", action="store_true", help="skip the SB3 rollout table")
    args = parser.parse_args(argv)
    load = os.getloadavg()
    print(f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} on {os.cpu_count()} cores")
    try:
        swimmer = single_rate("Swimmer-v5", args.steps)
    except (gym.error.DependencyNotInstalled, ImportError) as err:
        print(f"Swimmer-v5 unavailable ({err}); install gymnasium[mujoco] for the comparison")
        swimmer = None

    singles = [("Swimmer-v5 (MuJoCo)", swimmer)] if swimmer else []
    singles += [
        (f"crawl_env/Worm-v0, {kind}", single_rate("crawl_env/Worm-v0", args.steps, kind))
        for kind in ACTION_KINDS
    ]
    singles += [
        (f"{env_id}, random", single_rate(env_id, args.steps))
        for env_id in crawl_env.ENV_IDS
        if env_id != "crawl_env/Worm-v0"
    ]
    singles.append((f"{SHEET} finite, random", single_rate(SHEET, args.steps, kinematics="finite")))
    print_table("Single env (gym.make)", singles, swimmer)

    batches = []
    if swimmer:
        sync = gym.make_vec("Swimmer-v5", num_envs=16, vectorization_mode="sync")
        batches.append(("Swimmer-v5, SyncVectorEnv x 16", vector_rate(sync, args.steps * 4)))
    for n in (1, 16, 64, 256):
        for kind in ACTION_KINDS:
            env = gym.make_vec("crawl_env/Worm-v0", num_envs=n)
            rate = vector_rate(env, args.steps * 4, kind)
            batches.append((f"crawl_env/Worm-v0, native x {n}, {kind}", rate))
    for env_id in crawl_env.ENV_IDS:
        if env_id != "crawl_env/Worm-v0" and gym.spec(env_id).vector_entry_point:
            for n in (16, 64):
                env = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point")
                batches.append(
                    (f"{env_id}, native x {n}, random", vector_rate(env, args.steps * 4))
                )
    finite = gym.make_vec(
        SHEET, num_envs=64, vectorization_mode="vector_entry_point", kinematics="finite"
    )
    batches.append((f"{SHEET} finite, native x 64, random", vector_rate(finite, args.steps * 4)))
    print_table("Batches (env steps per second, all envs together)", batches, swimmer)

    if not args.skip_sb3:
        from stable_baselines3.common.vec_env import DummyVecEnv

        from crawl_agents.vec_env import SB3VecEnv

        rows = [
            (
                "Worm-v0, SB3VecEnv(native x 16)",
                sb3_rollout_rate(SB3VecEnv(gym.make_vec("crawl_env/Worm-v0", num_envs=16))),
            ),
            (
                "Worm-v0, DummyVecEnv(16 x gym.make)",
                sb3_rollout_rate(DummyVecEnv([lambda: gym.make("crawl_env/Worm-v0")] * 16)),
            ),
        ]
        if swimmer:
            rows.append(
                (
                    "Swimmer-v5, DummyVecEnv(16 x gym.make)",
                    sb3_rollout_rate(DummyVecEnv([lambda: gym.make("Swimmer-v5")] * 16)),
                )
            )
        print_table("SB3 PPO rollout collection (policy inference included)", rows, swimmer)

    profile_worm(args.steps)
    step_time_distribution(max(100, args.steps // 10))
    gradient_cost()


if __name__ == "__main__":
    main()
