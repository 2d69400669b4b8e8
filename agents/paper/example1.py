"""The paper's Example 1: a contractile square sheet, sweeping the position ``c`` of a band.

Two cases, each run to rest for every band position ``c`` (the band's centre line):

- **(a)** homogeneous friction, only the band at ``c`` contracts: the body centroid and the
  contact centroid stay put for every ``c`` (they coincide under homogeneous friction).
- **(b)** the whole sheet contracts, the band at ``c`` is frictionless: the contact centroid
  stays put; the body centroid moves forward for ``c < L/2``, backward for ``c > L/2``,
  and not at all at ``c = L/2``.

With an odd number of bands and ``nx`` a multiple of it, the middle band is centred on
``x = L/2`` exactly. At rest under (b) the sheet is uniformly shrunk about the fixed
contact centroid ``x_s``, so the body centroid moves by ``eps (x_s - x_b)``: the column
``predicted_dx`` gives that value and ``body_dx`` should match it.

Run ``python -m crawl_agents.paper.example1 --out DIR`` (or ``crawl paper example1 --out DIR``) to
write ``example1.csv`` and ``example1.png``.

Beyond the paper: with friction fixed nothing crawls, but an inchworm does
(``crawl_agents.gaits.inchworm_action``: lift the rear half and contract, then lift the front half
and relax); ``--inchworm`` prints its speed in ``crawl_env/Sheet-v0``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from crawl_agents.errors import CommandParser, number
from crawl_agents.gaits import rollout_inchworm
from crawl_agents.runfiles import write_csv, wrote
from crawl_env.physics.sheet.finite import build_sheet
from crawl_env.physics.sheet.linear import SheetParams


@dataclass(frozen=True)
class Example1Settings:
    """Settings of the sweep (the defaults reproduce the paper's figure qualitatively)."""

    n_bands: int = 11  # odd, so that the middle band is centred on x = L/2
    cells_per_band: int = 2  # nx = n_bands * cells_per_band; ny = nx
    contraction: float = 0.1  # eigenstrain of the contracting region
    dt: float = 0.1  # time step, in viscous times mu L^2 / E
    n_steps: int = 300  # steps held, long enough to come to rest
    kinematics: str = "linear"  # or "finite" (crawl_agents.paper.theory runs case (b) in both)


def run_example1(out_dir: str | Path | None = None, **settings) -> list[dict]:
    """Sweep both cases over every band; return one row per (case, band).

    Each row has ``case`` (``"a"`` or ``"b"``), ``band``, ``c`` (band centre, body
    lengths), ``body_dx``/``contact_dx`` (x displacement of the body/contact centroid at
    rest, body lengths) and ``predicted_dx`` (case (b)'s ``eps (x_s - x_b)``, 0 for (a)).
    With ``out_dir``, also writes ``example1.csv`` and ``example1.png`` there.
    """
    cfg = Example1Settings(**settings)
    nx = cfg.n_bands * cfg.cells_per_band
    params = SheetParams(
        nx=nx,
        ny=nx,
        n_bands=cfg.n_bands,
        dt=cfg.dt,
        max_contraction=cfg.contraction,
        kinematics=cfg.kinematics,
        newton_tol=1e-12,
    )
    sheet = build_sheet(params)
    u0 = np.zeros(sheet.n_dofs)
    length = sheet.params.length
    rows = []
    for case in ("a", "b"):
        for band in range(cfg.n_bands):
            one = np.eye(cfg.n_bands)[band]
            if case == "a":
                contraction, friction = cfg.contraction * one, np.ones(cfg.n_bands)
            else:
                contraction, friction = np.full(cfg.n_bands, cfg.contraction), 1.0 - one
            u = sheet.hold(u0, contraction, friction, cfg.n_steps)
            body = sheet.body_centroid(u) - sheet.body_centroid(u0)
            contact0 = sheet.contact_centroid(u0, friction)
            contact = sheet.contact_centroid(u, friction) - contact0
            offset = contact0[0] - sheet.body_centroid(u0)[0]
            rows.append(
                {
                    "case": case,
                    "band": band,
                    "c": float(sheet.params.band_centers[band] / length),
                    "body_dx": float(body[0] / length),
                    "contact_dx": float(contact[0] / length),
                    "predicted_dx": float(cfg.contraction * offset / length)
                    if case == "b"
                    else 0.0,
                }
            )
    if out_dir is not None:
        _write(Path(out_dir), rows)
    return rows


def _write(out_dir: Path, rows: list[dict]) -> None:
    """``example1.csv`` with every row and ``example1.png`` with both cases against ``c``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    write_csv(out_dir / "example1.csv", rows)
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6), sharey=True)
    titles = {
        "a": "(a) one band contracts, friction homogeneous",
        "b": "(b) all contract, band at c frictionless",
    }
    for ax, case in zip(axes, ("a", "b"), strict=True):
        sel = [r for r in rows if r["case"] == case]
        c = [r["c"] for r in sel]
        ax.plot(c, [r["body_dx"] for r in sel], "o-", label="body centroid")
        ax.plot(c, [r["contact_dx"] for r in sel], "s--", label="contact centroid")
        ax.axhline(0.0, color="0.6", lw=0.8)
        ax.axvline(0.5, color="0.8", lw=0.8)
        ax.set(title=titles[case], xlabel="band position c / L")
    axes[0].set_ylabel("x displacement / L")
    axes[1].legend()
    fig.tight_layout()
    fig.savefig(out_dir / "example1.png", dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> None:
    parser = CommandParser(prog="crawl paper example1", description=__doc__.splitlines()[0])
    parser.add_argument("--out", help="directory for example1.csv/.png (unless --inchworm)")
    parser.add_argument(
        "--inchworm",
        action="store_true",
        help="instead, print the speed of the open-loop inchworm in Sheet-v0",
    )
    defaults = Example1Settings()
    parser.add_argument("--n-bands", type=number(int, minimum=1), default=defaults.n_bands)
    parser.add_argument(
        "--cells-per-band", type=number(int, minimum=1), default=defaults.cells_per_band
    )
    parser.add_argument(
        "--contraction", type=number(float, minimum=0.0, below=1.0), default=defaults.contraction
    )
    args = parser.parse_args(argv)
    if args.inchworm:
        result = rollout_inchworm()
        print(
            f"inchworm: {result['displacement']:.4f} body lengths in {result['seconds']:g} "
            f"time units = {result['speed']:.4f} body lengths per unit time"
        )
        return
    if args.out is None:
        parser.error("--out is required")
    rows = run_example1(
        args.out,
        n_bands=args.n_bands,
        cells_per_band=args.cells_per_band,
        contraction=args.contraction,
    )
    for r in rows:
        print(
            f"({r['case']}) c={r['c']:.3f}  body dx={r['body_dx']:+.3e}  "
            f"contact dx={r['contact_dx']:+.3e}"
        )
    wrote([Path(args.out) / "example1.csv", Path(args.out) / "example1.png"])


if __name__ == "__main__":
    main()
