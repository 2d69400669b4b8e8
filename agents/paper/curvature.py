"""The flatness condition, tested: the contractile sheet on a cylinder and on a sphere.

    crawl paper curvature --out docs/results/curvature \
        --figure docs/figures/curvature.png   # curvature.csv, tables.md, the figure (~1 min)

Every run is the finite-strain two-band sheet of
``crawl_agents.paper.cycles``, now on a substrate (``SheetParams.substrate``): band ``j``
contracts as ``eps_j(t) = (e / 2) (1 - cos(2 pi t / T - phase_j))``, the front band lagging
by ``phase``; friction is isotropic and constant (no band is lifted); the last of
``cycles`` cycles is measured. The mesh is ``diagonals="quadrants"``, its own mirror image
about ``x = L/2``, so that the mirrored cycle (the bands swapped) is exactly the mirror
image of the original. ``d`` is the displacement per cycle along +x, in body lengths (on
the sphere, the arc its centre of mass turns through about the centre).

- **Fixed weights** (``friction_area="reference"``) remove the area-change mechanism: on
  the plane and on the cylinder (zero Gaussian curvature) ``d`` is zero to round-off,
  whatever the cycle; on the sphere the reactions point at the centre, the constraint
  ``sum_i w_i x_i x v_i = 0`` is one on velocities only, and a non-reciprocal cycle turns
  the body about the centre.
- **The curvature prediction** (derived in ``docs/physics/curved_sheet.md``): to leading
  order in ``L / R``, ``d = K M`` with ``K = 1 / R^2`` and the shape moment ``M = (1 / W)
  closed-integral sum_i w_i b_i^2 da_i`` of the same cycle on the plane (``(a_i, b_i)`` the
  nodes from their weighted centroid): second order in the amplitude (the area the cycle
  encloses), zero for a reciprocal cycle in the quasi-static limit.
- **Current-area friction** adds the flat sheet's area-change mechanism; isochoric
  contraction and ``poisson_ratio -> 0.5`` take most of it away again
  (``crawl_agents.paper.theory``). ``K M`` with current weights (the general ``M`` of
  :func:`shape_moment`) still takes the flat sheet's shape for the curved one's, which no
  longer suffices: the flat ``d`` now depends on the shape, and the sphere changes it.
- **A friction gradient** on flat ground moves even the linear sheet; the mirror image of
  field and cycle moves it back exactly.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from crawl_agents.errors import CommandParser
from crawl_agents.paper.cycles import fit_power, observed_orders
from crawl_agents.paper.theory import select
from crawl_agents.runfiles import write_csv
from crawl_env.physics.sheet.finite import FAILED, build_sheet
from crawl_env.physics.sheet.linear import SheetParams
from crawl_env.physics.substrate import Cylinder, Gradient, Plane, Sphere, Substrate


@dataclass(frozen=True)
class SurfaceCycle:
    """One periodic contraction of a two-band sheet on a substrate."""

    surface: str = "sphere"  # "plane", "cylinder" or "sphere"
    radius: float = 2.0  # of the cylinder or sphere, in body lengths
    axis_angle: float = 0.0  # the cylinder's axis from +x (0: the sheet crawls along it)
    friction_area: str = "reference"  # fixed weights, or "current"
    gradient: float = 0.0  # slope of a friction gradient m = 1 + gradient q . e
    gradient_angle: float = 0.0  # e = (cos, sin) of this angle
    amplitude: float = 0.1  # e: the largest contraction
    phase: float = math.pi / 2  # the front band's lag behind the rear band
    period: float = 2.0  # T, in viscous times mu L^2 / E
    reciprocal: bool = False  # only the rear band contracts
    mirrored: bool = False  # the bands swapped: the cycle's mirror image about x = L/2
    kinematics: str = "finite"
    contraction: str = "isotropic"
    poisson_ratio: float = 0.3
    cells: int = 12  # nx = ny
    dt: float = 0.05  # solver step; the contraction is held over it at its midpoint value
    cycles: int = 3  # the last one is measured
    newton_tol: float = 1e-12

    @property
    def substrate(self) -> Substrate:
        surfaces = {
            "plane": Plane(),
            "cylinder": Cylinder(radius=self.radius, angle=self.axis_angle),
            "sphere": Sphere(radius=self.radius),
        }
        friction = Gradient(slope=self.gradient, angle=self.gradient_angle)
        if self.gradient == 0.0:
            return Substrate(surface=surfaces[self.surface])
        return Substrate(friction=friction, surface=surfaces[self.surface])

    @property
    def params(self) -> SheetParams:
        return SheetParams(
            nx=self.cells,
            ny=self.cells,
            n_bands=2,
            poisson_ratio=self.poisson_ratio,
            dt=self.dt,
            max_contraction=self.amplitude,
            kinematics=self.kinematics,
            contraction=self.contraction,
            newton_tol=self.newton_tol,
            substrate=self.substrate,
            friction_area=self.friction_area,
            diagonals="quadrants",
        )

    def contraction_at(self, step: int, steps: int) -> np.ndarray:
        """``(2,)`` band contractions of ``step`` (of ``steps`` a cycle), at its midpoint."""
        angle = 2.0 * math.pi * (step + 0.5) / steps
        eps = 0.5 * self.amplitude * (1.0 - np.cos(angle - np.array([0.0, self.phase])))
        if self.reciprocal:
            eps[1] = 0.0
        return eps[::-1].copy() if self.mirrored else eps


def last_cycle(cycle: SurfaceCycle):
    """``(sheet, track)``: the sheet and its states ``(steps + 1, n_dofs)`` over the last
    cycle, from its start to its end."""
    sheet = build_sheet(cycle.params)
    steps = int(round(cycle.period / cycle.dt))
    u, friction, track = np.zeros(sheet.n_dofs), np.ones(2), []
    for step in range(steps * cycle.cycles):
        if step >= steps * (cycle.cycles - 1):
            track.append(u)
        u = sheet.step(u, cycle.contraction_at(step, steps), friction)
        if cycle.kinematics == "finite" and sheet.last_stats[0, FAILED]:
            raise RuntimeError(f"the solver failed on {cycle}")
    track.append(u)
    return sheet, np.array(track)


def displacement(sheet, start: np.ndarray, end: np.ndarray) -> float:
    """The body's displacement along +x from ``start`` to ``end`` ``(n_dofs,)``, in body
    lengths: the change of its centre of mass as a place on the ground
    (``Sheet.ground_centroid``, what ``Sheet-v0`` rewards): on the sphere the arc ``R
    alpha`` its centre of mass turns through about the sphere's centre (about the y axis;
    for a body that returns to its shape, the rotation of every point), elsewhere the
    change of its (chart, i.e. arc-length) centroid."""
    return float(sheet.ground_centroid(end)[0] - sheet.ground_centroid(start)[0])


def cycle_displacement(cycle: SurfaceCycle) -> float:
    """Net displacement along +x over the last cycle, in body lengths."""
    sheet, track = last_cycle(cycle)
    return displacement(sheet, track[0], track[-1])


def shape_moment(sheet, track: np.ndarray) -> float:
    """``M`` of a flat sheet's states ``track`` ``(steps + 1, n_dofs)`` over a cycle:
    ``(1 / W) closed-integral sum_i w_i (b_i^2 dc + (b_i^2 - a_i^2) da_i / 2 - a_i b_i
    db_i)``, ``w_i`` the contact weights (``W`` their sum), ``(a_i, b_i)`` the nodes'
    positions from the weighted centroid ``c`` (its x component ``c``); midpoint values over
    each step. Under fixed weights ``c`` is still and ``M = (1 / W) closed-integral sum_i
    w_i b_i^2 da_i``."""
    x = sheet.positions(track)  # (steps + 1, n_nodes, 2)
    w = np.array([sheet.contact_weights(u, np.ones(2)) for u in track])
    centroid = np.einsum("ti,tik->tk", w, x) / w.sum(axis=1)[:, None]
    relative = x - centroid[:, None, :]
    mid_w, mid = 0.5 * (w[1:] + w[:-1]), 0.5 * (relative[1:] + relative[:-1])
    a, b = mid[..., 0], mid[..., 1]
    da, db = np.diff(relative[..., 0], axis=0), np.diff(relative[..., 1], axis=0)
    dc = np.diff(centroid[:, 0])[:, None]
    integrand = b * b * dc + 0.5 * (b * b - a * a) * da - a * b * db
    return float(np.sum(np.sum(mid_w * integrand, axis=1) / mid_w.sum(axis=1)))


def curvature_prediction(cycle: SurfaceCycle) -> float:
    """The displacement per cycle the curvature adds to that on the plane, to leading order
    in ``L / R``: ``K M``, ``K = 1 / R^2`` the Gaussian curvature and ``M`` the
    :func:`shape_moment` of the same cycle on the plane, same friction area (0 on the plane
    and the cylinder, whose ``K`` is 0). It takes the flat sheet's shape for the curved one's:
    exact to leading order under fixed weights, whose flat ``d`` is zero for any shape."""
    if cycle.surface != "sphere":
        return 0.0
    flat = dataclasses.replace(cycle, surface="plane")
    return shape_moment(*last_cycle(flat)) / cycle.radius**2


@dataclass(frozen=True)
class CurvatureSettings:
    """What the script runs (the defaults make the committed tables, ~1 min)."""

    cells: int = 12
    radius: float = 2.0  # of the amplitude, period and mechanism sweeps
    radii: tuple[float, ...] = (0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0)
    amplitudes: tuple[float, ...] = (0.025, 0.05, 0.1, 0.2, 0.4)
    periods: tuple[float, ...] = (0.5, 1.0, 2.0, 4.0, 8.0, 16.0)
    mechanism_period: float = 8.0
    poisson_ratios: tuple[float, ...] = (0.3, 0.45, 0.49)
    dt_radius: float = 16.0
    dts: tuple[float, ...] = (0.1, 0.05, 0.025, 0.0125)
    slopes: tuple[float, ...] = (-1.0, -0.5, -0.25, 0.0, 0.25, 0.5, 1.0)
    mesh_cells: tuple[int, ...] = (6, 12, 24)
    mesh_radius: float = 1.0


QUICK = CurvatureSettings(  # a smoke run, seconds
    cells=4,
    radii=(1.0, 4.0),
    amplitudes=(0.05, 0.1),
    periods=(1.0, 2.0),
    poisson_ratios=(0.3,),
    dts=(0.1, 0.05),
    slopes=(-0.5, 0.0, 0.5),
    mesh_cells=(4, 8),
)


def radius_sweep(base: SurfaceCycle, radii) -> list[dict]:
    """``d`` against ``1 / R``: the sphere and the cylinder (along and around its axis),
    fixed and current weights, the curvature prediction, and the plane's ``d`` (each row)."""
    plane = {}
    for area in ("reference", "current"):
        plane[area] = last_cycle(dataclasses.replace(base, surface="plane", friction_area=area))
    moment = shape_moment(*plane["reference"])
    rows = []
    for radius in radii:
        row = {"sweep": "radius", "x": 1.0 / radius, "prediction": moment / radius**2}
        for area, (sheet, track) in plane.items():
            row[f"plane_{area}"] = displacement(sheet, track[0], track[-1])
        for surface in ("sphere", "cylinder"):
            for area in ("reference", "current"):
                cycle = dataclasses.replace(
                    base, surface=surface, radius=radius, friction_area=area
                )
                row[f"{surface}_{area}"] = cycle_displacement(cycle)
        around = dataclasses.replace(
            base, surface="cylinder", radius=radius, axis_angle=math.pi / 2
        )
        row["cylinder_around_reference"] = cycle_displacement(around)
        mirror = dataclasses.replace(base, radius=radius, mirrored=True)
        row["sphere_mirrored"] = cycle_displacement(mirror)
        rows.append(row)
    return rows


