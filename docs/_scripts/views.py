"""What the pages show of the result files: Markdown tables and named numbers.

``conf.py`` calls ``write_tables(docs)``, which writes ``docs/_generated/<name>.md`` (one
Markdown fragment per function of ``TABLES``, included by the pages), and
``substitutions(docs)``, the MyST substitutions (``{{ name }}`` in a page): the provenance
line of every job (``prov_<job>``), the citation, and the few numbers the prose quotes.
Everything is read from ``docs/results/`` (written by ``results.py``) and the repository's
own files; a missing file fails the build, naming it, rather than leaving a stale number.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import yaml

RESULTS = "results"


def read_csv(path: Path) -> list[dict]:
    with open(path, newline="") as stream:
        return list(csv.DictReader(stream))


def read_json(path: Path):
    return json.loads(path.read_text())


def table(header: list[str], rows: list[list], align: str | None = None) -> str:
    """A Markdown table; ``align`` one character per column (``l`` or ``r``)."""
    align = align or "l" + "r" * (len(header) - 1)
    rule = ["---" if a == "l" else "---:" for a in align]
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join(rule) + "|"]
    lines += ["| " + " | ".join(str(cell) for cell in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def sci(value, digits: int = 2) -> str:
    return f"{float(value):.{digits}e}"


# -- provenance -------------------------------------------------------------------------


def provenance(run: dict) -> str:
    """One line: how to regenerate a job's files and when, how and at what load it ran."""
    steps = run["steps"]
    commands = "; ".join(f"`{step['command']}`" for step in steps)
    seconds = sum(step["seconds"] for step in steps)
    load = steps[0]["load_average_before"][0]
    return (
        f"*Regenerate with `{run['regenerate']}`, which runs {commands}. Measured "
        f"{run['date']} at commit `{run['commit']}` in {seconds:.0f} s on {run['cpus']} "
        f"cores, load average {load:.2f} at the start.*"
    )


def runs(docs: Path) -> dict[str, dict]:
    return {
        path.parent.name: read_json(path) for path in sorted((docs / RESULTS).glob("*/run.json"))
    }


def jobs_table(docs: Path) -> str:
    """Every job that has run: how to rerun it, its commands, when and at what load."""
    rows = []
    for name, run in runs(docs).items():
        steps = run["steps"]
        first = steps[0]["command"]
        more = f" and {len(steps) - 1} more" if len(steps) > 1 else ""
        load = (
            f"{steps[0]['load_average_before'][0]:.2f} → {steps[-1]['load_average_after'][0]:.2f}"
        )
        rows.append([f"`{name}`", f"`{first}`{more}", run["date"], f"`{run['commit']}`",
                     f"{sum(s['seconds'] for s in steps):.0f}", load])  # fmt: skip
    header = ["job", "commands", "measured", "commit", "seconds", "load average"]
    return table(header, rows, "llllrl")


# -- the paper's examples and the theory ----------------------------------------------------


def example1(docs: Path) -> str:
    rows = read_csv(docs / RESULTS / "paper-example1" / "example1.csv")
    return table(
        [
            "case",
            "band",
            "c / L",
            "body centroid dx / L",
            "contact centroid dx / L",
            "predicted dx / L",
        ],
        [
            [
                r["case"],
                r["band"],
                f"{float(r['c']):.3f}",
                sci(r["body_dx"]),
                sci(r["contact_dx"]),
                sci(r["predicted_dx"]),
            ]
            for r in rows
        ],
    )


def example2(docs: Path) -> str:
    rows = read_csv(docs / RESULTS / "paper-example2" / "example2.csv")
    return table(
        ["sweep", "omega (rad/s)", "k (rad/L)", "displacement in 6 s (L)", "speed (L/s)"],
        [
            [
                r["sweep"],
                f"{float(r['omega']):.3f}",
                f"{float(r['k']):.3f}",
                f"{float(r['displacement']):.4f}",
                f"{float(r['speed']):.4f}",
            ]
            for r in rows
        ],
    )


THEORY_BLOCKS = {  # name: the title its block starts with, in the order printed
    "phase": "Displacement per cycle against the lag",
    "amplitude": "Against the amplitude",
    "period": "Against the period",
    "poisson": "Against the Poisson ratio",
    "example1b": "Example 1 (b)",
    "convergence_dt": "Convergence of d",
    "convergence_mesh": "Convergence of d",
}


def theory_blocks(docs: Path) -> dict[str, str]:
    """``crawl paper theory``'s printed tables, one block per title line."""
    text = (docs / RESULTS / "paper-theory" / "tables.md").read_text()
    blocks, current = {"preamble": []}, "preamble"
    names = iter(THEORY_BLOCKS.items())
    for line in text.splitlines():
        if line.endswith(":") and not line.startswith("|"):
            current, title = next(names)
            if not line.startswith(title):
                raise ValueError(f"crawl paper theory's tables changed: {line!r}")
            blocks[current] = []
        blocks[current].append(line)
    return {name: "\n".join(lines).strip() + "\n" for name, lines in blocks.items()}


# -- baselines --------------------------------------------------------------------------


