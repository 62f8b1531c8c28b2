"""Shared CLI pieces: option types, progress bars, config building."""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import contextmanager
from enum import Enum

from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn


class Estimator(str, Enum):
    corrected = "corrected"
    paper = "paper"


class Normalize(str, Enum):
    minmax = "minmax"
    zscore = "zscore"
    none = "none"


class NoiseMode(str, Enum):
    causal = "causal"
    oracle = "oracle"


def command_line() -> list[str]:
    """The command line as typed (for provenance)."""
    return ["eegctl", *sys.argv[1:]]


def drop_none(d: dict) -> dict:
    """Nested dict without the ``None`` values (options the user did not give)."""
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            v = drop_none(v)
            if v:
                out[k] = v
        elif v is not None:
            out[k] = v.value if isinstance(v, Enum) else v
    return out


@contextmanager
def progress_bar(description: str) -> Iterator:
    """A rich progress bar on stderr; yields a ``progress(done, total)`` callback."""
    from eegctl.cli.main import err_console

    with Progress(
        TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn(),
        console=err_console, transient=True, disable=not err_console.is_terminal,
    ) as bar:
        task = bar.add_task(description, total=None)

        def update(done: int, total: int) -> None:
            bar.update(task, completed=done, total=total)

        yield update
