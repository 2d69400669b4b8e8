"""``worm-wave``: the paper's travelling wave ``M_i = A sin(omega t - k s_i)`` on a worm
crawling forward, its frequency and wave number searched on a grid.

The amplitude is ``max_moment`` (the largest moment an action can ask for). The default grid
spans the frequencies a control interval can represent, ``(0, pi/dt]`` (Nyquist), and the
wave numbers of the env's wave mode, ``[-pi n/L, pi n/L]``. ``best_gait`` is a cheap coarse
grid plus a local refinement, used by ``crawl train`` (written to the run dir) and by
``crawl eval`` when a run dir has no ``baseline.json``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from crawl_agents.errors import json_mapping, number
from crawl_agents.families.base import GaitFamily
from crawl_agents.gaits import rollout_wave, worm_forward_id
from crawl_agents.plots import write_heatmap
from crawl_agents.runfiles import write_csv
from crawl_env import entry_of
from crawl_env.bodies.worm import WormBody
from crawl_env.tasks.forward import Forward


def wave_limits(env_kwargs: dict, env_id: str | None = None) -> tuple[float, float, float]:
    """``(amplitude, omega_max, k_max)`` of the wave of a worm so configured (its defaults:
    the Nyquist limits of ``dt`` and of the grid)."""
    config = entry_of(env_id or worm_forward_id()).configure(env_kwargs)
    return config.max_moment, config.omega_max, config.k_max


def default_grid(env_kwargs: dict, n_omegas: int = 20, n_ks: int = 49,
                 env_id: str | None = None) -> tuple[list, list]:  # fmt: skip
    """Frequencies ``omega_max/n .. omega_max`` and wave numbers ``-k_max .. k_max``."""
    _, omega_max, k_max = wave_limits(env_kwargs, env_id)
    omegas = np.linspace(omega_max / n_omegas, omega_max, n_omegas)
    ks = np.linspace(-k_max, k_max, n_ks)
    return omegas.tolist(), ks.tolist()


def grid_search(omegas, ks, seconds: float = 6.0, env_kwargs: dict | None = None,
                env_id: str | None = None) -> list[dict]:  # fmt: skip
    """Roll out every ``(omega, k)``; rows of ``omega, k, displacement, speed`` (L, L/s)."""
    env_kwargs = env_kwargs or {}
    amplitude, _, _ = wave_limits(env_kwargs, env_id)
    rows = []
    for omega in omegas:
        for k in ks:
            result = rollout_wave(amplitude, omega, k, seconds, env_kwargs, env_id=env_id)
            rows.append(
                {
                    "omega": float(omega),
                    "k": float(k),
                    "displacement": result["displacement"],
                    "speed": result["speed"],
                }
            )
    return rows


def best_row(rows: list[dict]) -> dict:
    """The fastest gait of a grid, with ``on_edge`` telling whether it sits on the boundary."""
    best = max(rows, key=lambda row: row["speed"])
    omegas = sorted({row["omega"] for row in rows})
    ks = sorted({row["k"] for row in rows})
    on_edge = best["omega"] in (omegas[0], omegas[-1]) or best["k"] in (ks[0], ks[-1])
    return {**best, "on_edge": bool(on_edge and len(omegas) > 1 and len(ks) > 1)}


def refine(best: dict, omegas, ks, seconds: float, env_kwargs: dict, n: int = 5,
           env_id: str | None = None) -> dict:  # fmt: skip
    """Best of an ``n x n`` grid spanning one grid cell around ``best`` (within the limits)."""
    _, omega_max, k_max = wave_limits(env_kwargs, env_id)
    d_omega = omegas[1] - omegas[0] if len(omegas) > 1 else 0.0
    d_k = ks[1] - ks[0] if len(ks) > 1 else 0.0
    offsets = np.linspace(-0.5, 0.5, n)
    fine_omegas = np.unique(np.clip(best["omega"] + d_omega * offsets, 1e-3, omega_max))
    fine_ks = np.unique(np.clip(best["k"] + d_k * offsets, -k_max, k_max))
    fine = grid_search(fine_omegas, fine_ks, seconds, env_kwargs, env_id)
    return {**max(fine, key=lambda row: row["speed"]), "seconds": seconds}


def best_gait(env_kwargs: dict | None = None, seconds: float = 6.0,
              env_id: str | None = None) -> dict:  # fmt: skip
    """Coarse grid (10 x 25) then a 5 x 5 refinement around its best; a few seconds."""
    env_kwargs = env_kwargs or {}
    omegas, ks = default_grid(env_kwargs, n_omegas=10, n_ks=25, env_id=env_id)
    coarse = best_row(grid_search(omegas, ks, seconds, env_kwargs, env_id))
    return refine(coarse, omegas, ks, seconds, env_kwargs, env_id=env_id)


def speed_over(gait: dict, seconds: float, env_kwargs: dict | None = None,
               env_id: str | None = None) -> float:  # fmt: skip
    """Mean speed (L/s) of a gait ``{omega, k}`` over ``seconds`` from the straight start."""
    env_kwargs = env_kwargs or {}
    amplitude, _, _ = wave_limits(env_kwargs, env_id)
    result = rollout_wave(amplitude, gait["omega"], gait["k"], seconds, env_kwargs, env_id=env_id)
    return result["speed"]


class WormWave(GaitFamily):
    kind = "worm-wave"
    help = "grid over (omega, k) of M = A sin(omega t - k s), A = max_moment"
    body, task = WormBody, Forward
    parameters = ("omega", "k")

    def search(self, env_id: str, env_kwargs: dict) -> dict:
        return {"kind": self.kind, **best_gait(env_kwargs, env_id=env_id)}

    def speed(self, env_id, gait, seconds, env_kwargs, seeds=(0,)) -> float:
        return speed_over(gait, seconds, env_kwargs, env_id)

    def describe(self, gait: dict) -> str:
        return f"wave omega={gait['omega']:.2f} rad/s, k={gait['k']:.2f} rad/L"

    def add_arguments(self, parser) -> None:
        parser.add_argument(
            "--omegas",
            type=number(float),
            nargs="+",
            help="angular frequencies, rad/s (default: 20 values up to the Nyquist limit pi/dt)",
        )
        parser.add_argument(
            "--ks",
            type=number(float),
            nargs="+",
            help="wave numbers, rad/L (default: 49 values over [-pi n/L, pi n/L])",
        )
        parser.add_argument(
            "--seconds",
            type=number(float, above=0.0),
            default=6.0,
            help="rollout duration, s (default: 6)",
        )
        parser.add_argument(
            "--env-kwargs",
            type=json_mapping,
            default={},
            help='Worm-v0 kwargs as JSON, e.g. \'{"friction": "agar"}\'',
        )
        parser.add_argument(
            "--out", default="runs/baseline", help="output dir (default: runs/baseline)"
        )

    def run(self, args) -> list[Path]:
        """The grid as CSV and a PNG heatmap, its best gait (and ``refined``, the best of a
        finer 5 x 5 grid one cell wide around it, ``on_edge``) as JSON."""
        self.check_env_kwargs(args.env_kwargs)
        self.check_seconds(args.seconds, args.env_kwargs)
        default_omegas, default_ks = default_grid(args.env_kwargs)
        omegas, ks = args.omegas or default_omegas, args.ks or default_ks
        out, seconds, kwargs = Path(args.out), args.seconds, args.env_kwargs
        out.mkdir(parents=True, exist_ok=True)
        written = [out / f"worm_wave_{name}" for name in ("grid.csv", "grid.png", "best.json")]
        rows = grid_search(omegas, ks, seconds, kwargs)
        write_csv(written[0], rows)
        best = {**best_row(rows), "seconds": seconds, "env_kwargs": kwargs}
        best["refined"] = refine(best, sorted(set(omegas)), sorted(set(ks)), seconds, kwargs)
        written[2].write_text(json.dumps(best, indent=2))
        write_heatmap(rows, written[1], best)
        refined = best["refined"]
        print(
            f"best wave of the grid: {best['speed']:.4f} L/s over {seconds:g} s at "
            f"omega={best['omega']:.3f} rad/s, k={best['k']:.3f} rad/L (displacement "
            f"{best['displacement']:.3f} L)"
        )
        print(
            f"refined:   {refined['speed']:.4f} L/s over {seconds:g} s at "
            f"omega={refined['omega']:.3f} rad/s, k={refined['k']:.3f} rad/L"
        )
        if best["on_edge"]:
            print("warning: the best gait lies on the edge of the grid; widen it", file=sys.stderr)
        return written
