"""How fast a worm steps on each substrate, against flat ground, in one run.

    python benchmarks/substrate_speed.py [--steps 100] [--rounds 3]

The paper's gait (``M_i = sin(2 pi t - 2 pi s_i)``, ``mu_n = 10 mu_t``) on the default worm,
from the substrate's stress-free reset, through ``physics.worm.advance`` (the envs' hot
path): flat ground, each friction field on the plane, each surface with uniform friction;
a single worm and a batch of 16 (the batched kernel on the threads numba is given); the
Newton iterations and Newton matrices (factorisations) of a worm-step; and the cost of one
stage residual and one Newton matrix of a single worm at a bent state, in compiled loops
(``residual_us``, ``matrix_us``: where a step's time goes). Each configuration is timed in
each of ``--rounds`` rounds, interleaved, by the process's CPU time (on a shared machine
the wall clock counts the other jobs; on one thread the two agree on a quiet one; after a
batch on the threads it waits for their spinning to stop), and the best round is kept; the
load is printed. ``ratio`` is the substrate's steps per second over flat ground's at the
same batch size, in the same run; the goal is at least 0.5.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np
from numba import njit

from crawl_agents.runfiles import write_csv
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
from crawl_env.physics.worm.banded import BAND, band_width
from crawl_env.physics.worm.ground import FLAT, pack, stage_matrix, stage_residual, stage_scratch
from crawl_env.physics.worm.placement import resting_positions
from crawl_env.physics.worm.step import (
    FACTORIZATIONS,
    ITERATIONS,
    N_STATS,
    PARALLEL_MIN_BATCH,
    WormParams,
    advance,
    pad_moments,
)
from crawl_env.physics.worm.surface import surface_scratch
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
# OpenMP's worker threads spin for up to about 0.2 s after a parallel region, and the
# process's CPU time counts them: a single-thread timing taken then reads up to 3x too slow
SPIN_SECONDS = 0.5


def timed_run(params: WormParams, substrate: Substrate, batch: int, steps: int) -> tuple:
    """CPU seconds per control step of ``batch`` worms, and Newton iterations and Newton
    matrices built (factorised) per worm-step."""
    x = np.repeat(resting_positions(params, substrate)[None], batch, axis=0)
    out, stats = np.empty_like(x), np.zeros((batch, N_STATS), dtype=np.int64)
    friction = np.ones((batch, params.n_nodes))
    gait = {"amplitude": 1.0, "omega": 2.0 * np.pi, "k": 2.0 * np.pi}
    moments = [pad_moments(np.repeat(held_wave(params, k, **gait)[None], batch, axis=0),
                           params.n_nodes) for k in range(steps)]  # fmt: skip
    ground = pack(substrate)  # as a body holds it
    advance(params, x, moments[0], friction, out, stats, ground)  # compiled
    totals = np.zeros_like(stats)
    start = time.process_time()
    for m in moments:
        advance(params, x, m, friction, out, stats, ground)
        x, out = out, x
        np.add(totals, stats, out=totals)  # one call a step, as small as the step allows
    seconds = (time.process_time() - start) / steps
    per_worm_step = totals.sum(axis=0) / (steps * batch)
    return seconds, per_worm_step[ITERATIONS], per_worm_step[FACTORIZATIONS]


@njit(cache=True)
def _residual_loop(calls, path, ground, q, base, moments, weights, c, args, work, gw):
    l0, k_s, k_b, mu_t, mu_n = args
    total = 0.0
    for _ in range(calls):
        total += stage_residual(path, ground, q, base, moments, weights, c, l0, k_s, k_b, mu_t,
                                mu_n, work, gw, False)  # fmt: skip
    return total


@njit(cache=True)
def _matrix_loop(calls, path, ground, q, moments, weights, c, args, ab, work, gw):
    l0, k_s, k_b, mu_t, mu_n = args
    for _ in range(calls):
        stage_matrix(path, ground, q, moments, weights, c, l0, k_s, k_b, mu_t, mu_n, ab, work, gw)


def piece_costs(params: WormParams, substrate: Substrate, calls: int = 5000) -> tuple:
    """CPU microseconds of one stage residual and one Newton matrix (measured just after
    it, as the solver does) of one worm at a bent state on ``substrate``."""
    rng = np.random.default_rng(0)
    q = resting_positions(params, substrate)
    q = q + 0.1 * params.rest_length * rng.standard_normal(q.shape)
    base = q - 0.01 * params.rest_length
    moments = pad_moments(rng.uniform(-1, 1, (1, params.n_segments - 1)), params.n_nodes)[0]
    weights = np.ones(params.n_nodes)
    path, ground = pack(substrate)
    work = stage_scratch(params.n_nodes)
    gw = surface_scratch(0 if path == FLAT else params.n_nodes)
    ab = np.empty((2 * params.n_nodes, band_width(BAND, BAND)))
    args = (params.rest_length, params.stretch_stiffness, params.bend_stiffness, params.mu_t,
            params.mu_n)  # fmt: skip
    c = 0.3 * params.substeps[0]
    costs = []
    for loop, extra in ((_residual_loop, (base,)), (_matrix_loop, ())):
        tail = (ab, work, gw) if loop is _matrix_loop else (work, gw)
        loop(2, path, ground, q, *extra, moments, weights, c, args, *tail)
        start = time.process_time()
        loop(calls, path, ground, q, *extra, moments, weights, c, args, *tail)
        costs.append((time.process_time() - start) / calls * 1e6)
    return tuple(costs)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=100, help="control steps per timing")
    parser.add_argument("--rounds", type=int, default=3, help="interleaved rounds (best kept)")
    parser.add_argument("--csv", type=Path, default=None, help="also write the table here")
    args = parser.parse_args(argv)
    params = WormParams()
    best: dict = {}
    pieces: dict = {}
    for _ in range(args.rounds):
        for name, substrate in SUBSTRATES.items():
            for batch in BATCHES:
                run = timed_run(params, substrate, batch, args.steps)
                best[(name, batch)] = min(best.get((name, batch), (np.inf,)), run)
                if batch >= PARALLEL_MIN_BATCH:
                    time.sleep(SPIN_SECONDS)
            costs = piece_costs(params, substrate)
            pieces[name] = tuple(map(min, zip(pieces.get(name, costs), costs, strict=True)))
    load = os.getloadavg()
    threads = os.environ.get("NUMBA_NUM_THREADS", "all")
    print(f"load average {load[0]:.2f} {load[1]:.2f} on {os.cpu_count()} cores; threads "
          f"{threads}; best of {args.rounds}")  # fmt: skip
    rows = []
    for batch in BATCHES:
        flat = best[("flat", batch)][0]
        for name in SUBSTRATES:
            seconds, iterations, factorizations = best[(name, batch)]
            rows.append(
                {
                    "substrate": name,
                    "batch": batch,
                    "worm_steps_per_s": round(batch / seconds),
                    "newton_iterations_per_step": round(iterations, 1),
                    "newton_matrices_per_step": round(factorizations, 1),
                    "ratio_to_flat": round(flat / seconds, 2),
                    "residual_us": round(pieces[name][0], 2),
                    "matrix_us": round(pieces[name][1], 2),
                    "load": round(load[0], 2),
                }
            )
    print()
    print("| substrate | batch | worm-steps/s | Newton iterations/step | Newton matrices/step | "
          "ratio to flat | residual (us) | Newton matrix (us) |")  # fmt: skip
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        print(f"| {r['substrate']} | {r['batch']} | {r['worm_steps_per_s']:,} | "
              f"{r['newton_iterations_per_step']} | {r['newton_matrices_per_step']} | "
              f"{r['ratio_to_flat']:.2f} | "
              f"{r['residual_us']} | {r['matrix_us']} |")  # fmt: skip
    if args.csv is not None:
        write_csv(args.csv, rows)


if __name__ == "__main__":
    main()
