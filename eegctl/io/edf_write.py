"""Write recordings as plain EDF (with edfio) and CHB-MIT-style ``chbNN-summary.txt`` files.

edfio keeps duplicated channel labels (CHB-MIT's two ``T8-P8``); MNE's exporter would rename
them. Both writers are atomic: they write a temporary sibling file and rename it into place.
"""

from __future__ import annotations

import datetime as _dt
import io
import math
import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import cast

import edfio
import numpy as np

from eegctl.errors import InputError
from eegctl.io.atomic import atomic_open

__all__ = ["SummaryEntry", "format_chbmit_summary", "write_chbmit_summary", "write_edf"]

_DEFAULT_START = _dt.datetime(2000, 1, 1, 0, 0, 0)


def _public_mode(fh) -> None:
    """Give the temporary file the usual 0o666 & ~umask mode (mkstemp creates it 0o600)."""
    umask = os.umask(0)
    os.umask(umask)
    os.fchmod(fh.fileno(), 0o666 & ~umask)


def _header_text(name: str, value: str) -> str:
    if not value.isascii() or len(value) > 80 or any(c in value for c in "\r\n"):
        raise InputError(
            f"EDF header field {name} must be printable ASCII of at most 80 characters; "
            f"got {value!r} ({len(value)} characters). Shorten it or drop non-ASCII characters."
        )
    return value


def write_edf(
    path: str | os.PathLike,
    data_uv: np.ndarray,
    sfreq: float,
    ch_names: Sequence[str],
    *,
    start_datetime: _dt.datetime | None = None,
    patient_id: str = "X X X X",
    recording_id: str | None = None,
    physical_range_uv: float | None = None,
    digital_range: tuple[int, int] = (-32768, 32767),
    record_duration_s: float = 1.0,
) -> Path:
    """Write a recording to a plain EDF file (not EDF+), atomically.

    Parameters
    ----------
    path : path-like
        Target ``.edf`` file; its folder is created if needed.
    data_uv : ndarray, shape (n_times, n_channels)
        Signals in microvolts, samples first. ``n_times`` must be a whole number of records.
    sfreq : float
        Sampling rate [Hz]; ``sfreq * record_duration_s`` must be an integer.
    ch_names : sequence of str
        ``n_channels`` labels (at most 16 ASCII characters each); duplicates are kept as is.
    start_datetime : datetime, optional
        Recording start (default 2000-01-01 00:00:00, a neutral placeholder).
    patient_id : str
        Local patient identification (default ``"X X X X"``: anonymous, no real identifiers).
    recording_id : str, optional
        Local recording identification (default ``"Startdate DD-MMM-YYYY X X X"``).
    physical_range_uv : float, optional
        Symmetric physical range ``[-r, r]`` [uV]. Default: 800 uV (CHB-MIT's), or the data's
        maximum absolute value rounded up to a multiple of 100 uV if that is larger.
    digital_range : (int, int)
        Digital minimum and maximum (16-bit by default; CHB-MIT uses -2048..2047).
    record_duration_s : float
        Duration of one data record [s] (CHB-MIT: 1 s).

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    InputError
        On inconsistent shapes, non-finite data, out-of-range data, or bad header text.
    """
    data = np.asarray(data_uv, dtype=float)
    names = [str(c) for c in ch_names]
    if data.ndim != 2 or data.shape[1] != len(names):
        raise InputError(
            f"data_uv must have shape (n_times, n_channels) with n_channels = len(ch_names) = "
            f"{len(names)}; got shape {data.shape}. Pass samples-first data (transpose if needed)."
        )
    if not np.all(np.isfinite(data)):
        raise InputError(
            "data_uv contains NaN or infinite values; EDF can store finite numbers only."
        )
    per_record = sfreq * record_duration_s
    if sfreq <= 0 or abs(per_record - round(per_record)) > 1e-9:
        raise InputError(
            f"sfreq * record_duration_s must be a positive integer (samples per record); got "
            f"{sfreq!r} Hz * {record_duration_s!r} s. Choose a record duration that fits."
        )
    per_record = int(round(per_record))
    if data.shape[0] == 0 or data.shape[0] % per_record:
        raise InputError(
            f"the number of samples must be a positive multiple of {per_record} (whole "
            f"{record_duration_s:g} s records); got {data.shape[0]}. Trim or pad the data."
        )
    for name in names:
        if not name.isascii() or len(name) > 16:
            raise InputError(f"EDF channel labels are ASCII, at most 16 characters; got {name!r}.")
    peak = float(np.max(np.abs(data)))
    if physical_range_uv is None:
        physical_range_uv = max(800.0, 100.0 * math.ceil(peak / 100.0))
    elif peak > physical_range_uv:
        raise InputError(
            f"data reach {peak:.1f} uV, beyond the physical range +-{physical_range_uv:g} uV; "
            "widen physical_range_uv or leave it unset (data-driven)."
        )
    start = start_datetime if start_datetime is not None else _DEFAULT_START
    signals = [
        edfio.EdfSignal(
            data[:, i],
            sampling_frequency=float(sfreq),
            label=name,
            physical_dimension="uV",
            physical_range=(-float(physical_range_uv), float(physical_range_uv)),
            digital_range=(int(digital_range[0]), int(digital_range[1])),
        )
        for i, name in enumerate(names)
    ]
    edf = edfio.Edf(
        signals,
        recording=edfio.Recording(startdate=start.date()),
        starttime=start.time().replace(microsecond=0),
        data_record_duration=float(record_duration_s),
    )
    edf.local_patient_identification = _header_text("patient_id", patient_id)
    if recording_id is not None:
        edf.local_recording_identification = _header_text("recording_id", recording_id)
    with atomic_open(path, "wb") as fh:
        _public_mode(fh)
        edf.write(cast(io.BufferedWriter, fh))  # a binary file opened by atomic_open
    return Path(path)


