"""The worm on real ground: the facts of ``docs/physics/substrates.md`` as tables and figures.

    crawl paper substrates --out docs/results/substrates --figures docs/figures

Physics only (``crawl_env.physics`` directly, no env): the paper's worm (``n = 20``) from
its substrate's stress-free reset, the paper's wave ``M_i = sin(2 pi t - 2 pi s_i)``
unless said otherwise. Writes ``gradient.csv``, ``gradient_drift.csv``, ``washboard.csv``,
``washboard_amplitude.csv``, ``reciprocal.csv``, ``held_bend.csv``, ``ratchet_wave.csv``,
``accuracy.csv``, ``convergence.csv``, ``round.csv``, ``twist.csv`` and ``summary.json``
(the fits) to ``--out``, and ``substrates_*.png`` to ``--figures`` (~2 min on one core).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from crawl_agents.errors import CommandParser
from crawl_agents.paper.cycles import fit_power
from crawl_agents.runfiles import write_csv, wrote
from crawl_env.physics.substrate import (
    FRICTION_FIELDS,
    SURFACES,
    Cylinder,
    Gradient,
    Plane,
    Ratchet,
    Sphere,
    Substrate,
    Washboard,
    as_substrate,
)
from crawl_env.physics.worm.ground import converged_trajectory
from crawl_env.physics.worm.placement import resting_positions
from crawl_env.physics.worm.step import FAILED, WormParams, step
from crawl_env.physics.worm.wave import held_wave

ISOTROPIC = WormParams(mu_t=1.0, mu_n=1.0)
# the same worm, Newton to 1e-10 (1e-4 by default) and four times the substeps
REFINED = WormParams(mu_t=1.0, mu_n=1.0, newton_tol=1e-10, n_substeps=16)
PAPER = WormParams()
MIRROR = np.array([-1.0, 1.0])
SLOPES = (0.02, 0.05, 0.1, 0.2, 0.5, 1.0)
AMPLITUDES = (0.0025, 0.005, 0.01, 0.02, 0.04)
OMEGAS = tuple(math.pi * w for w in (0.125, 0.25, 0.5, 1.0, 2.0, 4.0))
RADII = (2.0, 4.0, 8.0, 16.0, 32.0, 64.0)


def run(params, substrate, moments, x0=None) -> np.ndarray:
    """Positions ``(T + 1, n_nodes, 2)`` under ``moments: (T, n_segments - 1)``."""
    x = (resting_positions(params, substrate) if x0 is None else x0)[None]
    track = [x[0]]
    for m in moments:
        x, stats = step(params, x, m[None], substrate=substrate)
        if stats[0, FAILED]:
            raise RuntimeError(f"the solver failed on {substrate}")
        track.append(x[0])
    return np.asarray(track)


def paper_wave(params, seconds: float) -> np.ndarray:
    steps = int(round(seconds / params.dt))
    return np.array([held_wave(params, k, 1.0, 2 * math.pi, 2 * math.pi) for k in range(steps)])


def centroid(track: np.ndarray) -> np.ndarray:
    """``(T + 1, 2)`` mean chart coordinates, in body lengths."""
    return track.mean(axis=1)


# -- a friction gradient ---------------------------------------------------------------


def gradient_rows(seconds: float = 6.0) -> list[dict]:
    """Isotropic friction ``m = 1 + g x``: the displacement of the wave in ``seconds``, its
    mirror image, the reversed gradient alone, the last cycle's drift, and the shift that
    the invariant ``sum_i (x_i + g x_i^2 / 2)`` predicts from the final shape alone."""
    rows = []
    for g in SLOPES:
        field = Substrate(friction=Gradient(slope=g))
        track = run(ISOTROPIC, field, paper_wave(ISOTROPIC, seconds))
        image = run(ISOTROPIC, field.mirrored(), -paper_wave(ISOTROPIC, seconds),
                    resting_positions(ISOTROPIC, field) * MIRROR)  # fmt: skip
        reversed_ = run(ISOTROPIC, Substrate(friction=Gradient(slope=-g)),
                        paper_wave(ISOTROPIC, seconds))  # fmt: skip
        x, per = centroid(track)[:, 0], int(round(1.0 / ISOTROPIC.dt))
        rows.append(
            {
                "slope": g,
                "displacement": x[-1] - x[0],
                "mirrored": centroid(image)[-1, 0] - centroid(image)[0, 0],
                "reversed_gradient": centroid(reversed_)[-1, 0] - centroid(reversed_)[0, 0],
                "last_cycle_drift": x[-1] - x[-1 - per],
                "invariant_shift": invariant_shift(track, g),
                "y_displacement": centroid(track)[-1, 1] - centroid(track)[0, 1],
            }
        )
    return rows


def invariant_shift(track: np.ndarray, g: float) -> float:
    """The centroid's shift that keeps ``sum_i (x_i + g x_i^2 / 2)`` at its start for the
    final shape: ``N c + g/2 (sum xi^2 + 2 c sum xi + N c^2) = C`` with ``x_i = c + xi_i``."""
    start, end = track[0, :, 0], track[-1, :, 0]
    n, xi = end.size, end - end.mean()
    constant = (start + 0.5 * g * start**2).sum()
    a, b, c = 0.5 * g * n, n, 0.5 * g * (xi**2).sum() - constant
    root = (-b + math.sqrt(b * b - 4 * a * c)) / (2 * a)
    return root - start.mean()


def held_bend_rows(amplitude: float = 0.3, seconds: float = 20.0) -> list[dict]:
    """The front half held bent (``M_i = A`` for ``s_i < L/2``, constant), isotropic friction:
    the centroid's displacement every second on the washboard, the ratchet and flat ground
    (both signs of ``A`` give the same, by the ``y -> -y`` symmetry of the ridges)."""
    params = ISOTROPIC
    front = (params.arc_length[1:-1] < 0.5 * params.length).astype(float)
    steps, per = int(round(seconds / params.dt)), int(round(1.0 / params.dt))
    held = np.tile(amplitude * front, (steps, 1))
    tracks = {name: centroid(run(params, Substrate(surface=surface), held))[:, 0]
              for name, surface in (("washboard", Washboard()), ("ratchet", Ratchet()),
                                    ("flat", Plane()))}  # fmt: skip
    return [{"t": k * params.dt, **{name: x[k] - x[0] for name, x in tracks.items()}}
            for k in range(0, steps + 1, per)]  # fmt: skip


FINER_SUBSTEPS = (8, 16, 32, 64)  # the last is the reference
REFERENCE = f"substeps_{FINER_SUBSTEPS[-1]}"


def solvers() -> dict:
    """The default solver (``default``: 4 substeps, Newton to 1e-4) and the paper's worm
    with 8 to 64 substeps and Newton to 1e-10 (``substeps_N``)."""
    finer = {f"substeps_{n}": WormParams(n_substeps=n, newton_tol=1e-10) for n in FINER_SUBSTEPS}
    return {"default": PAPER, **finer}


def ratchet_wave_rows(seconds: float = 10.0) -> list[dict]:
    """The paper's wave on the ratchet (paper friction), the centroid's ``x`` every 0.5 s,
    by solver (``solvers``)."""
    ratchet = Substrate(surface=Ratchet())
    moments = paper_wave(PAPER, seconds)
    tracks = {name: centroid(run(params, ratchet, moments))[:, 0]
              for name, params in solvers().items()}  # fmt: skip
    per = int(round(0.5 / PAPER.dt))
    return [{"t": k * PAPER.dt, **{name: x[k] - x[0] for name, x in tracks.items()}}
            for k in range(0, len(moments) + 1, per)]  # fmt: skip


def gradient_drift_rows(g: float = 0.5, seconds: float = 4.0) -> list[dict]:
    """The fourth cycle's drift against the substeps (Newton to 1e-12), split into the part
    the invariant predicts from the change of shape and heading (``shape``) and the part by
    which the step breaks the invariant (``violation``: its change over ``N (1 + g c)``)."""
    rows = []
    for n in (4, 8, 16, 32):
        params = WormParams(mu_t=1.0, mu_n=1.0, n_substeps=n, newton_tol=1e-12)
        track = run(params, Substrate(friction=Gradient(slope=g)), paper_wave(params, seconds))
        per, x = int(round(1.0 / params.dt)), track[:, :, 0]
        invariant = (x + 0.5 * g * x**2).sum(axis=1)
        axis = track[:, 0] - track[:, -1]
        heading = np.arctan2(axis[:, 1], axis[:, 0])
        scale = x.shape[1] * (1.0 + g * x[-1].mean())
        rows.append(
            {
                "n_substeps": n,
                "drift": x[-1].mean() - x[-1 - per].mean(),
                "shape": invariant_shift(track, g) - invariant_shift(track[:-per], g),
                "violation": (invariant[-1] - invariant[-1 - per]) / scale,
                "heading_change": heading[-1] - heading[-1 - per],
            }
        )
    return rows


# -- washboard ---------------------------------------------------------------------------


def washboard_rows(seconds: float = 6.0) -> list[dict]:
    """Isotropic friction on the default washboard (ridges along ``y``): the centroid under
    the wave and under random moments, every step."""
    washboard = Substrate(surface=Washboard())
    steps = int(round(seconds / ISOTROPIC.dt))
    moments = np.random.default_rng(0).uniform(-1, 1, (steps, ISOTROPIC.n_segments - 1))
    wave = centroid(run(ISOTROPIC, washboard, paper_wave(ISOTROPIC, seconds)))
    rand = centroid(run(ISOTROPIC, washboard, moments))
    wave, rand = wave - wave[0], rand - rand[0]
    return [
        {"t": k * ISOTROPIC.dt, "wave_x": wave[k, 0], "wave_y": wave[k, 1],
         "random_x": rand[k, 0], "random_y": rand[k, 1]}
        for k in range(steps + 1)
    ]  # fmt: skip


def washboard_amplitude_rows(seconds: float = 6.0) -> list[dict]:
    rows = []
    for a in AMPLITUDES:
        x = centroid(run(ISOTROPIC, Substrate(surface=Washboard(amplitude=a)),
                         paper_wave(ISOTROPIC, seconds)))  # fmt: skip
        rows.append({"amplitude": a, "displacement": x[-1, 0] - x[0, 0]})
    return rows


# -- a reciprocal cycle ------------------------------------------------------------------


def reciprocal_rows(amplitude: float = 0.3, cycles: int = 3) -> list[dict]:
    """The front half bent back and forth, ``M_i = A sin(omega t)`` for ``s_i < L/2``, under
    isotropic friction: the displacement over the last of ``cycles`` cycles on the ratchet,
    the mirrored ratchet, the ratchet with the worm mirrored, the washboard and flat
    ground, and on the ratchet again with the solver refined (``REFINED``: is the
    displacement the ODE's, not the step's?)."""
    front = (ISOTROPIC.arc_length[1:-1] < 0.5 * ISOTROPIC.length).astype(float)
    ratchet = Substrate(surface=Ratchet())
    x0 = resting_positions(ISOTROPIC, ratchet)
    mirrored_x0 = resting_positions(ISOTROPIC, ratchet.mirrored()) * MIRROR
    cases = {
        "ratchet": (ratchet, 1.0, None, ISOTROPIC),
        "mirrored_ratchet": (ratchet.mirrored(), 1.0, x0, ISOTROPIC),
        "mirrored_worm": (ratchet, -1.0, mirrored_x0, ISOTROPIC),
        "washboard": (Substrate(surface=Washboard()), 1.0, None, ISOTROPIC),
        "flat": (Substrate(), 1.0, None, ISOTROPIC),
        "ratchet_refined": (ratchet, 1.0, None, REFINED),
    }
    rows = []
    for omega in OMEGAS:
        per = int(round(2 * math.pi / omega / ISOTROPIC.dt))
        t = (np.arange(cycles * per) + 0.5) * ISOTROPIC.dt
        moments = amplitude * np.sin(omega * t)[:, None] * front
        row = {"omega": omega}
        for name, (substrate, sign, start, params) in cases.items():
            x = centroid(run(params, substrate, sign * moments, start))[:, 0]
            row[name] = x[-1] - x[-1 - per]
        rows.append(row)
    return rows


def preset_names() -> list[str]:
    """Flat ground and every preset with its defaults that is not flat, uniform ground
    (the ``Grid`` preset is a uniform 2 x 2 array): the friction fields, then the surfaces."""
    fields = [name for name in FRICTION_FIELDS if name not in ("uniform", "grid")]
    return ["flat", *fields, *(name for name in SURFACES if name != "flat")]


def accuracy_rows(seconds: float = 5.0) -> list[dict]:
    """The default step on every preset (``preset_names``), paper friction, the paper's
    wave for ``seconds``: the centroid's displacement with the finest solver (64 substeps,
    ``displacement_x, displacement_y``), and the distance of each solver's final centroid
    from that one's (``default``, ``substeps_8`` .. ``substeps_32``; ``default_max`` the
    default's largest along the way), all in L."""
    moments = paper_wave(PAPER, seconds)
    rows = []
    for name in preset_names():
        substrate = as_substrate(name)
        tracks = {key: centroid(run(params, substrate, moments))
                  for key, params in solvers().items()}  # fmt: skip
        reference = tracks.pop(REFERENCE)
        gap = {key: np.linalg.norm(track - reference, axis=1) for key, track in tracks.items()}
        shift = reference[-1] - reference[0]
        rows.append({"substrate": name, "displacement_x": shift[0], "displacement_y": shift[1],
                     **{key: float(g[-1]) for key, g in gap.items()},
                     "default_max": float(gap["default"].max())})  # fmt: skip
    return rows


