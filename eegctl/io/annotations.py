"""Seizure annotations: CHB-MIT summary files, WFDB ``.seizures`` files and EDF+ annotations.

Precedence when several sources exist (first wins), as :func:`find_seizures` applies it:

1. an explicit onset (``--onset SECONDS``);
2. a CHB-MIT ``chbNN-summary.txt`` given with ``--summary``, or found beside the recording or
   one folder up (when it lists the recording);
3. a WFDB annotation file ``<recording>.edf.seizures`` beside the recording (when it marks a
   seizure);
4. a BIDS ``*_events.tsv`` beside a BIDS recording (:mod:`eegctl.io.bids`; rows whose
   ``eventType`` or ``trial_type`` starts with ``sz``);
5. a Siena ``Seizures-list-PNxx.txt`` beside the recording or one folder up, when it lists
   the recording (:mod:`eegctl.io.seizure_lists`);
6. a TUH ``<recording>.csv_bi``, else ``<recording>.tse_bi``, beside the recording;
7. annotations in the recording whose text mentions a seizure (``seizure``, ``sz``, ``ictal``).

Sources 4 and 6 are the recording's own annotation files: when present they are authoritative
even if they list no seizure (background only).
"""

from __future__ import annotations

import logging
import os
import re
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path

import numpy as np

from eegctl.errors import InputError

from .bounded import MAX_ANNOTATION_BYTES, MAX_SUMMARY_BYTES, read_bounded

__all__ = [
    "Seizure",
    "SummaryFile",
    "ChbmitSummary",
    "parse_chbmit_summary",
    "find_summary",
    "read_wfdb_seizures",
    "edf_annotation_seizures",
    "find_seizures",
]

logger = logging.getLogger("eegctl")


@dataclass(frozen=True)
class Seizure:
    """A seizure interval in seconds from the start of the recording, and its source.

    ``channels`` are the channels an annotator marked (BIDS ``events.tsv`` ``channels``
    column, TUH per-channel rows; empty when not given), ``confidence`` the annotation's
    confidence (0..1) when the source gives one, ``label`` the source's seizure type.
    """

    start_s: float
    stop_s: float | None
    source: str
    channels: tuple[str, ...] = ()
    confidence: float | None = None
    label: str | None = None

    def to_dict(self) -> dict:
        out: dict = {"start_s": self.start_s, "stop_s": self.stop_s, "source": self.source}
        if self.channels:
            out["channels"] = list(self.channels)
        if self.confidence is not None:
            out["confidence"] = self.confidence
        if self.label is not None:
            out["label"] = self.label
        return out


@dataclass(frozen=True)
class SummaryFile:
    """One ``File Name:`` block of a CHB-MIT summary.

    Clock times are seconds after the midnight that starts the recording day (CHB-MIT writes
    hours >= 24 for times past midnight, e.g. ``24:21:32`` = 87692 s).
    """

    name: str
    start_clock_s: float | None
    end_clock_s: float | None
    seizures: tuple[tuple[float, float | None], ...]
    channels: tuple[str, ...]


@dataclass(frozen=True)
class ChbmitSummary:
    """A parsed ``chbNN-summary.txt``."""

    path: Path
    sfreq: float | None
    files: dict[str, SummaryFile] = field(default_factory=dict)

    def seizures_for(self, recording: str | os.PathLike) -> list[Seizure] | None:
        """Seizures of the file named like ``recording`` (None if the file is not listed)."""
        entry = self.files.get(Path(recording).name)
        if entry is None:
            return None
        src = f"summary {self.path.name}"
        return [Seizure(float(a), None if b is None else float(b), src) for a, b in entry.seizures]


_CLOCK = re.compile(r"^(\d{1,3}):(\d{1,2}):(\d{1,2})$")  # CHB-MIT hours run past 24, never past 999
_START = re.compile(r"^Seizure(?:\s+\d+)?\s+Start\s+Time\s*:\s*([-+]?\d+(?:\.\d+)?)\s*(?:seconds?|s)?\s*$", re.I)
_END = re.compile(r"^Seizure(?:\s+\d+)?\s+End\s+Time\s*:\s*([-+]?\d+(?:\.\d+)?)\s*(?:seconds?|s)?\s*$", re.I)


