"""Batch runs: many recordings on Dask distributed, resumable, with a cohort report.

One task per recording runs on a Dask cluster (an embedded ``LocalCluster`` by default, one
single-threaded worker process per core, or an existing cluster given by its scheduler
address). Each worker reads one recording at a time, only the channels asked for and only the
analysis window (:func:`eegctl.pipeline.identify.run_identify` does that), and returns a few
kilobytes of flattened rows; the driver writes them as one Parquet file per recording,
atomically, as each finishes::

    OUT/batch/results/<recording>-<hash of its path>.parquet   one row per channel x regime
    OUT/batch/failures.csv                                     path, error, stage
    OUT/batch/result.json + report.html                        the cohort (kind "batch")

Each Parquet file carries a manifest in its metadata (key ``eegctl.batch``: input sha256,
config hash, stage, timings). A rerun skips a recording whose manifest has the current config
hash and whose file still has the same sha256 (checked on the worker), unless ``force``.
Per-recording ``report.html`` files are not written (``report=False`` in the tasks): they
would dominate the run time of a large batch; ``eegctl identify`` renders one on demand.
"""

from __future__ import annotations

import contextlib
import glob
import hashlib
import json
import logging
import os
import resource
import sys
import tempfile
import threading
import time
import warnings
from collections.abc import Callable, Iterable, Iterator
from dataclasses import asdict, dataclass, field
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from eegctl import __version__
from eegctl.errors import EegctlError, InputError, ModelError, check_option
from eegctl.io import read_info
from eegctl.io.atomic import atomic_open, write_json_atomic
from eegctl.io.formats import find_recordings, is_recording_name
from eegctl.io.paths import output_dir, safe_name

from .config import config_to_dict
from .eeg_config import EEGConfig
from .provenance import file_sha256, provenance

__all__ = [
    "STAGES", "REGIMES", "DEGENERATE_VERDICTS", "RecordingOutcome", "BatchResult",
    "expand_inputs", "config_hash", "process_recording", "identify_rows", "run_batch",
    "read_batch_results", "read_manifest",
]

logger = logging.getLogger("eegctl")

STAGES = ("identify", "control")
REGIMES = ("window", "pre-ictal", "ictal")
DEGENERATE_VERDICTS = ("collapses", "blows up")
ROW_SCHEMA_VERSION = 1
MANIFEST_KEY = b"eegctl.batch"
_DIAG_NUMBERS = (
    "negative_g2_fraction", "collapse_fraction", "blowup_fraction", "collapse_time_s", "blowup_time_s",
    "log_growth_per_sample", "wasserstein", "wasserstein_rel", "kde_overlap", "acf1_data", "acf1_model",
    "residual_skew", "residual_excess_kurtosis", "residual_normaltest_p",
)
_DIAG_TEXT = ("verdict", "behaviour", "residual_verdict")
_ONE_AT_A_TIME = threading.Lock()  # a worker with several threads still holds one recording at a time


@dataclass(frozen=True)
class RecordingOutcome:
    """What happened to one recording of a batch.

    status: "done" (computed now), "skipped" (already done with the same sha256 and config) or
    "failed"; stage: where it failed ("read", "identify", "control", "worker", "write");
    seconds: wall time of the task on its worker [s]; cpu_seconds: CPU time of the worker
    process during the task [s]; peak_rss_mb: peak resident memory of
    the worker process so far [MiB]; results_file: the Parquet file name (done/skipped).
    """

    path: str
    status: str
    seconds: float = 0.0
    cpu_seconds: float | None = None
    n_rows: int = 0
    error: str | None = None
    stage: str | None = None
    worker: str | None = None
    peak_rss_mb: float | None = None
    results_file: str | None = None
    sha256: str | None = None


@dataclass(frozen=True)
class BatchResult:
    """Where a batch wrote its outputs and what happened to each recording."""

    out_dir: Path
    results_dir: Path
    result_path: Path
    report_path: Path | None
    failures_path: Path
    outcomes: tuple[RecordingOutcome, ...]
    seconds: float
    n_workers: int
    scheduler: str
    counts: dict = field(default_factory=dict)

    @property
    def exit_code(self) -> int:
        """0 when every recording is done or skipped, 1 when some failed."""
        return 1 if self.counts.get("failed") else 0