@dataclass(frozen=True)
class SummaryEntry:
    """One ``File Name:`` block of a CHB-MIT summary.

    Attributes
    ----------
    file_name : EDF file name (no folder), e.g. ``"chb00_01.edf"``.
    start_time : clock time the file starts.
    duration_s : file length [s]; the end time is written as start + duration, with hours
        >= 24 past midnight, as CHB-MIT does.
    seizures : ((start_s, end_s), ...) in whole seconds from the start of the file.
    """

    file_name: str
    start_time: _dt.time
    duration_s: float
    seizures: tuple[tuple[float, float], ...] = field(default=())


def _clock(seconds: int) -> str:
    h, rem = divmod(int(seconds), 3600)
    m, s = divmod(rem, 60)
    return f"{h:02d}:{m:02d}:{s:02d}"


def _whole(value: float, what: str) -> int:
    if not float(value).is_integer() or value < 0:
        raise InputError(
            f"{what} must be a non-negative whole number of seconds (CHB-MIT summaries use "
            f"integers); got {value!r}. Round it before writing."
        )
    return int(value)


def _entry(e: SummaryEntry | Mapping) -> SummaryEntry:
    if isinstance(e, SummaryEntry):
        return e
    return SummaryEntry(
        file_name=e["file_name"],
        start_time=e["start_time"],
        duration_s=e["duration_s"],
        seizures=tuple(tuple(s) for s in e.get("seizures", ())),
    )


def format_chbmit_summary(
    entries: Iterable[SummaryEntry | Mapping], *, sfreq: float, ch_names: Sequence[str]
) -> str:
    """Text of a CHB-MIT ``chbNN-summary.txt`` (same layout as the official files).

    One seizure is written ``Seizure Start Time: N seconds``; several as ``Seizure 1 Start
    Time: ...`` (the form of the later CHB-MIT patients). ``entries`` are
    :class:`SummaryEntry` or mappings with the same keys.
    """
    rate = f"{sfreq:g}"
    lines = [f"Data Sampling Rate: {rate} Hz", "*************************", ""]
    lines += ["Channels in EDF Files:", "**********************"]
    lines += [f"Channel {i}: {name}" for i, name in enumerate(ch_names, start=1)]
    for e in map(_entry, entries):
        t0 = e.start_time.hour * 3600 + e.start_time.minute * 60 + e.start_time.second
        lines += [
            "",
            f"File Name: {e.file_name}",
            f"File Start Time: {_clock(t0)}",
            f"File End Time: {_clock(t0 + _whole(e.duration_s, 'duration_s'))}",
            f"Number of Seizures in File: {len(e.seizures)}",
        ]
        for k, (start, end) in enumerate(e.seizures, start=1):
            tag = "Seizure" if len(e.seizures) == 1 else f"Seizure {k}"
            s, t = _whole(start, "seizure start"), _whole(end, "seizure end")
            if t <= s:
                raise InputError(f"seizure end ({t} s) must come after its start ({s} s).")
            lines += [f"{tag} Start Time: {s} seconds", f"{tag} End Time: {t} seconds"]
    return "\n".join(lines) + "\n"


def write_chbmit_summary(
    path: str | os.PathLike,
    entries: Iterable[SummaryEntry | Mapping],
    *,
    sfreq: float,
    ch_names: Sequence[str],
) -> Path:
    """Write :func:`format_chbmit_summary` to ``path`` atomically; returns ``path``."""
    text = format_chbmit_summary(entries, sfreq=sfreq, ch_names=ch_names)
    with atomic_open(path, "w", encoding="ascii", newline="\n") as fh:
        _public_mode(fh)
        fh.write(text)
    return Path(path)
