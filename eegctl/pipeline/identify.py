"""The identify pipeline: recording -> per-channel Kramers-Moyal SDE -> typed result (+ report).

Output folder: ``OUT/<recording stem>/identify/`` with ``result.json`` (an
:class:`~eegctl.results.identify.IdentifyResult`, schema in the README), ``arrays.npz`` (the
plotted series) and ``report.html``, each written atomically.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Generic, TypeVar

import numpy as np

from eegctl._version import __version__
from eegctl.errors import EegctlError, InputError
from eegctl.identify import ChannelIdentification, identify_many, identify_series
from eegctl.io import RecordingInfo, read_info, resolve_channels
from eegctl.io.describe import left_out_channels
from eegctl.io.paths import config_folder, output_dir
from eegctl.preprocess import Prepared, prepare_recording
from eegctl.results.base import SCHEMA_VERSION, InputInfo, Result
from eegctl.results.files import save
from eegctl.results.identify import (
    NO_ONSET,
    REGIMES,
    ChannelFit,
    IdentifiedRecording,
    IdentifyResult,
    RegimeFits,
    SeriesFit,
)
from eegctl.seeds import CHANNEL_SEED_SCHEME, channel_seed

from .config import config_to_dict, load_config
from .eeg_config import EEGConfig
from .files import pipeline_path
from .identify_classes import check_classes, class_fields
from .provenance import file_sha256, provenance

__all__ = ["RunOutput", "load_eeg_config", "run_identify", "identify_recording", "identify_channel", "channel_seed"]

logger = logging.getLogger("eegctl")

MIN_REGIME_SAMPLES = 100

R = TypeVar("R", bound=Result)


@dataclass(frozen=True)
class RunOutput(Generic[R]):
    """What a pipeline run returns: its typed result and where it wrote its outputs."""

    result: R
    result_path: Path
    report_path: Path | None
    out_dir: Path


def load_eeg_config(path: str | Path | None = None, overrides: Sequence[str] = (), *,
                    data: dict[str, Any] | None = None) -> EEGConfig:
    """The EEG pipeline configuration: defaults < pipelines/eeg.toml (or ``path``) < ``data`` < ``overrides``."""
    from .config import _merge, load_toml

    base = load_toml(path if path is not None else pipeline_path("eeg"))
    return load_config(EEGConfig, None, overrides, data=_merge(base, data or {}))


def run_folder(kind: str, config: dict[str, Any], **extra: Any) -> str:
    """The output folder of a run (see :func:`eegctl.io.paths.config_folder`): ``kind`` for the
    default configuration (``pipelines/eeg.toml``, no ``extra``), else ``kind-<what differs>-<hash>``.

    ``config`` is the resolved configuration (``config_to_dict``); ``extra`` what else changes
    the result (channels, a model or summary file: ``None`` when not given).
    """
    default = {**config_to_dict(load_eeg_config()), **dict.fromkeys(extra)}
    return config_folder(kind, {**config, **extra}, default)


def identify_channel(
    x: np.ndarray, dt: float, cfg: EEGConfig, *, block_size: int, rng: np.random.Generator
) -> ChannelIdentification:
    """Identify one channel's series with the configured estimator (and the other one)."""
    ic = cfg.identify
    return identify_series(
        x, dt, estimator=ic.estimator, degree=ic.degree, block_size=block_size, random_state=rng,
        threshold=ic.threshold, n_alphas=ic.n_alphas, cv=ic.cv, test_size=ic.test_size,
        n_paths=ic.diagnostic_paths, intervals=ic.intervals,
    )


def _channel_arrays(fit: ChannelIdentification) -> dict[str, np.ndarray]:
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
        return f"duplicate of {ch.duplicate_of} (identical data)"
    if prep.nonfinite[name]:
        return f"{prep.nonfinite[name]} non-finite samples (NaN/inf) in the window"
    if prep.flat[name]:
        return "flat channel (max = min in the window): nothing to model"
    return None


def _regimes(x: np.ndarray, prep: Prepared, cfg: EEGConfig, rng: np.random.Generator) -> RegimeFits:
    """The pre-ictal and ictal parts of one channel's window, fitted separately."""
    onset = prep.onset_index
    if onset is None or not 0 < onset < x.size:
        return RegimeFits.of({}, dict.fromkeys(REGIMES, NO_ONSET))
    fits: dict[str, SeriesFit] = {}
    skipped: dict[str, str] = {}
    for label, part in zip(REGIMES, (x[:onset], x[onset:]), strict=True):
        if part.size < MIN_REGIME_SAMPLES:
            skipped[label] = f"only {part.size} samples (need {MIN_REGIME_SAMPLES})"
            continue
        try:
            ident = identify_channel(part, prep.dt, cfg, block_size=prep.downsample, rng=rng)
        except EegctlError as exc:
            skipped[label] = str(exc)
            continue
        fits[label] = SeriesFit.from_identification(ident)
    return RegimeFits.of(fits, skipped)


