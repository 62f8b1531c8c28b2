"""The ``eegctl`` command line: a thin layer over the library.

Each command group lives in its own module with a ``register(app)`` function; the app and
its consoles live in :mod:`eegctl.cli.app` (which the commands import). This module
registers the commands, installs the error handler and exposes :func:`main` (the console
script).

The error handler is the one place where a run ends badly, always with one ``error:`` line on
stderr (control characters neutralized by :func:`eegctl.cli.app.fail`) and no traceback:

- a user mistake (:class:`eegctl.errors.EegctlError`), a usage error of the command line and
  a file-system error (:class:`OSError`: an unwritable or full folder) exit with code 2;
- Ctrl-C exits with 130 and SIGTERM with 143, after the file being written is discarded
  (every output is written to a temporary file and renamed: :mod:`eegctl.io.atomic`).
"""

from __future__ import annotations

import contextlib
import signal
import sys
import threading
from collections.abc import Iterator

import typer

try:  # typer >= 0.22 vendors click as typer._click; older typer runs on click itself
    from typer._click import exceptions as click
except ImportError:  # pragma: no cover - older typer
    from click import exceptions as click  # type: ignore[no-redef]

from eegctl.cli import batch, control, demo, fetch, identify, info, report, sample, validate
from eegctl.cli.app import app, fail
from eegctl.errors import EegctlError

__all__ = ["app", "main", "INTERRUPTED", "TERMINATED"]

INTERRUPTED = 130
"""Exit code of a run stopped by Ctrl-C (128 + SIGINT)."""
TERMINATED = 143
"""Exit code of a run stopped by SIGTERM (128 + SIGTERM)."""

for _module in (info, sample, identify, validate, control, report, batch, fetch, demo):
    _module.register(app)


class Terminated(BaseException):
    """Raised in the main thread by SIGTERM, so that every ``finally`` and the atomic writers'
    clean-up run as for Ctrl-C (a :class:`BaseException`: no ``except Exception`` swallows it)."""


def _on_sigterm(signum: int, frame: object) -> None:  # noqa: ARG001
    raise Terminated()


@contextlib.contextmanager
def _sigterm_raises() -> Iterator[None]:
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


def _kept() -> str:
    from eegctl.io.atomic import written_files

    count, last = written_files()
    return f"{count} complete file(s) kept (the last: {last})" if count else "no output was written"


def _stopped(what: str, code: int) -> int:
    fail(f"{what}; {_kept()}; the file in progress, if any, was discarded (every output is written whole "
         "or not at all); run the command again to finish.")
    return code


def _usage_error(exc: click.UsageError) -> int:
    """One line: click's message, a hint for a file name read as an option, the ``--help`` to see."""
    message = exc.format_message().rstrip()
    command = exc.ctx.command_path if exc.ctx is not None else "eegctl"
    if isinstance(exc, click.NoSuchOption) and not exc.option_name.startswith("--"):
        message += f" (a file name starting with '-' goes after '--': {command} -- {exc.option_name}...)"
    if not message.endswith((".", "?", "!")):
        message += "."
    return fail(f"{message} See '{command} --help'.").exit_code


def main(argv: list[str] | None = None) -> int:
    """Console-script entry point. Returns the exit code (0 done, 1 some batch recordings
    failed, 2 bad input or usage, 130 Ctrl-C, 143 SIGTERM)."""
    from eegctl.io.atomic import forget_written

    forget_written()
    command = typer.main.get_command(app)
    try:
        with _sigterm_raises():
            code = command.main(args=argv, prog_name="eegctl", standalone_mode=False)
    except EegctlError as exc:
        return fail(str(exc)).exit_code
    except click.NoArgsIsHelpError as exc:  # `eegctl` alone: the help, as click shows it
        exc.show()
        return exc.exit_code
    except click.UsageError as exc:
        return _usage_error(exc)
    except click.ClickException as exc:  # a bad file argument and the like
        return fail(exc.format_message()).exit_code
    except OSError as exc:  # the file system said no (unwritable, full, a file where a folder belongs)
        where = f"{exc.filename}: " if exc.filename else ""
        return fail(f"{where}{exc.strerror or exc}; check the path and its permissions, or give another --out.").exit_code
    except (typer.Abort, KeyboardInterrupt):
        return _stopped("interrupted; stopped by Ctrl-C", INTERRUPTED)
    except Terminated:
        return _stopped("interrupted; stopped by SIGTERM", TERMINATED)
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    if code == INTERRUPTED:  # typer turns Ctrl-C (KeyboardInterrupt) into this exit code
        return _stopped("interrupted; stopped by Ctrl-C", INTERRUPTED)
    return code if isinstance(code, int) else 0


if __name__ == "__main__":
    sys.exit(main())
