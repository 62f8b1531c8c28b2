"""Consistency checks every recording gets before eegctl reads its samples.

eegctl puts every channel on one time base and reads windows lazily. Two kinds of file break
that silently, so both are refused with one clear error, in every format:

- **mixed sampling rates** (one EDF/BDF/GDF signal at 256 Hz, another at 128 Hz): MNE
  resamples the slower channels per data block, and its lazy windowed read returns them
  shifted (mne-python #10635, PR #11549). Signals at other rates are not exposed silently:
  the file is refused, naming the channels at each rate.
- **discontinuous recordings**: EDF+D/BDF+D files whose data records do not follow each
  other (their time-keeping TALs show gaps), EDF+C files whose records claim to be
  continuous but are not, and recordings of other formats whose annotations mark a gap
  (FIF acquisition skips ``BAD_ACQ_SKIP``, concatenation ``EDGE boundary`` /
  ``BAD boundary``, EEGLAB ``boundary`` events, a BrainVision ``New Segment`` after the
  start). Seizure times and windows would otherwise be placed in the wrong data time.

Duplicated channels are also recognized here by identical samples, not only by identical
header labels (a copy converted by MNE carries ``T8-P8-0`` / ``T8-P8-1``).
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from eegctl.errors import InputError

from .edf import ANNOTATION_LABELS, DUMMY_LABEL, EDFHeader

__all__ = ["check_edf_rates", "check_edf_continuity", "check_rates", "check_gap_annotations", "data_duplicates"]

_TAL_ONSET = re.compile(rb"^([+-]\d+(?:\.\d*)?)\x14")
_GAP_MARKS = re.compile(r"^(bad_acq_skip|edge boundary|bad boundary|boundary)$", re.I)
_NEW_SEGMENT = re.compile(r"^new segment", re.I)
_PROBE = 512  # samples per probe span for the duplicate check
_CHUNK = 1 << 18  # samples per channel per read when confirming a duplicate


def _rate_error(name: str, by_rate: dict[float, list[str]]) -> InputError:
    parts = "; ".join(
        f"{rate:g} Hz: {', '.join(chs[:6])}{' ...' if len(chs) > 6 else ''}"
        for rate, chs in sorted(by_rate.items(), reverse=True)
    )
    return InputError(
        f"{name}: channels are sampled at different rates ({parts}); eegctl reads recordings whose "
        "channels share one sampling rate (a windowed read would shift the slower channels). "
        "Resample the recording to one rate, or export only the channels at one rate."
    )


def check_edf_rates(path: Path, header: EDFHeader) -> None:
    """Refuse an EDF/BDF whose signals (annotation signals aside) differ in rate.

    Dummy channels count: MNE puts every signal on the fastest rate, so a dummy at 512 Hz
    beside EEG at 256 Hz would make MNE interpolate the EEG (and shift it in windows).
    """
    by_rate: dict[float, list[str]] = {}
    for label, n in zip(header.labels, header.n_samples, strict=True):
        if label in ANNOTATION_LABELS:
            continue
        by_rate.setdefault(n / header.record_duration, []).append(repr(label) if DUMMY_LABEL.match(label) else label)
    if len(by_rate) > 1:
        raise _rate_error(path.name, by_rate)


def check_rates(name: str, ch_names: Sequence[str], n_samps: Any, duration: float | None) -> None:
    """Refuse a recording whose per-channel samples per block (GDF) differ."""
    if n_samps is None:
        return
    counts = np.asarray(n_samps).ravel()
    if counts.size != len(ch_names) or np.unique(counts).size <= 1:
        return
    by_rate: dict[float, list[str]] = {}
    for ch, n in zip(ch_names, counts.tolist(), strict=True):
        by_rate.setdefault(float(n) / (duration or 1.0), []).append(ch)
    raise _rate_error(name, by_rate)


def check_edf_continuity(path: Path, header: EDFHeader) -> None:
    """Check that the data records of an EDF+/BDF+ follow each other without gaps.

    Each record's first TAL gives its onset; record ``k`` must start ``k`` record durations
    after record 0 (within half a sample of the fastest signal). A file without a time-keeping
    TAL in some record is refused as well: its data time cannot be checked.
    """
    if not header.is_edf_plus:
        return
    try:
        ann = next(i for i, lab in enumerate(header.labels) if lab in ANNOTATION_LABELS)
    except StopIteration:
        raise InputError(
            f"{path.name}: the header says {header.reserved[:5]} but the file has no annotation "
            "signal to keep time; the file is corrupt. Re-export it."
        ) from None
    bps = header.bytes_per_sample
    offset = bps * sum(header.n_samples[:ann])
    width = bps * header.n_samples[ann]
    rate = max(n / header.record_duration for n in header.n_samples)
    tol = max(0.5 / rate, 1e-6)
    first: float | None = None
    with open(path, "rb") as fh:
        for k in range(header.n_records):
            fh.seek(header.header_bytes + k * header.record_bytes + offset)
            m = _TAL_ONSET.match(fh.read(min(width, 64)))
            if m is None:
                raise InputError(
                    f"{path.name}: data record {k + 1} has no time-keeping annotation (EDF+ TAL); the "
                    "record onsets cannot be checked. Re-export the recording."
                )
            onset = float(m.group(1))
            if first is None:
                first = onset
            expected = first + k * header.record_duration
            if abs(onset - expected) > tol:
                kind = "discontinuous (EDF+D)" if header.reserved.startswith(("EDF+D", "BDF+D")) else (
                    "marked continuous but its records are not")
                raise InputError(
                    f"{path.name}: the recording is {kind}: data record {k + 1} starts at "
                    f"{onset - first:g} s, not {expected - first:g} s (a gap of {onset - expected:g} s). "
                    "eegctl does not analyse across gaps; export the continuous parts as separate files."
                )


def check_gap_annotations(name: str, annotations: Sequence[tuple[float, float, str]]) -> None:
    """Refuse a recording whose annotations mark a gap in the data (module docstring)."""
    for onset, _duration, text in annotations:
        if _GAP_MARKS.match(text.strip()) or (_NEW_SEGMENT.match(text.strip()) and onset > 0):
            raise InputError(
                f"{name}: the recording is discontinuous: an annotation {text.strip()!r} at {onset:g} s "
                "marks a gap or a new segment in the data. eegctl does not analyse across gaps; export "
                "the continuous parts as separate files."
            )


def _probe_spans(n_times: int) -> list[tuple[int, int]]:
    if n_times <= 3 * _PROBE:
        return [(0, n_times)]
    mid = n_times // 2
    return [(0, _PROBE), (mid - _PROBE // 2, mid + _PROBE // 2), (n_times - _PROBE, n_times)]


def data_duplicates(raw: Any, names: Sequence[str]) -> dict[str, str]:
    """Channels whose samples are identical to an earlier channel's: ``{later: earlier}``.

    Three short spans (start, middle, end) of every channel are compared first; candidate
    pairs are then compared over the whole recording in chunks. Constant channels (flat, e.g.
    all zero) are not matched: they carry no data to duplicate.
    """
    names = list(names)
    if len(names) < 2:
        return {}
    n_times = int(raw.n_times)
    spans = _probe_spans(n_times)
    try:
        probe = np.concatenate([raw.get_data(picks=names, start=a, stop=b) for a, b in spans], axis=1)
    except Exception as exc:
        raise InputError(f"could not read samples ({exc}); the file may be corrupt.") from None
    groups: dict[bytes, list[int]] = {}
    for i, row in enumerate(probe):
        if not np.all(np.isfinite(row)) or np.ptp(row) == 0:
            continue
        groups.setdefault(row.tobytes(), []).append(i)
    out: dict[str, str] = {}
    for members in groups.values():
        if len(members) < 2:
            continue
        first = names[members[0]]
        for j in members[1:]:
            if _identical(raw, first, names[j], n_times):
                out[names[j]] = first
    return out


def _identical(raw: Any, a: str, b: str, n_times: int) -> bool:
    for start in range(0, n_times, _CHUNK):
        block = raw.get_data(picks=[a, b], start=start, stop=min(n_times, start + _CHUNK))
        if not np.array_equal(block[0], block[1]):
            return False
    return True