# -- inputs, hashes, manifests -------------------------------------------------------------------
def _is_url(s: str) -> bool:
    return "://" in s and not s.startswith("file://")


def expand_inputs(inputs: Iterable[str | os.PathLike]) -> list[str]:
    """Recordings named by paths, folders and glob patterns.

    A folder is searched recursively for every format eegctl reads (``*.edf``, ``*.bdf``,
    ``*.vhdr``, ...; :func:`eegctl.io.formats.find_recordings`); a BIDS root gives its EEG
    recordings, without ``sourcedata/`` and ``derivatives/``.

    Local paths are made absolute (workers may run elsewhere: give paths on a shared
    filesystem). ``scheme://`` URLs (object stores, through fsspec) are kept as URLs.

    Raises
    ------
    InputError
        A path that does not exist, or a pattern or folder that matches no EDF file.
    """
    found: list[str] = []
    for item in inputs:
        s = os.fspath(item).removeprefix("file://")
        if _is_url(s):
            import fsspec

            fs, root = fsspec.core.url_to_fs(s)
            proto = s.split("://", 1)[0]
            hits = fs.glob(root) if glob.has_magic(root) else [root]
            matched = [f"{proto}://{h}" for h in sorted(hits) if is_recording_name(h)]
        elif glob.has_magic(s):
            matched = [str(Path(p).resolve()) for p in sorted(glob.glob(s, recursive=True)) if Path(p).is_file()]
        elif Path(s).is_dir():
            matched = find_recordings(s)
        elif Path(s).exists():
            matched = [str(Path(s).resolve())]
        else:
            raise InputError(f"recording not found: {s!r}; give an EDF file, a folder or a glob such as 'data/*.edf'.")
        if not matched:
            raise InputError(f"{s!r} matches no EDF recording (*.edf); check the pattern or folder.")
        found.extend(m for m in matched if m not in found)
    if not found:
        raise InputError("no recordings given; pass EDF files, folders or globs, e.g. eegctl batch 'data/*.edf'.")
    return found


def config_hash(config: EEGConfig, stage: str, channels: list[str] | None) -> str:
    """Short hash of everything that changes a recording's rows (config, stage, channels)."""
    blob = {"rows": ROW_SCHEMA_VERSION, "stage": stage, "channels": list(channels) if channels else None,
            "config": config_to_dict(config)}
    return hashlib.sha256(json.dumps(blob, sort_keys=True, default=str).encode()).hexdigest()[:16]


def results_file_name(path: str) -> str:
    """Parquet file name of a recording: safe stem + hash of the full path (stems may repeat)."""
    stem = Path(path.split("://", 1)[-1]).name.rsplit(".", 1)[0]
    return f"{safe_name(stem)}-{hashlib.sha1(path.encode()).hexdigest()[:8]}.parquet"


def read_manifest(parquet_path: str | os.PathLike) -> dict | None:
    """The manifest stored in a results file's metadata; None if absent or unreadable."""
    try:
        meta = pq.read_schema(parquet_path).metadata or {}
        return json.loads(meta[MANIFEST_KEY])
    except (OSError, KeyError, ValueError, pa.ArrowException):
        return None


def read_batch_results(out: str | os.PathLike) -> pd.DataFrame:
    """All rows under ``OUT/batch/results/`` (file by file, so differing schemas concatenate)."""
    folder = Path(out) / "batch" / "results"
    frames = [pd.read_parquet(p) for p in sorted(folder.glob("*.parquet"))]
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


# -- rows --------------------------------------------------------------------------------------
def _columns(degree: int) -> tuple[list[str], list[str]]:
    """(text columns, float columns) of the row schema."""
    coefs = [f"{p}_c{k}" for p in ("drift", "diffusion", "other_drift", "other_diffusion") for k in range(degree + 1)]
    text = ["recording", "recording_name", "channel", "regime", "skipped", "estimator", "other_estimator",
            "f_equation", "g2_equation", *_DIAG_TEXT, "sha256", "config_hash", "stage"]
    floats = ["dt", "window_start_s", "window_stop_s", "onset_s", *coefs, "drift_alpha", "diffusion_alpha",
              "drift_rmse_train", "drift_rmse_test", "diffusion_rmse_train", "diffusion_rmse_test", *_DIAG_NUMBERS]
    return text, floats


