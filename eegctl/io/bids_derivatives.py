"""``--bids-derivatives``: lay ``--out`` out as a BIDS derivatives dataset.

``--out`` gets a ``dataset_description.json`` (``DatasetType: derivative``, ``GeneratedBy``:
eegctl and its version, ``SourceDatasets``: the input dataset's DOI when it states one). Each
recording's outputs go to its BIDS folder (``sub-<label>/[ses-<label>/]eeg/``) under the source
entities, with ``desc-<run label>`` naming the configuration (``desc-identify`` for the default,
``desc-identify<what differs><hash>`` else, as the plain layout's folder names) and a suffix per
file: ``_sde.json`` (the result), ``_sde.npz`` (its arrays), ``_report.html``; ``batch`` writes
one ``_sde.parquet`` of rows per recording. The entities are parsed with mne-bids.

Nothing is ever written into the input dataset: an ``--out`` inside it is refused, and so is an
``--out`` that already holds a dataset that is not a derivative.
"""

from __future__ import annotations

import json
import os
import re
import tempfile
from pathlib import Path

from eegctl.errors import InputError

from .atomic import write_text_atomic
from .bids import find_bids_root

__all__ = ["DerivativeName", "derivative_name", "desc_label", "check_derivatives_out", "write_dataset_description"]

FLAG = "--bids-derivatives"


class DerivativeName:
    """Where one recording's derivative files go: ``folder / f"{stem}_{suffix}{ext}"``."""

    def __init__(self, folder: Path, stem: str) -> None:
        self.folder = folder
        self.stem = stem

    def file(self, suffix: str, ext: str) -> Path:
        """``folder/<stem>_<suffix><ext>``, e.g. ``file("sde", ".json")``."""
        return self.folder / f"{self.stem}_{suffix}{ext}"

    def __repr__(self) -> str:
        return f"DerivativeName({os.fspath(self.folder)!r}, {self.stem!r})"


def desc_label(run_name: str) -> str:
    """A run folder name as a BIDS ``desc`` label (alphanumeric only): ``identify-a1b2`` -> ``identifya1b2``."""
    label = re.sub(r"[^0-9A-Za-z]", "", run_name)
    if not label:
        raise ValueError(f"run name {run_name!r} has no alphanumeric character")
    return label


def derivative_name(recording: str | os.PathLike[str], out: str | os.PathLike[str], run_name: str) -> DerivativeName:
    """The derivative location of ``recording`` in the derivatives dataset ``out``.

    Raises
    ------
    InputError
        If the recording is not named like a BIDS recording (``sub-<label>_..._eeg.<ext>``).
    """
    from mne_bids import get_bids_path_from_fname

    path = Path(recording)
    if not path.name.startswith("sub-"):
        raise InputError(
            f"{FLAG} needs a BIDS recording (a file named sub-<label>_..._eeg.<ext> inside a BIDS "
            f"dataset), got {path.name!r}; drop {FLAG} to write the plain layout."
        )
    try:
        bp = get_bids_path_from_fname(path, check=False, verbose=False)
        stem = bp.copy().update(description=desc_label(run_name), suffix=None, extension=None, datatype=None,
                                check=False).basename
    except (ValueError, RuntimeError) as exc:
        raise InputError(f"{FLAG}: cannot read the BIDS entities of {path.name!r} ({exc}).") from None
    datatype = path.parent.name if path.parent.name in ("eeg", "ieeg", "meg") else "eeg"
    parts = [f"sub-{bp.subject}"] + ([f"ses-{bp.session}"] if bp.session else []) + [datatype]
    root = Path(out).resolve()
    folder = root.joinpath(*parts)
    if root not in folder.parents:
        raise InputError(f"{FLAG}: refusing to write outside the output folder {root}: {folder}")
    return DerivativeName(folder, stem)


def check_derivatives_out(out: str | os.PathLike[str], recordings: list[str]) -> Path | None:
    """Refuse an ``--out`` inside an input dataset or holding a non-derivative dataset.

    Returns the input dataset's root (of the first recording inside one), for
    :func:`write_dataset_description`.
    """
    root = Path(out).resolve()
    source = None
    for rec in recordings:
        src = find_bids_root(rec)
        if src is None:
            continue
        source = source or src
        if root == src or src in root.parents:
            raise InputError(
                f"{FLAG}: --out {os.fspath(out)!r} lies inside the input BIDS dataset {os.fspath(src)!r}, and eegctl "
                "never writes into its input; give a folder outside it (e.g. --out "
                f"{os.fspath(src.parent / (src.name + '-eegctl'))!r})."
            )
    desc = root / "dataset_description.json"
    if desc.is_file():
        try:
            kind = json.loads(desc.read_text(encoding="utf-8")).get("DatasetType", "raw")
        except (OSError, UnicodeDecodeError, json.JSONDecodeError, AttributeError):
            kind = None
        if kind != "derivative":
            raise InputError(
                f"{FLAG}: --out {os.fspath(out)!r} already holds a dataset_description.json that is not a "
                "BIDS derivative (a raw dataset?); give an empty folder or an eegctl derivatives folder."
            )
    return source


def write_dataset_description(out: str | os.PathLike[str], source: Path | None, version: str) -> Path:
    """Write ``out/dataset_description.json`` (with mne-bids, then atomically into place)."""
    from mne_bids import make_dataset_description

    source_datasets = None
    if source is not None:
        try:
            doi = json.loads((source / "dataset_description.json").read_text(encoding="utf-8")).get("DatasetDOI")
        except (OSError, UnicodeDecodeError, json.JSONDecodeError, AttributeError):
            doi = None
        if isinstance(doi, str) and doi:
            source_datasets = [{"DOI": doi}]
    generated_by = [{"Name": "eegctl", "Version": version,
                     "Description": "Kramers-Moyal SDE identification and S-NGRC control of EEG channels"}]
    with tempfile.TemporaryDirectory() as tmp:
        make_dataset_description(path=tmp, name="eegctl derivatives", dataset_type="derivative",
                                 generated_by=generated_by, source_datasets=source_datasets, overwrite=True,
                                 verbose=False)
        text = (Path(tmp) / "dataset_description.json").read_text(encoding="utf-8")
    return write_text_atomic(Path(out) / "dataset_description.json", text)
