"""A plain description of a recording: what ``eegctl info`` shows."""

from __future__ import annotations

import os
from typing import Any

from .annotations import find_seizures
from .edf import read_info

__all__ = ["describe_recording", "modelled_channels", "left_out_channels"]


def modelled_channels(info: Any) -> list[str]:
    """The channels ``eegctl identify`` models by default: the EEG channels without the
    duplicates of another of them (identify skips those as identical data)."""
    eeg = info.default_channels
    by_name = {c.name: c for c in info.channels}
    return [n for n in eeg if by_name[n].duplicate_of not in eeg]


def left_out_channels(info: Any) -> dict[str, str]:
    """The channels of the file outside the default set, with the reason: non-EEG channels
    (by name) and dummy channels (header label ``-`` or empty, dropped on reading)."""
    out = {c.name: "non-EEG channel (left out by default; name it with --channel to include it)"
           for c in info.channels if c.kind != "eeg"}
    for label in dict.fromkeys(info.dropped):
        n = info.dropped.count(label)
        out[label or "(empty label)"] = (f"dummy channel (label {label!r}"
                                         + (f", {n} signals" if n > 1 else "") + "): no data, dropped")
    return out


def describe_recording(
    path: str | os.PathLike | Any,
    *,
    summary: str | os.PathLike | None = None,
    onset: float | None = None,
    show_identifiers: bool = False,
) -> dict:
    """Channels (with flags), sampling rate, duration, start time and seizures of a recording.

    Returns a JSON-ready dict with at least ``path``, ``sfreq``, ``n_channels``, ``channels``
    (names as eegctl exposes them), ``duration_s`` and ``seizures`` (list of ``{start_s,
    stop_s, source}``, plus ``channels``, ``confidence`` and ``label`` when the source gives
    them). ``path`` is any recording :func:`~eegctl.io.edf.read_info` accepts. Header identifiers are included only with ``show_identifiers``.
    """
    info = read_info(path)
    seizures = find_seizures(
        info.path, duration_s=info.duration_s, annotations=info.annotations + info.annotations_beyond, onset=onset,
        summary=summary, sfreq=info.sfreq, start_time=info.start_time,
    )
    out = {
        "path": os.fspath(info.path),
        "format": info.file_format,
        "sfreq": info.sfreq,
        "n_channels": len(info.channels),
        "channels": info.ch_names,
        "channel_details": [
            {"name": c.name, "label": c.label, "kind": c.kind, "duplicate_of": c.duplicate_of}
            for c in info.channels
        ],
        "default_channels": modelled_channels(info),
        "dropped_channels": list(info.dropped),
        "n_times": info.n_times,
        "duration_s": info.duration_s,
        "start_time": info.start_time.isoformat() if info.start_time else None,
        "n_annotations": len(info.annotations),
        "seizures": [s.to_dict() for s in seizures],
    }
    if show_identifiers:
        out["identifiers"] = dict(info.identifiers)
    return out
