"""``eegctl report``: re-render the HTML report of any saved result."""

from __future__ import annotations

from pathlib import Path

import typer

from eegctl.cli.app import console
from eegctl.cli.common import DetailOption, progress_bar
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
    from eegctl.report.render import render_result

    with progress_bar(None):
        path = render_result(result, out, show_identifiers=show_identifiers, detail=detail or None)
    console.print(f"report: {path}", markup=False, highlight=False)


def register(app: typer.Typer) -> None:
    app.command("report")(report)
