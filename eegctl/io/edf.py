"""Reading EDF/EDF+ and BDF/BDF+ recordings (MNE is imported here and in :mod:`eegctl.io.formats`,
only when samples are read: the header and annotations come from :mod:`eegctl.io.edf_fast`).

Above this module every array is samples-first, ``(n_times, n_channels)``, in microvolts.

CHB-MIT quirks handled here:

- the duplicated ``T8-P8`` label: both channels are kept; MNE renames them ``T8-P8-0`` and
  ``T8-P8-1`` and eegctl exposes those names (``T8-P8`` selects ``T8-P8-0``). The second is
  flagged ``duplicate_of="T8-P8-0"`` when its samples are identical
  (:func:`eegctl.io.consistency.data_duplicates`; a label alone proves nothing).
- dummy channels labelled ``-`` (or empty) are dropped.
- non-EEG channels (ECG, VNS, EMG, ...) are exposed but left out of the default channel set.

The header is validated before MNE (or eegctl's reader) touches the file, so a truncated file or one whose header
declares more data than it holds is rejected before any large allocation.
"""

from __future__ import annotations

import logging
import os
import re
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import Any

import numpy as np

from eegctl.errors import InputError

__all__ = [
    "CONTROL_CHARS",
    "DUMMY_LABEL",
    "NON_EEG_LABEL",
    "ChannelInfo",
    "EDFHeader",
    "RecordingInfo",
    "Recording",
    "info_from_reader",
    "open_mne_raw",
    "read_edf_header",
    "read_info",
    "read_recording",
]

logger = logging.getLogger("eegctl")

#: Labels of channels that are not EEG (left out of the default channel set).
NON_EEG_LABEL = re.compile(r"(ECG|EKG|VNS|EMG|EOG|RESP|PHOTIC|PULSE|SPO2|STATUS|TRIGGER|LOC|ROC|EVENT)", re.I)
#: Labels of the dummy channels CHB-MIT writes as "-" (dropped).
DUMMY_LABEL = re.compile(r"^[-.\s]*$")
_MAX_SIGNALS = 4096
_BDF_VERSION = b"\xffBIOSEMI"
ANNOTATION_LABELS = ("EDF Annotations", "BDF Annotations")


@dataclass(frozen=True)
class ChannelInfo:
    """One channel as eegctl exposes it.

    Attributes
    ----------
    name : str
        The name eegctl uses (MNE's, with duplicates suffixed ``-0``, ``-1``).
    label : str
        The label in the EDF header.
    kind : {"eeg", "non-eeg"}
        ``"non-eeg"`` channels (ECG, VNS, ...) are not in the default set.
    duplicate_of : str or None
        Name of the earlier channel with identical samples
        (:func:`eegctl.io.consistency.data_duplicates`), whatever the labels.
    """

    name: str
    label: str
    kind: str = "eeg"
    duplicate_of: str | None = None


@dataclass(frozen=True)
class EDFHeader:
    """The fields of an EDF header that eegctl checks (units as in the file)."""

    version: str
    patient: str
    recording: str
    start: str
    header_bytes: int
    reserved: str
    n_records: int
    record_duration: float
    labels: tuple[str, ...]
    n_samples: tuple[int, ...]
    file_size: int
    bytes_per_sample: int = 2  # 3 for BDF

    @property
    def is_bdf(self) -> bool:
        return self.bytes_per_sample == 3

    @property
    def is_edf_plus(self) -> bool:
        return self.reserved.startswith(("EDF+", "BDF+"))

    @property
    def record_bytes(self) -> int:
        return self.bytes_per_sample * sum(self.n_samples)


