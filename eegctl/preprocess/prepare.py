"""From a recording on disk to the analysis-ready window: load, normalize, downsample."""

from __future__ import annotations

import logging
import os
from dataclasses import dataclass

import numpy as np

from eegctl.errors import InputError
from eegctl.io.annotations import Seizure, find_seizures
from eegctl.io.channels import resolve_channels
from eegctl.io.edf import RecordingInfo, read_info, read_recording

from .sampling import SamplingCheck, antialias_lowpass, check_sampling
from .transforms import apply_normalization, block_average, normalization_params
from .window import Window, choose_window

__all__ = ["Prepared", "prepare_recording"]

logger = logging.getLogger("eegctl")


@dataclass(frozen=True)
class Prepared:
    """An analysis window ready for identification.

    Attributes
    ----------
    data : ndarray, shape (n_samples, n_channels)
        Normalized, block-averaged samples (NaN columns where the raw data were not finite).
    dt : float
        Sample spacing in seconds (``downsample / sfreq``).
    ch_names : tuple of str
    window : Window
    seizures : tuple of Seizure
        All seizures known for the recording, with their source.
    info : RecordingInfo
    downsample : int
        Block length used (samples of the original rate per output sample).
    normalization : str
    flat : dict
        Channel name -> True for channels with no spread in the window.
    nonfinite : dict
        Channel name -> number of non-finite raw samples in the window.
    raw_overview : ndarray, shape (n_samples, n_channels)
        Block-averaged window in microvolts (for plots of the recording).
    sampling : SamplingCheck or None
        Sampling and aliasing checks of the downsampling (:mod:`eegctl.preprocess.sampling`).
    """

    data: np.ndarray
    dt: float
    ch_names: tuple[str, ...]
    window: Window
    seizures: tuple[Seizure, ...]
    info: RecordingInfo
    downsample: int
    normalization: str
    flat: dict
    nonfinite: dict
    raw_overview: np.ndarray
    sampling: SamplingCheck | None = None

    @property
    def onset_index(self) -> int | None:
        """Index of the seizure onset within ``data`` (None if unknown)."""
        if self.window.onset_s is None:
            return None
        return int(round((self.window.onset_s - self.window.start_s) / self.dt))

    @property
    def times(self) -> np.ndarray:
        """Time in seconds from the start of the recording of each sample (block start)."""
        return self.window.start_s + np.arange(self.data.shape[0]) * self.dt


def prepare_recording(
    path: str | os.PathLike | RecordingInfo,
    channels: list[str] | None = None,
    *,
    onset: float | None = None,
    summary: str | os.PathLike | None = None,
    start: float | None = None,
    duration: float | None = None,
    downsample: int = 16,
    normalization: str = "minmax",
    n_samples: int = 1500,
    onset_sample: int = 600,
    antialias: bool = False,
) -> Prepared:
    """Load the analysis window of a recording and preprocess it (METHOD.md section 1).

    Only the window's span of the chosen channels is read from disk. Normalization is computed
    over the window, before block averaging (the paper's order).

    Parameters
    ----------
    path : path or RecordingInfo
    channels : list of str, optional
        Default: the EEG channels.
    onset, summary : optional
        Seizure sources (see :func:`eegctl.io.annotations.find_seizures`).
    start, duration : float, optional
        Override the window placement (seconds).
    downsample : int
        Block length N; dt = N / sfreq.
    normalization : {"minmax", "zscore", "none"}
    n_samples, onset_sample : int
        The default window layout (paper: 1500 and 600).
    antialias : bool
        Low-pass the window before block averaging
        (:func:`eegctl.preprocess.sampling.antialias_lowpass`; off: the paper's method). The
        normalization then uses the filtered samples.
    """
    if int(downsample) != downsample or downsample < 1:
        raise InputError(f"--downsample must be a positive integer, got {downsample!r}.")
    info = path if isinstance(path, RecordingInfo) else read_info(path)
    names = resolve_channels(info, channels)
    seizures = find_seizures(
        info.path, duration_s=info.duration_s, annotations=info.annotations + info.annotations_beyond, onset=onset,
        summary=summary, sfreq=info.sfreq,
    )
    dt = downsample / info.sfreq
    onset_s = seizures[0].start_s if seizures else None
    window = choose_window(
        info.duration_s, dt, onset_s=onset_s, start_s=start, window_duration_s=duration,
        n_samples=n_samples, onset_sample=onset_sample, recording=info.path.name,
    )
    # Volts as stored: the min-max normalization is scale-free and the block average linear,
    # so only the small overview is converted to microvolts (saves a pass over the window).
    rec = read_recording(info, names, tmin=window.start_s, tmax=window.stop_s, units="V")
    raw = rec.data  # (n_times, n_channels) volts, a view of the loader's array
    # Non-finite samples: min/max propagate NaN and inf, so the reductions the min-max
    # normalization needs anyway find them.
    with np.errstate(invalid="ignore"):
        lo, hi = raw.min(axis=0), raw.max(axis=0)
    bad = ~(np.isfinite(lo) & np.isfinite(hi))
    nonfinite_counts = np.zeros(raw.shape[1], dtype=int)
    if bad.any():
        raw = raw.copy()
        for j in np.flatnonzero(bad):
            col_bad = ~np.isfinite(raw[:, j])
            nonfinite_counts[j] = int(col_bad.sum())
            raw[col_bad, j] = 0.0
            lo[j], hi[j] = raw[:, j].min(), raw[:, j].max()
    onset_native = None if window.onset_s is None else int(round((window.onset_s - rec.first_s) * info.sfreq))
    sampling = check_sampling(raw, info.sfreq, int(downsample), rec.ch_names, onset=onset_native,
                              antialias=antialias)
    if antialias and downsample > 1:
        raw = antialias_lowpass(raw, info.sfreq, int(downsample))
        lo, hi = raw.min(axis=0), raw.max(axis=0)
    # Block averaging commutes with the per-channel affine normalization, so the window is
    # averaged first and normalized after, with statistics from the full-rate samples: the
    # same numbers as normalize-then-average, without a full-size copy.
    center, scale, flat = normalization_params(raw, normalization, minmax=(lo, hi))
    if normalization == "none":  # the only scale-dependent choice: report microvolts
        scale = np.full_like(scale, 1e-6)
    overview = block_average(raw, downsample)
    data = apply_normalization(overview, center, scale, flat)
    overview = overview * 1e6  # microvolts
    if bad.any():
        data[:, bad] = np.nan
    if data.shape[0] < 2:
        raise InputError(f"{info.path.name}: the window holds fewer than 2 samples after downsampling.")
    return Prepared(
        data=data,
        dt=dt,
        ch_names=rec.ch_names,
        window=Window(rec.first_s, rec.first_s + data.shape[0] * dt, window.onset_s, window.placement, window.clipped),
        seizures=tuple(seizures),
        info=info,
        downsample=int(downsample),
        normalization=normalization,
        flat={n: bool(f) for n, f in zip(rec.ch_names, flat, strict=True)},
        nonfinite={n: int(c) for n, c in zip(rec.ch_names, nonfinite_counts, strict=True)},
        raw_overview=overview,
        sampling=sampling,
    )
