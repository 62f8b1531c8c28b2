"""The Typer app of the ``eegctl`` command line and its consoles.

The command modules import :data:`app`'s consoles and :func:`fail` from here; :mod:`eegctl.cli.main`
registers the commands on :data:`app` and exposes the console script. This module imports no
scientific library, so ``eegctl --help`` stays fast.
"""

from __future__ import annotations

import logging
import re
import sys
from typing import Any

import typer
from rich.console import Console
from rich.text import Text

from eegctl._version import __version__

__all__ = ["app", "console", "err_console", "fail", "neutral", "warn"]

app = typer.Typer(
    name="eegctl",
    help=(
        "eegctl: identify stochastic models of seizure EEG and simulate closed-loop control.\n\n"
        "Example: eegctl demo"
    ),
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    # click's plain help: option names whole, flags without a value, defaults shown, help texts
    # as written (never read as markup) and rewrapped to the terminal (issue 12)
    rich_markup_mode=None,
)

_CONTROL = re.compile(r"[\x00-\x08\x0b-\x1f\x7f-\x9f]")


def neutral(text: object) -> str:
    """``text`` with every control character (ESC, BEL, CSI, carriage return, ...) shown as
    ``\\xNN``: a file name or a label from outside can neither clear the screen nor set the
    window title (tab and newline stay)."""
    return _CONTROL.sub(lambda m: f"\\x{ord(m.group()):02x}", str(text))


class SafeConsole(Console):
    """A rich console that neutralizes the control characters of every string and
    :class:`~rich.text.Text` it prints (the terminal output boundary: names from input files
    reach it inside paths, titles and table cells)."""

    def print(self, *objects: Any, **kwargs: Any) -> None:
        super().print(*(_neutral_renderable(o) for o in objects), **kwargs)


def _neutral_renderable(obj: Any) -> Any:
    if isinstance(obj, str):
        return neutral(obj)
    if isinstance(obj, Text) and _CONTROL.search(obj.plain):
        return Text(neutral(obj.plain), style=obj.style)
    return obj


console = SafeConsole(soft_wrap=True)  # printed lines (output paths) stay whole, even when piped
err_console = SafeConsole(stderr=True, highlight=False, soft_wrap=True)


def _version_callback(value: bool) -> None:
    if value:
        console.print(f"eegctl {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(
        False, "--version", callback=_version_callback, is_eager=True, help="Show the version and exit."
    ),
    verbose: bool = typer.Option(False, "--verbose", "-v", help="Log progress details to stderr."),
) -> None:
    """eegctl: identify stochastic models of seizure EEG and simulate closed-loop control."""
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(_UserFormatter())
    if not verbose:  # Dask's and its event loop's records (tracebacks of a lost connection, INFO
        handler.addFilter(_not_dask)  # lines while a cluster closes): eegctl says what matters in one line
    logging.basicConfig(level=logging.INFO if verbose else logging.WARNING, handlers=[handler])


def _not_dask(record: logging.LogRecord) -> bool:
    return not record.name.startswith(("distributed", "tornado", "asyncio"))


class _UserFormatter(logging.Formatter):
    """One warning style for every command: ``warning: ...`` (what :func:`warn` prints);
    progress details (``--verbose``) as ``eegctl: ...``."""

    def format(self, record: logging.LogRecord) -> str:
        message = " ".join(record.getMessage().split())
        if record.levelno >= logging.ERROR:  # an unexpected bug: keep its traceback
            return f"error: {super().format(record)}"
        return f"warning: {message}" if record.levelno >= logging.WARNING else f"eegctl: {message}"


def warn(message: str, *, recording: str | None = None) -> None:
    """Print one line ``warning: [<recording>: ]...`` on stderr."""
    one_line = " ".join(str(message).split())
    err_console.print(f"warning: {recording}: {one_line}" if recording else f"warning: {one_line}", markup=False)


def fail(message: str) -> typer.Exit:
    """Print one line ``error: ...`` on stderr and return an exit (code 2) to raise."""
    one_line = " ".join(str(message).split())
    err_console.print(f"error: {one_line}", markup=False)
    return typer.Exit(code=2)