def _fit_fields(fit: dict) -> dict:
    row: dict = {"estimator": fit["estimator"], "dt": fit["dt"]}
    for part in ("drift", "diffusion"):
        for k, c in enumerate(fit[part]["coef"]):
            row[f"{part}_c{k}"] = c
        for key in ("alpha", "rmse_train", "rmse_test"):
            row[f"{part}_{key}"] = fit[part].get(key)
    other = fit.get("other_estimator") or {}
    if other:
        row["other_estimator"] = other.get("estimator")
        for part in ("drift", "diffusion"):
            for k, c in enumerate(other[part]["coef"]):
                row[f"other_{part}_c{k}"] = c
    eq = fit.get("equations") or [None, None]
    row["f_equation"], row["g2_equation"] = eq[0], eq[1]
    diag = fit.get("diagnostics") or {}
    row.update({k: diag.get(k) for k in (*_DIAG_TEXT, *_DIAG_NUMBERS)})
    return row


def identify_rows(result: dict, *, recording: str, config_hash: str) -> list[dict]:
    """Flatten an identify result into rows: one per channel x regime (window, pre-ictal, ictal).

    Skipped channels and regimes get a row with the reason in ``skipped`` and no numbers.
    """
    base = {"recording": recording, "recording_name": Path(recording).name, "sha256": result["input"]["sha256"],
            "config_hash": config_hash, "stage": "identify"}
    rows = []
    for name, ch in result["channels"].items():
        win = ch.get("window") or {}
        where = {"window_start_s": win.get("start_s"), "window_stop_s": win.get("stop_s"), "onset_s": win.get("onset_s")}
        rows.append({**base, **where, "channel": name, "regime": "window", **_fit_fields(ch)})
        regimes = ch.get("regimes")
        if not isinstance(regimes, dict):
            continue
        for label in ("pre-ictal", "ictal"):
            part = regimes.get(label, {"skipped": regimes.get("skipped", "not fitted")})
            if "drift" in part:
                rows.append({**base, **where, "channel": name, "regime": label, **_fit_fields(part)})
            else:
                rows.append({**base, **where, "channel": name, "regime": label, "skipped": str(part.get("skipped"))})
    for name, reason in result.get("skipped", {}).items():
        rows.append({**base, "channel": name, "regime": "window", "skipped": str(reason)})
    return rows


def _control_rows(path: str, channels: list[str] | None, cfg: EEGConfig, out: str, cfg_hash: str, sha: str) -> list[dict]:
    """Run the control pipeline per channel; a degenerate or unusable channel model gives a skipped row."""
    try:
        from .control import run_control
    except ImportError as exc:
        raise InputError("--stage control needs eegctl.pipeline.control, which this eegctl does not have yet.") from exc
    if not channels:
        raise InputError("--stage control needs the channel(s) to control: add --channel NAME (repeatable).")
    base = {"recording": path, "recording_name": Path(path).name, "regime": "window", "sha256": sha,
            "config_hash": cfg_hash, "stage": "control"}
    rows = []
    for name in channels:
        try:
            res = run_control(path, name, config=cfg, out=out, report=False).result
        except ModelError as exc:  # degenerate model: this channel only
            rows.append({**base, "channel": name, "skipped": " ".join(str(exc).split())})
            continue
        m = res["model"]
        row = {**base, "channel": res["channel"], "estimator": m.get("estimator"), "verdict": m.get("verdict"),
               "f_equation": (m.get("equations") or [None, None])[0], "g2_equation": (m.get("equations") or [None, None])[1],
               "noise_mode": res.get("noise_mode"), "dt": res["phases"]["dt"], "window_start_s": res["phases"]["window_start_s"]}
        for part in ("drift", "diffusion"):
            row.update({f"{part}_c{k}": c for k, c in enumerate(m[f"{part}_coef"])})
        row.update(_scalars(res.get("ngrc", {}), "ngrc_"))
        row.update(_scalars(res.get("control", {}), "control_"))
        rows.append(row)
    return rows


