"""``eegctl demo``: the main job on the bundled sample recording."""

from __future__ import annotations

from pathlib import Path

import typer

from eegctl.cli.app import console, err_console
from eegctl.cli.common import command_line, progress_bar
from eegctl.io.paths import check_out_folder


def demo(
    out: Path = typer.Option(Path("reports"), "--out", help="Output folder."),
) -> None:
    """Run info, identify and control on the bundled synthetic recording and print the reports.

    Example: eegctl demo --out reports
    """
    check_out_folder(out)
    from eegctl.pipeline.demo import run_demo

    with progress_bar(None):  # (the reports' figures)
        res = run_demo(out, progress=lambda msg: err_console.print(f"demo: {msg}", markup=False, highlight=False),
                       command_line=command_line())
    info, ident = res.info, res.identify.result
    sz = ", ".join(f"{s.start_s:g}-{s.stop_s:g} s ({s.source})" for s in ident.recording.seizures) or "none"
    console.print(f"{res.sample.name}: {len(info.channels)} channels, {info.sfreq:g} Hz, "
                  f"{info.duration_s:g} s; seizures: {sz}", markup=False, highlight=False)
    verdicts: dict[str, int] = {}
    for ch in ident.channels.values():
        verdicts[ch.diagnostics.verdict] = verdicts.get(ch.diagnostics.verdict, 0) + 1
    console.print(f"identify: {len(ident.channels)} channels modelled ("
                  + ", ".join(f"{n} {v}" for v, n in verdicts.items()) + f"), {len(ident.skipped)} skipped",
                  markup=False, highlight=False)
    console.print(f"  report: {res.identify.report_path}", markup=False, highlight=False)
    for mode, run in res.control.items():
        c = run.result.control
        extra = f", causal floor {c.causal_floor:.4g}" if c.causal_floor is not None and mode == "causal" else ""
        console.print(f"control {res.channel} ({mode} mode): RMSE {c.rmse:.4g} vs uncontrolled "
                      f"{c.uncontrolled_rmse:.4g}{extra}, max |u| {c.max_abs_u:.3g}", markup=False, highlight=False)
        console.print(f"  report: {run.report_path}", markup=False, highlight=False)


def register(app: typer.Typer) -> None:
    app.command("demo")(demo)
