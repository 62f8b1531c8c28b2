"""``eegctl info``: what a recording holds."""

from __future__ import annotations

import json
from pathlib import Path

import typer

from eegctl.cli.app import console
from eegctl.cli.common import add_text_row, check_flag, ranged, text_table


def info(
    recording: Path = typer.Argument(..., help="Recording (EDF, BDF, GDF, BrainVision .vhdr, EEGLAB .set, FIF) or a BIDS folder holding one.", show_default=False),
    summary: Path | None = typer.Option(None, "--summary", help="CHB-MIT chbNN-summary.txt (default: found beside the recording or one folder up)."),
    onset: float | None = typer.Option(None, "--onset", help=ranged("Seizure onset in seconds (overrides annotations).", "preprocess.onset")),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object instead of tables."),
    show_identifiers: bool = typer.Option(False, "--show-identifiers", help="Also show EDF header patient/recording identifiers."),
) -> None:
    """Show channels, sampling rate, duration, start time and seizures of a recording.

    Example: eegctl info data/chb00_01.edf --json
    """
    check_flag("--onset", "preprocess.onset", onset)
    from eegctl.io.describe import describe_recording

    desc = describe_recording(recording, summary=summary, onset=onset, show_identifiers=show_identifiers)
    if as_json:
        typer.echo(json.dumps(desc))
        return
    console.print(f"{desc['path']}  ({desc['format']})", markup=False, highlight=False, style="bold")
    console.print(
        f"{desc['n_channels']} channels at {desc['sfreq']:g} Hz, {desc['duration_s']:.2f} s "
        f"({desc['n_times']} samples), start {desc['start_time'] or 'unknown'}",
        highlight=False,
    )
    default = set(desc["default_channels"])
    table = text_table("Channels", ("#", "name", "header label", "kind", "note"))
    for i, ch in enumerate(desc["channel_details"], start=1):
        note = f"duplicate of {ch['duplicate_of']}" if ch["duplicate_of"] else ""
        if ch["name"] not in default:
            note = (note + "; " if note else "") + "not in the default channel set"
        add_text_row(table, i, ch["name"], ch["label"], ch["kind"], note)
    console.print(table)
    if desc["dropped_channels"]:
        console.print(f"dropped dummy channels: {len(desc['dropped_channels'])}", highlight=False)
    if desc["seizures"]:
        st = text_table("Seizures", ("start (s)", "stop (s)", "source"))
        for s in desc["seizures"]:
            marked = f" (channels: {', '.join(s['channels'])})" if s.get("channels") else ""
            add_text_row(st, f"{s['start_s']:g}", "?" if s["stop_s"] is None else f"{s['stop_s']:g}", s["source"] + marked)
        console.print(st)
    else:
        console.print("no seizure annotation found (give --summary FILE or --onset SECONDS)")
    if show_identifiers and desc.get("identifiers"):
        for k, v in desc["identifiers"].items():
            console.print(f"{k}: {v}", markup=False, highlight=False)


def register(app: typer.Typer) -> None:
    app.command("info")(info)