def _scalars(d: dict, prefix: str = "") -> dict:
    out: dict = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_scalars(v, f"{prefix}{k}_"))
        elif isinstance(v, int | float | str | bool) or v is None:
            out[f"{prefix}{k}".replace("-", "_").replace(".", "_")] = v
    return out


def _table(rows: list[dict], degree: int, manifest: dict) -> pa.Table:
    text, floats = _columns(degree)
    fixed = [pa.field(c, pa.string()) for c in text] + [pa.field(c, pa.float64()) for c in floats]
    known = set(text) | set(floats)
    extra = [c for r in rows for c in r if c not in known]
    frame = pd.DataFrame(rows)
    for c in text:
        frame[c] = frame[c].astype(object).where(frame[c].notna(), None) if c in frame else None
    for c in floats:
        frame[c] = pd.to_numeric(frame[c], errors="coerce").astype(float) if c in frame else float("nan")
    extra_cols = list(dict.fromkeys(extra))
    table = pa.Table.from_pandas(frame[text + floats + extra_cols], preserve_index=False,
                                 schema=pa.schema(fixed + [pa.field(c, pa.infer_type(frame[c].tolist())) for c in extra_cols]))
    return table.replace_schema_metadata({**(table.schema.metadata or {}), MANIFEST_KEY: json.dumps(manifest).encode()})


# -- the task (runs on a worker) ---------------------------------------------------------------
def _peak_rss_mb() -> float:
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / 2**20 if sys.platform == "darwin" else peak / 1024


def _worker_name() -> str:
    try:
        from distributed import get_worker

        return str(get_worker().name)
    except (ImportError, ValueError):
        return f"pid {os.getpid()}"


@contextlib.contextmanager
def _local_copy(path: str) -> Iterator[str]:
    """A local file for ``path``: itself, or an object-store URL streamed to a temporary file."""
    if not _is_url(path):
        yield path
        return
    import fsspec

    with tempfile.TemporaryDirectory(prefix="eegctl-in-") as tmp:
        local = os.path.join(tmp, Path(path.split("://", 1)[1]).name)
        fsspec.open(path, "rb").fs.get(path, local)
        yield local


def process_recording(path: str, *, stage: str, channels: list[str] | None, config: EEGConfig,
                      config_hash: str, known_sha256: str | None = None) -> dict:
    """Process one recording (a Dask task). Never raises for a bad recording: returns a dict.

    Returns ``{"status": "done", "rows": [...], "sha256": ...}``, ``{"status": "skipped"}`` when
    the file's sha256 equals ``known_sha256`` (its rows exist for this config), or
    ``{"status": "failed", "error": ..., "stage": ...}``; all with ``seconds``, ``worker`` and
    ``peak_rss_mb``.
    """
    t0, c0 = time.perf_counter(), time.process_time()
    out: dict = {"path": path}
    phase = "read"
    with _ONE_AT_A_TIME:
        try:
            with _local_copy(path) as local:
                sha = file_sha256(local)
                out["sha256"] = sha
                if known_sha256 == sha:
                    out["status"] = "skipped"
                else:
                    read_info(local)  # header only: an unreadable file fails at stage "read"
                    phase = stage
                    with tempfile.TemporaryDirectory(prefix="eegctl-batch-") as tmp, warnings.catch_warnings():
                        warnings.simplefilter("ignore", RuntimeWarning)
                        if stage == "identify":
                            from .identify import run_identify

                            run = run_identify(local, channels=channels, config=config, out=tmp, report=False)
                            rows = identify_rows(run.result, recording=path, config_hash=config_hash)
                        else:
                            rows = _control_rows(local, channels, config, tmp, config_hash, sha)
                    for r in rows:
                        r["recording"], r["recording_name"] = path, Path(path).name
                    out.update(status="done", rows=rows)
        except (EegctlError, OSError) as exc:
            out.update(status="failed", error=" ".join(str(exc).split()), stage=phase)
        except Exception as exc:  # an unexpected bug must not stop the batch either
            logger.exception("unexpected error on %s", path)
            out.update(status="failed", error=f"{type(exc).__name__}: {' '.join(str(exc).split())}", stage=phase)
    out.update(seconds=time.perf_counter() - t0, cpu_seconds=time.process_time() - c0, worker=_worker_name(),
               peak_rss_mb=_peak_rss_mb())
    return out