def amplitude_sweep(base: SurfaceCycle, amplitudes) -> list[dict]:
    """``d`` against the amplitude ``e`` on the sphere (radius ``base.radius``) and the
    plane, fixed and current weights, and the curvature prediction."""
    rows = []
    for amplitude in amplitudes:
        cycle = dataclasses.replace(base, amplitude=amplitude)
        row = {"sweep": "amplitude", "x": amplitude, "prediction": curvature_prediction(cycle)}
        for surface in ("sphere", "plane"):
            for area in ("reference", "current"):
                changed = dataclasses.replace(cycle, surface=surface, friction_area=area)
                row[f"{surface}_{area}"] = cycle_displacement(changed)
        rows.append(row)
    return rows


def period_sweep(base: SurfaceCycle, periods) -> list[dict]:
    """``d`` against the period on the sphere under fixed weights: the two-band cycle (and
    its prediction) and one band alone (reciprocal)."""
    rows = []
    for period in periods:
        cycle = dataclasses.replace(base, period=period)
        rows.append(
            {
                "sweep": "period",
                "x": period,
                "two_bands": cycle_displacement(cycle),
                "prediction": curvature_prediction(cycle),
                "reciprocal": cycle_displacement(dataclasses.replace(cycle, reciprocal=True)),
            }
        )
    return rows


