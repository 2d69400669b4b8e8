"""Steps per second of the finite sheet on curved and textured substrates against flat ground.

    python benchmarks/sheet_surface_speed.py [--steps 200] [--rounds 5] [--batch 16]

Every configuration steps the default sheet (12 x 12 cells, 6 bands, ``dt = 0.05``,
``newton_tol = 1e-8``) under random contractions up to ``max_contraction = 0.1``, with the
band friction either held at 1 (the chord iteration's factor stays cached) or drawn anew
each step (a new factor every step, as under ``friction_control``), one sheet at a time and
as a batch (``step_batch``; batches of 4 or more run on numba's threads). The rounds of all
configurations are interleaved and the median round is reported, so that a load shared
with other work affects them alike; the table gives microseconds per sheet-step, the
chord and Newton iterations per step, and the speed relative to flat ground in the same
mode (the target: the curved sheet at least 0.5x). Timings depend on the machine and its
load (printed with them): compare the ratios.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numba
import numpy as np

from crawl_env.physics.sheet.finite import build_sheet
from crawl_env.physics.sheet.finite_solver import CHORD, NEWTON
from crawl_env.physics.sheet.linear import SheetParams

CONFIGURATIONS = {  # name: SheetParams keywords beyond kinematics="finite"
    "flat": {},
    "flat, fixed weights": {"friction_area": "reference"},
    "flat, friction gradient": {"substrate": "gradient"},
    "cylinder R = 1": {"substrate": "cylinder"},
    "cylinder R = 1, fixed weights": {"substrate": "cylinder", "friction_area": "reference"},
    "sphere R = 1": {"substrate": "sphere"},
    "sphere R = 1, fixed weights": {"substrate": "sphere", "friction_area": "reference"},
}


def one_round(sheet, batch: int, steps: int, new_friction: bool, seed: int):
    """``(microseconds per sheet-step, chord, Newton iterations per step)`` of ``steps``
    steps of ``batch`` sheets from rest."""
    rng = np.random.default_rng(seed)
    n_bands = sheet.params.n_bands
    u = np.zeros((batch, sheet.n_dofs))
    friction = np.ones((batch, n_bands))
    chord = newton = 0
    start = time.perf_counter()
    for _ in range(steps):
        if new_friction:
            friction = rng.uniform(0.0, 1.0, (batch, n_bands))
        u = sheet.step_batch(u, rng.uniform(0.0, 0.1, (batch, n_bands)), friction)
        chord += sheet.last_stats[:, CHORD].sum()
        newton += sheet.last_stats[:, NEWTON].sum()
    elapsed = time.perf_counter() - start
    per = steps * batch
    return 1e6 * elapsed / per, chord / per, newton / per


def measure(steps: int, rounds: int, batch: int) -> list[dict]:
    sheets = {
        name: build_sheet(SheetParams(kinematics="finite", **kwargs))
        for name, kwargs in CONFIGURATIONS.items()
    }
    modes = [(b, f) for b in (1, batch) for f in (False, True)]
    for sheet in sheets.values():  # compile every path before timing
        for b, f in modes:
            one_round(sheet, b, 3, f, 0)
    times = {(name, mode): [] for name in sheets for mode in modes}
    stats = {}
    for r in range(rounds):
        for b, f in modes:
            for name, sheet in sheets.items():
                micros, chord, newton = one_round(sheet, b, steps, f, r)
                times[name, (b, f)].append(micros)
                stats[name, (b, f)] = (chord, newton)
    rows = []
    for b, f in modes:
        flat = statistics.median(times["flat", (b, f)])
        for name in sheets:
            median = statistics.median(times[name, (b, f)])
            rows.append(
                {
                    "batch": b,
                    "friction": "new each step" if f else "held",
                    "substrate": name,
                    "us_per_step": median,
                    "chord": stats[name, (b, f)][0],
                    "newton": stats[name, (b, f)][1],
                    "speed_vs_flat": flat / median,
                }
            )
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=200, help="steps per round")
    parser.add_argument("--rounds", type=int, default=5, help="interleaved rounds (median)")
    parser.add_argument("--batch", type=int, default=16, help="sheets of the batched mode")
    args = parser.parse_args()
    load = os.getloadavg()
    rows = measure(args.steps, args.rounds, args.batch)
    print(
        f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} on {os.cpu_count()} CPUs, "
        f"numba threads {numba.get_num_threads()}; {args.rounds} rounds of {args.steps} steps\n"
    )
    print("| batch | friction | substrate | us / sheet-step | chord its | Newton its | vs flat |")
    print("|---:|---|---|---:|---:|---:|---:|")
    for r in rows:
        print(
            f"| {r['batch']} | {r['friction']} | {r['substrate']} | {r['us_per_step']:.0f} | "
            f"{r['chord']:.2f} | {r['newton']:.2f} | {r['speed_vs_flat']:.2f}x |"
        )


if __name__ == "__main__":
    main()