@dataclass(frozen=True)
class RecordingInfo:
    """What a recording holds, read from its header (no samples are read).

    Attributes
    ----------
    path : Path
    sfreq : float
        Sampling rate in Hz of the exposed channels.
    n_times : int
        Samples per channel.
    channels : tuple of ChannelInfo
        Exposed channels (dummy channels dropped).
    dropped : tuple of str
        Header labels of dropped dummy channels.
    start_time : datetime or None
        Recording start (from the header).
    file_format : str
        ``"EDF"``, ``"EDF+"``, ``"BDF"``, ``"BDF+"``, ``"GDF"``, ``"BrainVision"``,
        ``"EEGLAB"``, ``"FIF"`` or ``"MNE Raw"`` (an in-memory ``mne.io.BaseRaw``).
    annotations : tuple of (onset_s, duration_s, description)
        The file's annotations (EDF+ TALs, markers, events; empty for plain EDF), within the data.
    annotations_beyond : tuple of (onset_s, duration_s, description)
        EDF+/BDF+ annotations that start after the end of the data (MNE drops them); a seizure
        among them is an error (:func:`eegctl.io.annotations.find_seizures`), never ignored.
    identifiers : dict
        Header fields that may identify a person (patient, recording, subject info, BIDS
        participant age and sex). Never shown by default.
    reader : mne.io.BaseRaw, eegctl.io.edf_fast.EDFReader or None
        The reader opened for the header (no samples loaded): for an EDF/BDF eegctl's own,
        which opens MNE once when samples are first read; for other formats MNE's; or the
        in-memory recording given instead of a path. :func:`read_recording` reads from it
        instead of opening the file again (not compared).
    """

    path: Path
    sfreq: float
    n_times: int
    channels: tuple[ChannelInfo, ...]
    dropped: tuple[str, ...] = ()
    start_time: datetime | None = None
    file_format: str = "EDF"
    annotations: tuple[tuple[float, float, str], ...] = ()
    annotations_beyond: tuple[tuple[float, float, str], ...] = ()
    identifiers: dict = field(default_factory=dict)
    reader: Any = field(default=None, repr=False, compare=False)

    @property
    def duration_s(self) -> float:
        return self.n_times / self.sfreq

    @property
    def ch_names(self) -> list[str]:
        return [c.name for c in self.channels]

    @property
    def default_channels(self) -> list[str]:
        """EEG channels (non-EEG ones excluded)."""
        return [c.name for c in self.channels if c.kind == "eeg"]


@dataclass(frozen=True)
class Recording:
    """Samples of some channels over a time span.

    Attributes
    ----------
    data : ndarray, shape (n_times, n_channels)
        Amplitudes in microvolts, samples-first.
    sfreq : float
        Sampling rate in Hz.
    ch_names : tuple of str
    first_s : float
        Time in seconds (from the start of the file) of ``data[0]``.
    info : RecordingInfo
    """

    data: np.ndarray
    sfreq: float
    ch_names: tuple[str, ...]
    first_s: float
    info: RecordingInfo

    @property
    def times(self) -> np.ndarray:
        """Times in seconds from the start of the file, shape (n_times,)."""
        return self.first_s + np.arange(self.data.shape[0]) / self.sfreq


def _field(raw: bytes, what: str, path: Path) -> str:
    try:
        return raw.decode("ascii").strip()
    except UnicodeDecodeError:
        raise InputError(
            f"{path.name}: EDF header field {what!r} is not ASCII; the file is corrupt or not an EDF "
            "file. Re-export it as EDF/EDF+."
        ) from None


def _number(text: str, what: str, path: Path, kind=int):
    try:
        value = kind(text)
    except ValueError:
        raise InputError(
            f"{path.name}: EDF header field {what!r} should be a number, got {text!r}; the file is "
            "corrupt. Re-export it as EDF/EDF+."
        ) from None
    if kind is float and not np.isfinite(value):
        raise InputError(f"{path.name}: EDF header field {what!r} is not finite ({text!r}).")
    return value


#: Control characters, replaced by "?" in any text from an input file.
CONTROL_CHARS = re.compile(r"[\x00-\x1f\x7f]")


def _label(raw: bytes, index: int, path: Path) -> str:
    """A signal label: printable ASCII (the EDF rule); trailing NUL padding is tolerated.

    Control characters (terminal escapes, newlines, tabs) are refused: labels are shown on
    terminals and in reports, and a label must never carry instructions to either.
    """
    text = _field(raw.rstrip(b"\x00"), "label", path)
    if CONTROL_CHARS.search(text):
        raise InputError(
            f"{path.name}: the label of signal {index + 1} ({text!r}) holds control characters; EDF "
            "labels are printable ASCII only. Fix the label in the recording's header (re-export it)."
        )
    return text


def _printable(raw: bytes) -> str:
    """A free-text header field (patient, recording) decoded with control characters replaced."""
    return CONTROL_CHARS.sub("?", raw.decode("ascii", "replace")).strip()


