"""``eegctl identify``: Kramers-Moyal SDE identification of every channel."""

from __future__ import annotations

from pathlib import Path

import typer

from eegctl.cli.app import console, warn
from eegctl.cli.common import (
    AntialiasOption,
    BidsDerivativesOption,
    ConfigOption,
    DetailOption,
    Estimator,
    IntervalsOption,
    ModelClassOption,
    NoReportOption,
    Normalize,
    OnsetOption,
    OutOption,
    ShowIdentifiersOption,
    SummaryOption,
    add_text_row,
    command_line,
    drop_none,
    int_max,
    int_min,
    naming_flags,
    print_outputs,
    progress_bar,
    ranged,
    text_table,
)
from eegctl.io.paths import check_out_folder
from eegctl.options import ESTIMATOR_LABELS


def identify(
    recording: Path = typer.Argument(..., help="Recording (EDF, BDF, GDF, BrainVision .vhdr, EEGLAB .set, FIF) or a BIDS folder holding one.", show_default=False),
    channel: list[str] | None = typer.Option(None, "--channel", "-c", help="Channel to identify (repeatable; default: all EEG channels)."),
    onset: OnsetOption = None,
    summary: SummaryOption = None,
    start: float | None = typer.Option(None, "--start", help=ranged("Window start in seconds [default: the paper's layout, the onset at sample 600 of 1500].", "preprocess.start")),
    duration: float | None = typer.Option(None, "--duration", help=ranged("Window length in seconds [default: 1500 samples, from the pipeline file].", "preprocess.duration")),
    downsample: int | None = typer.Option(None, "--downsample", min=int_min("preprocess.downsample"), max=int_max("preprocess.downsample"), help=ranged("Average blocks of N samples [default: 16, from the pipeline file].", "preprocess.downsample")),
    normalize: Normalize | None = typer.Option(None, "--normalize", help="Per-channel normalization [default: minmax, from the pipeline file]."),
    estimator: Estimator | None = typer.Option(None, "--estimator", help="corrected (dt-aware) or paper (naive) [default: corrected]."),
    degree: int | None = typer.Option(None, "--degree", min=int_min("identify.degree"), max=int_max("identify.degree"), help=ranged("Polynomial degree of f and g^2 [default: 3].", "identify.degree")),
    seed: int | None = typer.Option(None, "--seed", help=ranged("Seed of the diagnostic simulations [default: 0].", "seed")),
    regimes: bool = typer.Option(False, "--regimes", help="Also fit the pre-ictal and ictal parts separately."),
    intervals: IntervalsOption = None,
    antialias: AntialiasOption = False,
    model_class: ModelClassOption = None,
    config: ConfigOption = None,
    out: OutOption = Path("reports"),
    no_report: NoReportOption = False,
    show_identifiers: ShowIdentifiersOption = False,
    bids_derivatives: BidsDerivativesOption = False,
    detail: DetailOption = None,
) -> None:
    """Identify dX = f(X)dt + g(X)dW per channel (Kramers-Moyal + LassoCV), with diagnostics.

    Example: eegctl identify data/chb00_01.edf --channel FP1-F7
    """
    check_out_folder(out)
    from eegctl.pipeline.identify import load_eeg_config, run_identify

    data = drop_none({
        "seed": seed,
        "preprocess": {"onset": onset, "start": start, "duration": duration, "downsample": downsample, "normalize": normalize,
                       "antialias": True if antialias else None},
        "identify": {"estimator": estimator, "degree": degree, "regimes": True if regimes else None, "intervals": intervals,
                     "model_class": model_class},
    })
    with naming_flags(data):
        cfg = load_eeg_config(config, data=data)
    with naming_flags(data), progress_bar("identifying channels") as update:
        run = run_identify(
            recording, channels=channel or None, config=cfg, summary=summary, out=out,
            report=not no_report, show_identifiers=show_identifiers, progress=update, detail=detail or None,
            command_line=command_line(), bids_derivatives=bids_derivatives,
        )
    res = run.result
    rec, win = res.recording, res.recording.window
    console.print(
        f"window {win.start_s:.2f}-{win.stop_s:.2f} s ({win.placement}), dt = {rec.dt:g} s, "
        f"{ESTIMATOR_LABELS.get(res.config['identify']['estimator'], res.config['identify']['estimator'])}",
        highlight=False, markup=False,
    )
    name = Path(res.input.path).name if res.input else Path(recording).name
    for w in res.sampling.warnings if res.sampling else ():
        warn(w, recording=name)
    table = text_table(f"Identified SDEs: {name}", ("channel", "f(x)", "g^2(x)", "test RMSE (f / g^2)", "verdict"))
    for label, ch in res.channels.items():
        f, g2 = ch.equations
        add_text_row(
            table, label, f.removeprefix("f(x) = "), g2.removeprefix("g^2(x) = "),
            f"{ch.drift.rmse_test:.3g} / {ch.diffusion.rmse_test:.3g}", ch.overall_verdict,
        )
        if ch.oscillator is not None:
            kept = " (kept)" if ch.model_class == "oscillator" else ""
            add_text_row(table, f"  oscillator{kept}", ch.oscillator.equations[0].removeprefix("F(x, v) = "),
                         ch.oscillator.equations[1].removeprefix("G^2(x, v) = "), "-",
                         f"auto kept: {ch.model_class}" if ch.selection else "")
    for label, reason in res.skipped.items():
        add_text_row(table, label, "-", "-", "-", f"skipped: {reason}")
    print_outputs(console, table, run.result_path, run.report_path)


def register(app: typer.Typer) -> None:
    app.command("identify")(identify)