def mechanism_sweep(base: SurfaceCycle, poisson_ratios) -> list[dict]:
    """Curvature and area change, alone and together: ``d`` on the plane and the sphere,
    fixed and current weights, isotropic and isochoric contraction, against the Poisson
    ratio; the curvature prediction of each."""
    rows = []
    for contraction in ("isotropic", "isochoric"):
        for nu in poisson_ratios:
            cycle = dataclasses.replace(base, contraction=contraction, poisson_ratio=nu)
            row = {"sweep": "mechanisms", "x": nu, "contraction": contraction}
            row["prediction"] = curvature_prediction(cycle)
            current = dataclasses.replace(cycle, friction_area="current")
            row["prediction_current"] = curvature_prediction(current)
            for surface in ("plane", "sphere"):
                for area in ("reference", "current"):
                    changed = dataclasses.replace(cycle, surface=surface, friction_area=area)
                    row[f"{surface}_{area}"] = cycle_displacement(changed)
            rows.append(row)
    return rows


def dt_sweep(base: SurfaceCycle, dts) -> list[dict]:
    """``d / (K M)`` on a large sphere against the solver step: the discrete sheet against
    the continuum prediction (backward Euler: first order)."""
    rows = []
    for dt in dts:
        cycle = dataclasses.replace(base, dt=dt)
        d, predicted = cycle_displacement(cycle), curvature_prediction(cycle)
        rows.append({"sweep": "dt", "x": dt, "sphere_reference": d, "prediction": predicted})
    return rows