# -- convergence to solve_ivp, round surfaces --------------------------------------------


def convergence_rows(seconds: float = 1.0) -> list[dict]:
    """Paper friction, 10 segments: the error of the final positions against a converged
    Radau solution of the same ODE, for each number of graded substeps."""
    small = WormParams(n_segments=10)
    rows = []
    for name, substrate in (("washboard", Substrate(surface=Washboard(0.03, 0.3))),
                            ("gradient", Substrate(friction=Gradient(slope=0.8)))):  # fmt: skip
        x0 = resting_positions(small, substrate)
        reference = converged_trajectory(small, paper_wave(small, seconds), x0, substrate)[-1]
        for n in (2, 4, 8, 16):
            params = WormParams(n_segments=10, n_substeps=n, newton_tol=1e-12)
            error = np.abs(run(params, substrate, paper_wave(params, seconds), x0)[-1] - reference)
            rows.append({"substrate": name, "n_substeps": n, "error": float(error.max())})
    return rows


def round_rows(seconds: float = 2.0) -> list[dict]:
    """Paper friction: the largest difference of the final positions from the flat worm's."""
    flat = run(PAPER, Substrate(), paper_wave(PAPER, seconds))[-1]
    shapes = {"cylinder_along": lambda R: Cylinder(R), "cylinder_across":
              lambda R: Cylinder(R, math.pi / 2), "sphere": lambda R: Sphere(R)}  # fmt: skip
    rows = []
    for radius in RADII:
        row = {"radius": radius}
        for name, shape in shapes.items():
            track = run(PAPER, Substrate(surface=shape(radius)), paper_wave(PAPER, seconds))
            row[name] = float(np.abs(track[-1] - flat).max())
        rows.append(row)
    return rows