# -- the driver ----------------------------------------------------------------------------------
@contextlib.contextmanager
def _client(scheduler: str | None, n_workers: int | None) -> Iterator:
    from distributed import Client, LocalCluster

    quiet = logging.getLogger("distributed")
    level = quiet.level
    if not logger.isEnabledFor(logging.DEBUG):  # Dask's INFO chatter is not for eegctl users
        quiet.setLevel(logging.ERROR)
    try:
        with _connect(Client, LocalCluster, scheduler, n_workers) as client:
            yield client
    finally:
        quiet.setLevel(level)


@contextlib.contextmanager
def _connect(Client, LocalCluster, scheduler: str | None, n_workers: int | None) -> Iterator:
    if scheduler:
        with Client(scheduler, timeout="30s") as client:
            yield client
        return
    n = n_workers or os.cpu_count() or 1
    with LocalCluster(n_workers=n, threads_per_worker=1, processes=True, scheduler_kwargs={"dashboard": False},
                      silence_logs=logging.ERROR) as cluster, Client(cluster) as client:
        yield client


def _write_failures(path: Path, failures: list[dict]) -> None:
    with atomic_open(path, "w", encoding="utf-8", newline="") as fh:
        pd.DataFrame(failures, columns=["path", "error", "stage"]).to_csv(fh, index=False)


def run_batch(
    inputs: Iterable[str | os.PathLike],
    *,
    stage: str = "identify",
    channels: list[str] | None = None,
    config: EEGConfig | None = None,
    out: str | os.PathLike = "reports",
    scheduler: str | None = None,
    n_workers: int | None = None,
    force: bool = False,
    report: bool = True,
    progress: Callable[[int, int], None] | None = None,
    on_outcome: Callable[[RecordingOutcome], None] | None = None,
    command_line: list[str] | str | None = None,
) -> BatchResult:
    """Run a stage over many recordings on Dask, resumably; write Parquet rows and a cohort report.

    Parameters
    ----------
    inputs : paths, folders or glob patterns (see :func:`expand_inputs`).
    stage : {"identify", "control"}
    channels : list of str, optional
        Channels per recording (default: all EEG channels; required for control).
    config : EEGConfig, optional
        Default: ``pipelines/eeg.toml``.
    out : path
        Output root; everything goes to ``out/batch/``.
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:8786``); default: an embedded
        ``LocalCluster`` of ``n_workers`` single-threaded processes (default: one per core).
    force : bool
        Recompute recordings already done with the same sha256 and config.
    report : bool
        Render the cohort ``report.html``.
    progress : callable(done, total), optional
        Called as recordings finish (done counts done + skipped + failed).
    on_outcome : callable(RecordingOutcome), optional
        Called with each recording's outcome as it finishes.

    Raises
    ------
    InputError, ConfigError
        Bad inputs or options (nothing is run).
    """
    from distributed import as_completed

    check_option("stage", stage, STAGES)
    if config is None:
        from .identify import load_eeg_config

        config = load_eeg_config()
    if stage == "control" and not channels:
        raise InputError("--stage control needs the channel(s) to control: add --channel NAME (repeatable).")
    paths = expand_inputs(inputs)
    chash = config_hash(config, stage, channels)
    root = output_dir(out, "batch")
    results = root / "results"
    results.mkdir(parents=True, exist_ok=True)
    started = time.time()
    t0 = time.perf_counter()
    outcomes: list[RecordingOutcome] = []
    failures: list[dict] = []
    total = len(paths)
    if progress:
        progress(0, total)
    with _client(scheduler, n_workers) as client:
        workers = len(client.scheduler_info().get("workers", {}))
        address = scheduler or "embedded LocalCluster"
        futures = {}
        for path in paths:
            manifest = None if force else read_manifest(results / results_file_name(path))
            known = manifest.get("sha256") if manifest and manifest.get("config_hash") == chash else None
            fut = client.submit(process_recording, path, stage=stage, channels=channels, config=config,
                                config_hash=chash, known_sha256=known, pure=False,
                                key=f"eegctl-batch-{hashlib.sha1(path.encode()).hexdigest()[:12]}-{time.time_ns()}")
            futures[fut] = path
        for fut in as_completed(futures):
            path = futures[fut]
            try:
                res = fut.result()
            except Exception as exc:  # the task was lost (worker died) or could not be deserialized
                res = {"path": path, "status": "failed", "error": f"{type(exc).__name__}: {exc}", "stage": "worker"}
            outcome = _finish(res, results, stage, chash, config, channels)
            outcomes.append(outcome)
            if outcome.status == "failed":
                failures.append({"path": outcome.path, "error": outcome.error, "stage": outcome.stage})
                _write_failures(root / "failures.csv", failures)
            if on_outcome:
                on_outcome(outcome)
            if progress:
                progress(len(outcomes), total)
    seconds = time.perf_counter() - t0
    _write_failures(root / "failures.csv", failures)
    order = {p: i for i, p in enumerate(paths)}
    outcomes.sort(key=lambda o: order[o.path])
    counts = {s: sum(o.status == s for o in outcomes) for s in ("done", "skipped", "failed")} | {"total": total}
    result = {
        "schema_version": 1, "kind": "batch", "eegctl_version": __version__,
        "input": {"inputs": [os.fspath(i) for i in inputs] if not isinstance(inputs, str) else [inputs],
                  "n_recordings": total},
        "config": config_to_dict(config),
        "provenance": provenance(command_line, {"seed": config.seed, "scheme": "per recording, as eegctl identify"}),
        "batch": {"stage": stage, "channels": list(channels) if channels else None, "config_hash": chash,
                  "scheduler": address, "n_workers": workers, "force": force, "seconds": seconds,
                  "started": time.strftime("%Y-%m-%dT%H:%M:%S%z", time.localtime(started)),
                  "counts": counts, "results_dir": "results", "row_schema_version": ROW_SCHEMA_VERSION},
        "recordings": [asdict(o) for o in outcomes],
        "failures": failures,
    }
    result_path = write_json_atomic(root / "result.json", result)
    report_path = None
    if report:
        from eegctl.report.render import render_result

        report_path = render_result(result_path)
    logger.info("batch: %s in %.1f s", counts, seconds)
    return BatchResult(out_dir=root, results_dir=results, result_path=result_path, report_path=report_path,
                       failures_path=root / "failures.csv", outcomes=tuple(outcomes), seconds=seconds,
                       n_workers=workers, scheduler=address, counts=counts)