def gradient_sweep(base: SurfaceCycle, slopes) -> list[dict]:
    """Flat ground, a friction gradient ``m = 1 + slope x`` (the substrate's frame): ``d``
    of the linear and the finite sheet (fixed weights), and of the mirror image (the field
    ``1 - slope x`` under the bands swapped)."""
    rows = []
    for slope in slopes:
        row = {"sweep": "gradient", "x": slope}
        for kinematics in ("linear", "finite"):
            cycle = dataclasses.replace(
                base, surface="plane", kinematics=kinematics, gradient=slope
            )
            mirror = dataclasses.replace(cycle, gradient=-slope, mirrored=True)
            row[kinematics] = cycle_displacement(cycle)
            row[f"{kinematics}_mirrored"] = cycle_displacement(mirror)
        rows.append(row)
    return rows


def mesh_sweep(base: SurfaceCycle, cells, radius: float) -> list[dict]:
    """The cylinder against the plane under current-area friction, refining the mesh: what
    differs is the chordal mesh's departure from a developable surface, ``O((h / R)^2)``."""
    rows = []
    for n in cells:
        cycle = dataclasses.replace(base, cells=n, friction_area="current", radius=radius)
        row = {"sweep": "mesh", "x": n, "plane_current": cycle_displacement(
            dataclasses.replace(cycle, surface="plane"))}  # fmt: skip
        for name, angle in (("along", 0.0), ("around", math.pi / 2)):
            cylinder = dataclasses.replace(cycle, surface="cylinder", axis_angle=angle)
            row[f"cylinder_{name}_current"] = cycle_displacement(cylinder)
        rows.append(row)
    return rows


