"""What MNE would say about an EDF/BDF, without importing MNE (``eegctl info`` in a blink).

``mne.io.read_raw_edf`` costs about 0.3 s of imports (scipy among them). For a file whose
header eegctl already validated, the names, sampling rate, length, start time and EDF+
annotations MNE gives are rebuilt here by the same rules, from the header bytes and the
annotation signal (read record by record, bounded by the file size eegctl checked). The rules
follow mne 1.13 (``mne/io/edf/edf.py``: ``_read_edf_header``, ``_get_info``,
``_read_segment_file``, ``_read_annotations_edf``; ``mne/_fiff/meas_info.py``:
``_unique_channel_names``; ``BaseRaw.set_annotations`` crops the annotations to the data).
``tests/unit/test_edf_fast.py`` compares every field with MNE's on every EDF/BDF at hand.

A file outside what is rebuilt here (channels at several rates, a channel named ``auto``,
annotations MNE cannot decode, ...) raises :class:`NeedsMNE`: the caller opens it with MNE,
which then gives its own answer, or its own error.

:class:`EDFReader` reads physical samples exactly as MNE computes them (for the duplicate
check) and opens the MNE reader only when :func:`mne_raw` is asked for (the samples of an
analysis): one MNE open per reader, however often the samples are read.
"""

from __future__ import annotations

import re
import string
from datetime import UTC, datetime, timedelta
from pathlib import Path
from typing import Any

import numpy as np

from .edf import EDFHeader

__all__ = ["NeedsMNE", "EDFReader", "mne_view"]

_TAL_NAMES = ("EDF Annotations", "BDF Annotations")
_STIM_NAMES = ("status", "trigger")
_CHUNK_BYTES = 10 * 1024 * 1024  # MNE's _EDF_CHUNK_BYTES: the TAL bytes are joined per chunk
_TAL = re.compile("([+-]\\d+\\.?\\d*)(\x15(\\d+\\.?\\d*))?(\x14.*?)\x14\x00")
_EPOCH = datetime.fromtimestamp(0, tz=UTC)


class NeedsMNE(Exception):  # noqa: N818 - a signal to the caller, not an error shown to anyone
    """The file is outside what this module rebuilds: open it with MNE."""


def _str(raw: bytes) -> str:  # MNE's _edf_str
    return raw.decode("latin-1").split("\x00")[0]


def unique_names(names: list[str]) -> list[str]:
    """MNE's ``_unique_channel_names`` (no length limit): duplicates get ``-0``, ``-1``, ..."""
    names = list(names)
    if len(set(names)) == len(names):
        return names
    seen: set[str] = set()
    dups = set()
    for n in names:
        if n in seen:
            dups.add(n)
        seen.add(n)
    for stem in dups:  # a set, iterated as MNE iterates it
        overlaps = [i for i, n in enumerate(names) if n == stem]
        for idx, ch_idx in enumerate(overlaps):
            for suffix in (idx, *string.ascii_lowercase):
                name = f"{stem}-{suffix}"
                if name not in names:
                    break
            if name in names:
                raise NeedsMNE("MNE refuses the duplicated names")
            names[ch_idx] = name
    return names


def _meas_date(fixed: bytes) -> datetime | None:
    """The start MNE reads: the EDF+ recording field's date (4-digit year), else the
    ``dd.mm.yy`` field (years < 85 are 20yy), with ``hh.mm.ss``; UTC."""
    rec = fixed[88:168].decode("latin-1").rstrip().split(" ")
    date: datetime | None = None
    if len(rec) == 5:
        try:
            date = datetime.strptime(rec[1], "%d-%b-%Y")
        except Exception:
            date = None
    if date is None:
        try:
            day, month, year = (int(x) for x in fixed[168:176].decode("latin-1").split("."))
            date = datetime(year + 2000 if year < 85 else year + 1900, month, day)
        except Exception:
            return None
    try:
        hour, minute, second = (int(x) for x in fixed[176:184].decode("latin-1").split("."))
    except Exception:
        hour, minute, second = 0, 0, 0
    try:
        return date.replace(hour=hour, minute=minute, second=second, tzinfo=UTC)
    except ValueError:
        raise NeedsMNE("MNE refuses the start time") from None


def _check_patient(fixed: bytes) -> None:
    """MNE parses ``key=value`` items of the EDF+ patient field and fails on ``a=b=c``."""
    items = fixed[8:88].decode("latin-1").rstrip().split(" ")
    for item in items[4:] if len(items) >= 4 else ():
        if "=" in item and item.count("=") != 1:
            raise NeedsMNE("MNE refuses the patient field")