def identify_recording(
    recording: str | os.PathLike[str] | RecordingInfo,
    *,
    channels: list[str] | None = None,
    config: EEGConfig | None = None,
    summary: str | os.PathLike[str] | None = None,
    sha256: str | None = None,
    progress: Callable[[int, int], None] | None = None,
    command_line: list[str] | str | None = None,
) -> tuple[IdentifyResult, dict[str, np.ndarray]]:
    """The science of :func:`run_identify` without writing anything: the typed result and the
    plotted series (``arrays.npz`` content).

    ``recording`` may be a :class:`~eegctl.io.RecordingInfo` already read (the header is then not
    read again); ``sha256`` the file's hash if already known (else computed once, in a
    background thread while the recording is prepared and identified).
    """
    cfg = config or load_eeg_config()
    info = recording if isinstance(recording, RecordingInfo) else read_info(recording)
    with ThreadPoolExecutor(max_workers=1) as pool:  # hashlib releases the GIL
        sha = pool.submit(file_sha256, info.path) if sha256 is None else None
        fits, skipped, prep, arrays = _identify_channels(info, cfg, channels, summary, progress)
        digest = sha.result() if sha is not None else sha256
    result = IdentifyResult(
        schema_version=SCHEMA_VERSION,
        eegctl_version=__version__,
        input=InputInfo.from_recording(info, digest),
        config=config_to_dict(cfg),
        provenance=provenance(command_line, {"seed": cfg.seed, "scheme": CHANNEL_SEED_SCHEME}),
        recording=IdentifiedRecording(
            channels=tuple(prep.ch_names), seizures=tuple(prep.seizures), window=prep.window, dt=float(prep.dt),
            downsample=int(prep.downsample), normalization=prep.normalization,
            onset_index=None if prep.onset_index is None else int(prep.onset_index),
        ),
        channels=fits,
        skipped=skipped,
        sampling=prep.sampling,
    )
    return result, arrays


def _identify_channels(info: RecordingInfo, cfg: EEGConfig, channels: list[str] | None, summary,
                       progress) -> tuple[dict[str, ChannelFit], dict[str, str], Prepared, dict[str, np.ndarray]]:
    names = resolve_channels(info, channels)
    pp, ic = cfg.preprocess, cfg.identify
    prep = prepare_recording(
        info, names, onset=pp.onset, summary=summary, start=pp.start, duration=pp.duration,
        downsample=pp.downsample, normalization=pp.normalize, n_samples=pp.window_samples,
        onset_sample=pp.onset_sample, antialias=pp.antialias,
    )
    arrays: dict[str, np.ndarray] = {"overview": prep.raw_overview.astype(np.float32),
                                     "overview_normalized": prep.data.astype(np.float32), "time": prep.times}
    skipped: dict[str, str] = {}
    todo: dict[str, np.ndarray] = {}
    for i, name in enumerate(prep.ch_names):
        reason = _skip_reason(name, prep, list(prep.ch_names))
        if reason is None:
            todo[name] = prep.data[:, i]
        else:
            skipped[name] = reason
    if progress:
        progress(0, len(prep.ch_names))
    found = identify_many(
        todo, prep.dt, estimator=ic.estimator, degree=ic.degree, block_size=prep.downsample,
        random_state={n: channel_seed(cfg.seed, n) for n in todo}, n_paths=ic.diagnostic_paths,
        threshold=ic.threshold, n_alphas=ic.n_alphas, cv=ic.cv, test_size=ic.test_size,
        intervals=ic.intervals,
    ) if todo else {}
    fine = [n for n in todo if not isinstance(found.get(n), EegctlError)]
    classes = class_fields({n: todo[n] for n in fine}, prep.dt, prep.downsample, cfg)
    checks, osc_checks = check_classes({n: f.model for n, f in found.items() if not isinstance(f, EegctlError)},
                                       todo, prep.dt, int(prep.downsample), cfg.seed, classes)
    for name, c in osc_checks.items():
        classes[name]["oscillator"] = replace(classes[name]["oscillator"], checks=c)
    fits: dict[str, ChannelFit] = {}
    for i, name in enumerate(prep.ch_names):
        fit = found.get(name)
        if name in skipped or fit is None:
            continue
        if isinstance(fit, EegctlError):
            skipped[name] = str(fit)
            logger.info("skipped %s: %s", name, fit)
            continue
        regimes = (_regimes(prep.data[:, i], prep, cfg, np.random.default_rng(channel_seed(cfg.seed, name)))
                   if ic.regimes else None)
        fits[name] = ChannelFit.of(SeriesFit.from_identification(fit), index=i, window=prep.window, regimes=regimes,
                                   checks=checks.get(name), **classes.get(name, {}))
        arrays.update({f"ch{i}/{key}": arr for key, arr in _channel_arrays(fit).items()})
    if progress:
        progress(len(prep.ch_names), len(prep.ch_names))
    if channels is None:  # every channel of the file is identified or listed with its reason
        skipped.update({k: v for k, v in left_out_channels(info).items() if k not in fits})
    if not fits:
        reasons = "; ".join(f"{k}: {v}" for k, v in skipped.items())
        raise InputError(f"no channel of {info.path.name} could be identified ({reasons}).")
    return fits, skipped, prep, arrays