def run(settings: CurvatureSettings) -> list[dict]:
    """Every sweep of ``settings``."""
    base = SurfaceCycle(cells=settings.cells, radius=settings.radius)
    slow = dataclasses.replace(base, period=settings.mechanism_period)
    return [
        *radius_sweep(base, settings.radii),
        *amplitude_sweep(base, settings.amplitudes),
        *period_sweep(base, settings.periods),
        *mechanism_sweep(slow, settings.poisson_ratios),
        *dt_sweep(dataclasses.replace(base, radius=settings.dt_radius), settings.dts),
        *gradient_sweep(base, settings.slopes),
        *mesh_sweep(base, settings.mesh_cells, settings.mesh_radius),
    ]


def _g(value: float) -> str:
    return f"{value:.3e}"


def _ratio(value: float, reference: float) -> str:
    return f"{value / reference:.4f}" if reference else ""


def _table(out: list[str], title: str, header: list[str], lines: list[str]) -> None:
    out.extend(["", title, "", "| " + " | ".join(header) + " |", "|" + "---:|" * len(header)])
    out.extend(lines)


def _fit_line(label: str, x, y) -> str:
    power, prefactor = fit_power(x, y)
    return f"{label}: |d| = {prefactor:.4g} x^{power:.3f} (fit over x = {min(x):g}..{max(x):g})"


