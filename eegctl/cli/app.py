"""The Typer app of the ``eegctl`` command line and its consoles.

The command modules import :data:`app`'s consoles and :func:`fail` from here; :mod:`eegctl.cli.main`
registers the commands on :data:`app` and exposes the console script. This module imports no
scientific library, so ``eegctl --help`` stays fast.
"""

from __future__ import annotations

import logging
import sys

import typer
from rich.console import Console

from eegctl._version import __version__

__all__ = ["app", "console", "err_console", "fail", "warn"]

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

console = Console(soft_wrap=True)  # printed lines (output paths) stay whole, even when piped
err_console = Console(stderr=True, highlight=False, soft_wrap=True)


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
    logging.basicConfig(level=logging.INFO if verbose else logging.WARNING, handlers=[handler])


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