def _clock(text: str, path: Path, lineno: int) -> float:
    m = _CLOCK.match(text.strip())
    if not m:
        shown = text.strip()[:24] + ("..." if len(text.strip()) > 24 else "")
        raise InputError(f"{path.name} line {lineno}: clock time {shown!r} is not HH:MM:SS (hours 0-999).")
    h, mnt, sec = (int(g) for g in m.groups())
    if mnt > 59 or sec > 59:
        raise InputError(f"{path.name} line {lineno}: clock time {text.strip()!r} is out of range.")
    return float(h * 3600 + mnt * 60 + sec)


def _finite(text: str, path: Path, lineno: int) -> float:
    value = float(text)
    if not np.isfinite(value):
        raise InputError(f"{path.name} line {lineno}: seizure time {text[:20]!r}... is not a finite number of seconds.")
    return value


def parse_chbmit_summary(path: str | os.PathLike) -> ChbmitSummary:
    """Parse a CHB-MIT summary file.

    Understands ``Seizure Start Time:`` and ``Seizure N Start Time:``, ``Channels changed:``
    blocks (the new channel list applies to the files that follow) and clock times with
    hours >= 24.

    Raises
    ------
    InputError
        If the file is missing, not text, or a seizure block is malformed (a start without an
        end, an end before its start, a negative time).
    """
    path = Path(path)
    if not path.exists():
        raise InputError(f"summary file not found: {os.fspath(path)!r}; check the --summary path.")
    raw = read_bounded(path, "CHB-MIT summary", MAX_SUMMARY_BYTES)
    if b"\x00" in raw:
        raise InputError(f"{path.name} is not a text file; give a CHB-MIT chbNN-summary.txt.")
    try:
        text = raw.decode("utf-8", errors="strict")
    except UnicodeDecodeError:
        text = raw.decode("latin-1")
    sfreq: float | None = None
    channels: list[str] = []
    reading_channels = False
    files: dict[str, SummaryFile] = {}
    current: dict | None = None
    pending_start: float | None = None

    def close(lineno: int) -> None:
        nonlocal current, pending_start
        if current is None:
            return
        if pending_start is not None:
            raise InputError(
                f"{path.name}: seizure starting at {pending_start:g} s in {current['name']} has no "
                f"'Seizure End Time' line (before line {lineno}); the summary is malformed."
            )
        files[current["name"]] = SummaryFile(
            name=current["name"],
            start_clock_s=current["start"],
            end_clock_s=current["end"],
            seizures=tuple(current["seizures"]),
            channels=tuple(channels),
        )
        current = None

    for lineno, raw_line in enumerate(text.splitlines(), start=1):
        line = raw_line.strip()
        if not line or set(line) <= {"*"}:
            continue
        low = line.lower()
        if low.startswith("data sampling rate"):
            m = re.search(r"([\d.]+)\s*hz", low)
            if m:
                try:
                    sfreq = float(m.group(1))
                except ValueError:
                    sfreq = None
                if sfreq is not None and not (np.isfinite(sfreq) and sfreq > 0):
                    sfreq = None
            continue
        if low.startswith("channels in edf files") or low.startswith("channels changed"):
            close(lineno)
            channels = []
            reading_channels = True
            continue
        m = re.match(r"^Channel\s+\d+\s*:\s*(.*)$", line, re.I)
        if m and reading_channels:
            channels.append(m.group(1).strip())
            continue
        if low.startswith("file name"):
            close(lineno)
            reading_channels = False
            name = line.split(":", 1)[1].strip() if ":" in line else ""
            if not name:
                raise InputError(f"{path.name} line {lineno}: 'File Name:' without a name.")
            current = {"name": name, "start": None, "end": None, "seizures": []}
            continue
        if current is None:
            continue
        if low.startswith("file start time"):
            current["start"] = _clock(line.split(":", 1)[1], path, lineno)
        elif low.startswith("file end time"):
            current["end"] = _clock(line.split(":", 1)[1], path, lineno)
        elif (ms := _START.match(line)) is not None:
            if pending_start is not None:
                raise InputError(f"{path.name} line {lineno}: a seizure start follows another start without an end.")
            pending_start = _finite(ms.group(1), path, lineno)
            if pending_start < 0:
                raise InputError(f"{path.name} line {lineno}: negative seizure start time {pending_start:g} s.")
        elif (me := _END.match(line)) is not None:
            end = _finite(me.group(1), path, lineno)
            if pending_start is None:
                raise InputError(f"{path.name} line {lineno}: 'Seizure End Time' without a start.")
            if end < pending_start:
                raise InputError(
                    f"{path.name} line {lineno}: seizure ends at {end:g} s, before its start at {pending_start:g} s."
                )
            current["seizures"].append((pending_start, end))
            pending_start = None
        elif low.startswith("seizure") and "time" in low:
            raise InputError(f"{path.name} line {lineno}: cannot read seizure time {line!r}.")
    close(len(text.splitlines()) + 1)
    return ChbmitSummary(path=path, sfreq=sfreq, files=files)