def tables(rows: list[dict]) -> str:
    """The page's markdown tables of ``rows``."""
    out: list[str] = []
    radius = select(rows, "radius")
    _table(
        out,
        "Against the curvature (e = 0.1, T = 2; fixed weights unless said; K M the prediction):",
        ["R", "sphere", "sphere, mirrored", "K M", "sphere / K M",
         "sphere, current - plane, current", "cylinder, along", "cylinder, around",
         "cylinder, current - plane, current"],
        [
            f"| {1 / r['x']:g} | {_g(r['sphere_reference'])} | {_g(r['sphere_mirrored'])} | "
            f"{_g(r['prediction'])} | {_ratio(r['sphere_reference'], r['prediction'])} | "
            f"{_g(r['sphere_current'] - r['plane_current'])} | {_g(r['cylinder_reference'])} | "
            f"{_g(r['cylinder_around_reference'])} | "
            f"{_g(r['cylinder_current'] - r['plane_current'])} |"
            for r in radius
        ],
    )  # fmt: skip
    if radius:
        first = radius[0]
        out += ["", f"plane, fixed weights: d = {_g(first['plane_reference'])}; plane, current "
                f"area: d = {_g(first['plane_current'])}"]  # fmt: skip
        far = [r for r in radius if r["x"] <= 0.5]
        if len(far) > 1:
            x = [r["x"] for r in far]
            out.append(
                _fit_line("sphere against 1/R, R >= 2", x, [r["sphere_reference"] for r in far])
            )
            diff = [r["sphere_current"] - r["plane_current"] for r in far]
            out.append(_fit_line("sphere current - plane current against 1/R, R >= 2", x, diff))
    amplitude = select(rows, "amplitude")
    _table(
        out,
        "Against the amplitude e (R = 2, T = 2):",
        ["e", "sphere", "K M", "sphere / K M", "plane, current", "sphere, current"],
        [
            f"| {r['x']:g} | {_g(r['sphere_reference'])} | {_g(r['prediction'])} | "
            f"{_ratio(r['sphere_reference'], r['prediction'])} | {_g(r['plane_current'])} | "
            f"{_g(r['sphere_current'])} |"
            for r in amplitude
        ],
    )
    out.append("")
    for small, label in ((math.inf, "all e"), (0.05, "e <= 0.05")):
        fitted = [r for r in amplitude if r["x"] <= small]
        if len(fitted) > 1:
            e = [r["x"] for r in fitted]
            for key, name in (("sphere_reference", "sphere"), ("prediction", "K M")):
                out.append(_fit_line(f"{name} against e, {label}", e, [r[key] for r in fitted]))
    period = select(rows, "period")
    _table(
        out,
        "Against the period T (R = 2, e = 0.1, fixed weights):",
        ["T", "two bands", "K M", "two bands / K M", "one band (reciprocal)"],
        [
            f"| {r['x']:g} | {_g(r['two_bands'])} | {_g(r['prediction'])} | "
            f"{_ratio(r['two_bands'], r['prediction'])} | {_g(r['reciprocal'])} |"
            for r in period
        ],
    )
    slow = [r for r in period if r["x"] >= 4.0]
    if len(slow) > 1:
        t = [r["x"] for r in slow]
        out += ["", _fit_line("one band against T, T >= 4", t, [r["reciprocal"] for r in slow])]
    _table(
        out,
        "Curvature and area change, alone and together (R = 2, e = 0.1, T = 8):",
        ["contraction", "nu", "plane, fixed", "sphere, fixed", "K M, fixed", "plane, current",
         "sphere, current", "sphere - plane, current", "K M, current"],
        [
            f"| {r['contraction']} | {r['x']:g} | {_g(r['plane_reference'])} | "
            f"{_g(r['sphere_reference'])} | {_g(r['prediction'])} | {_g(r['plane_current'])} | "
            f"{_g(r['sphere_current'])} | {_g(r['sphere_current'] - r['plane_current'])} | "
            f"{_g(r['prediction_current'])} |"
            for r in select(rows, "mechanisms")
        ],
    )  # fmt: skip
    steps = select(rows, "dt")
    ratios = [r["sphere_reference"] / r["prediction"] for r in steps]
    orders = observed_orders(ratios)
    _table(
        out,
        "The discrete sheet against the continuum, refining dt (R = 16, e = 0.1, T = 2):",
        ["dt", "sphere", "K M", "sphere / K M", "observed order"],
        [
            f"| {r['x']:g} | {_g(r['sphere_reference'])} | {_g(r['prediction'])} | "
            f"{ratio:.5f} | {'' if math.isnan(order) else f'{order:.2f}'} |"
            for r, ratio, order in zip(steps, ratios, orders, strict=True)
        ],
    )
    _table(
        out,
        "Flat ground, a friction gradient m = 1 + slope x (fixed weights, e = 0.1, T = 2):",
        ["slope", "linear", "linear, mirrored", "finite", "finite, mirrored"],
        [
            f"| {r['x']:g} | {_g(r['linear'])} | {_g(r['linear_mirrored'])} | "
            f"{_g(r['finite'])} | {_g(r['finite_mirrored'])} |"
            for r in select(rows, "gradient")
        ],
    )
    mesh = select(rows, "mesh")
    _table(
        out,
        "The cylinder against the plane, current-area friction, refining the mesh (R = 1):",
        ["cells", "plane", "cylinder along - plane", "cylinder around - plane"],
        [
            f"| {r['x']:g} | {_g(r['plane_current'])} | "
            f"{_g(r['cylinder_along_current'] - r['plane_current'])} | "
            f"{_g(r['cylinder_around_current'] - r['plane_current'])} |"
            for r in mesh
        ],
    )
    return "\n".join(out)


def _floor(values, floor: float = 1e-17) -> list[float]:
    """``|values|`` raised to ``floor``: round-off zeros on a log axis."""
    return [max(abs(v), floor) for v in values]


