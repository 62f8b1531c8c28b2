"""The Parquet rows of a batch: one file per recording, typed rows (:class:`BatchRow`) as columns.

Each file carries a manifest in its metadata (key ``eegctl.batch``: input sha256, config hash,
stage, timings), which lets a rerun skip a recording already done with the same file and
configuration.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

from eegctl.io.paths import safe_name
from eegctl.results.batch import DIAGNOSTIC_NUMBERS, DIAGNOSTIC_TEXT, ROW_SCHEMA_VERSION, BatchRow

from .config import config_to_dict
from .eeg_config import EEGConfig

if TYPE_CHECKING:
    import pandas as pd
    import pyarrow as pa

__all__ = ["MANIFEST_KEY", "config_hash", "results_file_name", "rows_table", "read_manifest", "read_batch_results"]

MANIFEST_KEY = b"eegctl.batch"


def config_hash(config: EEGConfig, stage: str, channels: list[str] | None) -> str:
    """Short hash of everything that changes a recording's rows (config, stage, channels)."""
    blob = {"rows": ROW_SCHEMA_VERSION, "stage": stage, "channels": list(channels) if channels else None,
            "config": config_to_dict(config)}
    return hashlib.sha256(json.dumps(blob, sort_keys=True, default=str).encode()).hexdigest()[:16]


def results_file_name(path: str) -> str:
    """Parquet file name of a recording: safe stem + hash of the full path (stems may repeat)."""
    stem = Path(path.split("://", 1)[-1]).name.rsplit(".", 1)[0]
    return f"{safe_name(stem)}-{hashlib.sha1(path.encode()).hexdigest()[:8]}.parquet"


def _columns(degree: int) -> tuple[list[str], list[str]]:
    """(text columns, float columns) of the row schema."""
    coefs = [f"{p}_c{k}" for p in ("drift", "diffusion", "other_drift", "other_diffusion") for k in range(degree + 1)]
    text = ["recording", "recording_name", "channel", "regime", "skipped", "estimator", "other_estimator",
            "f_equation", "g2_equation", *DIAGNOSTIC_TEXT, "sha256", "config_hash", "stage"]
    floats = ["dt", "window_start_s", "window_stop_s", "onset_s", *coefs, "drift_alpha", "diffusion_alpha",
              "drift_rmse_train", "drift_rmse_test", "diffusion_rmse_train", "diffusion_rmse_test", *DIAGNOSTIC_NUMBERS]
    return text, floats


def rows_table(rows: list[BatchRow], degree: int, manifest: dict[str, Any]) -> pa.Table:
    """The Parquet table of one recording's rows: the fixed columns of ``degree`` in a fixed
    order and type (text, float), stage-specific columns after them, the manifest in the metadata."""
    import pandas as pd
    import pyarrow as pa

    text, floats = _columns(degree)
    fixed = [pa.field(c, pa.string()) for c in text] + [pa.field(c, pa.float64()) for c in floats]
    known = set(text) | set(floats)
    records = [r.record() for r in rows]
    extra_cols = list(dict.fromkeys(c for r in records for c in r if c not in known))
    frame = pd.DataFrame(records)
    for c in text:
        frame[c] = frame[c].astype(object).where(frame[c].notna(), None) if c in frame else None
    for c in floats:
        frame[c] = pd.to_numeric(frame[c], errors="coerce").astype(float) if c in frame else float("nan")
    schema = pa.schema(fixed + [pa.field(c, pa.infer_type(frame[c].tolist())) for c in extra_cols])
    table = pa.Table.from_pandas(frame[text + floats + extra_cols], preserve_index=False, schema=schema)
    return table.replace_schema_metadata({**(table.schema.metadata or {}), MANIFEST_KEY: json.dumps(manifest).encode()})


def read_manifest(parquet_path: str | os.PathLike[str]) -> dict[str, Any] | None:
    """The manifest stored in a results file's metadata; None if absent or unreadable."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    try:
        meta = pq.read_schema(parquet_path).metadata or {}
        manifest: dict[str, Any] = json.loads(meta[MANIFEST_KEY])
        return manifest
    except (OSError, KeyError, ValueError, pa.ArrowException):
        return None


def read_batch_results(out: str | os.PathLike[str]) -> pd.DataFrame:
    """The rows of a batch folder (``OUT/batch...``), or of every batch folder under ``OUT``, or of
    a BIDS derivatives ``OUT`` (each row carries its ``config_hash``); file by file, so differing
    schemas concatenate."""
    import pandas as pd

    root = Path(out)
    files = (sorted((root / "results").glob("*.parquet")) or sorted(root.glob("batch*/results/*.parquet"))
             or sorted(root.glob("sub-*/**/*_sde.parquet")))  # the BIDS derivatives layout
    frames = [pd.read_parquet(p) for p in files]
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()
