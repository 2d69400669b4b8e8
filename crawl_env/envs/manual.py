"""Env manuals built from shared parts: a task env on the worm states the worm's actions
and arguments as ``WormEnv``'s manual does, taken from it, not copied by hand."""

from __future__ import annotations

import inspect

from crawl_env.tasks.base import body_keywords


def section(cls, title: str) -> str:
    """The body of the ``## title`` section of ``cls``'s docstring (up to the next ``##``)."""
    text = inspect.getdoc(cls).split(f"## {title}\n", 1)[1]
    return text.split("\n## ", 1)[0].strip("\n")


def argument_rows(cls, body_class, skip: tuple[str, ...] = ()) -> str:
    """The rows of ``cls``'s ``## Arguments`` table naming keywords of ``body_class`` but
    ``skip`` (each with its continuation lines), in the table's order."""
    rows, keep = [], False
    for line in section(cls, "Arguments").splitlines():
        if not line.startswith("|"):
            continue
        first = line.strip("|").split("|")[0].strip()
        if first:
            names = {name.strip().strip("`") for name in first.split(",")}
            keep = names <= set(body_keywords(body_class)) - set(skip)
        if keep:
            rows.append(line)
    return "\n".join(rows)
