"""Turning without moving the centroid: the worm's falling-cat effect, as tables.

    crawl paper turning            # the tables below (~2 s)
    crawl paper turning --out DIR  # and DIR/turning.md

Under isotropic friction the worm's internal forces have zero net force and torque, so
``sum_i v_i = 0`` and ``sum_i x_i x v_i = 0``: the centroid cannot move, but a cycle of
shapes turns the body. The cycle here is the two-mode loop of ``crawl_agents.gaits``: the front
half bent (moment ``a`` at every interior node ahead of the middle), both halves, the back
half, none, ``steps`` control steps each; backwards it runs back half, both, front half,
none, from the same straight start. The turn per cycle is measured on the last of
``cycles`` cycles (the motion is then periodic), with the heading of WormTurn-v0 (the
rear-to-front axis); the drift is the farthest the centroid got from its start.
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np

from crawl_agents.errors import CommandParser, number
from crawl_agents.gaits import rollout_turn_cycle, turn_cycle_action
from crawl_agents.paper.cycles import fit_power
from crawl_agents.runfiles import write_text, wrote

AMPLITUDES = (0.05, 0.1, 0.2, 0.4, 0.8, 1.0)  # of max_moment


def centroid_drift(amplitude: float, steps: int, cycles: int, env_kwargs: dict) -> float:
    """The farthest the centroid gets from its start (L) over the cycles."""
    env = gym.make("crawl_env/WormTurn-v0", max_episode_steps=None, reset_noise_scale=0.0,
                   **env_kwargs).unwrapped  # fmt: skip
    env.reset(seed=0)
    start, drift = env.centroid, 0.0
    for step in range(4 * steps * cycles):
        env.step(turn_cycle_action(step, env.params, amplitude, steps))
        drift = max(drift, float(np.linalg.norm(env.centroid - start)))
    return drift / env.params.length


def table(steps: int, cycles: int, env_kwargs: dict) -> str:
    """The turn per cycle, forward and backward, against the amplitude, and the fit."""
    lines = [
        f"Turn per cycle (rad), {steps} steps per phase, cycle {cycles} of {cycles}, {env_kwargs}:",
        "",
        "| a | forward | backward | forward + backward | centroid drift (L) |",
        "|---:|---:|---:|---:|---:|",
    ]
    forward = []
    for a in AMPLITUDES:
        f = rollout_turn_cycle(a, steps, cycles, env_kwargs=env_kwargs)[-1]
        b = rollout_turn_cycle(a, steps, cycles, reverse=True, env_kwargs=env_kwargs)[-1]
        drift = centroid_drift(a, steps, cycles, env_kwargs)
        lines.append(f"| {a:g} | {f:.4e} | {b:.4e} | {f + b:.1e} | {drift:.1e} |")
        forward.append(f)
    small = slice(0, 4)  # a <= 0.4: the small cycles
    exponent, prefactor = fit_power(np.array(AMPLITUDES[small]), np.array(forward[small]))
    lines += ["", f"fit over a = {AMPLITUDES[0]:g} .. {AMPLITUDES[3]:g}: "
              f"|turn| = {prefactor:.4g} a^{exponent:.3f}"]  # fmt: skip
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    parser = CommandParser(prog="crawl paper turning", description=__doc__.splitlines()[0])
    parser.add_argument(
        "--steps", type=number(int, minimum=1), default=10, help="steps per phase (default: 10)"
    )
    parser.add_argument(
        "--cycles", type=number(int, minimum=1), default=3, help="cycles run (default: 3)"
    )
    parser.add_argument("--friction", default="isotropic", help="preset (default: isotropic)")
    parser.add_argument("--out", help="also write the table to OUT/turning.md")
    args = parser.parse_args(argv)
    text = table(args.steps, args.cycles, {"friction": args.friction})
    print(text)
    if args.out:
        path = Path(args.out) / "turning.md"
        path.parent.mkdir(parents=True, exist_ok=True)
        write_text(path, text + "\n")
        wrote([path])


if __name__ == "__main__":
    main()
