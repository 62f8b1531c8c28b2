"""Seizure lists of other databases: Siena ``Seizures-list-PNxx.txt`` and TUH ``.csv_bi`` / ``.tse_bi``.

**Siena Scalp EEG** (PhysioNet ``siena-scalp-eeg``): one list per patient, found beside the
recording or one folder up (``PN00-1.edf`` -> ``Seizures-list-PN00.txt``). Each block names
a file and gives clock times ``hh.mm.ss``: registration start and end, seizure start and end.
Times are converted to seconds from the EDF's own header start time (which in the database
equals the registration start); a clock time earlier than the registration start is on the
next day (past midnight). A seizure ending after its registration ends (PN00-3 in the
published list) is clipped to the registration end, with a warning.

**TUH EEG Seizure Corpus**: ``<recording>.csv_bi`` (``channel,start_time,stop_time,label,
confidence`` rows after ``#`` comment lines) or the older ``<recording>.tse_bi`` (``start stop
label confidence`` rows after a ``version = tse_v1.0.0`` line), beside the recording. Rows
labelled ``seiz`` (or a seizure type ending in ``sz``) are seizures, ``bckg`` is background;
times are seconds from the recording start. ``confidence`` is kept with the seizure.

Every file is read only if it is a regular file of at most :data:`~eegctl.io.bounded.MAX_LIST_BYTES`
(:mod:`eegctl.io.bounded`).
"""

from __future__ import annotations

import logging
import os
import re
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path

import numpy as np

from eegctl.errors import InputError

from .annotations import Seizure
from .bounded import MAX_LIST_BYTES, read_annotation_text
from .edf import CONTROL_CHARS

__all__ = ["MAX_LIST_BYTES", "read_annotation_text", "annotation_number", "SienaEntry", "parse_siena_list", "find_siena_list", "siena_seizures", "read_tuh_seizures"]

logger = logging.getLogger("eegctl")

_DAY = 86400.0
_SIENA_CLOCK = re.compile(r"^(\d{1,2})[.:](\d{1,2})[.:](\d{1,2})$")
_SIENA_FIELD = re.compile(r"^\s*(file\s*name|registration\s+start\s+time|registration\s+end\s+time|"
                          r"(?:seizure\s+)?start\s+time|(?:seizure\s+)?end\s+time)\s*:\s*(.*?)\s*$", re.I)
_PATIENT = re.compile(r"^(PN\d+)", re.I)


@dataclass(frozen=True)
class SienaEntry:
    """One seizure of a Siena list: clock times in seconds after midnight (unwrapped so that
    every time is at or after the registration start)."""

    file_name: str
    registration_start: float
    registration_end: float | None
    start: float
    end: float | None
    line: int


def _clock(text: str, path: Path, lineno: int) -> float:
    m = _SIENA_CLOCK.match(text.strip())
    if not m:
        raise InputError(f"{path.name} line {lineno}: clock time {text.strip()[:30]!r} is not hh.mm.ss.")
    h, mnt, sec = (int(g) for g in m.groups())
    if h > 23 or mnt > 59 or sec > 59:
        raise InputError(f"{path.name} line {lineno}: clock time {text.strip()!r} is out of range.")
    return float(h * 3600 + mnt * 60 + sec)


