"""BIDS datasets: recordings, seizure events from ``events.tsv``, participant identifiers.

Recordings are found with mne-bids (``find_matching_paths``), skipping ``sourcedata/`` and
``derivatives/``. Seizures are the ``events.tsv`` rows whose ``eventType`` (the szCORE /
epilepsy2bids convention: ``sz``, ``sz_foc_ia``, ... and ``bckg``) or else ``trial_type``
starts with ``sz``; ``onset`` and ``duration`` are seconds from the recording start. The
``channels`` column (the channels the annotator marked, comma-separated) and ``confidence``
are kept with the seizure. Nothing is ever written into the dataset.
"""

from __future__ import annotations

import os
from pathlib import Path

from eegctl.errors import InputError

from .annotations import Seizure
from .bounded import MAX_TABLE_BYTES, read_annotation_text
from .edf import CONTROL_CHARS
from .seizure_lists import annotation_number

__all__ = ["find_bids_root", "participant_identifiers", "read_events_seizures", "events_path", "EVENTS_SOURCE"]

EVENTS_SOURCE = "bids events.tsv"
_MAX_DEPTH = 8


def find_bids_root(path: str | os.PathLike) -> Path | None:
    """The BIDS root holding ``path`` (the nearest folder with ``dataset_description.json``)."""
    p = Path(path).resolve()
    for folder in [p, *p.parents][: _MAX_DEPTH + 1]:
        if folder.is_dir() and (folder / "dataset_description.json").is_file():
            return folder
    return None


def _read_tsv(path: Path) -> list[dict[str, str]]:
    text = read_annotation_text(path, "BIDS table", MAX_TABLE_BYTES)
    lines = [ln for ln in text.splitlines() if ln.strip()]
    if not lines:
        return []
    names = [c.strip() for c in lines[0].split("\t")]
    return [dict(zip(names, (v.strip() for v in ln.split("\t")), strict=False)) for ln in lines[1:]]


def _subject(path: Path) -> str | None:
    for part in path.name.split("_"):
        if part.startswith("sub-"):
            return part
    return None


def participant_identifiers(path: str | os.PathLike) -> dict:
    """The recording's ``participants.tsv`` row (age, sex, ...) as ``{"participant": {...}}``."""
    p = Path(path)
    if "sub-" not in p.name:
        return {}
    root = find_bids_root(p.parent)
    sub = _subject(p)
    table = root / "participants.tsv" if root else None
    if table is None or sub is None or not table.is_file():
        return {}
    try:
        rows = _read_tsv(table)
    except InputError:
        return {}
    for row in rows:
        if row.get("participant_id") == sub:
            return {"participant": {k: v for k, v in row.items() if k != "participant_id"}}
    return {}


def events_path(recording: str | os.PathLike) -> Path | None:
    """The ``*_events.tsv`` beside a BIDS recording (``None`` if the name is not BIDS or absent)."""
    p = Path(recording)
    if "sub-" not in p.name or "_" not in p.name:
        return None
    stem = p.name.rsplit("_", 1)[0]
    candidate = p.with_name(f"{stem}_events.tsv")
    return candidate if candidate.exists() else None


def _number(text: str, what: str, path: Path, lineno: int) -> float | None:
    return None if text in ("", "n/a") else annotation_number(text, path, f"row {lineno}", what)


def read_events_seizures(recording: str | os.PathLike) -> list[Seizure] | None:
    """Seizures of a BIDS recording from its ``events.tsv`` (``None`` when there is no such file).

    Raises
    ------
    InputError
        A table without ``onset``, with a non-numeric or negative onset or duration, or that is
        not text.
    """
    path = events_path(recording)
    if path is None:
        return None
    rows = _read_tsv(path)
    if rows and "onset" not in rows[0]:
        raise InputError(f"{path.name}: no 'onset' column; a BIDS events.tsv starts with onset and duration.")
    column = "eventType" if rows and "eventType" in rows[0] else "trial_type"
    out: list[Seizure] = []
    for lineno, row in enumerate(rows, start=2):
        kind = row.get(column, "")
        if not kind.lower().startswith("sz"):
            continue
        onset = _number(row.get("onset", ""), "onset", path, lineno)
        duration = _number(row.get("duration", ""), "duration", path, lineno)
        if onset is None or onset < 0 or (duration is not None and duration < 0):
            raise InputError(f"{path.name} row {lineno}: a seizure needs an onset >= 0 and a duration >= 0 (got "
                             f"onset {row.get('onset')!r}, duration {row.get('duration')!r}).")
        confidence = _number(row.get("confidence", ""), "confidence", path, lineno)
        chans = tuple(CONTROL_CHARS.sub("?", c.strip()) for c in row.get("channels", "").split(",")
                      if c.strip() and c.strip() != "n/a")
        kind = CONTROL_CHARS.sub("?", kind)
        stop = onset + duration if duration else None
        out.append(Seizure(onset, stop, EVENTS_SOURCE, channels=chans, confidence=confidence, label=kind))
    return out


def bids_recordings(root: str | os.PathLike) -> list[Path]:
    """EEG recordings of a BIDS dataset, found with mne-bids (``sourcedata``/``derivatives`` skipped)."""
    from mne_bids import find_matching_paths

    from .formats import RECORDING_SUFFIXES

    root = Path(root).resolve()
    exts = [s for s in RECORDING_SUFFIXES if s != ".fif.gz"]
    paths = find_matching_paths(root, datatypes=["eeg", "ieeg"], suffixes=["eeg", "ieeg"], extensions=exts,
                                ignore_json=True)
    out = []
    for bp in paths:
        fpath = Path(bp.fpath).resolve()
        rel = fpath.relative_to(root).parts
        if rel and rel[0] in ("sourcedata", "derivatives"):
            continue
        if fpath.is_file() and fpath not in out:
            out.append(fpath)
    return sorted(out)
