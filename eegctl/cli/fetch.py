"""``eegctl fetch``: download public recordings, verified against the database's checksums."""

from __future__ import annotations

from enum import StrEnum
from pathlib import Path

import typer

from eegctl.io.fetch import DATASETS

DatasetName = StrEnum("DatasetName", {name: name for name in DATASETS})  # type: ignore[misc]


def fetch(
    dataset: DatasetName = typer.Argument(..., help="Database.", show_default=False),
    records: list[str] = typer.Argument(None, help="Records (chb01_03), patients (chb01) or relative paths.", show_default=False),
    out: Path = typer.Option(Path("data"), "--out", help="Output folder (the database's relative paths below it)."),
    base_url: str | None = typer.Option(None, "--base-url", help="URL of the database's folder (holds SHA256SUMS.txt); default PhysioNet's."),
    sha256sums: Path | None = typer.Option(None, "--sha256sums", help="Local checksum list to trust instead of the pinned server list (private mirrors)."),
) -> None:
    """Download public recordings; every file is verified against its sha256.

    Example: eegctl fetch chbmit chb01_03 --out data
    """
    from rich.progress import BarColumn, DownloadColumn, Progress, TextColumn

    from eegctl.cli.app import console, err_console
    from eegctl.io.fetch import fetch as run_fetch

    with Progress(TextColumn("{task.description}"), BarColumn(), DownloadColumn(), console=err_console,
                  transient=True) as bar:
        tasks: dict[str, object] = {}

        def progress(rel: str, done: int, total: int | None) -> None:
            if rel not in tasks:
                tasks[rel] = bar.add_task(rel, total=total)
            bar.update(tasks[rel], completed=done, total=total)  # type: ignore[arg-type]

        result = run_fetch(str(dataset.value), records or [], out=out, base_url=base_url, sha256sums=sha256sums, progress=progress)
    console.print(
        f"{len(result.downloaded)} file(s) downloaded and verified, {len(result.skipped)} already verified, in "
        f"{result.out_dir}", markup=False, highlight=False,
    )


def register(app: typer.Typer) -> None:
    app.command("fetch")(fetch)