def twist_rows(seconds: float = 2.0, heading: float = 0.6) -> list[dict]:
    """Isotropic friction on a cylinder (axis along ``x``), the worm at ``heading``: the
    turn of its mean angle about the axis under the wave, and the axial drift."""
    rows = []
    for radius in (0.5, 1.0, 2.0, 4.0, 8.0):
        substrate = Substrate(surface=Cylinder(radius))
        track = run(ISOTROPIC, substrate, paper_wave(ISOTROPIC, seconds),
                    resting_positions(ISOTROPIC, substrate, heading))  # fmt: skip
        c = centroid(track)
        rows.append({"radius": radius, "turn": (c[-1, 1] - c[0, 1]) / radius,
                     "axial_drift": float(np.abs(c[:, 0] - c[0, 0]).max())})  # fmt: skip
    return rows


# -- summary and figures -----------------------------------------------------------------


def column(rows: list[dict], key: str) -> np.ndarray:
    return np.array([r[key] for r in rows])


def orders(errors: np.ndarray) -> list[float]:
    """``log2`` of successive error ratios (each row halves the step or doubles ``R``)."""
    return [float(v) for v in np.log2(np.abs(errors[:-1] / errors[1:]))]


def accuracy_fits(rows: list[dict]) -> dict:
    """The default step's final error relative to the displacement, its largest on every
    preset but the ratchet and the ratchet's, and the order from 8 to 16 substeps."""
    relative = {r["substrate"]: r["default"] / math.hypot(r["displacement_x"], r["displacement_y"])
                for r in rows}  # fmt: skip
    return {
        "accuracy_default_relative_max": max(v for k, v in relative.items() if k != "ratchet"),
        "accuracy_ratchet_default_relative": relative["ratchet"],
        "accuracy_orders": {
            r["substrate"]: math.log2(r["substeps_8"] / r["substeps_16"]) for r in rows
        },
    }


