"""The ``eegctl`` command line: a thin layer over the library.

Each command group lives in its own module with a ``register(app)`` function; this module
builds the Typer app, installs the error handler and exposes :func:`main` (the console script).
"""

from __future__ import annotations

import logging
import sys

import typer
from rich.console import Console

from eegctl import __version__
from eegctl.errors import EegctlError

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


def _register_commands() -> None:
    from eegctl.cli import batch, control, demo, identify, info, report, sample, validate

    for module in (info, sample, identify, validate, control, report, batch, demo):
        module.register(app)
    from eegctl.cli import fetch as fetch_command  # datasets: eegctl fetch

    fetch_command.register(app)


_register_commands()


def main(argv: list[str] | None = None) -> int:
    """Console-script entry point. Returns the exit code.

    User mistakes (:class:`eegctl.errors.EegctlError`) become one line on stderr and exit
    code 2; usage errors are reported by click (also exit code 2).
    """
    try:
        app(args=argv, prog_name="eegctl")
    except EegctlError as exc:
        return fail(str(exc)).exit_code
    except SystemExit as exc:
        code = exc.code
        return code if isinstance(code, int) else (0 if code is None else 1)
    except KeyboardInterrupt:
        err_console.print("error: interrupted", markup=False)
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