def describe(gait: dict) -> str:
    """A recorded gait in words (the worm's wave is recorded without its kind)."""
    from crawl_agents.baseline import describe as describe_gait

    return describe_gait(gait, "crawl_env/Worm-v0")


def baselines(docs: Path) -> str:
    """The best member of each gait family at the defaults, from ``crawl baseline``."""
    root = docs / RESULTS
    wave = read_json(root / "baseline-worm-wave" / "worm_wave_best.json")
    rows = [
        [
            "`worm-wave`",
            "Worm-v0",
            describe(wave),
            f"{wave['speed']:.4f} L/s",
            f"{wave['seconds']:g} s",
        ],
        [
            "`worm-wave`, refined",
            "Worm-v0",
            describe(wave["refined"]),
            f"{wave['refined']['speed']:.4f} L/s",
            f"{wave['seconds']:g} s",
        ],
    ]
    for job, name, env in (
        ("baseline-sheet", "sheet_inchworm_best.json", "Sheet-v0"),
        ("baseline-sheet", "sheet_two_band_best.json", "Sheet-v0, finite, no lifting"),
        ("baseline-worm-inchworm", "worm_inchworm_isotropic_0.json", "WormLift-v0, isotropic"),
        ("baseline-worm-inchworm", "worm_inchworm_paper_0.json", "WormLift-v0, paper"),
    ):
        gait = read_json(root / job / name)
        sheet = env.startswith("Sheet")
        unit, time_unit = ("L per unit time", "time units") if sheet else ("L/s", "s")
        rows.append([f"`{gait['kind']}`", env, describe(gait), f"{gait['speed']:.4g} {unit}",
                     f"{gait['seconds']:g} {time_unit}"])  # fmt: skip
    for name, env in (("turn_isotropic.json", "WormTurn-v0, isotropic"),
                      ("turn_paper.json", "WormTurn-v0, paper")):  # fmt: skip
        gait = read_json(root / "baseline-worm-steering" / name)
        rows.append(["`worm-turn`", env, describe(gait), f"{gait['rate']:.4g} rad/s",
                     f"{gait['seconds']:g} s"])  # fmt: skip
    return table(["command", "env", "best gait", "speed", "over"], rows, "lllrr")


def goal_baseline(docs: Path) -> str:
    gait = read_json(docs / RESULTS / "baseline-worm-steering" / "goal.json")
    median = gait["median_time_to_goal"]
    return table(
        ["gait", "episodes", "goals reached", "median time to the goal"],
        [
            [
                describe(gait),
                gait["episodes"],
                f"{gait['success_rate']:.0%}",
                "-" if median is None else f"{median:.2f} s",
            ]
        ],
        "lrrr",
    )


def worm_inchworm(docs: Path) -> str:
    """The lifting worm's best inchworm against the lifting floor, both frictions."""
    root = docs / RESULTS / "baseline-worm-inchworm"
    rows = []
    for floor in ("0", "0.01", "0.03", "0.1", "0.3"):
        cells = [floor if floor != "0" else "0 (solver floor 1e-3)"]
        for friction in ("isotropic", "paper"):
            gait = read_json(root / f"worm_inchworm_{friction}_{floor}.json")
            cells += [
                f"{gait['speed']:.3f}",
                gait["grip_nodes"],
                f"{gait['amplitude']:g}, {gait['bend_steps']}/{gait['relax_steps']}",
            ]
        rows.append(cells)
    header = ["`min_friction`", "isotropic: speed (L/s)", "grip nodes", "amplitude, steps",
              "paper: speed (L/s)", "grip nodes", "amplitude, steps"]  # fmt: skip
    return table(header, rows)


# -- optimal gaits ------------------------------------------------------------------------


def optimum_row(name: str, result: dict) -> list:
    period = result.get("period", "the episode")
    start = f"from {result['start']}"
    if "iterations" in result:
        start += f" ({result['start_speed']:.4f} L/s), {result['iterations']} iterations"
    return [name, period, start, f"{result['speed']:.4f}",
            f"{100 * result['verify_relative_change']:.2f}%"]  # fmt: skip


OPTIMUM_HEADER = ["gait", "period (steps)", "found", "speed over 50 s (L/s)", "verify"]


def optimum(docs: Path) -> str:
    """The optimal periodic gait and episode of Worm-v0."""
    root = docs / RESULTS / "optimize-worm"
    periodic = read_json(root / "worm_periodic.json")
    episode = read_json(root / "worm_episode.json")
    rows = [optimum_row("optimal periodic gait", periodic),
            optimum_row("optimal episode", episode)]  # fmt: skip
    return table(OPTIMUM_HEADER, rows, "lrlrr")


def optimum_runs(docs: Path) -> str:
    """Every run of the periodic search: period, start, speed over the window and episode."""
    runs = read_json(docs / RESULTS / "optimize-worm" / "worm_periodic.json")["runs"]
    return table(
        [
            "period (steps)",
            "start",
            "speed over the window (L/s)",
            "over the episode (L/s)",
            "L-BFGS-B iterations",
        ],
        [
            [
                r["period"],
                r["start"],
                f"{r['window_speed']:.4f}",
                f"{r['episode_speed']:.4f}",
                r["iterations"],
            ]
            for r in runs
        ],
        "rlrrr",
    )


