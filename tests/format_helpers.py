"""Recordings in other formats and layouts for the io tests, written with MNE's own writers,
edfio, or by hand from the format specification (importable as ``tests.format_helpers``)."""

from __future__ import annotations

import datetime as dt
from pathlib import Path

import edfio
import numpy as np


def read_mne(path: Path, *, valid_date: bool = True):
    """The EDF read by MNE, preloaded (meas_date moved into FIF's range when asked)."""
    import mne

    raw = mne.io.read_raw_edf(path, preload=True, verbose="error")
    if valid_date and raw.info["meas_date"] is not None:
        raw.set_meas_date(raw.info["meas_date"].replace(year=2000))  # CHB-MIT's is 2076
    return raw


def convert(edf: Path, folder: Path, fmt: str) -> Path:
    """``edf`` converted with MNE's writers: "fif" (double), "brainvision" or "eeglab"."""
    import mne

    raw = read_mne(edf)
    stem = edf.stem
    if fmt == "fif":
        out = folder / f"{stem}_raw.fif"
        raw.save(out, fmt="double", overwrite=True, verbose="error")
        return out
    out = folder / (f"{stem}.vhdr" if fmt == "brainvision" else f"{stem}.set")
    mne.export.export_raw(out, raw, fmt=fmt, overwrite=True, verbose="error")
    return out


def _signal(x: np.ndarray, sfreq: float, label: str) -> edfio.EdfSignal:
    return edfio.EdfSignal(x, sampling_frequency=sfreq, label=label, physical_dimension="uV",
                           physical_range=(-800.0, 800.0), digital_range=(-32768, 32767))


def mixed_rate_edf(path: Path, seconds: int = 20) -> Path:
    """An EDF with FP1-F7 at 256 Hz and F7-T7 at 128 Hz (10 Hz sines)."""
    fast = 100 * np.sin(2 * np.pi * 10 * np.arange(256 * seconds) / 256)
    slow = 100 * np.sin(2 * np.pi * 10 * np.arange(128 * seconds) / 128)
    edfio.Edf([_signal(fast, 256, "FP1-F7"), _signal(slow, 128, "F7-T7")]).write(path)
    return path


def edf_plus(path: Path, seconds: int = 60, sfreq: float = 64.0,
             annotations: tuple[tuple[float, float | None, str], ...] = ()) -> Path:
    """An EDF+C (time-keeping TALs in every 1 s record) of two channels."""
    rng = np.random.default_rng(3)
    sig = [_signal(50 * rng.standard_normal(int(sfreq * seconds)), sfreq, lab) for lab in ("FP1-F7", "F7-T7")]
    anns = [edfio.EdfAnnotation(o, d, t) for o, d, t in annotations]
    edfio.Edf(sig, annotations=anns, starttime=dt.time(10, 0, 0)).write(path)
    return path


def with_gap(path: Path, *, from_record: int, gap_s: float, reserved: str = "EDF+D") -> Path:
    """Rewrite the record-onset TALs of an EDF+ so records from ``from_record`` on start
    ``gap_s`` later (a discontinuous recording), and set the reserved field."""
    buf = bytearray(path.read_bytes())
    ns = int(buf[252:256].decode())
    labels = [buf[256 + 16 * i: 256 + 16 * (i + 1)].decode().strip() for i in range(ns)]
    samples = [int(buf[256 + 216 * ns + 8 * i: 256 + 216 * ns + 8 * (i + 1)].decode()) for i in range(ns)]
    n_records = int(buf[236:244].decode())
    duration = float(buf[244:252].decode())
    ann = labels.index("EDF Annotations")
    head, rec = 256 * (ns + 1), 2 * sum(samples)
    off, width = 2 * sum(samples[:ann]), 2 * samples[ann]
    for k in range(from_record, n_records):
        start = head + k * rec + off
        old = bytes(buf[start: start + width])
        rest = old[old.index(b"\x14\x14\x00") + 3:] if b"\x14\x14\x00" in old else b""  # annotations kept
        tal = f"+{k * duration + gap_s:g}\x14\x14\x00".encode() + rest.rstrip(b"\x00")
        if len(tal) > width:
            raise ValueError(f"record {k}: the new onset does not fit the {width}-byte annotation signal")
        buf[start: start + width] = tal.ljust(width, b"\x00")
    buf[192:236] = reserved.encode().ljust(44)
    path.write_bytes(bytes(buf))
    return path


