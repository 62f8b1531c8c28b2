"""``eegctl batch``: many recordings on Dask distributed, resumable, with a cohort report."""

from __future__ import annotations

from enum import Enum
from pathlib import Path
from typing import TYPE_CHECKING

import typer

from eegctl.cli.app import console, err_console, warn
from eegctl.cli.common import (
    AntialiasOption,
    BidsDerivativesOption,
    Estimator,
    IntervalsOption,
    ModelClassOption,
    command_line,
    drop_none,
    naming_flags,
    report_progress,
)
from eegctl.io.paths import check_out_folder

if TYPE_CHECKING:
    from eegctl.results.batch import RecordingOutcome


class Stage(str, Enum):  # noqa: UP042 (as eegctl.cli.common)
    identify = "identify"
    control = "control"


def batch(
    inputs: list[str] = typer.Argument(..., help="Recordings (any format eegctl reads), folders (searched recursively; a BIDS root gives its EEG recordings) or quoted globs.", show_default=False),
    stage: Stage = typer.Option(Stage.identify, "--stage", help="What to run on each recording."),
    channel: list[str] | None = typer.Option(None, "--channel", "-c", help="Channel (repeatable; default: all EEG channels)."),
    regimes: bool = typer.Option(False, "--regimes", help="Also fit the pre-ictal and ictal parts separately."),
    scheduler: str | None = typer.Option(None, "--scheduler", help="Running Dask scheduler, e.g. tcp://host:8786 (default: a local cluster)."),
    workers: int | None = typer.Option(None, "--workers", min=1, help="Local cluster worker processes [default: one per core]."),
    estimator: Estimator | None = typer.Option(None, "--estimator", help="corrected or paper [default: corrected, from the pipeline file]."),
    intervals: IntervalsOption = None,
    antialias: AntialiasOption = False,
    model_class: ModelClassOption = None,
    config: Path | None = typer.Option(None, "--config", help="Pipeline TOML (default: pipelines/eeg.toml)."),
    out: Path = typer.Option(Path("reports"), "--out", help="Output folder (results go to OUT/batch/)."),
    force: bool = typer.Option(False, "--force", help="Recompute recordings already done with the same file and config."),
    no_report: bool = typer.Option(False, "--no-report", help="Skip the cohort report.html."),
    bids_derivatives: BidsDerivativesOption = False,
) -> None:
    """Run identify (or control) over many recordings on Dask; resumable; cohort report.

    Exit code 0 when every recording succeeded, 1 when some failed (listed in OUT/batch/failures.csv).

    Example: eegctl batch 'data/*.edf' --channel FP1-F7 --regimes --workers 2
    """
    check_out_folder(out)
    import logging

    if not logging.getLogger("eegctl").isEnabledFor(logging.INFO):  # Dask's chatter and its tracebacks of a lost
        logging.getLogger("distributed").setLevel(logging.CRITICAL)  # scheduler: the batch says it in one line
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    from eegctl.pipeline.batch import run_batch
    from eegctl.pipeline.identify import load_eeg_config

    data = drop_none({"preprocess": {"antialias": True if antialias else None},
                      "identify": {"estimator": estimator, "regimes": True if regimes else None, "intervals": intervals,
                                   "model_class": model_class}})
    with naming_flags(data):
        cfg = load_eeg_config(config, data=data)
    counts = {"done": 0, "skipped": 0, "failed": 0}
    with Progress(
        TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(), TextColumn("ETA"),
        TimeRemainingColumn(), console=err_console, transient=True, disable=not err_console.is_terminal,
    ) as bar:
        task = bar.add_task("starting the cluster", total=None)

        def on_outcome(o: RecordingOutcome) -> None:
            counts[o.status] += 1
            if o.window_clipped:
                warn("the analysis window did not fit the recording and was clipped to it", recording=Path(o.path).name)
            for w in o.warnings:
                warn(w, recording=Path(o.path).name)
            if o.status == "failed":
                bar.console.print(f"failed: {Path(o.path).name} ({o.stage}): {o.error}", markup=False, highlight=False)
            bar.update(task, description=f"done {counts['done']}, reused {counts['skipped']}, failed {counts['failed']}")

        def progress(done: int, total: int) -> None:
            bar.update(task, completed=done, total=total)

        with report_progress(bar):
            res = run_batch(
                inputs, stage=stage.value, channels=channel or None, config=cfg, out=out, scheduler=scheduler,
                n_workers=workers, force=force, report=not no_report, progress=progress, on_outcome=on_outcome,
                command_line=command_line(), bids_derivatives=bids_derivatives,
            )
    run, c = res.result.run, res.counts
    console.print(
        f"batch: {c.total} recording(s) on {run.n_workers} worker(s) ({run.scheduler}) in {run.seconds:.1f} s: "
        f"{c.done} done, {c.skipped} skipped (already done), {c.failed} failed",
        highlight=False, markup=False,
    )
    console.print(f"results: {res.results_dir}", highlight=False, markup=False)
    if c.failed:
        console.print(f"failures: {res.failures_path}", highlight=False, markup=False)
    if res.report_path:
        console.print(f"report: {res.report_path}", highlight=False, markup=False)
    if res.exit_code:
        raise typer.Exit(code=res.exit_code)


def register(app: typer.Typer) -> None:
    app.command("batch")(batch)
