"""The identify pipeline: recording -> per-channel Kramers-Moyal SDE -> result.json (+ report).

Output folder: ``OUT/<recording stem>/identify/`` with ``result.json`` (schema in the README),
``arrays.npz`` (the plotted series) and ``report.html``, each written atomically.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from eegctl import __version__
from eegctl.errors import EegctlError, InputError
from eegctl.identify import identify_many, identify_series
from eegctl.io import read_info, resolve_channels, write_json_atomic, write_npz_atomic
from eegctl.io.paths import output_dir
from eegctl.preprocess import Prepared, prepare_recording
from eegctl.seeds import CHANNEL_SEED_SCHEME, channel_seed

from .config import config_to_dict, load_config
from .eeg_config import EEGConfig
from .files import pipeline_path
from .provenance import file_sha256, provenance

__all__ = ["RunOutput", "load_eeg_config", "run_identify", "identify_channel", "channel_seed"]

SEED_SCHEME = CHANNEL_SEED_SCHEME

logger = logging.getLogger("eegctl")

SCHEMA_VERSION = 1
MIN_REGIME_SAMPLES = 100


@dataclass(frozen=True)
class RunOutput:
    """Where a run wrote its outputs, and the result it saved."""

    result: dict
    result_path: Path
    report_path: Path | None
    out_dir: Path


def load_eeg_config(path: str | os.PathLike | None = None, overrides=(), *, data: dict | None = None) -> EEGConfig:
    """The EEG pipeline configuration: defaults < pipelines/eeg.toml (or ``path``) < ``data`` < ``overrides``."""
    from .config import _merge, load_toml

    base = load_toml(path if path is not None else pipeline_path("eeg"))
    return load_config(EEGConfig, None, overrides, data=_merge(base, data or {}))


def _input_block(info, sha: str) -> dict:
    return {
        "path": os.fspath(info.path),
        "sha256": sha,
        "sfreq": info.sfreq,
        "n_channels": len(info.channels),
        "duration_s": info.duration_s,
        "format": info.file_format,
        "start_time": info.start_time.isoformat() if info.start_time else None,
        "identifiers": dict(info.identifiers),
    }


def identify_channel(x: np.ndarray, dt: float, cfg: EEGConfig, *, block_size: int, rng) -> object:
    """Identify one channel's series with the configured estimator (and the other one)."""
    ic = cfg.identify
    return identify_series(
        x, dt, estimator=ic.estimator, degree=ic.degree, block_size=block_size, random_state=rng,
        threshold=ic.threshold, n_alphas=ic.n_alphas, cv=ic.cv, test_size=ic.test_size,
        n_paths=ic.diagnostic_paths,
    )


def _channel_arrays(fit) -> dict[str, np.ndarray]:
    """The per-channel series the report plots (targets, fits, simulated paths)."""
    t, o = fit.targets, fit.other_targets
    f32 = np.float32  # plotting precision keeps an hour-long result small
    return {
        "index": t.index.astype(np.int32), "f_true": t.y1.astype(f32), "f": t.f.astype(f32),
        "g2_true": t.y2.astype(f32), "g2_fit": t.y2_fit.astype(f32), "n_train": np.array(t.n_train),
        "other_index": o.index.astype(np.int32), "other_f": o.f.astype(f32), "other_g2_fit": o.y2_fit.astype(f32),
        "simulated": fit.simulated[:, :4].astype(f32),
    }


def _skip_reason(name: str, prep: Prepared, selected: list[str]) -> str | None:
    ch = next(c for c in prep.info.channels if c.name == name)
    if ch.duplicate_of and ch.duplicate_of in selected:
        return f"duplicate of {ch.duplicate_of} (same header label, identical data)"
    if prep.nonfinite[name]:
        return f"{prep.nonfinite[name]} non-finite samples (NaN/inf) in the window"
    if prep.flat[name]:
        return "flat channel (max = min in the window): nothing to model"
    return None


def _regimes(x, dt, onset, cfg, block_size, rng) -> dict:
    out: dict = {}
    parts = {"pre-ictal": x[:onset], "ictal": x[onset:]}
    for label, part in parts.items():
        if part.size < MIN_REGIME_SAMPLES:
            out[label] = {"skipped": f"only {part.size} samples (need {MIN_REGIME_SAMPLES})"}
            continue
        try:
            out[label] = identify_channel(part, dt, cfg, block_size=block_size, rng=rng).to_dict()
        except EegctlError as exc:
            out[label] = {"skipped": str(exc)}
    pre, ict = out.get("pre-ictal", {}), out.get("ictal", {})
    if "drift" in pre and "drift" in ict:
        out["change"] = {
            "drift_coef": [b - a for a, b in zip(pre["drift"]["coef"], ict["drift"]["coef"], strict=True)],
            "diffusion_coef": [b - a for a, b in zip(pre["diffusion"]["coef"], ict["diffusion"]["coef"], strict=True)],
        }
    return out