def bdf(path: Path, data: np.ndarray, sfreq: int, labels: list[str]) -> Path:
    """A BDF (24-bit samples) written by hand from the BioSemi specification.

    ``data`` (n_times, n_channels) in digital units (|x| < 2**23); physical = digital / 10 uV.
    """
    n, ns = data.shape
    n_rec = n // sfreq

    def f(text: str | bytes, width: int) -> bytes:
        raw = text.encode() if isinstance(text, str) else text
        return raw[:width].ljust(width)

    fixed = (b"\xffBIOSEMI" + f("X X X X", 80) + f("Startdate X X X X", 80) + f("01.01.00", 8) + f("10.00.00", 8)
             + f(str(256 * (ns + 1)), 8) + f("24BIT", 44) + f(str(n_rec), 8) + f("1", 8) + f(str(ns), 4))
    cols = [
        [f(lab, 16) for lab in labels], [f("", 80)] * ns, [f("uV", 8)] * ns,
        [f("-838860.8", 8)] * ns, [f("838860.7", 8)] * ns, [f("-8388608", 8)] * ns, [f("8388607", 8)] * ns,
        [f("", 80)] * ns, [f(str(sfreq), 8)] * ns, [f("", 32)] * ns,
    ]
    header = fixed + b"".join(b"".join(c) for c in cols)
    d = data[: n_rec * sfreq].astype("<i4").reshape(n_rec, sfreq, ns).transpose(0, 2, 1)
    b = np.ascontiguousarray(d.astype("<i4")).view(np.uint8).reshape(n_rec, ns, sfreq, 4)[..., :3]
    path.write_bytes(header + b.tobytes())
    return path


def gdf(path: Path, data: list[np.ndarray], samples_per_record: list[int], labels: list[str],
        n_records: int) -> Path:
    """A GDF 1.25 file (int16 samples, 1 s records) written by hand from the GDF specification.

    ``data[i]`` holds ``n_records * samples_per_record[i]`` digital values of channel ``i``
    (physical = digital / 10 uV). Channels may differ in rate (``samples_per_record``).
    """
    ns = len(labels)

    def f(text: str, width: int) -> bytes:
        return text.encode()[:width].ljust(width, b" ")

    fixed = (f("GDF 1.25", 8) + f("X X", 80) + f("X", 80) + f("2000010110000000", 16)
             + np.int64(256 * (ns + 1)).tobytes() + b"\x00" * 24 + b"\x00" * 20
             + np.int64(n_records).tobytes() + np.array([1, 1], "<u4").tobytes() + np.uint32(ns).tobytes())
    per = (b"".join(f(lab, 16) for lab in labels) + f("", 80) * ns + f("uV", 8) * ns
           + np.full(ns, -3276.8, "<f8").tobytes() + np.full(ns, 3276.7, "<f8").tobytes()
           + np.full(ns, -32768, "<i8").tobytes() + np.full(ns, 32767, "<i8").tobytes()
           + f("", 80) * ns + np.array(samples_per_record, "<i4").tobytes() + np.full(ns, 3, "<i4").tobytes()
           + b"\x00" * 32 * ns)
    body = b"".join(
        np.asarray(data[i][k * n: (k + 1) * n], "<i2").tobytes()
        for k in range(n_records) for i, n in enumerate(samples_per_record)
    )
    events = bytes([1, 0, 0, 0]) + np.uint32(0).tobytes()  # an empty event table (mode 1)
    path.write_bytes(fixed + per + body + events)
    return path
