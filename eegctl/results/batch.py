"""The results of ``eegctl batch`` (kind ``"batch"``): Parquet rows and the cohort ``result.json``.

- :class:`BatchRow`: one Parquet row, a recording x channel x regime (``window``,
  ``pre-ictal``, ``ictal``; control: ``window`` only), flattened from a typed
  :class:`~eegctl.results.identify.IdentifyResult` (:func:`identify_rows`) or
  :class:`~eegctl.results.control.ControlResult` (:func:`control_row`).
- :class:`BatchResult`: the cohort ``OUT/batch/result.json`` (schema_version 2)::

      {kind, schema_version, eegctl_version, config, input: null, provenance,
       inputs: [str], run: BatchRun, recordings: [RecordingOutcome], failures: [Failure]}

  The rows themselves stay in ``OUT/batch/<run.results_dir>/*.parquet`` (one file per
  recording, named in ``recordings[].results_file``).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar, Literal

from .base import SCHEMA_VERSION, Result, register
from .control import ControlResult
from .identify import NO_ONSET, IdentifyResult, SeriesFit

__all__ = [
    "ROW_SCHEMA_VERSION", "REGIMES", "DIAGNOSTIC_NUMBERS", "DIAGNOSTIC_TEXT", "BatchRow", "identify_rows",
    "control_row", "RecordingOutcome", "Failure", "Counts", "BatchRun", "BatchResult", "upgrade_v1",
]

ROW_SCHEMA_VERSION = 2
"""Version of the Parquet row layout (part of the config hash: a new layout recomputes)."""

REGIMES = ("window", "pre-ictal", "ictal", "none")
"""Row regimes: the analysis window, its pre-ictal and ictal parts (``--regimes``), and ``none``:
regimes were asked for but no seizure onset is known inside the window (one row per channel, the
reason in ``skipped``, no numbers; never counted as pre-ictal or ictal)."""
DIAGNOSTIC_NUMBERS = (
    "negative_g2_fraction", "collapse_fraction", "blowup_fraction", "collapse_time_s", "blowup_time_s",
    "log_growth_per_sample", "wasserstein", "wasserstein_rel", "kde_overlap", "acf1_data", "acf1_model",
    "residual_skew", "residual_excess_kurtosis", "residual_normaltest_p",
)
"""Diagnostics copied into a row as numbers (:class:`~eegctl.results.identify.FitDiagnostics`)."""
DIAGNOSTIC_TEXT = ("verdict", "behaviour", "residual_verdict")

Scalar = float | int | str | bool | None


@dataclass(frozen=True)
class BatchRow:
    """One row of a batch's Parquet files: a recording x channel x regime.

    Attributes
    ----------
    recording, recording_name : str
        The input as given (path or URL) and its file name.
    channel, regime, stage : str
        Channel label; ``"window"``, ``"pre-ictal"`` or ``"ictal"``; ``"identify"`` or ``"control"``.
    sha256, config_hash : str or None
        The input file's hash and the hash of everything that changes the rows.
    skipped : str or None
        Why this channel / regime has no model (then no numbers).
    estimator, other_estimator : str or None
        The estimator of the model and of the comparison fit.
    f_equation, g2_equation : str or None
        The identified drift and squared diffusion.
    dt : float or None
        Sampling interval of the modelled series, s.
    window_start_s, window_stop_s, onset_s : float or None
        Analysis window and seizure onset, s from the start of the recording.
    window_clipped : bool or None
        The analysis window did not fit the recording and was clipped to it.
    drift, diffusion, other_drift, other_diffusion : tuple of float
        Polynomial coefficients (columns ``drift_c0``, ``drift_c1``, ...).
    drift_alpha, diffusion_alpha, drift_rmse_train, ... : float or None
        The Lasso penalties and RMSEs of the model.
    diagnostics : dict of str to scalar
        :data:`DIAGNOSTIC_TEXT` and :data:`DIAGNOSTIC_NUMBERS` of the simulation diagnostics.
    extra : dict of str to scalar
        Stage-specific columns (control: ``noise_mode``, ``ngrc_*``, ``control_*``).
    """

    recording: str
    recording_name: str
    channel: str
    regime: str
    stage: str
    sha256: str | None
    config_hash: str
    skipped: str | None = None
    estimator: str | None = None
    other_estimator: str | None = None
    f_equation: str | None = None
    g2_equation: str | None = None
    dt: float | None = None
    window_start_s: float | None = None
    window_stop_s: float | None = None
    onset_s: float | None = None
    window_clipped: bool | None = None
    drift: tuple[float, ...] = ()
    diffusion: tuple[float, ...] = ()
    other_drift: tuple[float, ...] = ()
    other_diffusion: tuple[float, ...] = ()
    drift_alpha: float | None = None
    diffusion_alpha: float | None = None
    drift_rmse_train: float | None = None
    drift_rmse_test: float | None = None
    diffusion_rmse_train: float | None = None
    diffusion_rmse_test: float | None = None
    diagnostics: dict[str, Scalar] = field(default_factory=dict)
    extra: dict[str, Scalar] = field(default_factory=dict)

    def record(self) -> dict[str, Scalar]:
        """The flat column -> value mapping of the Parquet row."""
        out: dict[str, Scalar] = {}
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if f.name in ("drift", "diffusion", "other_drift", "other_diffusion"):
                out.update({f"{f.name}_c{k}": c for k, c in enumerate(value)})
            elif f.name in ("diagnostics", "extra"):
                out.update(value)
            else:
                out[f.name] = value
        return out


def _fit_fields(fit: SeriesFit) -> dict[str, Any]:
    d = fit.diagnostics
    return {
        "estimator": fit.estimator, "dt": fit.dt, "f_equation": fit.equations[0], "g2_equation": fit.equations[1],
        "drift": fit.drift.coef, "diffusion": fit.diffusion.coef,
        "drift_alpha": fit.drift.alpha, "diffusion_alpha": fit.diffusion.alpha,
        "drift_rmse_train": fit.drift.rmse_train, "drift_rmse_test": fit.drift.rmse_test,
        "diffusion_rmse_train": fit.diffusion.rmse_train, "diffusion_rmse_test": fit.diffusion.rmse_test,
        "other_estimator": fit.other.estimator, "other_drift": fit.other.drift.coef,
        "other_diffusion": fit.other.diffusion.coef,
        "diagnostics": {k: getattr(d, k) for k in (*DIAGNOSTIC_TEXT, *DIAGNOSTIC_NUMBERS)},
    }


def identify_rows(result: IdentifyResult, *, recording: str, config_hash: str) -> list[BatchRow]:
    """Rows of an identify result: one per channel x regime (window, pre-ictal, ictal).

    Skipped channels and regimes get a row with the reason in ``skipped`` and no numbers. A
    channel whose window holds no known seizure onset gets no pre-ictal / ictal rows but one
    row of regime ``none`` (reason :data:`~eegctl.results.identify.NO_ONSET`): a reader who
    filters ``regime == "ictal"`` gets only ictal rows.
    """
    base: dict[str, Any] = {"recording": recording, "recording_name": Path(recording).name, "config_hash": config_hash,
            "stage": "identify", "sha256": result.input.sha256 if result.input else None}
    rows = []
    for name, ch in result.channels.items():
        where: dict[str, Any] = {"window_start_s": ch.window.start_s, "window_stop_s": ch.window.stop_s,
                                 "onset_s": ch.window.onset_s, "window_clipped": ch.window.clipped}
        rows.append(BatchRow(**base, **where, channel=name, regime="window", **_fit_fields(ch)))
        if ch.regimes is None:
            continue
        fits = ch.regimes.fits()
        if all(part is None for part in fits.values()) and set(ch.regimes.skipped.values()) == {NO_ONSET}:
            rows.append(BatchRow(**base, **where, channel=name, regime="none", skipped=NO_ONSET))
            continue
        for label, part in fits.items():
            if part is not None:
                rows.append(BatchRow(**base, **where, channel=name, regime=label, **_fit_fields(part)))
            else:
                reason = ch.regimes.skipped.get(label, "not fitted")
                rows.append(BatchRow(**base, **where, channel=name, regime=label, skipped=reason))
    for name, reason in result.skipped.items():
        rows.append(BatchRow(**base, channel=name, regime="window", skipped=str(reason)))
    return rows


def _scalars(obj: Any, prefix: str) -> dict[str, Scalar]:
    """The scalar fields of a dataclass as ``<prefix><field>`` columns (lists are left out)."""
    out: dict[str, Scalar] = {}
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        if isinstance(value, int | float | str | bool) or value is None:
            out[f"{prefix}{f.name}"] = value
    return out


def control_row(result: ControlResult, *, recording: str, config_hash: str) -> BatchRow:
    """The row of a control result (one channel, regime ``window``)."""
    m = result.model
    return BatchRow(
        recording=recording, recording_name=Path(recording).name, channel=result.channel, regime="window",
        stage="control", sha256=result.input.sha256 if result.input else None, config_hash=config_hash,
        estimator=m.estimator, f_equation=m.equations[0], g2_equation=m.equations[1], dt=result.phases.dt,
        window_start_s=result.phases.window_start_s, drift=tuple(m.drift_coef), diffusion=tuple(m.diffusion_coef),
        diagnostics={"verdict": m.verdict},
        extra={"noise_mode": result.noise_mode, **_scalars(result.ngrc, "ngrc_"), **_scalars(result.control, "control_")},
    )


# --------------------------------------------------------------------------- the cohort result
@dataclass(frozen=True)
class RecordingOutcome:
    """What happened to one recording of a batch.

    Attributes
    ----------
    path : str
        The recording (absolute path or URL).
    status : {"done", "skipped", "failed"}
        Computed now, already done with the same sha256 and config, or failed.
    seconds : float
        Wall time of the task on its worker, s; ``cpu_seconds`` the worker process's CPU time.
    n_rows : int
        Rows written (or kept, when skipped).
    error, stage : str or None
        Why and where it failed (``"read"``, ``"identify"``, ``"control"``, ``"worker"``, ``"write"``).
    worker : str or None
        The Dask worker that ran it; ``peak_rss_mb`` that worker process's peak memory so far, MiB.
    results_file : str or None
        The Parquet file name (done or skipped).
    sha256 : str or None
        The input file's hash.
    window_clipped : bool
        The analysis window did not fit the recording and was clipped (rows computed now).
    warnings : tuple of str
        The recording's sampling warnings (identify stage; :mod:`eegctl.preprocess.sampling`).
    """

    path: str
    status: Literal["done", "skipped", "failed"]
    seconds: float = 0.0
    cpu_seconds: float | None = None
    n_rows: int = 0
    error: str | None = None
    stage: str | None = None
    worker: str | None = None
    peak_rss_mb: float | None = None
    results_file: str | None = None
    sha256: str | None = None
    window_clipped: bool = False
    warnings: tuple[str, ...] = ()


@dataclass(frozen=True)
class Failure:
    """A failed recording (the rows of ``failures.csv``)."""

    path: str
    error: str | None
    stage: str | None


@dataclass(frozen=True)
class Counts:
    """Recordings per outcome, and in all."""

    done: int
    skipped: int
    failed: int
    total: int


@dataclass(frozen=True)
class BatchRun:
    """How the batch ran.

    Attributes
    ----------
    stage : str
        ``"identify"`` or ``"control"``.
    channels : list of str or None
        Channels asked for (None: every EEG channel).
    config_hash : str
        Hash of what changes the rows (rows of another hash are not this batch's).
    scheduler : str
        The Dask scheduler address, or ``"embedded LocalCluster"``; ``n_workers`` its workers.
    force : bool
        Recomputed recordings already done.
    seconds : float
        Wall time of the whole batch, s; ``started`` its start (ISO 8601, local time).
    counts : Counts
    results_dir : str
        Folder of the Parquet files, relative to the result.json.
    row_schema_version : int
        :data:`ROW_SCHEMA_VERSION` of the rows.
    """

    stage: str
    channels: list[str] | None
    config_hash: str
    scheduler: str
    n_workers: int
    force: bool
    seconds: float
    started: str
    counts: Counts
    results_dir: str
    row_schema_version: int


@dataclass(frozen=True)
class BatchResult(Result):
    """The cohort result of ``eegctl batch`` (``OUT/batch/result.json``)."""

    KIND: ClassVar[str] = "batch"
    inputs: list[str]
    run: BatchRun
    recordings: list[RecordingOutcome]
    failures: list[Failure]


def upgrade_v1(data: dict[str, Any]) -> dict[str, Any]:
    """A version-1 batch result (eegctl <= 0.1) in the version-2 layout.

    Version 1 had ``input: {inputs, n_recordings}`` (now ``inputs``; the count is
    ``run.counts.total``) and the run in ``batch`` (now ``run``).
    """
    out = {k: v for k, v in data.items() if k not in ("input", "batch")}
    return {**out, "schema_version": SCHEMA_VERSION, "inputs": list(data["input"]["inputs"]), "run": data["batch"]}


register(BatchResult, upgrade_v1)
