"""How fast a worm steps on each substrate, against flat ground, in one run.

    python benchmarks/substrate_speed.py [--steps 100] [--rounds 3]

The paper's gait (``M_i = sin(2 pi t - 2 pi s_i)``, ``mu_n = 10 mu_t``) on the default worm,
from the substrate's stress-free reset, through ``physics.worm.advance`` (the envs' hot
path): flat ground, each friction field on the plane, each surface with uniform friction;
a single worm and a batch of 16 (the batched kernel on the threads numba is given). Each
configuration is timed in each of ``--rounds`` rounds, interleaved, by the process's CPU
time (on a shared machine the wall clock counts the other jobs; on one thread the two
agree on a quiet one), and the best round is kept; the load is printed. ``ratio`` is the
substrate's steps per second over flat ground's at the same batch size, in the same run;
the goal is at least 0.5.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from crawl_env.physics.substrate import (
    Cylinder,
    Gradient,
    Grid,
    Patches,
    Ratchet,
    Sphere,
    Stripes,
    Substrate,
    Terrain,
    Texture,
    Washboard,
)
from crawl_env.physics.worm.ground import pack
from crawl_env.physics.worm.placement import resting_positions
from crawl_env.physics.worm.step import N_STATS, WormParams, advance, pad_moments
from crawl_env.physics.worm.wave import held_wave

SUBSTRATES = {
    "flat": Substrate(),
    "gradient": Substrate(friction=Gradient()),
    "stripes": Substrate(friction=Stripes()),
    "patches": Substrate(friction=Patches()),
    "texture": Substrate(friction=Texture()),
    "grid": Substrate(friction=Grid(np.random.default_rng(0).uniform(0.5, 2.0, (9, 9)))),
    "washboard": Substrate(surface=Washboard()),
    "ratchet": Substrate(surface=Ratchet()),
    "terrain": Substrate(surface=Terrain()),
    "cylinder": Substrate(surface=Cylinder()),
    "sphere": Substrate(surface=Sphere()),
}
BATCHES = (1, 16)


def timed_run(params: WormParams, substrate: Substrate, batch: int, steps: int) -> tuple:
    """CPU seconds per control step of ``batch`` worms and Newton iterations per worm-step."""
    x = np.repeat(resting_positions(params, substrate)[None], batch, axis=0)
    out, stats = np.empty_like(x), np.zeros((batch, N_STATS), dtype=np.int64)
    friction = np.ones((batch, params.n_nodes))
    gait = {"amplitude": 1.0, "omega": 2.0 * np.pi, "k": 2.0 * np.pi}
    moments = [pad_moments(np.repeat(held_wave(params, k, **gait)[None], batch, axis=0),
                           params.n_nodes) for k in range(steps)]  # fmt: skip
    ground = pack(substrate)  # as a body holds it
    advance(params, x, moments[0], friction, out, stats, ground)  # compiled
    iterations = 0
    start = time.process_time()
    for m in moments:
        advance(params, x, m, friction, out, stats, ground)
        x, out = out, x
        iterations += int(stats[:, 0].sum())
    return (time.process_time() - start) / steps, iterations / (steps * batch)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=100, help="control steps per timing")
    parser.add_argument("--rounds", type=int, default=3, help="interleaved rounds (best kept)")
    args = parser.parse_args(argv)
    params = WormParams()
    best: dict = {}
    for _ in range(args.rounds):
        for name, substrate in SUBSTRATES.items():
            for batch in BATCHES:
                seconds, iterations = timed_run(params, substrate, batch, args.steps)
                old = best.get((name, batch), (np.inf, 0.0))
                best[(name, batch)] = min(old, (seconds, iterations))
    print(
        f"load average {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} on {os.cpu_count()} "
        f"cores; threads {os.environ.get('NUMBA_NUM_THREADS', 'all')}; best of {args.rounds}"
    )
    print()
    print("| substrate | batch | worm-steps/s | Newton iterations/step | ratio to flat |")
    print("|---|---:|---:|---:|---:|")
    for batch in BATCHES:
        flat = best[("flat", batch)][0]
        for name in SUBSTRATES:
            seconds, iterations = best[(name, batch)]
            print(
                f"| {name} | {batch} | {batch / seconds:,.0f} | {iterations:.1f} | "
                f"{flat / seconds:.2f} |"
            )


if __name__ == "__main__":
    main()