def _finish(res: dict, results: Path, stage: str, chash: str, config: EEGConfig, channels) -> RecordingOutcome:
    """Write a finished task's rows (driver side) and turn it into a :class:`RecordingOutcome`."""
    path = res["path"]
    target = results / results_file_name(path)
    keep = {k: res.get(k) for k in ("seconds", "cpu_seconds", "worker", "peak_rss_mb", "sha256")}
    keep["seconds"] = keep["seconds"] or 0.0
    if res["status"] == "skipped":
        return RecordingOutcome(path, "skipped", n_rows=(read_manifest(target) or {}).get("n_rows", 0),
                                results_file=target.name, **keep)
    if res["status"] == "done":
        manifest = {"recording": path, "sha256": res["sha256"], "config_hash": chash, "stage": stage,
                    "channels": list(channels) if channels else None, "n_rows": len(res["rows"]),
                    "eegctl_version": __version__, "seconds": res["seconds"], "worker": res["worker"],
                    "created": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
        try:
            table = _table(res["rows"], config.identify.degree, manifest)
            with atomic_open(target, "wb") as fh:
                pq.write_table(table, fh)
        except (OSError, pa.ArrowException, ValueError, TypeError) as exc:
            res = {**res, "status": "failed", "error": f"writing {target.name}: {exc}", "stage": "write"}
        else:
            return RecordingOutcome(path, "done", n_rows=len(res["rows"]), results_file=target.name, **keep)
    if target.exists():  # results of an older input or config: they no longer describe this file
        target.unlink()
        logger.warning("removed the stale results of %s (%s)", path, target.name)
    return RecordingOutcome(path, "failed", error=res.get("error"), stage=res.get("stage"), **keep)
