"""The optimal periodic gait against friction anisotropy and moment strength: CSV and PNG.

    crawl paper optimum --out out/optimum     # about 15 minutes on 2 cores

For each ``K = mu_n / mu_t`` (``mu_n = 1``): the best periodic gait (``crawl_agents.optimize``;
even periods 2-8, glide-symmetric, from the sine and a random start) and the best
travelling sine wave of the baseline grid, each as a speed over the 50-s episode from the
straight start. The optimal gait's wave speed ``c = omega / k`` (from the phase of its
fundamental along the body) gives ``U / c``, drawn against the resistive-force-theory bound
``(K - 1) / K`` that a wave of large amplitude approaches. Then the same at ``K = 10``
against ``max_moment / bend_stiffness``. Writes ``optimum_vs_K.csv``,
``optimum_vs_moment.csv`` and ``optimum_study.png``.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from crawl_agents import optimize
from crawl_agents.errors import CommandParser
from crawl_agents.families.worm_wave import best_gait, speed_over
from crawl_agents.gaits import worm_forward_id
from crawl_agents.runfiles import write_csv, wrote

K_VALUES = (1.5, 2.0, 3.0, 5.0, 10.0, 20.0, 40.0, 100.0)
MOMENTS = (0.25, 0.5, 1.0, 1.5, 2.0)
PERIODS = (2, 4, 6, 8)


def wave_speed(theta: np.ndarray, dt: float, arc: np.ndarray) -> float:
    """Phase speed ``omega / k`` (L/s) of the fundamental of a periodic gait ``theta: (P,
    n - 1)``: the phase of each node's first temporal harmonic, fitted linearly along the
    body (``k > 0``: travelling head to tail); NaN for a period of 2 steps."""
    period = len(theta)
    if period <= 2:  # at the Nyquist rate a pattern has no direction of travel
        return math.nan
    omega = 2.0 * math.pi / (period * dt)
    phases = np.exp(-2j * math.pi * np.arange(period) / period) @ theta
    # theta ~ A sin(omega t - k s): its projection on exp(-i omega t) has phase const - k s
    k = -np.polyfit(arc, np.unwrap(np.angle(phases)), 1)[0]
    return omega / k if k != 0 else math.inf


def study(env_kwargs: dict, seconds: float) -> dict:
    """The periodic optimum and the best sine for one env setting."""
    optimum = optimize.periodic_optimum(worm_forward_id(), env_kwargs, periods=PERIODS,
                                        log=lambda *_: None)  # fmt: skip
    params = optimize.worm_setup(worm_forward_id(), env_kwargs)[0].params
    theta = np.asarray(optimum["theta"])
    c = wave_speed(theta, params.dt, params.arc_length[1:-1])
    sine = best_gait(env_kwargs)
    return {
        "optimum_speed": optimum["speed"],
        "period": optimum["period"],
        "wave_speed": c,
        "u_over_c": optimum["speed"] / c,
        "sine_speed": speed_over(sine, seconds, env_kwargs),
        "sine_omega": sine["omega"],
        "sine_k": sine["k"],
        "sine_u_over_c": speed_over(sine, seconds, env_kwargs) / (sine["omega"] / sine["k"]),
        "verify": optimum["verify_relative_change"],
    }


def plot(by_k: list[dict], by_moment: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(14, 4))
    k = np.array([r["K"] for r in by_k])
    axes[0].plot(k, [r["optimum_speed"] for r in by_k], "o-", label="optimal periodic gait")
    axes[0].plot(k, [r["sine_speed"] for r in by_k], "s--", label="best sine wave")
    axes[0].set_xscale("log")
    axes[0].set_xlabel("K = mu_n / mu_t")
    axes[0].set_ylabel("speed over 50 s (L/s)")
    axes[0].legend()
    fine = np.geomspace(k.min(), k.max(), 100)
    axes[1].plot(fine, (fine - 1) / fine, "k:", label="RFT bound (K - 1) / K")
    axes[1].plot(k, [r["u_over_c"] for r in by_k], "o-", label="optimal gait")
    axes[1].plot(k, [r["sine_u_over_c"] for r in by_k], "s--", label="best sine wave")
    axes[1].set_xscale("log")
    axes[1].set_xlabel("K = mu_n / mu_t")
    axes[1].set_ylabel("U / c (speed over wave speed)")
    axes[1].legend()
    ratio = [r["max_moment"] for r in by_moment]
    axes[2].plot(ratio, [r["optimum_speed"] for r in by_moment], "o-", label="optimal gait")
    axes[2].plot(ratio, [r["sine_speed"] for r in by_moment], "s--", label="best sine wave")
    axes[2].set_xlabel("max_moment / bend_stiffness (K = 10)")
    axes[2].set_ylabel("speed over 50 s (L/s)")
    axes[2].legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> None:
    parser = CommandParser(prog="crawl paper optimum", description=__doc__.split("\n")[0])
    parser.add_argument("--out", default="out/optimum", help="output directory")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    by_k = []
    for K in K_VALUES:
        row = {"K": K, **study({"mu_t": 1.0 / K, "mu_n": 1.0}, 50.0)}
        by_k.append(row)
        print(f"K {K:6.1f}: optimum {row['optimum_speed']:.3f} L/s (period {row['period']}, "
              f"U/c {row['u_over_c']:.3f}), sine {row['sine_speed']:.3f}", flush=True)  # fmt: skip
    by_moment = []
    for moment in MOMENTS:
        row = {"max_moment": moment, **study({"max_moment": moment}, 50.0)}
        by_moment.append(row)
        print(f"max_moment {moment:4.2f}: optimum {row['optimum_speed']:.3f} L/s, "
              f"sine {row['sine_speed']:.3f} L/s", flush=True)  # fmt: skip
    write_csv(out / "optimum_vs_K.csv", by_k)
    write_csv(out / "optimum_vs_moment.csv", by_moment)
    plot(by_k, by_moment, out / "optimum_study.png")
    wrote([out / "optimum_vs_K.csv", out / "optimum_vs_moment.csv", out / "optimum_study.png"])


if __name__ == "__main__":
    main()