def lift_optimum(docs: Path) -> str:
    root = docs / RESULTS / "optimize-lift"
    rows = [optimum_row(f"WormLift-v0, {friction} friction",
                        read_json(root / f"lift_{friction}.json"))
            for friction in ("isotropic", "paper")]  # fmt: skip
    return table(OPTIMUM_HEADER, rows, "lrlrr")


# -- sweeps -------------------------------------------------------------------------------


def k_baseline(docs: Path) -> str:
    """The fastest wave of the K sweep at each K."""
    rows = read_csv(docs / RESULTS / "sweep-k" / "k_baseline.csv")
    best = {}
    for row in rows:
        if row["status"] == "ok" and (
            row["K"] not in best or float(row["speed"]) > float(best[row["K"]]["speed"])
        ):
            best[row["K"]] = row
    return table(
        ["K", "friction", "best omega (rad/s)", "best k (rad/L)", "speed over 6 s (L/s)"],
        [
            [
                f"{float(K):g}",
                r["env_kwargs.friction"],
                f"{float(r['omega']):.2f}",
                f"{float(r['k']):.2f}",
                f"{float(r['speed']):.3f}",
            ]
            for K, r in sorted(best.items(), key=lambda item: float(item[0]))
        ],
        "rlrrr",
    )


def k_ppo(docs: Path) -> str:
    """PPO's speed at each K, per seed, next to the best wave each trial measured."""
    rows = [r for r in read_csv(docs / RESULTS / "sweep-k" / "k_ppo.csv") if r["status"] == "ok"]
    by_k = {}
    for row in rows:
        by_k.setdefault(float(row["K"]), []).append(row)
    out = []
    for K, group in sorted(by_k.items()):
        speeds = [float(r["mean_speed"]) for r in sorted(group, key=lambda r: int(r["seed"]))]
        wave = float(group[0]["best_gait_speed"])
        mean = sum(speeds) / len(speeds)
        out.append([f"{K:g}", group[0]["env_kwargs.friction"],
                    ", ".join(f"{v:.3f}" for v in speeds), f"{mean:.3f}", f"{wave:.3f}",
                    f"{mean / wave:.2f}"])  # fmt: skip
    header = ["K", "friction", "PPO speed per seed (L/s)", "PPO mean", "best wave (L/s)",
              "PPO / wave"]  # fmt: skip
    return table(header, out, "rlrrrr")


# -- the table of every fragment ------------------------------------------------------------


def theory_tables(docs: Path) -> dict[str, str]:
    return {f"theory_{name}": block for name, block in theory_blocks(docs).items()}


TABLES = {
    "jobs": jobs_table,
    "example1": example1,
    "example2": example2,
    "baselines": baselines,
    "goal_baseline": goal_baseline,
    "worm_inchworm": worm_inchworm,
    "optimum": optimum,
    "optimum_runs": optimum_runs,
    "lift_optimum": lift_optimum,
    "k_baseline": k_baseline,
    "k_ppo": k_ppo,
}
GROUPS = (theory_tables,)


def write_tables(docs: Path) -> None:
    out = docs / "_generated"
    out.mkdir(exist_ok=True)
    fragments = {name: make(docs) for name, make in TABLES.items()}
    for group in GROUPS:
        fragments.update(group(docs))
    for name, text in fragments.items():
        path = out / f"{name}.md"
        if not path.exists() or path.read_text() != text:
            path.write_text(text)


# -- named numbers ------------------------------------------------------------------------


def citation(docs: Path) -> dict[str, str]:
    cff = yaml.safe_load((docs.parent / "CITATION.cff").read_text())
    paper = cff["preferred-citation"]
    authors = ", ".join(f"{a['given-names']} {a['family-names']}" for a in paper["authors"])
    identifier = paper["identifiers"][0]["value"]
    return {
        "citation_paper": f"{authors}, *{paper['title']}*, {identifier} ({paper['year']}), "
        f"<{paper['url']}>.",
        "citation_software": f"{cff['authors'][0]['name']}, *{cff['title']}*, version "
        f"{cff['version']} ({cff['license']} licence).",
    }


def example_numbers(docs: Path) -> dict[str, str]:
    rows = read_csv(docs / RESULTS / "paper-example2" / "example2.csv")
    best = max(rows, key=lambda r: float(r["displacement"]))
    sheet = (docs / RESULTS / "paper-example1" / "inchworm.txt").read_text()
    return {
        "example2_best": f"`omega = {float(best['omega']):.3g} rad/s`, "
        f"`k = {float(best['k']):.3g} rad/L`: {float(best['speed']):.3f} L/s over 6 s",
        "sheet_inchworm_speed": sheet.split("=")[1].split()[0],  # crawl paper example1 --inchworm
    }


NUMBERS = (citation, example_numbers)


def substitutions(docs: Path) -> dict[str, str]:
    values = {f"prov_{name.replace('-', '_')}": provenance(run) for name, run in runs(docs).items()}
    for numbers in NUMBERS:
        values.update(numbers(docs))
    return values
