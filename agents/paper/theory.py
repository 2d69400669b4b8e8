"""The paper's nonlinear conditions as experiments: net displacement per contraction cycle.

    crawl paper theory --out out/theory      # theory.csv, theory.png and the tables (~1 min)

All runs have homogeneous, constant friction (no band is ever lifted). A sheet of two
bands, its rear and front halves, contracts periodically: band ``j`` has
``eps_j(t) = (e / 2) (1 - cos(2 pi t / T - phase_j))``, held over each step at its value
at the step's midpoint. After ``cycles - 1`` cycles the motion is periodic; the body
centroid's displacement over the last cycle is the net displacement per cycle ``d``
(positive along +x). Over a cycle that returns the sheet to its shape the contact
centroid moves by the same ``d``.

- **Linear kinematics**: ``d = 0`` to round-off, whatever the phases (the theorem).
- **Finite kinematics, one band, reciprocal** (``phase`` irrelevant, the other band at
  rest): ``d -> 0`` as the cycle slows (``d ~ 1/T``): a reciprocal shape change returns
  the body in the quasi-static limit.
- **Finite kinematics, two bands out of phase by ``phi``** (front lagging): ``d`` is odd in
  ``phi``, vanishes at ``phi = 0`` and grows like ``e^2`` (a geometric phase: the area the
  cycle encloses in the space of the two band stretches).
- **The 1-D analogue** (``bar_cycle_displacement``): a bar ``X in [0, 1]`` whose halves are
  stretched to ``1 + a(t)`` and ``1 + b(t)``, with friction per current length to the power
  ``m`` (``m = 1``: a bar; ``m = 2`` mimics an area under isotropic stretch). The balance
  ``integral v rho dX = 0`` gives the velocity of its end ``X = 0``,
  ``v_0 = -(rho_a a'/8 + rho_b (a'/4 + b'/8)) / ((rho_a + rho_b)/2)``,
  ``rho = (1 + .)^m``. Expanded to second order, the exact differentials integrate to zero
  over a cycle and ``(m/16)(b a' - a b')`` remains, so for ``a = A sin(wt)``,
  ``b = A sin(wt - phi)`` the bar moves by ``d = (m pi / 8) A^2 sin(phi)`` per cycle:
  ``c = pi/8`` for the bar. The sheet's bands stretch by ``1 - eps`` with amplitude
  ``A = e/2`` and their areas by the square, hence the prediction ``(pi/16) e^2 sin(phi)``.
- **Incompressibility**: ``contraction="isochoric"`` keeps each band's stress-free area,
  and ``poisson_ratio -> 0.5`` stiffens the material against area change; ``d`` falls.
- **Example 1 (b)** (``crawl_agents.paper.example1``): the contact centroid at rest moves by
  ``O(e^2)`` in finite strain, by round-off in linear strain.

The convergence tables refine the two-band cycle (``phi = pi/2``) in time (``n_substeps``,
the contraction held over each control step) and in space (``nx = ny``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

from crawl_agents.errors import CommandParser
from crawl_agents.paper.cycles import (
    Cycle,
    amplitude_sweep,
    bar_cycle_displacement,
    convergence,
    example1b,
    fit_power,
    incompressibility_sweep,
    observed_orders,
    period_sweep,
    phase_sweep,
)
from crawl_agents.runfiles import write_csv


@dataclass(frozen=True)
class TheorySettings:
    """What ``crawl paper theory`` runs (the defaults make the site's tables, ~1 min)."""

    cells: int = 12  # mesh of every sweep but the convergence study
    phases: tuple[float, ...] = tuple(math.pi * k / 8 for k in range(-8, 9))
    amplitudes: tuple[float, ...] = (0.025, 0.0375, 0.05, 0.075, 0.1)
    slow_period: float = 8.0  # the quasi-static column of the amplitude sweep
    periods: tuple[float, ...] = (0.5, 1.0, 2.0, 4.0, 8.0, 16.0)
    poisson_ratios: tuple[float, ...] = (0.3, 0.4, 0.45, 0.49, 0.499)
    fine_cells: int = 24  # the isochoric column's refined mesh
    example_amplitudes: tuple[float, ...] = (0.025, 0.05, 0.1, 0.2)
    example_bands: int = 11
    substeps: tuple[int, ...] = (1, 2, 4, 8, 16, 32)
    mesh_cells: tuple[int, ...] = (4, 8, 16, 32, 64)


QUICK = TheorySettings(  # a smoke run (coarse, few points), seconds
    cells=4,
    phases=(-math.pi / 2, 0.0, math.pi / 2),
    amplitudes=(0.05, 0.1),
    periods=(1.0, 2.0),
    poisson_ratios=(0.3, 0.45),
    fine_cells=6,
    example_amplitudes=(0.05, 0.1),
    example_bands=3,
    substeps=(1, 2, 4),
    mesh_cells=(2, 4, 8),
)


def run(settings: TheorySettings) -> list[dict]:
    """Every sweep of ``settings`` (rows as the sweep functions return them)."""
    base = Cycle(cells=settings.cells)
    slow = dataclasses.replace(base, period=settings.slow_period)
    return [
        *phase_sweep(base, settings.phases),
        *amplitude_sweep(base, settings.amplitudes, settings.slow_period),
        *period_sweep(base, settings.periods),
        *incompressibility_sweep(slow, settings.poisson_ratios, settings.fine_cells),
        *example1b(settings.example_amplitudes, n_bands=settings.example_bands),
        *convergence(base, settings.substeps, settings.mesh_cells),
    ]


def select(rows: list[dict], sweep: str) -> list[dict]:
    return [row for row in rows if row["sweep"] == sweep]


def tables(rows: list[dict]) -> str:
    """The markdown tables of ``rows`` (docs/results/paper-theory/tables.md)."""
    out = []

    def table(title, header, lines):
        out.extend(
            ["", title, "", "| " + " | ".join(header) + " |", "|" + "---:|" * len(header), *lines]
        )

    def g(value):
        return f"{value:.3e}"

    phase = select(rows, "phase")
    table(
        "Displacement per cycle against the lag phi (e = 0.1, T = 2):",
        ["phi / pi", "linear", "finite", "bar analogue (pi/16) e^2 sin phi"],
        [
            f"| {r['x'] / math.pi:+.2f} | {g(r['linear'])} | {g(r['finite'])} | {g(r['bar'])} |"
            for r in phase
        ],
    )
    amp = select(rows, "amplitude")
    e = [r["x"] for r in amp]
    fits = [fit_power(e, [r[key] for r in amp]) for key in ("finite", "finite_slow")]
    table(
        "Against the amplitude e (phi = pi/2):",
        ["e", "linear", "finite, T = 2", "finite, T = 8", "bar analogue", "T = 8 / bar"],
        [
            f"| {r['x']:g} | {g(r['linear'])} | {g(r['finite'])} | {g(r['finite_slow'])}"
            f" | {g(r['bar'])} | {r['finite_slow'] / r['bar']:.3f} |"
            for r in amp
        ],
    )
    out.append("")
    for (power, prefactor), name in zip(fits, ("T = 2", "T = 8"), strict=True):
        out.append(
            f"fit over e = {min(e):g}..{max(e):g}, {name}: d = {prefactor:.4f} e^{power:.3f}"
            f" (bar analogue: {math.pi / 16:.4f} e^2)"
        )
    table(
        "Against the period T (e = 0.1): one band (reciprocal) and two bands (phi = pi/2):",
        ["T", "one band", "two bands"],
        [
            f"| {r['x']:g} | {g(r['reciprocal'])} | {g(r['finite'])} |"
            for r in select(rows, "period")
        ],
    )
    table(
        "Against the Poisson ratio (e = 0.1, phi = pi/2, T = 8):",
        ["nu", "isotropic", "isochoric", "isochoric, finer mesh"],
        [
            f"| {r['x']:g} | {g(r['finite'])} | {g(r['isochoric'])} | {g(r['isochoric_fine'])} |"
            for r in select(rows, "poisson_ratio")
        ],
    )
    example = select(rows, "example1")
    power, _ = fit_power([r["x"] for r in example], [r["finite"] for r in example])
    table(
        "Example 1 (b): largest contact-centroid displacement at rest over the band positions:",
        ["e", "linear", "finite"],
        [f"| {r['x']:g} | {g(r['linear'])} | {g(r['finite'])} |" for r in example],
    )
    out += ["", f"finite: grows as e^{power:.2f}"]
    for sweep, label in (("dt", "solver step dt"), ("mesh", "cell size h = L / cells")):
        conv = select(rows, sweep)
        values = [r["finite"] for r in conv]
        orders = observed_orders(values)
        table(
            f"Convergence of d (e = 0.1, phi = pi/2, T = 2) in the {label}:",
            [label, "d", "change from previous", "observed order"],
            [
                f"| {r['x']:.5g} | {r['finite']:.6e} | "
                + (f"{abs(r['finite'] - values[i - 1]):.2e}" if i else "")
                + f" | {'' if math.isnan(orders[i]) else f'{orders[i]:.2f}'} |"
                for i, r in enumerate(conv)
            ],
        )
    return "\n".join(out)


def plot(rows: list[dict], path: Path) -> None:
    """Six panels: d against phi, e, T and nu; Example 1 (b); the convergence study."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(2, 3, figsize=(13, 7.5))
    phase = select(rows, "phase")
    phi = [r["x"] / math.pi for r in phase]
    ax[0, 0].plot(phi, [r["finite"] for r in phase], "o-", label="finite")
    ax[0, 0].plot(phi, [r["linear"] for r in phase], "s--", label="linear (round-off)")
    ax[0, 0].plot(phi, [r["bar"] for r in phase], ":", color="k", label="bar analogue")
    ax[0, 0].set(xlabel="lag phi / pi", ylabel="d per cycle / L", title="two bands, e = 0.1, T = 2")
    amp = select(rows, "amplitude")
    e = [r["x"] for r in amp]
    for key, label in (
        ("finite", "finite, T = 2"),
        ("finite_slow", "finite, T = 8"),
        ("bar", "bar analogue (pi/16) e^2"),
    ):
        ax[0, 1].loglog(e, [abs(r[key]) for r in amp], "o-" if key != "bar" else ":", label=label)
    ax[0, 1].set(xlabel="amplitude e", ylabel="|d| per cycle / L", title="phi = pi/2")
    period = select(rows, "period")
    t = [r["x"] for r in period]
    ax[0, 2].loglog(t, [abs(r["finite"]) for r in period], "o-", label="two bands, phi = pi/2")
    ax[0, 2].loglog(t, [abs(r["reciprocal"]) for r in period], "s-", label="one band (reciprocal)")
    ax[0, 2].set(xlabel="period T", ylabel="|d| per cycle / L", title="the quasi-static limit")
    nu = select(rows, "poisson_ratio")
    x = [r["x"] for r in nu]
    for key, label in (
        ("finite", "isotropic"),
        ("isochoric", "isochoric"),
        ("isochoric_fine", "isochoric, finer mesh"),
    ):
        ax[1, 0].semilogy(x, [abs(r[key]) for r in nu], "o-", label=label)
    ax[1, 0].set(xlabel="poisson_ratio", ylabel="|d| per cycle / L", title="e = 0.1, T = 8")
    example = select(rows, "example1")
    e = [r["x"] for r in example]
    for key in ("finite", "linear"):
        ax[1, 1].loglog(e, [max(abs(r[key]), 1e-17) for r in example], "o-", label=key)
    ax[1, 1].set(
        xlabel="contraction e", ylabel="contact centroid shift / L", title="Example 1 (b), at rest"
    )
    for sweep, label in (("dt", "time: dt"), ("mesh", "space: h")):
        conv = select(rows, sweep)
        change = [abs(b["finite"] - a["finite"]) for a, b in zip(conv, conv[1:], strict=False)]
        ax[1, 2].loglog([r["x"] for r in conv[1:]], change, "o-", label=label)
    ax[1, 2].set(
        xlabel="dt or h (refined by halving)",
        ylabel="change of d / L",
        title="convergence, e = 0.1, T = 2",
    )
    for a in ax.flat:
        a.legend(fontsize=8)
        a.grid(alpha=0.3)
        a.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> list[dict]:
    parser = CommandParser(prog="crawl paper theory", description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, help="directory for theory.csv and theory.png")
    parser.add_argument("--quick", action="store_true", help="coarse smoke run (seconds)")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = run(QUICK if args.quick else TheorySettings())
    write_csv(out / "theory.csv", rows)  # a column a sweep does not have is left empty
    plot(rows, out / "theory.png")
    bar = bar_cycle_displacement(1e-3, math.pi / 2) / 1e-6
    print(
        f"1-D bar (solve_ivp): d / (A^2 sin phi) = {bar:.6f} at A = 1e-3; pi/8 = {math.pi / 8:.6f}"
    )
    print(tables(rows))
    print(f"\nwrote {out / 'theory.csv'} and {out / 'theory.png'}")
    return rows


if __name__ == "__main__":
    main()