def summary(results: dict) -> dict:
    """The fits the page quotes."""
    grad, wash, twist = results["gradient"], results["washboard"], results["twist"]
    held, rec = results["held_bend"], results["reciprocal"]
    ratchet, accuracy = results["ratchet_wave"], results["accuracy"]
    slopes, disp = column(grad, "slope"), column(grad, "displacement")
    linear, quadratic = np.linalg.lstsq(np.stack([slopes, slopes**2], 1), disp, rcond=None)[0]
    by_substrate = {}
    for name in ("washboard", "gradient"):
        rows = [r for r in results["convergence"] if r["substrate"] == name]
        by_substrate[name] = orders(column(rows, "error"))
    amplitude = column(results["washboard_amplitude"], "displacement")
    rounds = {}
    for name in ("cylinder_along", "cylinder_across", "sphere"):
        rounds[name] = -fit_power(np.array(RADII), column(results["round"], name))[0]
    return {
        "gradient_fit": {"linear": float(linear), "quadratic": float(quadratic)},
        "gradient_mirror_sum_max": float(np.abs(disp + column(grad, "mirrored")).max()),
        "gradient_invariant_error_max": float(np.abs(disp - column(grad, "invariant_shift")).max()),
        "gradient_violation_orders": orders(column(results["gradient_drift"], "violation")),
        "gradient_converged_drift": results["gradient_drift"][-1]["drift"],
        "gradient_converged_shape": results["gradient_drift"][-1]["shape"],
        "gradient_heading_change": results["gradient_drift"][-1]["heading_change"],
        "washboard_y_max": float(
            np.abs(np.r_[column(wash, "wave_y"), column(wash, "random_y")]).max()
        ),
        "washboard_amplitude_exponent": fit_power(np.array(AMPLITUDES), amplitude)[0],
        "convergence_orders": by_substrate,
        "round_exponents": rounds,
        "gradient_y_exponent": fit_power(slopes, column(grad, "y_displacement"))[0],
        "reciprocal_refined_relative_max": float(
            np.abs(1.0 - column(rec, "ratchet") / column(rec, "ratchet_refined")).max()
        ),
        "ratchet_wave_default_error_max": float(
            np.abs(column(ratchet, "default") - column(ratchet, REFERENCE)).max()
        ),
        "ratchet_wave_default_error_end": abs(ratchet[-1]["default"] - ratchet[-1][REFERENCE]),
        "ratchet_wave_substeps_32_error_max": float(
            np.abs(column(ratchet, "substeps_32") - column(ratchet, REFERENCE)).max()
        ),
        **accuracy_fits(accuracy),
        "held_bend_washboard_speed": (held[-1]["washboard"] - held[-11]["washboard"]) / 10.0,
        "held_bend_ratchet_last_10s": held[-1]["ratchet"] - held[-11]["ratchet"],
        "held_bend_flat_max": float(np.abs(column(held, "flat")).max()),
        "twist_exponent": -fit_power(column(twist, "radius"), column(twist, "turn"))[0],
        "twist_axial_drift_max": float(column(twist, "axial_drift").max()),
    }


