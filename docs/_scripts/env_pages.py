"""One page per registered id, generated from its env's docstring at build time.

``conf.py`` calls ``write_pages(docs_dir)``, which writes into ``docs/envs/generated/``:

* ``<id>.md`` per id of ``crawl_env.ENV_SPECS``: a summary table read from the registry
  and the spaces of a made env (never typed), an animation of the body rendered with
  ``render_mode="rgb_array"``, then the docstring's own sections (Gymnasium's: Description,
  Action Space, Observation Space, Rewards, Starting State, Episode End, Arguments, Version
  History, and any others it has);
* ``_table.md`` (every id in one table) and ``_toctree.md``, included by ``envs/index.md``.

As Gymnasium's ``docs/_scripts/gen_mds.py`` does, so the manual and the page cannot drift
apart; a new id gets its page the day it is registered. A docstring missing one of
Gymnasium's sections fails the build, naming the id and the section.
"""

from __future__ import annotations

import inspect
import math
from pathlib import Path

import gymnasium as gym
import numpy as np
from PIL import Image

import crawl_env
from crawl_env.physics.worm.wave import held_wave

SECTIONS = ("Description", "Action Space", "Observation Space", "Rewards", "Starting State",
            "Episode End", "Arguments", "Version History")  # fmt: skip
FRAMES = 60  # control steps animated
BEST_WAVE = (10.0 * math.pi, 9.163)  # omega (rad/s), k (rad/L): a fast travelling wave


def slug(env_id: str) -> str:
    return env_id.split("/")[-1].lower()


def sections(doc: str) -> tuple[str, list[tuple[str, str]]]:
    """``(summary, [(title, body), ...])`` of a docstring made of ``## Title`` sections."""
    head, *parts = ("\n" + doc).split("\n## ")
    titled = []
    for part in parts:
        title, _, body = part.partition("\n")
        titled.append((title.strip(), body.strip("\n")))
    return head.strip(), titled


def demo_action(env, step: int) -> np.ndarray:
    """A gait that shows the body: a fast travelling wave of moments (plus a bias for the
    steering tasks, full contact for a worm that lifts), the wave mode's action naming the
    same wave, the sheet's inchworm (lift the rear and contract, lift the front and relax);
    seeded random actions for a body this function does not know."""
    from crawl_agents.gaits import inchworm_action, worm_inchworm_action

    core, shape = env.unwrapped, env.action_space.shape
    params = core.params
    if hasattr(core, "action_mode") and core.action_mode == "wave":
        omega, k = BEST_WAVE
        return np.array([1.0, 2 * omega / core.omega_max - 1, k / core.k_max], np.float32)
    if hasattr(core, "action_mode"):
        if core.body.friction_control:
            return worm_inchworm_action(step, params.n_segments, 1.0, 5, 1, 1)
        bias = 0.0 if crawl_env.task_of(env.spec.id) == "forward" else -0.3
        wave = held_wave(params, step, core.max_moment, *BEST_WAVE) / core.max_moment
        return np.clip(wave + bias, -1, 1).astype(np.float32)
    if hasattr(core, "sheet"):
        return inchworm_action(step, params.n_bands, 1, 1)
    return np.random.default_rng(step).uniform(-1, 1, shape).astype(np.float32)