def read_edf_header(path: str | os.PathLike) -> EDFHeader:
    """Read and validate the EDF header of ``path``.

    Raises
    ------
    InputError
        If the file is missing, not EDF, its header is inconsistent, or it holds less data
        than the header declares (truncated).
    """
    path = Path(path)
    if not path.exists():
        raise InputError(f"recording not found: {os.fspath(path)!r}; check the path.")
    if not path.is_file():
        raise InputError(f"{os.fspath(path)!r} is not a file; give the path of an .edf recording.")
    size = path.stat().st_size
    with open(path, "rb") as fh:
        fixed = fh.read(256)
        if len(fixed) < 256 or fixed[:8] not in (b"0       ", _BDF_VERSION):
            raise InputError(
                f"{path.name} is not an EDF file (no EDF header: expected the version field '0' in "
                "the first 8 bytes, or BDF's '\\xffBIOSEMI'); give an EDF, EDF+ or BDF recording."
            )
        bytes_per_sample = 3 if fixed[:8] == _BDF_VERSION else 2
        header_bytes = _number(_field(fixed[184:192], "header bytes", path), "header bytes", path)
        n_records = _number(_field(fixed[236:244], "number of records", path), "number of records", path)
        duration = _number(_field(fixed[244:252], "record duration", path), "record duration", path, float)
        ns = _number(_field(fixed[252:256], "number of signals", path), "number of signals", path)
        if not 1 <= ns <= _MAX_SIGNALS:
            raise InputError(f"{path.name}: EDF header declares {ns} signals (expected 1..{_MAX_SIGNALS}); the file is corrupt.")
        if header_bytes != 256 * (ns + 1):
            raise InputError(
                f"{path.name}: EDF header size field says {header_bytes} bytes but {ns} signals need "
                f"{256 * (ns + 1)}; the file is corrupt."
            )
        if n_records < 1:
            raise InputError(
                f"{path.name}: EDF header declares {n_records} data records (expected >= 1); the file "
                "is empty, or was not closed by the recorder. Re-export it."
            )
        if duration <= 0:
            raise InputError(
                f"{path.name}: EDF record duration is {duration} s (expected > 0); the file is corrupt."
            )
        sig = fh.read(256 * ns)
        if len(sig) < 256 * ns:
            raise InputError(f"{path.name}: the EDF header is truncated ({size} bytes); the file is incomplete.")
    labels = tuple(_label(sig[16 * i : 16 * (i + 1)], i, path) for i in range(ns))
    off = 216 * ns
    n_samples = tuple(
        _number(_field(sig[off + 8 * i : off + 8 * (i + 1)], "samples per record", path), "samples per record", path)
        for i in range(ns)
    )
    if any(n < 1 for n in n_samples):
        raise InputError(f"{path.name}: a signal declares fewer than 1 sample per record; the file is corrupt.")
    for what, base, kind in (("physical minimum", 104, float), ("physical maximum", 112, float),
                             ("digital minimum", 120, int), ("digital maximum", 128, int)):
        vals = [_number(_field(sig[base * ns + 8 * i : base * ns + 8 * (i + 1)], what, path), what, path, kind) for i in range(ns)]
        if what.endswith("minimum"):
            lows = vals
        elif any(hi == lo for hi, lo in zip(vals, lows, strict=True)):
            raise InputError(
                f"{path.name}: a signal has a {what.split()[0]} range of zero width; the file is corrupt."
            )
    header = EDFHeader(
        version="0" if bytes_per_sample == 2 else "BIOSEMI",
        patient=_printable(fixed[8:88]),
        recording=_printable(fixed[88:168]),
        start=fixed[168:184].decode("ascii", "replace"),
        header_bytes=header_bytes,
        reserved=fixed[192:236].decode("ascii", "replace").strip(),
        n_records=n_records,
        record_duration=duration,
        labels=labels,
        n_samples=n_samples,
        file_size=size,
        bytes_per_sample=bytes_per_sample,
    )
    expected = header_bytes + n_records * header.record_bytes
    if size < expected:
        raise InputError(
            f"{path.name} is truncated: its header declares {n_records} records ({expected} bytes) but "
            f"the file holds {size} bytes; re-copy or re-export the recording."
        )
    return header


def open_mne_raw(path: Path, bdf: bool = False):
    import warnings

    import mne

    reader, kind = (mne.io.read_raw_bdf, "BDF") if bdf else (mne.io.read_raw_edf, "EDF")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            return reader(path, preload=False, verbose="error")
        except Exception as exc:  # MNE raises many types for corrupt files
            raise InputError(f"{path.name}: MNE could not read this {kind} ({exc}); re-export the recording.") from None