def plots(results: dict, fits: dict, folder: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import NullFormatter

    paths = []

    def save(fig, name):
        for ax in fig.axes:  # log axes: decades only, the minor labels overlap
            ax.xaxis.set_minor_formatter(NullFormatter())
            ax.yaxis.set_minor_formatter(NullFormatter())
        fig.savefig(folder / name, dpi=120)
        plt.close(fig)
        paths.append(folder / name)

    grad, drift = results["gradient"], results["gradient_drift"]
    fig, (a, b) = plt.subplots(1, 2, figsize=(9.5, 3.6), constrained_layout=True)
    g = np.array([r["slope"] for r in grad])
    a.plot(g, [r["displacement"] for r in grad], "o-", label="gradient $m = 1 + g x$")
    a.plot(g, [-r["mirrored"] for r in grad], "x", label="mirror image, negated")
    a.plot(
        g,
        [-r["reversed_gradient"] for r in grad],
        "s--",
        mfc="none",
        label="gradient reversed, negated",
    )
    a.plot(
        g, [r["invariant_shift"] for r in grad], "+", ms=10, label=r"from $\sum_i F(x_i)$ = const"
    )
    fit = fits["gradient_fit"]
    a.plot(g, fit["linear"] * g + fit["quadratic"] * g**2, "k:", lw=1, label="fit $a g + b g^2$")
    a.set(
        xlabel="slope $g$ (1/L)", ylabel="displacement in 6 s (L)", title="isotropic friction, wave"
    )
    a.legend(fontsize=7)
    n = [r["n_substeps"] for r in drift]
    for key, style in (("drift", "o-"), ("shape", "s--"), ("violation", "^:")):
        b.loglog(n, [abs(r[key]) for r in drift], style, mfc="none", label=key)
    b.set(xlabel="graded substeps per control step", ylabel="per cycle (L)",
          title="$g = 0.5$: drift = shape (turning) + the step's violation")  # fmt: skip
    b.legend(fontsize=7)
    save(fig, "substrates_gradient.png")

    wash, amp = results["washboard"], results["washboard_amplitude"]
    fig, (a, b) = plt.subplots(1, 2, figsize=(9.5, 3.6), constrained_layout=True)
    t = [r["t"] for r in wash]
    for key, style in (("wave_x", "-"), ("random_x", "--"), ("wave_y", "-"), ("random_y", "--")):
        a.plot(t, [r[key] for r in wash], style, label=key.replace("_", " "))
    a.set(xlabel="t", ylabel="centroid displacement (L)", title="washboard, isotropic friction")
    a.legend(fontsize=7)
    b.loglog(AMPLITUDES, [abs(r["displacement"]) for r in amp], "o-")
    b.set(xlabel="washboard amplitude (L), wavelength 0.25 L", ylabel="|x displacement| in 6 s (L)",
          title=f"slope {fits['washboard_amplitude_exponent']:.2f}")  # fmt: skip
    save(fig, "substrates_washboard.png")

    rec, held, rw = results["reciprocal"], results["held_bend"], results["ratchet_wave"]
    fig, (a, b, c) = plt.subplots(1, 3, figsize=(15, 3.8), constrained_layout=True)
    w = [r["omega"] for r in rec]
    for key, style in (("ratchet", "o-"), ("mirrored_ratchet", "x"), ("mirrored_worm", "s--"),
                       ("washboard", "^-"), ("ratchet_refined", "+")):  # fmt: skip
        a.plot(w, [r[key] for r in rec], style, mfc="none", label=key.replace("_", " "))
    a.set_xscale("log")
    a.set_yscale("symlog", linthresh=1e-5)
    a.set(xlabel=r"$\omega$ (rad/s)", ylabel="displacement per cycle (L)",
          title="front half bent back and forth, isotropic")  # fmt: skip
    a.legend(fontsize=7)
    for key in ("washboard", "ratchet", "flat"):
        b.plot([r["t"] for r in held], [r[key] for r in held], "o-", ms=3, label=key)
    b.set(xlabel="t", ylabel="centroid displacement (L)",
          title="front half held bent (constant moments)")  # fmt: skip
    b.legend(fontsize=7)
    for key in rw[0]:
        if key != "t":
            c.plot([r["t"] for r in rw], [r[key] for r in rw], "-" if key == "default" else "--",
                   label=key.replace("_", " "))  # fmt: skip
    c.set(xlabel="t", ylabel="centroid displacement (L)",
          title="the paper's wave on the ratchet, by substeps")  # fmt: skip
    c.legend(fontsize=7)
    save(fig, "substrates_reciprocal.png")

    conv, rnd, tw = results["convergence"], results["round"], results["twist"]
    fig, (a, b, c) = plt.subplots(1, 3, figsize=(12, 3.6), constrained_layout=True)
    for name in ("washboard", "gradient"):
        rows = [r for r in conv if r["substrate"] == name]
        a.loglog([r["n_substeps"] for r in rows], [r["error"] for r in rows], "o-", label=name)
    a.set(xlabel="graded substeps", ylabel="error vs solve_ivp (L)", title="second order")
    a.legend(fontsize=7)
    for name in ("cylinder_along", "cylinder_across", "sphere"):
        b.loglog(RADII, [r[name] for r in rnd], "o-", label=name.replace("_", " "))
    b.set(xlabel="radius R (L)", ylabel="difference from flat (L)", title=r"$R \to \infty$")
    b.legend(fontsize=7)
    c.loglog([r["radius"] for r in tw], [abs(r["turn"]) for r in tw], "o-")
    c.set(xlabel="cylinder radius R (L)", ylabel="|turn about the axis| in 2 s (rad)",
          title="the moments' twist, isotropic")  # fmt: skip
    save(fig, "substrates_round.png")

    fig, a = plt.subplots(figsize=(6.4, 4.2), constrained_layout=True)
    counts = [4, *FINER_SUBSTEPS[:-1]]
    for r in results["accuracy"]:
        scale = math.hypot(r["displacement_x"], r["displacement_y"])
        errors = [r["default"], *(r[f"substeps_{n}"] for n in FINER_SUBSTEPS[:-1])]
        a.loglog(counts, np.array(errors) / scale, "o-" if r["substrate"] != "ratchet" else "s--",
                 ms=4, label=r["substrate"])  # fmt: skip
    guide = 1e-3 * (np.array(counts) / 4.0) ** -2.0
    a.loglog(counts, guide, "k:", lw=1, label="slope -2")
    a.set_xticks(counts, [str(n) for n in counts])
    a.set(xlabel="graded substeps (4: the default solver, Newton to 1e-4)",
          ylabel="final centroid error / displacement",
          title="the paper's wave for 5 s, against 64 substeps")  # fmt: skip
    a.legend(fontsize=7, ncol=2)
    save(fig, "substrates_accuracy.png")
    return paths


EXPERIMENTS = {
    "gradient": gradient_rows,
    "gradient_drift": gradient_drift_rows,
    "washboard": washboard_rows,
    "washboard_amplitude": washboard_amplitude_rows,
    "reciprocal": reciprocal_rows,
    "held_bend": held_bend_rows,
    "ratchet_wave": ratchet_wave_rows,
    "accuracy": accuracy_rows,
    "convergence": convergence_rows,
    "round": round_rows,
    "twist": twist_rows,
}


def main(argv: list[str] | None = None) -> None:
    parser = CommandParser(prog="crawl paper substrates", description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("out/substrates"), help="tables")
    parser.add_argument("--figures", type=Path, default=None, help="figures (default: --out)")
    args = parser.parse_args(argv)
    figures = args.figures or args.out
    for folder in (args.out, figures):
        folder.mkdir(parents=True, exist_ok=True)
    results, paths = {}, []
    for name, experiment in EXPERIMENTS.items():
        results[name] = experiment()
        write_csv(args.out / f"{name}.csv", results[name])
        paths.append(args.out / f"{name}.csv")
        print(f"{name}: done", flush=True)
    fits = summary(results)
    (args.out / "summary.json").write_text(json.dumps(fits, indent=2) + "\n")
    paths.append(args.out / "summary.json")
    paths += plots(results, fits, figures)
    print(json.dumps(fits, indent=2))
    wrote(paths)


if __name__ == "__main__":
    main()
