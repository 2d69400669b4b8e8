"""Mistakes a user can fix, as one line each.

A ``UserError`` is a bad config, an unknown env id or keyword, a missing, truncated or
corrupted file, or a missing extra. ``crawl`` prints its message as one line on stderr and
exits with status 2, with no traceback unless ``--debug``. Library functions keep raising
``ValueError``/``TypeError``; the commands turn them into ``UserError`` where they read the
user's input (``user_errors``).
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import math
from contextlib import contextmanager

EXTRAS = {  # module -> the extra that installs it
    "stable_baselines3": "train",
    "torch": "train",
    "matplotlib": "train",
    "yaml": "train",
    "tqdm": "train",
    "ray": "sweep",
    "optuna": "sweep",
}


class UserError(Exception):
    """A mistake the user can fix; its message is the one line the CLI prints."""


def one_line(error: BaseException) -> str:
    """An exception's message on one line (its lines joined by "; "), or its type name."""
    lines = [line.strip() for line in str(error).splitlines() if line.strip()]
    return "; ".join(lines) if lines else type(error).__name__


@contextmanager
def user_errors(context: str):
    """Turn a ``ValueError``, ``TypeError`` or ``OSError`` (bad values, missing files) raised
    inside the block into a ``UserError`` prefixed with ``context``."""
    try:
        yield
    except UserError:
        raise
    except FileNotFoundError as error:
        raise UserError(f"{context}: no such file: {error.filename}") from error
    except (ValueError, TypeError, OSError, *_yaml_errors()) as error:
        raise UserError(f"{context}: {one_line(_unwrapped(error))}") from error


def _unwrapped(error: BaseException) -> BaseException:
    """The env's own error where ``gym.make`` re-raised it with words appended."""
    inner = error.__context__
    if isinstance(error, TypeError) and isinstance(inner, TypeError):
        if str(error).startswith(str(inner)):
            return inner
    return error


def _yaml_errors() -> tuple[type[BaseException], ...]:
    try:
        import yaml
    except ImportError:
        return ()
    return (yaml.YAMLError,)


def require_extra(*modules: str) -> None:
    """Raise a ``UserError`` naming the extra to install if any of ``modules`` is missing."""
    for module in modules:
        if importlib.util.find_spec(module) is None:
            extra = EXTRAS[module]
            raise UserError(
                f"this needs the '{extra}' extra, which is not installed (no {module}): "
                f'pip install "crawl-env[{extra}]"'
            )


def json_mapping(text: str) -> dict:
    """An ``--env-kwargs`` value: a JSON object (otherwise argparse's one-line error)."""
    try:
        value = json.loads(text)
    except json.JSONDecodeError as error:
        raise argparse.ArgumentTypeError(f"not JSON ({error}): {text!r}") from None
    if not isinstance(value, dict):
        raise argparse.ArgumentTypeError(f"not a JSON object: {text!r}")
    return value


class CommandParser(argparse.ArgumentParser):
    """An argparse parser whose mistakes are one line naming its own command, e.g. ``crawl
    baseline worm-wave: argument --seconds: must be > 0, got 0.0 (crawl baseline worm-wave
    --help)``, and exit status 2. Its subcommands' parsers are of this class too."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: {message} (see {self.prog} --help)\n")


def number(kind: type = float, minimum: float | None = None, above: float | None = None,
           below: float | None = None):  # fmt: skip
    """An argparse ``type``: a finite ``kind`` (``int`` or ``float``) that is at least
    ``minimum`` or more than ``above``, and less than ``below``, else argparse's one-line
    error naming the flag and the range. ``bounds`` keeps the range (every numeric flag of
    ``crawl`` has one)."""

    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            noun = "an integer" if kind is int else "a number"
            raise argparse.ArgumentTypeError(f"must be {noun}, got {text!r}") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
        if minimum is not None and value < minimum:
            raise argparse.ArgumentTypeError(f"must be >= {minimum}, got {value}")
        if above is not None and value <= above:
            raise argparse.ArgumentTypeError(f"must be > {above}, got {value}")
        if below is not None and value >= below:
            raise argparse.ArgumentTypeError(f"must be < {below}, got {value}")
        return value

    parse.__name__ = kind.__name__  # argparse's word for the type
    parse.bounds = (minimum, above, below)
    return parse