def info_from_reader(path: Path, header: EDFHeader, raw: Any) -> RecordingInfo:
    """The RecordingInfo of an EDF/BDF from its header and a reader: an MNE raw, or an
    :class:`eegctl.io.edf_fast.EDFReader` (names, rate, length, start and annotations as MNE's)."""
    names = list(raw.ch_names)
    labels = [lab for lab in header.labels if lab not in ANNOTATION_LABELS]
    if len(labels) != len(names):  # cannot map header labels to MNE names
        labels = names
    channels: list[ChannelInfo] = []
    dropped: list[str] = []
    for name, label in zip(names, labels, strict=True):
        if DUMMY_LABEL.match(label):
            dropped.append(label)
            continue
        kind = "non-eeg" if NON_EEG_LABEL.search(label) else "eeg"
        channels.append(ChannelInfo(name=name, label=label, kind=kind))
    if not channels:
        raise InputError(f"{path.name}: the recording has no usable channels (only dummy channels).")
    if hasattr(raw, "info"):  # MNE
        sfreq, meas = float(raw.info["sfreq"]), raw.info["meas_date"]
        annotations = tuple((float(a["onset"]), float(a["duration"]), str(a["description"])) for a in raw.annotations)
        beyond = _mne_annotations_beyond(path, raw.n_times / sfreq) if header.is_edf_plus else ()
    else:
        sfreq, meas, annotations, beyond = raw.sfreq, raw.meas_date, raw.annotations, raw.annotations_beyond
    return RecordingInfo(
        path=path,
        sfreq=sfreq,
        n_times=int(raw.n_times),
        channels=tuple(channels),
        dropped=tuple(dropped),
        start_time=meas if isinstance(meas, datetime) else None,
        file_format=("BDF" if header.is_bdf else "EDF") + ("+" if header.is_edf_plus else ""),
        annotations=annotations,
        annotations_beyond=tuple(beyond),
        identifiers={"patient": header.patient, "recording": header.recording},
        reader=raw,
    )


def _mne_annotations_beyond(path: Path, duration_s: float) -> tuple[tuple[float, float, str], ...]:
    """The EDF+ annotations MNE's reader cropped off: those starting after ``duration_s``."""
    import mne

    try:
        ann = mne.read_annotations(path)
    except Exception:  # noqa: BLE001 - MNE already read the file; what it cannot re-read is not there
        return ()
    return tuple((float(a["onset"]), float(a["duration"]), str(a["description"]))
                 for a in ann if float(a["onset"]) > duration_s)


def read_info(path: str | os.PathLike | Any) -> RecordingInfo:
    """Read what a recording holds from its header (validated), without reading its samples.

    ``path`` is any file ``mne.io.read_raw`` opens (EDF, BDF, GDF, BrainVision ``.vhdr``,
    EEGLAB ``.set``, FIF) or an ``mne.io.BaseRaw``; see :mod:`eegctl.io.formats` for the
    checks each format gets (a few short spans are read to recognize duplicated channels).
    """
    from .formats import open_recording

    return open_recording(path)[0]


def read_recording(
    path: str | os.PathLike | RecordingInfo,
    channels: list[str] | None = None,
    *,
    tmin: float | None = None,
    tmax: float | None = None,
    include_non_eeg: bool = False,
    units: str = "uV",
) -> Recording:
    """Read some channels over ``[tmin, tmax)`` seconds; only that part is read from disk.

    Parameters
    ----------
    path : path, mne.io.BaseRaw or RecordingInfo
        Any recording :func:`read_info` accepts.
    channels : list of str, optional
        Names as in :func:`eegctl.io.channels.resolve_channels`; default: the EEG channels.
    tmin, tmax : float, optional
        Span in seconds from the start of the file (default: the whole recording).
    units : {"uV", "V"}
        Microvolts (default, eegctl's unit above this module) or volts as stored by MNE
        (saves a pass over the data for callers that only need scale-free products).

    Returns
    -------
    Recording
        Samples-first data in ``units``.
    """
    from .channels import resolve_channels
    from .formats import open_recording, reopen

    info = path if isinstance(path, RecordingInfo) else open_recording(path)[0]
    raw = reopen(info)
    names = resolve_channels(info, channels, include_non_eeg=include_non_eeg)
    start = 0 if tmin is None else int(round(tmin * info.sfreq))
    stop = info.n_times if tmax is None else int(round(tmax * info.sfreq))
    start, stop = max(0, start), min(info.n_times, stop)
    if stop <= start:
        lo = "the start" if tmin is None else f"{tmin:.12g} s"
        hi = "the end" if tmax is None else f"{tmax:.12g} s"
        why = ("starts beyond the recording's end" if start >= info.n_times else
               "ends before the recording starts" if stop <= 0 else "is empty")
        raise InputError(
            f"{info.path.name}: the requested span from {lo} to {hi} {why} (the recording lasts "
            f"{info.duration_s:.12g} s); ask for a span inside [0, {info.duration_s:.12g}) s."
        )
    try:
        data = raw.get_data(picks=names, start=start, stop=stop, units=None if units == "V" else "uV")
    except Exception as exc:
        raise InputError(f"{info.path.name}: could not read samples ({exc}); the file may be corrupt.") from None
    return Recording(data=data.T, sfreq=info.sfreq, ch_names=tuple(names), first_s=start / info.sfreq, info=info)
