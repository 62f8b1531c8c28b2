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
        code = exc.code
        return code if isinstance(code, int) else (0 if code is None else 1)
    except KeyboardInterrupt:
        err_console.print("error: interrupted", markup=False)
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
