"""The paper's Example 2 figure: worm displacement against wave frequency and wave number.

    python -m crawl_agents.paper.example2 --out out/example2   # or: crawl paper example2

Sweeps ``omega`` at ``k = 2 pi`` and ``k`` at ``omega = 2 pi`` of the travelling wave
``M_i = sin(omega t - k s_i)`` on the default Worm-v0 (``mu_n = 10 mu_t = 1``) and writes
``example2.csv`` and ``example2.png``.
"""

from __future__ import annotations

import math
from pathlib import Path

from crawl_agents.errors import CommandParser, number
from crawl_agents.gaits import rollout_wave
from crawl_agents.runfiles import write_csv, wrote

OMEGAS = tuple(math.pi * w for w in (0.25, 0.5, 1, 2, 3, 4, 6, 8, 10, 12, 16))
WAVE_NUMBERS = tuple(math.pi * k for k in (0.25, 0.5, 1, 1.5, 2, 2.5, 3, 4, 6, 8))


def sweep(seconds: float = 6.0, env_kwargs: dict | None = None) -> list[dict]:
    """Rows ``{sweep, omega, k, displacement, speed}`` of both sweeps."""
    rows = []
    for name, pairs in (
        ("omega", [(w, 2 * math.pi) for w in OMEGAS]),
        ("k", [(2 * math.pi, k) for k in WAVE_NUMBERS]),
    ):
        for omega, k in pairs:
            r = rollout_wave(1.0, omega, k, seconds, env_kwargs)
            rows.append(
                {
                    "sweep": name,
                    "omega": omega,
                    "k": k,
                    "displacement": r["displacement"],
                    "speed": r["speed"],
                }
            )
    return rows


def plot(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(9, 3.4), constrained_layout=True)
    for ax, name, label in (
        (axes[0], "omega", r"$\omega$ (rad/s), $k=2\pi$"),
        (axes[1], "k", r"$k$ (rad/L), $\omega=2\pi$"),
    ):
        sel = [r for r in rows if r["sweep"] == name]
        ax.plot([r[name] for r in sel], [r["displacement"] for r in sel], "o-")
        ax.set_xlabel(label)
        ax.set_ylabel("centroid displacement in 6 s (L)")
        ax.grid(alpha=0.3)
    fig.suptitle("Worm-v0, paper gait $M_i = \\sin(\\omega t - k s_i)$, $\\mu_n = 10\\mu_t$")
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> None:
    parser = CommandParser(prog="crawl paper example2", description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, default=Path("out/example2"), help="output folder")
    parser.add_argument(
        "--seconds", type=number(float, above=0.0), default=6.0, help="duration of each gait"
    )
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    rows = sweep(args.seconds)
    write_csv(args.out / "example2.csv", rows)
    plot(rows, args.out / "example2.png")
    best = max(rows, key=lambda r: r["displacement"])
    print(
        f"best of the sweeps: omega={best['omega']:.3g}, k={best['k']:.3g}, "
        f"{best['speed']:.3f} L/s over {args.seconds:g} s"
    )
    wrote([args.out / "example2.csv", args.out / "example2.png"])


if __name__ == "__main__":
    main()