def find_summary(recording: str | os.PathLike) -> Path | None:
    """Find a CHB-MIT summary beside ``recording`` or one folder up.

    For ``chb05_06.edf`` it looks for ``chb05-summary.txt``, then any ``*-summary.txt``
    that lists the file.
    """
    rec = Path(recording)
    patient = rec.stem.split("_")[0]
    folders = [rec.parent, rec.parent.parent]
    for folder in folders:
        candidate = folder / f"{patient}-summary.txt"
        if candidate.is_file():
            return candidate
    for folder in folders:
        for candidate in sorted(folder.glob("*-summary.txt")):
            try:
                text = read_bounded(candidate, "CHB-MIT summary", MAX_SUMMARY_BYTES).decode("latin-1")
            except InputError as exc:  # a FIFO, a device or a huge file is not a summary: said, skipped
                logger.warning("%s; skipped (not read as a summary)", str(exc).rstrip("."))
                continue
            if rec.name in text:
                return candidate
    return None


_FS_NOTE = re.compile(r"^## time resolution: ([0-9]+(?:\.[0-9]*)?)")
_SKIP, _NUM, _SUB, _CHN, _AUX = 59, 60, 61, 62, 63
_NOTE, _SEIZURE_ON, _SEIZURE_OFF = 22, 32, 33  # MIT codes of "[" and "]" (wfdb's "[" / "]")


def _parse_mit_annotations(raw: bytes, name: str) -> tuple[float | None, list[tuple[int, int]]]:
    """Parse a WFDB (MIT format) annotation file: ``(fs, [(sample, code), ...])``.

    A bounded, strict reader: every step consumes at least two bytes, so a corrupt file ends
    in an :class:`InputError`, never a loop (``wfdb.rdann`` can loop forever on a note that
    starts with ``"## "``). Layout: 16-bit little-endian words, code = word >> 10, interval =
    word & 1023; SKIP carries a 32-bit interval (high word first), AUX a text of ``interval``
    bytes padded to an even length; a zero word ends the file.
    """

    def bad(why: str) -> InputError:
        return InputError(f"{name}: not a readable WFDB annotation file ({why}); remove it or give --onset.")

    fs: float | None = None
    out: list[tuple[int, int]] = []
    sample, i, last_code = 0, 0, None
    while True:
        if i + 2 > len(raw):
            raise bad("it ends without the end-of-file marker")
        word = raw[i] | raw[i + 1] << 8
        code, interval = word >> 10, word & 0x3FF
        i += 2
        if code == 0 and interval == 0:
            break
        if code == _SKIP:
            if i + 4 > len(raw):
                raise bad("a skip record is cut")
            skip = ((raw[i] | raw[i + 1] << 8) << 16) | (raw[i + 2] | raw[i + 3] << 8)
            sample += skip - (1 << 32) if skip >= 1 << 31 else skip
            i += 4
        elif code == _AUX:
            if i + interval > len(raw):
                raise bad("an annotation note is cut")
            note = raw[i : i + interval].split(b"\x00", 1)[0].decode("ascii", "replace")
            i += interval + (interval & 1)
            if last_code == _NOTE and sample == 0 and fs is None and (m := _FS_NOTE.match(note)):
                fs = float(m.group(1))
        elif code in (_NUM, _SUB, _CHN):
            continue
        else:
            sample += interval
            last_code = code
            if code in (_SEIZURE_ON, _SEIZURE_OFF):
                if sample < 0:
                    raise bad(f"a seizure mark at negative sample {sample}")
                out.append((sample, code))
    return fs, out


