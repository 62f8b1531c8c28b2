"""Open any recording ``mne.io.read_raw`` reads, or an ``mne.io.BaseRaw``, with checks.

The format is chosen by the file name (an unknown suffix is read as EDF, whose header check
then says what is wrong):

========================  ===========  ==========================================================
suffix                    format       checks before or after MNE opens it
========================  ===========  ==========================================================
``.edf`` (and others)     EDF / EDF+   eegctl's header validation (:func:`~eegctl.io.edf.read_edf_header`:
                                       fields, ranges, size declared vs held); record onsets;
                                       opened without MNE (:mod:`~eegctl.io.edf_fast`) until
                                       samples are read
``.bdf``                  BDF / BDF+   the same, with 24-bit samples
``.gdf``                  GDF          ``GDF`` magic; size declared by the header vs held
``.vhdr``                 BrainVision  text header of bounded size; data file holds whole samples
``.set``                  EEGLAB       one trial (continuous data); ``.fdt`` holds the samples
``.fif``, ``.fif.gz``     FIF          MNE's tag checks
========================  ===========  ==========================================================

Every format then gets the same consistency checks (:mod:`eegctl.io.consistency`): one
sampling rate, no gap in the data, duplicated channels recognized by identical samples.
Only regular files are opened (a FIFO or a device is refused before anything is read).

Identifiers (EDF patient and recording fields, FIF/EEGLAB subject info and experimenter,
the BrainVision header comment, BIDS ``participants.tsv`` age and sex) go to
``RecordingInfo.identifiers``, which is never shown unless asked for.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import os
import re
import warnings
from pathlib import Path
from typing import Any

from eegctl.errors import InputError

from .consistency import (
    check_edf_continuity,
    check_edf_rates,
    check_gap_annotations,
    check_rates,
    data_duplicates,
)
from .edf import (
    CONTROL_CHARS,
    DUMMY_LABEL,
    NON_EEG_LABEL,
    ChannelInfo,
    RecordingInfo,
    info_from_reader,
    open_mne_raw,
    read_edf_header,
)
from .edf_fast import EDFReader, NeedsMNE, mne_view

__all__ = [
    "FORMATS", "RECORDING_SUFFIXES", "format_of", "is_recording_name", "find_recordings", "open_recording", "reopen",
]

FORMATS = {  # suffix -> format name
    ".edf": "EDF", ".bdf": "BDF", ".gdf": "GDF", ".vhdr": "BrainVision", ".set": "EEGLAB",
    ".fif": "FIF", ".fif.gz": "FIF",
}
RECORDING_SUFFIXES = tuple(FORMATS)
_MAX_TEXT_HEADER = 4 * 2**20  # a BrainVision .vhdr is a few kilobytes
_EEG_TYPES = {"eeg", "seeg", "ecog", "dbs"}


def format_of(path: str | os.PathLike) -> str:
    """The format eegctl reads ``path`` as (by its name; EDF when the suffix is unknown)."""
    name = Path(path).name.lower()
    for suffix, fmt in FORMATS.items():
        if name.endswith(suffix):
            return fmt
    return "EDF"


def is_recording_name(path: str | os.PathLike) -> bool:
    """Whether ``path`` is named like a recording eegctl reads (for folder and BIDS searches)."""
    return Path(path).name.lower().endswith(RECORDING_SUFFIXES)


def find_recordings(folder: str | os.PathLike) -> list[str]:
    """Absolute paths of the recordings under ``folder`` (recursive, sorted).

    A BIDS dataset (a folder with ``dataset_description.json``) gives its EEG recordings as
    mne-bids finds them, skipping ``sourcedata/`` and ``derivatives/``.
    """
    root = Path(folder)
    if (root / "dataset_description.json").is_file():
        from .bids import bids_recordings

        return [os.fspath(p) for p in bids_recordings(root)]
    return [str(p.resolve()) for p in sorted(root.rglob("*")) if is_recording_name(p) and p.is_file()]


def _single_recording(folder: Path) -> Path:
    """The one recording of a BIDS dataset folder (its root, or a folder inside it)."""
    from .bids import bids_recordings, find_bids_root

    root = find_bids_root(folder)
    if root is None:
        raise InputError(f"{os.fspath(folder)!r} is a folder, not a recording; give a recording file (or a BIDS "
                         "dataset folder), or run 'eegctl batch' on the folder.")
    here = folder.resolve()
    found = [p for p in bids_recordings(root) if p == here or here in p.parents]
    if len(found) != 1:
        names = ", ".join(p.name for p in found[:3]) + (" ..." if len(found) > 3 else "")
        raise InputError(f"the BIDS folder {folder.name!r} holds {len(found)} EEG recordings ({names or 'none'}); "
                         "give one recording, or run 'eegctl batch' on the folder.")
    return found[0]


def _regular_file(path: Path) -> None:
    if not path.exists():
        raise InputError(f"recording not found: {os.fspath(path)!r}; check the path.")
    if not path.is_file():
        raise InputError(
            f"{os.fspath(path)!r} is not a regular file; give the path of a recording (EDF, BDF, GDF, "
            "BrainVision .vhdr, EEGLAB .set or FIF)."
        )


def _is_base_raw(obj: Any) -> bool:
    return hasattr(obj, "get_data") and hasattr(obj, "info") and hasattr(obj, "n_times") and hasattr(obj, "annotations")


def open_recording(source: str | os.PathLike | Any) -> tuple[RecordingInfo, Any]:
    """Validate and open a recording: ``(RecordingInfo, reader)`` (samples not loaded).

    The reader is MNE's, except for an EDF/BDF: eegctl's :class:`~eegctl.io.edf_fast.EDFReader`
    (MNE is not imported until :func:`reopen` asks for the samples).

    Parameters
    ----------
    source : path or mne.io.BaseRaw
        A file of any format in the module table, or a recording already in memory.

    Raises
    ------
    InputError
        A missing or irregular file, a corrupt or inconsistent header, mixed sampling rates,
        a discontinuous recording, or a file MNE cannot read.
    """
    if _is_base_raw(source):
        info = _info_from_mne(source, None, "MNE Raw")
        return _finish(info, source), source
    path = Path(os.fspath(source))
    if path.is_dir():
        path = _single_recording(path)
    fmt = format_of(path)
    if fmt in ("EDF", "BDF"):
        header = read_edf_header(path)
        check_edf_rates(path, header)
        check_edf_continuity(path, header)
        try:
            raw = EDFReader(path, header)
        except NeedsMNE:  # outside what eegctl rebuilds: MNE decides
            raw = open_mne_raw(path, bdf=header.is_bdf)
        info = info_from_reader(path, header, raw)
    else:
        _regular_file(path)
        _check_header(path, fmt)
        raw = _read_mne(path, fmt)
        _check_after_open(path, fmt, raw)
        info = _info_from_mne(raw, path, fmt)
    return _finish(info, raw), raw


def reopen(info: RecordingInfo) -> Any:
    """The MNE raw of a recording already validated by :func:`open_recording` (the reader it
    kept, opened by MNE on first use, else the file opened again)."""
    if info.reader is not None:
        return mne_view(info.reader)
    fmt = format_of(info.path)
    if fmt in ("EDF", "BDF"):
        return open_mne_raw(info.path, bdf=info.file_format.startswith("BDF"))
    return _read_mne(info.path, fmt)


def _finish(info: RecordingInfo, raw: Any) -> RecordingInfo:
    name = info.path.name
    check_gap_annotations(name, info.annotations)
    extras = (getattr(raw, "_raw_extras", None) or [{}])[0]
    if info.file_format == "GDF":
        dur = extras.get("record_length")
        duration = float(dur[0] / dur[1]) if dur is not None and len(dur) == 2 and dur[1] else None
        check_rates(name, list(raw.ch_names), extras.get("n_samps"), duration)
    try:
        dups = data_duplicates(raw, info.ch_names)
    except InputError as exc:
        raise InputError(f"{name}: {exc}") from None
    channels = tuple(
        dataclasses.replace(c, duplicate_of=dups.get(c.name)) for c in info.channels
    )
    from .bids import participant_identifiers

    ids = dict(info.identifiers)
    ids.update(participant_identifiers(info.path))
    return dataclasses.replace(info, channels=channels, identifiers=ids)


def _check_header(path: Path, fmt: str) -> None:
    size = path.stat().st_size
    if fmt == "GDF":
        with open(path, "rb") as fh:
            magic = fh.read(8)
        if len(magic) < 8 or not magic.startswith(b"GDF"):
            raise InputError(f"{path.name} is not a GDF file (no 'GDF' version field); give a GDF recording.")
        if size < 256:
            raise InputError(f"{path.name}: the GDF header is truncated ({size} bytes).")
        with open(path, "rb") as fh:
            fixed = fh.read(256)
        v2 = magic[4:5] == b"2"  # GDF 2.x counts the header in 256-byte blocks, 1.x in bytes
        head = int.from_bytes(fixed[184:186], "little") * 256 if v2 else int.from_bytes(fixed[184:192], "little", signed=True)
        if head < 256 or size < head:
            raise InputError(
                f"{path.name}: the GDF header declares {head} header bytes but the file holds {size}; the file "
                "is truncated or corrupt. Re-copy or re-export the recording."
            )
    elif fmt == "BrainVision":
        if size > _MAX_TEXT_HEADER:
            raise InputError(f"{path.name}: {size} bytes is too large for a BrainVision header (.vhdr); give the .vhdr file.")
        with open(path, "rb") as fh:
            first = fh.read(64)
        if b"Brain Vision" not in first and b"BrainVision" not in first:
            raise InputError(
                f"{path.name} is not a BrainVision header (its first line should name the 'Brain Vision "
                "Data Exchange Header File'); give the .vhdr file of the recording."
            )
    elif fmt == "EEGLAB" and size < 128:
        raise InputError(f"{path.name}: {size} bytes is too small for an EEGLAB .set file; the file is incomplete.")


def _read_mne(path: Path, fmt: str) -> Any:
    import mne

    readers = {
        "GDF": mne.io.read_raw_gdf, "BrainVision": mne.io.read_raw_brainvision,
        "EEGLAB": mne.io.read_raw_eeglab, "FIF": mne.io.read_raw_fif,
    }
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            raw = readers[fmt](path, preload=False, verbose="warning")
        except Exception as exc:  # MNE raises many types for corrupt files
            text = CONTROL_CHARS.sub("?", " ".join(str(exc).split()))[:300]
            raise InputError(f"{path.name}: MNE could not read this {fmt} file ({text}); re-export the recording.") from None
    for w in caught:  # MNE reads what it can of a cut FIF and only warns
        if re.search(r"invalid tag|truncat", str(w.message), re.I):
            raise InputError(
                f"{path.name}: the {fmt} file is truncated or corrupt ({CONTROL_CHARS.sub('?', str(w.message))[:200]}); "
                "re-copy or re-export the recording."
            )
    return raw


def _check_after_open(path: Path, fmt: str, raw: Any) -> None:
    """Sizes the header declares against what the files hold."""
    extras = (getattr(raw, "_raw_extras", None) or [{}])[0]
    if fmt == "GDF" and {"data_offset", "n_records", "bytes_tot"} <= set(extras):
        need = int(extras["data_offset"]) + int(extras["n_records"]) * int(extras["bytes_tot"])
        if path.stat().st_size < need:
            raise InputError(
                f"{path.name} is truncated: its header declares {int(extras['n_records'])} records ({need} "
                f"bytes) but the file holds {path.stat().st_size} bytes; re-copy or re-export the recording."
            )
    data = Path(raw.filenames[0]) if raw.filenames and raw.filenames[0] else None
    if data is None or data == path:
        return
    if not data.is_file():
        raise InputError(f"{data.name} (the data file of {path.name}) is not a regular file; give the recording's own data file.")
    if fmt == "BrainVision" and isinstance(extras.get("fmt"), str):
        width = {"short": 2, "int": 4, "single": 4, "double": 8}.get(extras["fmt"])
        if width and data.stat().st_size % (width * int(extras.get("orig_nchan", raw.info["nchan"]))):
            raise InputError(
                f"{data.name} (the data file of {path.name}) does not hold a whole number of samples; it is "
                "truncated. Re-copy or re-export the recording."
            )
    if fmt == "EEGLAB" and not extras.get("is_embedded", True):
        need = 4 * int(raw.info["nchan"]) * int(raw.n_times)
        if data.stat().st_size < need:
            raise InputError(
                f"{data.name} (the data file of {path.name}) holds {data.stat().st_size} bytes but the .set "
                f"declares {raw.n_times} samples of {raw.info['nchan']} channels ({need} bytes); it is truncated."
            )


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, (_dt.date, _dt.datetime)):
        return value.isoformat()
    if hasattr(value, "tolist"):
        return value.tolist()
    return value if isinstance(value, (str, int, float, bool)) or value is None else str(value)


def _identifiers(raw: Any, path: Path | None, fmt: str) -> dict:
    info = raw.info
    ids: dict = {}
    for key in ("subject_info", "experimenter", "description", "proj_name", "proj_id"):
        value = info.get(key)
        if value:
            ids[key] = _jsonable(value)
    if fmt == "BrainVision" and path is not None:
        text = path.read_text(encoding="latin-1", errors="replace")[:_MAX_TEXT_HEADER]
        comment = text.split("[Comment]", 1)[1].strip() if "[Comment]" in text else ""
        if comment:
            ids["header_comment"] = comment[:4000]
    return ids


def _info_from_mne(raw: Any, path: Path | None, fmt: str) -> RecordingInfo:
    """A RecordingInfo of a non-EDF recording (or an in-memory raw)."""
    if path is None:
        files = [f for f in (getattr(raw, "filenames", None) or []) if f]
        path = Path(files[0]) if files else Path("<in-memory recording>")
    sfreq = float(raw.info["sfreq"])
    if not (sfreq > 0 and sfreq < float("inf")):
        raise InputError(f"{path.name}: the sampling rate is {sfreq!r} Hz (expected a positive number).")
    if raw.n_times < 1:
        raise InputError(f"{path.name}: the recording holds no samples.")
    types = raw.get_channel_types()
    channels: list[ChannelInfo] = []
    dropped: list[str] = []
    for name, kind in zip(raw.ch_names, types, strict=True):
        if CONTROL_CHARS.search(name):
            raise InputError(
                f"{path.name}: the channel name {name!r} holds control characters; channel names are "
                "printable text only. Fix the name in the recording (re-export it)."
            )
        if DUMMY_LABEL.match(name):
            dropped.append(name)
            continue
        eeg = kind in _EEG_TYPES and not NON_EEG_LABEL.search(name)
        channels.append(ChannelInfo(name=name, label=name, kind="eeg" if eeg else "non-eeg"))
    if not channels:
        raise InputError(f"{path.name}: the recording has no usable channels.")
    ann = raw.annotations
    shift = float(raw.first_time) if ann.orig_time is not None else 0.0
    annotations = tuple((float(a["onset"]) - shift, float(a["duration"]), str(a["description"])) for a in ann)
    meas = raw.info["meas_date"]
    return RecordingInfo(
        path=path,
        sfreq=sfreq,
        n_times=int(raw.n_times),
        channels=tuple(channels),
        dropped=tuple(dropped),
        start_time=meas if isinstance(meas, _dt.datetime) else None,
        file_format=fmt,
        annotations=annotations,
        identifiers=_identifiers(raw, path if fmt != "MNE Raw" else None, fmt),
        reader=raw,
    )
