"""Env steps per second of crawl_env against MuJoCo's Swimmer-v5, measured in the same run.

    python benchmarks/throughput.py [--steps 3000] [--skip-sb3]

Prints four tables:

1. single envs through ``gym.make`` (the wrappers a user gets), random actions;
2. batches: crawl_env's native vector envs at 16 / 64 / 256 envs against Swimmer-v5 in
   Gymnasium's ``SyncVectorEnv`` (the only batching MuJoCo's Swimmer has);
3. SB3 rollout collection (PPO ``collect_rollouts``) through ``agents.vec_env.SB3VecEnv``
   against ``DummyVecEnv`` over single envs, 16 envs each;
4. where a worm step's time goes: the kernel's share, Newton iterations per step, and the
   cost of each piece of one Newton iteration (residual, Jacobian, banded LU, solve).

Swimmer needs ``pip install "gymnasium[mujoco]"`` (``make bench`` installs it). Each row
is timed after a warm-up (compiled kernels, caches); rates are steps of one env per second.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import crawl_env

SHEET = "crawl_env/Sheet-v0"  # its finite-strain rows use kinematics="finite"


def timed(step, n: int) -> float:
    """Seconds for ``n`` calls of ``step(i)`` after ``max(20, n // 20)`` warm-up calls."""
    for i in range(max(20, n // 20)):
        step(i)
    start = time.perf_counter()
    for i in range(n):
        step(i)
    return time.perf_counter() - start


def single_rate(env_id: str, steps: int, **kwargs) -> float:
    env = gym.make(env_id, **kwargs)
    env.reset(seed=0)
    env.action_space.seed(0)
    actions = [env.action_space.sample() for _ in range(64)]

    def step(i):
        *_, terminated, truncated, _ = env.step(actions[i % 64])
        if terminated or truncated:
            env.reset()

    return steps / timed(step, steps)


def vector_rate(env, steps: int) -> float:
    """Env steps per second of a Gymnasium vector env (autoresetting itself)."""
    env.reset(seed=0)
    env.action_space.seed(0)
    actions = [env.action_space.sample() for _ in range(16)]
    calls = max(4, steps // env.num_envs)
    return calls * env.num_envs / timed(lambda i: env.step(actions[i % 16]), calls)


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
    print(f"{'':44s} {'env steps/s':>12s} {'x Swimmer-v5':>13s}")
    for name, rate in rows:
        ratio = f"{rate / reference:13.2f}" if reference else f"{'-':>13s}"
        print(f"{name:44s} {rate:12,.0f} {ratio}")


def profile_worm(steps: int) -> None:
    """Where a Worm-v0 step's time goes, and the cost of one Newton iteration's pieces."""
    from crawl_env.physics import worm as physics
    from crawl_env.physics.banded import lu_factor_banded, lu_solve_banded
    from crawl_env.physics.worm_forces import add_internal_forces, add_internal_jacobian

    env = gym.make("crawl_env/Worm-v0").unwrapped
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (steps, 19))
    iterations = []

    def env_step(i):
        _, _, _, _, info = env.step(actions[i])
        iterations.append(info["newton_iterations"])

    env_seconds = timed(env_step, steps) / steps
    batch = env._batch
    p = batch.params
    x, out = batch.positions.copy(), np.empty_like(batch.positions)
    moments = np.zeros((1, p.n_nodes))

    def kernel_step(i):
        moments[0, 1:-1] = actions[i]
        physics.advance(p, x, moments, out, batch.stats)

    kernel_seconds = timed(kernel_step, steps) / steps
    its = float(np.mean(iterations))
    n = p.n_nodes
    xw, m = x[0], moments[0]
    forces, jac = np.zeros((n, 2)), np.zeros((2 * n, 2 * n))
    da, db = np.zeros((3, 2, 2)), np.zeros((3, 2, 2))
    add_internal_jacobian(
        xw, m, p.rest_length, p.stretch_stiffness, p.bend_stiffness, 1.0, jac, da, db
    )
    jac += np.eye(2 * n)
    lu, piv, rhs = jac.copy(), np.zeros(2 * n, dtype=np.int64), np.ones(2 * n)
    pieces = {
        "residual (forces + friction)": lambda i: add_internal_forces(
            xw, m, p.rest_length, p.stretch_stiffness, p.bend_stiffness, forces
        ),
        "analytic Jacobian assembly": lambda i: add_internal_jacobian(
            xw, m, p.rest_length, p.stretch_stiffness, p.bend_stiffness, 1.0, jac, da, db
        ),
        "banded LU factorisation (42 x 42, 5 + 5)": lambda i: (
            lu.__setitem__(slice(None), jac),
            lu_factor_banded(lu, piv, 5, 5),
        ),
        "banded LU solve": lambda i: lu_solve_banded(lu, piv, rhs, 5, 5),
    }
    print("\nWhere a Worm-v0 step goes (defaults, random actions)")
    print(f"  env.step (unwrapped)            {env_seconds * 1e6:8.1f} us")
    print(
        f"  physics kernel                  {kernel_seconds * 1e6:8.1f} us "
        f"({kernel_seconds / env_seconds:.0%} of the step)"
    )
    print(
        f"  Newton iterations per step      {its:8.1f} ({p.n_substeps} SDIRK2 substeps x 2 stages)"
    )
    print(f"  kernel time per iteration       {kernel_seconds / its * 1e6:8.2f} us")
    for name, fn in pieces.items():
        seconds = timed(fn, 20000) / 20000
        print(f"    {name:38s} {seconds * 1e6:6.2f} us (numba call overhead included)")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=3000, help="timed steps per row")
    parser.add_argument("--skip-sb3", action="store_true", help="skip the SB3 rollout table")
    args = parser.parse_args(argv)
    try:
        swimmer = single_rate("Swimmer-v5", args.steps)
    except (gym.error.DependencyNotInstalled, ImportError) as err:
        print(f"Swimmer-v5 unavailable ({err}); install gymnasium[mujoco] for the comparison")
        swimmer = None

    singles = [("Swimmer-v5 (MuJoCo)", swimmer)] if swimmer else []
    singles += [(env_id, single_rate(env_id, args.steps)) for env_id in crawl_env.ENV_IDS]
    singles.append((f"{SHEET} finite", single_rate(SHEET, args.steps, kinematics="finite")))
    print_table("Single env (gym.make)", singles, swimmer)

    batches = []
    if swimmer:
        sync = gym.make_vec("Swimmer-v5", num_envs=16, vectorization_mode="sync")
        batches.append(("Swimmer-v5, SyncVectorEnv x 16", vector_rate(sync, args.steps * 4)))
    vector_ids = [i for i in crawl_env.ENV_IDS if gym.spec(i).vector_entry_point]
    for env_id in vector_ids:
        for n in (16, 64, 256):
            env = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point")
            batches.append((f"{env_id}, native x {n}", vector_rate(env, args.steps * 4)))
    finite = gym.make_vec(
        SHEET, num_envs=64, vectorization_mode="vector_entry_point", kinematics="finite"
    )
    batches.append((f"{SHEET} finite, native x 64", vector_rate(finite, args.steps * 4)))
    print_table("Batches (env steps per second, all envs together)", batches, swimmer)

    if not args.skip_sb3:
        from stable_baselines3.common.vec_env import DummyVecEnv

        from agents.vec_env import SB3VecEnv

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


if __name__ == "__main__":
    main()