def read_wfdb_seizures(recording: str | os.PathLike, sfreq: float | None = None) -> list[Seizure] | None:
    """Read ``<recording>.seizures`` (WFDB annotations, ``[`` / ``]`` pairs) if it exists.

    The sampling frequency comes from the file's ``## time resolution`` note, else ``sfreq``.
    """
    rec = Path(recording)
    ann_path = rec.with_name(rec.name + ".seizures")
    if not ann_path.exists():
        return None
    raw = read_bounded(ann_path, "WFDB annotation file", MAX_ANNOTATION_BYTES)
    fs_file, marks = _parse_mit_annotations(raw, ann_path.name)
    fs = fs_file or sfreq
    if not fs or not np.isfinite(fs) or fs <= 0:
        raise InputError(f"{ann_path.name}: the annotation file has no usable sampling frequency ({fs!r}).")
    src = f"WFDB {ann_path.name}"
    out: list[Seizure] = []
    start = None
    for sample, code in marks:
        t = float(sample) / float(fs)
        if code == _SEIZURE_ON:
            start = t
        elif start is not None:
            out.append(Seizure(start, t, src))
            start = None
    if start is not None:
        out.append(Seizure(start, None, src))
    return out


_SEIZURE_TEXT = re.compile(r"(seizure|\bsz\b|ictal|onset)", re.I)


def edf_annotation_seizures(annotations) -> list[Seizure]:
    """Seizures from EDF+ annotations ``(onset_s, duration_s, description)``."""
    out = []
    for onset, duration, text in annotations:
        if _SEIZURE_TEXT.search(text) and not re.search(r"pre-?ictal|inter-?ictal", text, re.I):
            stop = onset + duration if duration > 0 else None
            out.append(Seizure(float(onset), stop, "EDF+ annotation"))
    return out


def find_seizures(
    recording: str | os.PathLike,
    *,
    duration_s: float,
    annotations=(),
    onset: float | None = None,
    summary: str | os.PathLike | None = None,
    sfreq: float | None = None,
    start_time: datetime | None = None,
) -> list[Seizure]:
    """Seizures of ``recording`` from the first source that has them (module docstring).

    ``start_time`` is the recording's header start, used to place Siena clock times (read
    from the EDF header when not given).

    Raises
    ------
    InputError
        An explicit summary that does not mention the recording; an onset outside the
        recording.
    """
    rec = Path(recording)
    if onset is not None:
        if not 0 <= onset < duration_s:
            raise InputError(
                f"onset {onset:g} s is beyond the end of {rec.name} (it lasts {duration_s:.2f} s); give "
                "--onset within the recording."
            )
        return [Seizure(float(onset), None, "--onset")]
    if summary is not None:
        parsed = parse_chbmit_summary(summary)
        found = parsed.seizures_for(rec)
        if found is None:
            raise InputError(
                f"summary {Path(summary).name} does not mention {rec.name}; give the summary of this "
                "patient or --onset SECONDS."
            )
        return _check_within(found, duration_s, rec)
    auto = find_summary(rec)
    if auto is not None:
        found = parse_chbmit_summary(auto).seizures_for(rec)
        if found is not None:
            return _check_within(found, duration_s, rec)
        logger.info("summary %s does not list %s; trying other sources", auto.name, rec.name)
    wf = read_wfdb_seizures(rec, sfreq)
    if wf:
        return _check_within(wf, duration_s, rec)
    from .bids import read_events_seizures
    from .seizure_lists import find_siena_list, read_tuh_seizures, siena_seizures

    found = read_events_seizures(rec)
    if found is None and (siena := find_siena_list(rec)) is not None:
        found = siena_seizures(rec, siena, start_time)
    if found is None:
        found = read_tuh_seizures(rec)
    if found is not None:
        return _check_within(found, duration_s, rec)
    return _check_within(edf_annotation_seizures(annotations), duration_s, rec)


def _check_within(seizures: list[Seizure], duration_s: float, rec: Path) -> list[Seizure]:
    for s in seizures:
        if s.start_s >= duration_s:
            raise InputError(
                f"the seizure at {s.start_s:g} s ({s.source}) is beyond the end of {rec.name} (it lasts "
                f"{duration_s:.2f} s); the annotation belongs to a longer recording: give --onset or the "
                "right file."
            )
    return seizures