def parse_siena_list(path: str | os.PathLike) -> list[SienaEntry]:
    """Parse a Siena ``Seizures-list-PNxx.txt`` (irregular spacing tolerated).

    Raises
    ------
    InputError
        A seizure block without a file name, registration start or seizure start; a malformed
        clock time; a seizure ending before it starts.
    """
    path = Path(path)
    text = read_annotation_text(path, "Siena seizure list")
    out: list[SienaEntry] = []
    block: dict[str, tuple[str, int]] = {}

    def close() -> None:
        if not block:
            return
        if "start" not in block and "end" not in block:
            block.clear()
            return
        for need in ("file", "reg_start", "start"):
            if need not in block:
                line = min(n for _, n in block.values())
                what = {"file": "'File name'", "reg_start": "'Registration start time'", "start": "'Seizure start time'"}[need]
                raise InputError(f"{path.name}: the seizure block at line {line} has no {what} line; the list is malformed.")
        reg0 = _clock(block["reg_start"][0], path, block["reg_start"][1])

        def unwrap(key: str) -> float | None:
            if key not in block:
                return None
            t = _clock(block[key][0], path, block[key][1])
            return t + _DAY if t < reg0 else t

        start, end = _clock(block["start"][0], path, block["start"][1]), unwrap("end")
        start = start + _DAY if start < reg0 else start
        if end is not None and end < start:
            raise InputError(f"{path.name} line {block['end'][1]}: the seizure ends before it starts.")
        out.append(SienaEntry(block["file"][0], reg0, unwrap("reg_end"), start, end, block["start"][1]))
        block.clear()

    keys = {"file name": "file", "registration start time": "reg_start", "registration end time": "reg_end",
            "seizure start time": "start", "start time": "start", "seizure end time": "end", "end time": "end"}
    for lineno, line in enumerate(text.splitlines(), start=1):
        if re.match(r"^\s*seizure\s+n\b", line, re.I):
            close()
            continue
        m = _SIENA_FIELD.match(line)
        if not m:
            continue
        key = keys[re.sub(r"\s+", " ", m.group(1).lower())]
        if key == "file" and ("start" in block or "end" in block):
            close()  # a block without its "Seizure n" line
        if key in block and key in ("start", "end"):
            close()
            raise InputError(f"{path.name} line {lineno}: a second seizure {key} time in one block.")
        if key == "file" and not m.group(2):
            raise InputError(f"{path.name} line {lineno}: 'File name' without a name.")
        block[key] = (m.group(2), lineno)
    close()
    return out


def find_siena_list(recording: str | os.PathLike) -> Path | None:
    """``Seizures-list-PNxx.txt`` beside ``recording`` (``PNxx-k.edf``) or one folder up."""
    rec = Path(recording)
    m = _PATIENT.match(rec.name)
    if not m:
        return None
    for folder in (rec.parent, rec.parent.parent):
        for name in (f"Seizures-list-{m.group(1)}.txt", f"Seizures-list-{m.group(1).upper()}.txt"):
            if (folder / name).exists():
                return folder / name
    return None


def _header_clock(recording: Path, start_time: datetime | None) -> float:
    if start_time is not None:
        return float(start_time.hour * 3600 + start_time.minute * 60 + start_time.second)
    from .edf import read_edf_header

    start = read_edf_header(recording).start  # "dd.mm.yyhh.mm.ss"
    return _clock(start[8:16], recording, 1)


def siena_seizures(recording: str | os.PathLike, list_path: str | os.PathLike,
                   start_time: datetime | None = None) -> list[Seizure] | None:
    """Seizures of ``recording`` from a Siena list (``None`` if the list does not name it).

    ``start_time`` is the recording's header start (read from the EDF header if not given).
    """
    rec, list_path = Path(recording), Path(list_path)
    entries = [e for e in parse_siena_list(list_path) if e.file_name.lower() == rec.name.lower()]
    if not entries:
        return None
    t0 = _header_clock(rec, start_time)
    src = f"Siena {list_path.name}"
    out = []
    for e in entries:
        offset = (e.registration_start - t0 + _DAY / 2) % _DAY - _DAY / 2  # header start vs registration
        if abs(offset) > 1:
            logger.warning("%s: the EDF header starts %+g s from the registration start in %s; seizure "
                           "times are taken from the header start", rec.name, -offset, list_path.name)
        start, stop = e.start - e.registration_start + offset, None
        if e.end is not None:
            stop = e.end - e.registration_start + offset
            if e.registration_end is not None:
                reg_end = (e.registration_end + _DAY if e.registration_end < e.registration_start
                           else e.registration_end) - e.registration_start + offset
                if stop > reg_end:
                    logger.warning("%s line %d: the seizure of %s ends %g s after its registration ends; "
                                   "clipped to the registration end (%g s)", list_path.name, e.line, rec.name,
                                   stop - reg_end, reg_end)
                    stop = reg_end
        out.append(Seizure(start, stop, src))
    return out