def animate(env_id: str, path: Path) -> None:
    """A GIF of ``FRAMES`` control steps of ``demo_action`` from the seeded start."""
    env = gym.make(env_id, render_mode="rgb_array")
    env.reset(seed=0)
    frames = [env.render()]
    for step in range(FRAMES):
        env.step(demo_action(env, step))
        frames.append(env.render())
    env.close()
    images = [Image.fromarray(frame).convert("P", palette=Image.ADAPTIVE) for frame in frames]
    fps = env.metadata.get("render_fps", 20)
    images[0].save(path, save_all=True, append_images=images[1:], duration=1000 // fps, loop=0)


def describe_space(space) -> str:
    """``Box(low, high, shape, dtype)``, with per-entry bounds summarised by their range."""
    if not isinstance(space, gym.spaces.Box):
        return f"`{space}`"

    def bound(values) -> str:
        low, high = float(values.min()), float(values.max())
        return f"{low:g}" if low == high else f"[{low:g} .. {high:g}]"

    return f"`Box({bound(space.low)}, {bound(space.high)}, {space.shape}, {space.dtype})`"


def summary_rows(entry, env) -> list[tuple[str, str]]:
    """The summary table of an id: from the registry and the made env."""
    spec = gym.spec(entry.id)
    kwargs = "" if not entry.kwargs else f" (registered with `{entry.kwargs}`)"
    return [
        ("Id", f"`{entry.id}`"),
        ("Import", "`import crawl_env`"),
        ("Make", f'`gym.make("{entry.id}")`'),
        (
            "Vector env",
            f'`gym.make_vec("{entry.id}", num_envs=16)` (native batch)'
            if entry.vector_entry_point
            else "Gymnasium's `SyncVectorEnv`",
        ),
        ("Action space", describe_space(env.action_space)),
        ("Observation space", describe_space(env.observation_space)),
        ("Max episode steps", f"{spec.max_episode_steps}"),
        ("Body, task", f"{entry.body}, {entry.task}"),
        ("Class", f"`{entry.entry_point.replace(':', '.')}`{kwargs}"),
    ]


def page(entry) -> str:
    env = gym.make(entry.id)
    doc = inspect.getdoc(type(env.unwrapped))
    rows = summary_rows(entry, env)
    env.close()
    summary, titled = sections(doc)
    missing = [name for name in SECTIONS if name not in dict(titled)]
    if missing:
        raise ValueError(f"the docstring of {entry.id} lacks the sections {missing}")
    lines = [f"# {entry.id}", "", "| | |", "|---|---|"]
    lines += [f"| {name} | {value} |" for name, value in rows]
    lines += ["", f"![{entry.id}](media/{slug(entry.id)}.gif)", ""]
    lines += [f"*{FRAMES} control steps of a demonstration gait from the seeded start "
              "(`docs/_scripts/env_pages.py`, `demo_action`), rendered with "
              '`render_mode="rgb_array"` when the site is built.*', ""]  # fmt: skip
    if summary:
        lines += [summary, ""]
    for title, body in titled:
        lines += [f"## {title}", "", body, ""]
    return "\n".join(lines)


def write_if_changed(path: Path, text: str) -> None:
    if not path.exists() or path.read_text() != text:
        path.write_text(text)


def write_pages(docs_dir: Path) -> list[str]:
    """Write every id's page, its animation and the index fragments; return the slugs."""
    out = docs_dir / "envs" / "generated"
    (out / "media").mkdir(parents=True, exist_ok=True)
    table = ["| id | body | task | actions | observations | max steps |", "|---" * 6 + "|"]
    for entry in crawl_env.ENV_SPECS:
        write_if_changed(out / f"{slug(entry.id)}.md", page(entry))
        gif = out / "media" / f"{slug(entry.id)}.gif"
        if not gif.exists():
            animate(entry.id, gif)
        env = gym.make(entry.id)
        link = f"{{doc}}`{entry.id} </envs/generated/{slug(entry.id)}>`"
        table.append(
            f"| {link} | {entry.body} | {entry.task} | {env.action_space.shape} "
            f"| {env.observation_space.shape} | {gym.spec(entry.id).max_episode_steps} |"
        )
        env.close()
    write_if_changed(out / "_table.md", "\n".join(table) + "\n")
    toctree = ["```{toctree}", ":maxdepth: 1", ""]
    toctree += [f"generated/{slug(entry.id)}" for entry in crawl_env.ENV_SPECS] + ["```", ""]
    write_if_changed(out / "_toctree.md", "\n".join(toctree))
    return [slug(entry.id) for entry in crawl_env.ENV_SPECS]
