"""The ``eegctl`` command line: a thin layer over the library.

Each command group lives in its own module with a ``register(app)`` function; the app and
its consoles live in :mod:`eegctl.cli.app` (which the commands import). This module
registers the commands, installs the error handler and exposes :func:`main` (the console
script).
"""

from __future__ import annotations

import sys

from eegctl.cli import batch, control, demo, fetch, identify, info, report, sample, validate
from eegctl.cli.app import app, err_console, fail
from eegctl.errors import EegctlError

__all__ = ["app", "main"]

INTERRUPTED = 130
"""Exit code of a run stopped by Ctrl-C (128 + SIGINT)."""

for _module in (info, sample, identify, validate, control, report, batch, fetch, demo):
    _module.register(app)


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
        code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
        if code == INTERRUPTED:  # typer turns Ctrl-C (KeyboardInterrupt) into this exit code
            err_console.print(
                "error: interrupted; the files already written are complete (each is written whole "
                "or not at all) and the one in progress was discarded; run the command again to finish.",
                markup=False,
            )
        return code
    return 0


if __name__ == "__main__":
    sys.exit(main())