def run_identify(
    recording: str | os.PathLike,
    *,
    channels: list[str] | None = None,
    config: EEGConfig | None = None,
    summary: str | os.PathLike | None = None,
    out: str | os.PathLike = "reports",
    report: bool = True,
    save_arrays: bool = True,
    show_identifiers: bool = False,
    progress: Callable[[int, int], None] | None = None,
    command_line: list[str] | str | None = None,
) -> RunOutput:
    """Identify ``dX = f(X)dt + g(X)dW`` for each channel of a recording and save the result.

    Parameters
    ----------
    recording : path
        EDF/EDF+ file.
    channels : list of str, optional
        Default: all EEG channels.
    config : EEGConfig, optional
        Default: ``pipelines/eeg.toml``.
    summary : path, optional
        CHB-MIT summary file (else found automatically).
    out : path
        Output root; results go to ``out/<stem>/identify/``.
    report : bool
        Also render ``report.html``.
    save_arrays : bool
        Save the plotted series (``arrays.npz``) beside the result; needed by the report
        (a batch that only wants the table turns it off).
    progress : callable(done, total), optional

    Raises
    ------
    InputError
        Bad input, or no channel could be identified.
    """
    cfg = config or load_eeg_config()
    info = read_info(recording)
    # I/O-bound work runs in one background thread (hashlib and file writes release the GIL):
    # the input's SHA-256 while the recording is prepared and identified, arrays.npz while
    # the result is assembled
    with ThreadPoolExecutor(max_workers=1) as pool:
        sha = pool.submit(file_sha256, info.path)
        return _run_identify(info, cfg, channels, summary, out, report, save_arrays,
                             show_identifiers, progress, command_line, sha, pool)


def _run_identify(info, cfg, channels, summary, out, report, save_arrays, show_identifiers,
                  progress, command_line, sha: Future, pool: ThreadPoolExecutor) -> RunOutput:
    names = resolve_channels(info, channels)
    pp = cfg.preprocess
    prep = prepare_recording(
        info, names, onset=pp.onset, summary=summary, start=pp.start, duration=pp.duration,
        downsample=pp.downsample, normalization=pp.normalize, n_samples=pp.window_samples,
        onset_sample=pp.onset_sample,
    )
    channels_out: dict = {}
    skipped: dict = {}
    arrays: dict = {"overview": prep.raw_overview.astype(np.float32),
                    "overview_normalized": prep.data.astype(np.float32), "time": prep.times}
    onset = prep.onset_index
    todo = {}
    for i, name in enumerate(prep.ch_names):
        reason = _skip_reason(name, prep, list(prep.ch_names))
        if reason is None:
            todo[name] = prep.data[:, i]
        else:
            skipped[name] = reason
    if progress:
        progress(0, len(prep.ch_names))
    ic = cfg.identify
    fits = identify_many(
        todo, prep.dt, estimator=ic.estimator, degree=ic.degree, block_size=prep.downsample,
        random_state={n: channel_seed(cfg.seed, n) for n in todo}, n_paths=ic.diagnostic_paths,
        threshold=ic.threshold, n_alphas=ic.n_alphas, cv=ic.cv, test_size=ic.test_size,
    ) if todo else {}
    for i, name in enumerate(prep.ch_names):
        fit = fits.get(name)
        if name in skipped:
            continue
        if isinstance(fit, EegctlError):
            skipped[name] = str(fit)
            logger.info("skipped %s: %s", name, fit)
            continue
        x = prep.data[:, i]
        entry = fit.to_dict()
        entry["window"] = {"start_s": prep.window.start_s, "stop_s": prep.window.stop_s, "onset_s": prep.window.onset_s}
        entry["index"] = i
        if cfg.identify.regimes:
            if onset is None or not 0 < onset < x.size:
                entry["regimes"] = {"skipped": "no seizure onset inside the window"}
            else:
                entry["regimes"] = _regimes(x, prep.dt, onset, cfg, prep.downsample,
                                             np.random.default_rng(channel_seed(cfg.seed, name)))
        channels_out[name] = entry
        for key, arr in _channel_arrays(fit).items():
            arrays[f"ch{i}/{key}"] = arr
    if progress:
        progress(len(prep.ch_names), len(prep.ch_names))
    if not channels_out:
        reasons = "; ".join(f"{k}: {v}" for k, v in skipped.items())
        raise InputError(f"no channel of {info.path.name} could be identified ({reasons}).")
    folder = output_dir(out, Path(info.path).stem, "identify")
    npz = pool.submit(write_npz_atomic, folder / "arrays.npz", arrays) if save_arrays or report else None
    result = {
        "schema_version": SCHEMA_VERSION,
        "kind": "identify",
        "eegctl_version": __version__,
        "input": _input_block(info, sha.result()),
        "config": config_to_dict(cfg),
        "provenance": provenance(command_line, {"seed": cfg.seed, "scheme": SEED_SCHEME}),
        "recording": {
            "channels": list(prep.ch_names),
            "seizures": [s.to_dict() for s in prep.seizures],
            "window": prep.window.to_dict(),
            "dt": prep.dt,
            "downsample": prep.downsample,
            "normalization": prep.normalization,
            "onset_index": onset,
        },
        "channels": channels_out,
        "skipped": skipped,
    }
    if npz is not None:
        npz.result()  # result.json is written after arrays.npz, as a complete pair
    result_path = write_json_atomic(folder / "result.json", result)
    report_path = None
    if report:
        from eegctl.report.render import render_result

        report_path = render_result(result_path, show_identifiers=show_identifiers)
    return RunOutput(result=result, result_path=result_path, report_path=report_path, out_dir=folder)