def run_identify(
    recording: str | os.PathLike[str] | RecordingInfo,
    *,
    channels: list[str] | None = None,
    config: EEGConfig | None = None,
    summary: str | os.PathLike[str] | None = None,
    out: str | os.PathLike[str] = "reports",
    report: bool = True,
    save_arrays: bool = True,
    show_identifiers: bool = False,
    progress: Callable[[int, int], None] | None = None,
    command_line: list[str] | str | None = None,
    sha256: str | None = None,
    bids_derivatives: bool = False,
    detail: Sequence[str] | None = None,
) -> RunOutput[IdentifyResult]:
    """Identify ``dX = f(X)dt + g(X)dW`` for each channel of a recording and save the result.

    Parameters
    ----------
    recording : path or RecordingInfo
        EDF/EDF+ file (or its header, already read by :func:`eegctl.io.read_info`).
    channels : list of str, optional
        Default: all EEG channels.
    config : EEGConfig, optional
        Default: ``pipelines/eeg.toml``.
    summary : path, optional
        CHB-MIT summary file (else found automatically).
    out : path
        Output root; results go to ``out/<stem>/identify/`` with the default configuration and
        all channels, else to ``out/<stem>/identify-<what differs>-<hash>/`` (:func:`run_folder`),
        so a run never replaces the result of another configuration.
    report : bool
        Also render ``report.html``.
    save_arrays : bool
        Save the plotted series (``arrays.npz``) beside the result; needed by the report.
    show_identifiers : bool
        Show the EDF header identifiers in the report.
    progress : callable(done, total), optional
    command_line : list of str or str, optional
        Recorded in the provenance (default: ``sys.argv`` when run as ``eegctl``).
    sha256 : str, optional
        The file's SHA-256 if already computed (it is then not hashed again).
    bids_derivatives : bool
        Lay ``out`` out as a BIDS derivatives dataset (:mod:`eegctl.io.bids_derivatives`): the
        files go to ``out/sub-<label>/[ses-<label>/]eeg/<entities>_desc-<run>_sde.json`` (and
        ``_sde.npz``, ``_report.html``) instead of ``out/<stem>/<run>/``.
    detail : list of str, optional
        The channels with a full section in the report, or ``["all"]`` (default: every channel
        of a report of up to 8, else none; see :func:`eegctl.report.identify.detail_channels`).

    Returns
    -------
    RunOutput
        ``result`` is the :class:`~eegctl.results.identify.IdentifyResult` that was saved.

    Raises
    ------
    InputError
        Bad input, or no channel could be identified.
    """
    source = None
    if bids_derivatives:
        from eegctl.io.bids_derivatives import check_derivatives_out

        path = recording.path if isinstance(recording, RecordingInfo) else recording
        source = check_derivatives_out(out, [os.fspath(path)])
    result, arrays = identify_recording(recording, channels=channels, config=config, summary=summary,
                                        sha256=sha256, progress=progress, command_line=command_line)
    assert result.input is not None
    name = run_folder("identify", result.config, channels=list(result.recording.channels) if channels else None,
                      summary=os.fspath(Path(summary).resolve()) if summary is not None else None)
    kept = arrays if save_arrays or report else None
    if report and detail is not None:
        from eegctl.report.identify import detail_channels

        detail_channels(result, detail)  # a wrong name stops here, before anything is written
    if bids_derivatives:
        from eegctl.io.bids_derivatives import derivative_name, write_dataset_description

        where = derivative_name(result.input.path, out, name)
        write_dataset_description(out, source, __version__)
        return write_run(where.folder, result, kept, report=report, show_identifiers=show_identifiers,
                         stem=where.stem, detail=detail)
    folder = output_dir(out, Path(result.input.path).stem, name)
    return write_run(folder, result, kept, report=report, show_identifiers=show_identifiers, detail=detail)


def write_run(folder: Path, result: R, arrays: dict[str, np.ndarray] | None, *, report: bool,
              show_identifiers: bool = False, stem: str | None = None,
              detail: Sequence[str] | None = None) -> RunOutput[R]:
    """Save a typed result (``arrays.npz`` first, then ``result.json``) and render its report
    from the objects in memory (nothing is read back). ``stem``: the BIDS derivatives names
    ``<stem>_sde.json``, ``<stem>_sde.npz`` and ``<stem>_report.html`` instead; ``detail`` as
    :func:`eegctl.report.render.render`."""
    result_path = save(folder, result, arrays, stem=f"{stem}_sde" if stem else None)
    report_path = None
    if report:
        from eegctl.report.render import render

        html = folder / (f"{stem}_report.html" if stem else "report.html")
        report_path = render(result, arrays or {}, html, show_identifiers=show_identifiers, result_path=result_path,
                             detail=detail)
    return RunOutput(result=result, result_path=result_path, report_path=report_path, out_dir=folder)
