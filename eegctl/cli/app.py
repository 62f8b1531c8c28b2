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

__all__ = ["app", "console", "err_console", "fail"]

app = typer.Typer(
    name="eegctl",
    help=(
        "eegctl: identify stochastic models of seizure EEG and simulate closed-loop control.\n\n"
        "Example: eegctl demo"
    ),
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode="rich",
)

console = Console()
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
    logging.basicConfig(
        level=logging.INFO if verbose else logging.WARNING,
        format="eegctl: %(levelname)s: %(message)s",
        stream=sys.stderr,
    )


def fail(message: str) -> typer.Exit:
    """Print one line ``error: ...`` on stderr and return an exit (code 2) to raise."""
    one_line = " ".join(str(message).split())
    err_console.print(f"error: {one_line}", markup=False)
    return typer.Exit(code=2)