class EDFReader:
    """An EDF/BDF as MNE would open it (names, rate, length, start, annotations), without MNE.

    Attributes
    ----------
    ch_names : list of str
        MNE's names of the signals (annotation signals left out, duplicates renamed).
    sfreq : float
    n_times : int
    meas_date : datetime or None
    annotations : tuple of (onset_s, duration_s, description)
    annotations_beyond : tuple of (onset_s, duration_s, description)
        Annotations that start after the end of the data (MNE's crop drops them silently).
    """

    def __init__(self, path: Path, header: EDFHeader) -> None:
        self.path = path
        self.is_bdf = header.is_bdf
        self._raw: Any = None
        if path.suffix[1:].lower() != ("bdf" if self.is_bdf else "edf"):  # MNE's reader refuses it
            raise NeedsMNE("a suffix MNE's reader does not take")
        with open(path, "rb") as fh:
            fixed = fh.read(256)
            sig = fh.read(256 * len(header.labels))
        ns = len(header.labels)

        def fields(base: int, width: int) -> list[bytes]:
            return [sig[base * ns + width * i: base * ns + width * (i + 1)] for i in range(ns)]

        try:
            _check_patient(fixed)
            sig[224 * ns:].decode()  # MNE decodes the signals' reserved fields as UTF-8
            self.meas_date = _meas_date(fixed)
            names = [raw.strip().decode("latin-1") for raw in fields(0, 16)]
            self._tal = [i for i, n in enumerate(names) if n in _TAL_NAMES]
            sel = [i for i in range(ns) if i not in self._tal]
            if not sel:
                raise NeedsMNE("no signal besides annotations")
            self.ch_names = unique_names([names[i] for i in sel])
            if "auto" in self.ch_names:  # MNE's stim_channel="auto" then fails
                raise NeedsMNE("a channel named 'auto'")
            low = [n.lower() for n in self.ch_names]
            stim = {low.index(s) for s in _STIM_NAMES if s in low}
            units = [u.strip().decode("latin-1") for u in fields(96, 8)]
            gains = np.array([1e-6 if u in ("\u03bcV", "\u00b5V", "\x83\xcaV", "uV") else 1e-3 if u == "mV" else 1.0
                              for u in units], float)[sel]
            pmin, pmax, dmin, dmax = (
                np.array([float(_str(f).replace(",", ".")) for f in fields(base, 8)])[sel] for base in (104, 112, 120, 128)
            )
            n_samps = np.array([int(_str(f)) for f in fields(216, 8)])
            duration = float(_str(fixed[244:252]))
        except NeedsMNE:
            raise
        except Exception as exc:  # anything MNE itself may stumble over
            raise NeedsMNE(str(exc)) from None
        spr = n_samps[sel]
        if len(set(spr.tolist())) != 1:  # MNE resamples the slower channels: its own business
            raise NeedsMNE("signals at several rates")
        prange, drange = pmax - pmin, dmax - dmin
        if not (np.all(np.isfinite(drange)) and np.all(drange != 0) and np.all(prange != 0)):
            raise NeedsMNE("a zero calibration range")
        self._cal = prange / drange
        self._offsets = pmin - dmin * self._cal
        for i in stim:  # MNE reads stim channels as integers
            gains[i] = 1.0
            if self.is_bdf:
                self._cal[i], self._offsets[i] = 1.0, 0.0
        self._gains, self._stim = gains, sorted(stim)
        self._sel, self._n_samps = sel, n_samps
        self._spr = int(spr[0])
        self._bps = header.bytes_per_sample
        self._record_bytes = self._bps * int(n_samps.sum())
        self._offset = header.header_bytes
        records = (header.file_size - header.header_bytes) // self._bps // int(n_samps.sum())
        self.n_records = int(records)  # MNE infers the count from the size when they differ
        self.sfreq = self._spr * 1.0 / (duration if duration != 0 else 1.0)
        self.n_times = self.n_records * self._spr
        self.annotations_beyond: tuple[tuple[float, float, str], ...] = ()
        self.annotations = self._annotations() if self._tal else ()

    # -- samples ---------------------------------------------------------------------------

    def _records(self, first: int, count: int) -> np.ndarray:
        """Digital samples of records ``[first, first + count)``: ``(count, samples per record)``."""
        with open(self.path, "rb") as fh:
            fh.seek(self._offset + first * self._record_bytes)
            raw = np.frombuffer(fh.read(count * self._record_bytes), np.uint8)
        if raw.size != count * self._record_bytes:
            raise OSError("the file is shorter than its header declares")
        if not self.is_bdf:
            return raw.view("<i2").reshape(count, -1)
        b = raw.reshape(-1, 3).astype(np.int32)
        out = b[:, 0] | (b[:, 1] << 8) | (b[:, 2] << 16)
        out = (out << 8) >> 8  # sign-extend bit 23
        return out.reshape(count, -1)

    def _tal_bytes(self) -> bytes:
        n_per = max(_CHUNK_BYTES // self._record_bytes, 1)
        starts = np.concatenate([[0], np.cumsum(self._n_samps)])
        out = bytearray()
        for first in range(0, self.n_records, n_per):
            count = min(n_per, self.n_records - first)
            with open(self.path, "rb") as fh:
                fh.seek(self._offset + first * self._record_bytes)
                block = np.frombuffer(fh.read(count * self._record_bytes), np.uint8).reshape(count, -1)
            for ci in self._tal:
                out += block[:, starts[ci] * self._bps: starts[ci + 1] * self._bps].tobytes()
        return bytes(out)

    def get_data(self, picks: list[str], start: int = 0, stop: int | None = None) -> np.ndarray:
        """Physical samples (volts) of ``picks`` over ``[start, stop)``, as MNE's ``get_data``."""
        stop = self.n_times if stop is None else min(stop, self.n_times)
        idx = [self.ch_names.index(p) for p in picks]
        first, last = start // self._spr, -(-stop // self._spr)
        block = self._records(first, last - first)
        starts = np.concatenate([[0], np.cumsum(self._n_samps)])
        out = np.empty((len(idx), stop - start))
        lo = start - first * self._spr
        for row, i in enumerate(idx):
            ci = self._sel[i]
            flat = block[:, starts[ci]: starts[ci + 1]].reshape(-1)[lo: lo + stop - start]
            x = np.multiply(flat, self._cal[i], out=out[row])
            x += self._offsets[i]
            x *= self._gains[i]
            if i in self._stim:
                out[row] = np.bitwise_and(out[row].astype(int), 2**17 - 1)
        return out

    # -- annotations -----------------------------------------------------------------------

    def _annotations(self) -> tuple[tuple[float, float, str], ...]:
        """The TALs as ``raw.annotations`` holds them (after MNE's crop to the data span)."""
        try:
            triggers = _TAL.findall(self._tal_bytes().decode("utf8"))
        except UnicodeDecodeError:
            raise NeedsMNE("annotations MNE cannot decode") from None
        events: dict[str, list] = {}
        offset = 0.0
        for k, ev in enumerate(triggers):
            onset = float(ev[0]) + offset
            duration = float(ev[2]) if ev[2] else 0
            for description in ev[3].split("\x14")[1:]:
                if description:
                    if "@@" in description and description.split("@@")[1] in self.ch_names:
                        description, ch_name = description.split("@@")
                        key = f"{onset}_{duration}_{description}"
                    else:
                        ch_name = None
                        key = f"{onset}_{duration}_{description}"
                        if key in events:
                            key += f"_{k}"
                    if not (key in events and ch_name):
                        events[key] = [onset, duration, description]
                elif k == 0:
                    offset = -onset
        try:
            rows = sorted((float(o), float(d), i, t) for i, (o, d, t) in enumerate(events.values()))
            return tuple(self._crop([(o, d, t) for o, d, _, t in rows]))
        except (OverflowError, ValueError):
            raise NeedsMNE("annotation times MNE cannot place") from None

    def _crop(self, rows: list[tuple[float, float, str]]) -> list[tuple[float, float, str]]:
        """``Annotations.crop(0, end)`` as ``BaseRaw.set_annotations`` calls it (microsecond times)."""
        end = (self.n_times - 1) / self.sfreq + 1.0 / self.sfreq
        frac, whole = np.modf(end)
        stamp = np.round(np.array([whole, frac]) * [1, 1e6])
        tmax = _EPOCH + timedelta(seconds=int(stamp[0]), microseconds=int(stamp[1]))
        out = []
        for onset, duration, text in rows:
            a = timedelta(seconds=onset) + _EPOCH
            b = a + timedelta(seconds=duration)
            if a > tmax:
                self.annotations_beyond += ((onset, duration, text),)
                continue
            if b < _EPOCH:
                continue
            left, right = a < _EPOCH, b > tmax
            a, b = max(a, _EPOCH), min(b, tmax)
            out.append(((a - _EPOCH).total_seconds(), (b - a).total_seconds() if left or right else duration, text))
        return out

    # -- MNE, when the samples are needed ---------------------------------------------------

    def mne_raw(self) -> Any:
        """The MNE reader of the file (opened on first use, then kept)."""
        if self._raw is None:
            from .edf import open_mne_raw

            self._raw = open_mne_raw(self.path, bdf=self.is_bdf)
        return self._raw


def mne_view(reader: Any) -> Any:
    """The MNE raw behind ``reader`` (an :class:`EDFReader`, or already an MNE raw)."""
    return reader.mne_raw() if isinstance(reader, EDFReader) else reader