def plot(rows: list[dict], path: Path) -> None:
    """Six panels: d against 1/R, e and T; the mechanisms; dt; the friction gradient."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(2, 3, figsize=(14, 8))
    radius = [
        {
            **r,
            **{f"{s}_gap": r[f"{s}_current"] - r["plane_current"] for s in ("sphere", "cylinder")},
        }
        for r in select(rows, "radius")
    ]
    panels = (
        (ax[0, 0], radius, "1 / R", "e = 0.1, T = 2", (
            ("sphere_reference", "o-", "sphere, fixed weights"),
            ("prediction", "k:", "curvature prediction K M"),
            ("cylinder_reference", "s-", "cylinder (along), fixed weights"),
            ("cylinder_around_reference", "^-", "cylinder (around), fixed weights"),
            ("sphere_gap", "o--", "sphere, current - plane, current"),
            ("cylinder_gap", "s--", "cylinder, current - plane, current"),
        )),
        (ax[0, 1], select(rows, "amplitude"), "amplitude e", "R = 2, T = 2", (
            ("sphere_reference", "o-", "sphere, fixed"),
            ("prediction", "k:", "K M"),
            ("plane_current", "s-", "plane, current area"),
            ("sphere_current", "^-", "sphere, current area"),
            ("plane_reference", "x-", "plane, fixed"),
        )),
        (ax[0, 2], select(rows, "period"), "period T", "sphere R = 2, fixed", (
            ("two_bands", "o-", "two bands"),
            ("prediction", "k:", "K M"),
            ("reciprocal", "s-", "one band (reciprocal)"),
        )),
    )  # fmt: skip
    for axes, sweep, xlabel, title, series in panels:
        x = [r["x"] for r in sweep]
        for key, style, label in series:
            axes.loglog(x, _floor(r[key] for r in sweep), style, label=label)
        axes.set(xlabel=xlabel, ylabel="|d| per cycle / L", title=title)
    mechanisms = select(rows, "mechanisms")
    labels = [f"{r['contraction'][:5]}\nnu={r['x']:g}" for r in mechanisms]
    width = 0.16
    bars = {
        "plane, current": [r["plane_current"] for r in mechanisms],
        "sphere, fixed": [r["sphere_reference"] for r in mechanisms],
        "K M, fixed": [r["prediction"] for r in mechanisms],
        "sphere - plane, current": [r["sphere_current"] - r["plane_current"] for r in mechanisms],
        "K M, current": [r["prediction_current"] for r in mechanisms],
    }
    for j, (label, values) in enumerate(bars.items()):
        x = np.arange(len(mechanisms)) + (j - 2) * width
        ax[1, 0].bar(x, _floor(values), width, label=label, log=True)
    ax[1, 0].set_xticks(np.arange(len(mechanisms)), labels, fontsize=7)
    ax[1, 0].set(ylabel="|d| per cycle / L (signs: the table)", title="mechanisms, R = 2, T = 8")
    steps = select(rows, "dt")
    ax[1, 1].semilogx(
        [r["x"] for r in steps],
        [r["sphere_reference"] / r["prediction"] for r in steps],
        "o-",
        label="sphere, fixed weights",
    )
    ax[1, 1].axhline(1.0, color="k", ls=":")
    ax[1, 1].set(xlabel="dt", ylabel="d / (K M)", title="R = 16: the discrete sheet -> K M")
    gradient = select(rows, "gradient")
    slope = [r["x"] for r in gradient]
    for key, style in (("linear", "o-"), ("finite", "s-")):
        ax[1, 2].plot(slope, [r[key] for r in gradient], style, label=key)
        mirrored = [-r[f"{key}_mirrored"] for r in gradient]
        ax[1, 2].plot(slope, mirrored, "k+", ms=10, label=f"{key}, minus the mirror image")
    ax[1, 2].set(xlabel="slope of m = 1 + slope x", ylabel="d per cycle / L",
                 title="flat ground, friction gradient")  # fmt: skip
    for a in ax.flat:
        a.legend(fontsize=7)
        a.grid(alpha=0.3)
        a.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> list[dict]:
    parser = CommandParser(prog="crawl paper curvature", description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, help="directory for curvature.csv, tables.md")
    parser.add_argument("--figure", help="the PNG (default: OUT/curvature.png)")
    parser.add_argument("--quick", action="store_true", help="coarse smoke run (seconds)")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    figure = Path(args.figure) if args.figure else out / "curvature.png"
    figure.parent.mkdir(parents=True, exist_ok=True)
    rows = run(QUICK if args.quick else CurvatureSettings())
    write_csv(out / "curvature.csv", rows)
    text = tables(rows)
    (out / "tables.md").write_text(text.lstrip() + "\n")
    plot(rows, figure)
    print(text)
    print(f"\nwrote {out / 'curvature.csv'}, {out / 'tables.md'} and {figure}")
    return rows


if __name__ == "__main__":
    main()
