"""``eegctl report``: re-render the HTML report of any saved result."""

from __future__ import annotations

import logging
from pathlib import Path

import typer

from eegctl.cli.app import console
from eegctl.cli.common import DetailOption, progress_bar
from eegctl.errors import EegctlError, InputError
from eegctl.io.paths import check_out_file


def report(
    result: Path = typer.Argument(..., help="A saved result.json (or its folder).", show_default=False),
    out: Path | None = typer.Option(None, "--out", help="Report file to write (default: report.html beside the result)."),
    show_identifiers: bool = typer.Option(False, "--show-identifiers", help="Show EDF header identifiers (patient, recording)."),
    detail: DetailOption = None,
) -> None:
    """Re-render a report from a saved result alone (no science is recomputed).

    Example: eegctl report reports/chb00_01/identify/result.json --detail P8-O2
    """
    if out is not None:
        check_out_file(out)
    from eegctl.pipeline.result_checks import check_result
    from eegctl.report.render import render_result
    from eegctl.results import load, result_file

    path_in = result_file(result)
    check_result(load(path_in), path_in)  # a hand-edited file: the field that is wrong
    try:
        with progress_bar(None):
            path = render_result(result, out, show_identifiers=show_identifiers, detail=detail or None)
    except EegctlError:  # already one clear message
        raise
    except (ValueError, TypeError, KeyError, IndexError, OverflowError) as exc:  # values no run writes
        logging.getLogger("eegctl").debug("rendering %s failed", path_in, exc_info=True)
        raise InputError(
            f"{path_in}: cannot render a report from its values ({type(exc).__name__}: {' '.join(str(exc).split())}). "
            "The file may be damaged or edited by hand; re-run the command that wrote it (--verbose shows where)."
        ) from None
    console.print(f"report: {path}", markup=False, highlight=False)


def register(app: typer.Typer) -> None:
    app.command("report")(report)