def annotation_number(text: str, path: Path, where: str, what: str) -> float:
    """A finite number from an annotation file (``where``: "line 3", "row 2")."""
    try:
        value = float(text)
    except ValueError:
        raise InputError(f"{path.name} {where}: {what} {text.strip()[:30]!r} is not a number.") from None
    if not np.isfinite(value):
        raise InputError(f"{path.name} {where}: {what} {text.strip()[:30]!r} is not finite.")
    return value


def _is_seizure_label(label: str) -> bool:
    low = label.strip().lower()
    return low == "seiz" or (low.endswith("sz") and low != "bckg")


def read_tuh_seizures(recording: str | os.PathLike) -> list[Seizure] | None:
    """Seizures from ``<recording>.csv_bi`` or else ``<recording>.tse_bi`` (``None`` if neither exists).

    Raises
    ------
    InputError
        A row with the wrong number of fields, a non-numeric time or confidence, a negative
        start, a stop before its start, or a file that is not text.
    """
    rec = Path(recording)
    for suffix in (".csv_bi", ".tse_bi"):
        path = rec.with_suffix(suffix)
        if path.exists():
            break
    else:
        return None
    text = read_annotation_text(path, "TUH annotation file")
    src = f"TUH {path.name}"
    rows: list[tuple[float, float, str, float | None, str | None, int]] = []
    header_seen = False
    for lineno, raw_line in enumerate(text.splitlines(), start=1):
        line = raw_line.strip()
        if not line or line.startswith("#") or line.lower().startswith("version"):
            continue
        if suffix == ".csv_bi":
            parts = [p.strip() for p in line.split(",")]
            if not header_seen and parts[:1] == ["channel"]:
                header_seen = True
                continue
            if len(parts) not in (4, 5):
                raise InputError(f"{path.name} line {lineno}: expected channel,start_time,stop_time,label,confidence; got {line[:60]!r}.")
            channel, start_t, stop_t, label = parts[:4]
            conf = parts[4] if len(parts) == 5 else None
        else:
            parts = line.split()
            if len(parts) not in (3, 4):
                raise InputError(f"{path.name} line {lineno}: expected 'start stop label confidence'; got {line[:60]!r}.")
            channel, (start_t, stop_t, label), conf = None, parts[:3], (parts[3] if len(parts) == 4 else None)
        start = annotation_number(start_t, path, f"line {lineno}", "start time")
        stop = annotation_number(stop_t, path, f"line {lineno}", "stop time")
        if start < 0 or stop < start:
            raise InputError(f"{path.name} line {lineno}: the interval [{start:g}, {stop:g}] s is not a valid span.")
        confidence = annotation_number(conf, path, f"line {lineno}", "confidence") if conf else None
        rows.append((start, stop, label, confidence, channel, lineno))
    merged: dict[tuple[float, float, str], Seizure] = {}
    for start, stop, label, confidence, channel, _ in rows:
        if not _is_seizure_label(label):
            continue
        key = (start, stop, label.lower())
        chans: tuple[str, ...] = () if channel in (None, "", "TERM") else (CONTROL_CHARS.sub("?", channel),)
        label = CONTROL_CHARS.sub("?", label)
        if key in merged:
            prev = merged[key]
            chans = prev.channels + tuple(c for c in chans if c not in prev.channels)
        merged[key] = Seizure(start, stop, src, channels=chans, confidence=confidence, label=label)
    return sorted(merged.values(), key=lambda s: s.start_s)
