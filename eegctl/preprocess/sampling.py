"""Sampling and aliasing checks of the downsampling, and the optional anti-alias low-pass.

The paper's preprocessing (METHOD.md section 1) averages blocks of ``N`` samples: ``fs`` ->
``fs / N``. Two things can go wrong, and both are measured here at the native rate ``fs``
(scipy Welch PSD, 4 s segments, 0.25 Hz resolution):

1. **The seizure rhythm does not fit.** The rhythm is the dominant PSD peak in
   :data:`RHYTHM_BAND` (1-30 Hz) of the ictal part of the window (from the known onset to the
   end). Background alpha (8-13 Hz) dominates the native-rate spectrum of many channels, so
   only frequencies whose ictal power is at least :data:`MIN_ICTAL_GAIN` times their
   pre-ictal power count: a peak that was already there before the onset is background, not
   the seizure's rhythm. Without a known onset in the window (or without 2 s on either side)
   the peak of the whole window is used, outside the alpha band (8-13 Hz), for the same
   reason. A peak must stand :data:`MIN_PEAK_RATIO` (10) times above the median PSD of the
   band (the seizure rhythms measured on the shared recordings stand 12-130 times above it;
   weaker peaks, e.g. a harmonic of the rhythm on an uninvolved channel, are not a rhythm).
   Warning when the rhythm lies above, or within :data:`NYQUIST_MARGIN` (20 %) of, the new
   Nyquist frequency ``fs / (2 N)``, with the largest factor that keeps it:
   ``floor((1 - margin) fs / (2 f))``.
2. **Power aliases into the band.** A block mean is a weak low-pass: its transfer function is
   the Dirichlet kernel ``H(f) = sin(pi f N / fs) / (N sin(pi f / fs))`` (a sinc-like comb
   with zeros at multiples of ``fs / N``), and decimation folds every frequency above the new
   Nyquist into the band below it (``f -> |((f + fn) mod 2 fn) - fn|``). The aliased power is
   ``sum_{f > fn} P(f) |H(f)|^2`` over the native-rate PSD ``P``, stated relative to the
   in-band power ``sum_{f <= fn} P(f) |H(f)|^2``, with the strongest aliased component (its
   frequency, where it lands, and the gain ``|H|^2`` in dB). Warning when the aliased power
   is at least :data:`ALIAS_WARN_DB` (-10 dB, 10 %) of the in-band power. For example at
   256 Hz / 16, 10 Hz alpha lands on 6 Hz at -6.5 dB and 60 Hz mains on 4 Hz at -24 dB.

:func:`antialias_lowpass` is the proper filter before averaging (``--antialias``, off by
default so that the paper's method stays the default): scipy's Chebyshev type I, order 8,
0.05 dB ripple, edge at 0.8 of the new Nyquist frequency (the filter of
:func:`scipy.signal.decimate`), applied forward and backward (zero phase). The checks then use
the combined transfer function. The corrected estimator's block-average correction assumes
plain block means; after the low-pass it is approximate.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "ALIAS_WARN_DB",
    "MIN_ICTAL_GAIN",
    "MIN_PEAK_RATIO",
    "NYQUIST_MARGIN",
    "RHYTHM_BAND",
    "ChannelSampling",
    "SamplingCheck",
    "antialias_lowpass",
    "block_transfer",
    "check_sampling",
    "max_downsample",
]

RHYTHM_BAND = (1.0, 30.0)
ALPHA_BAND = (8.0, 13.0)
NYQUIST_MARGIN = 0.2
MIN_ICTAL_GAIN = 2.0
MIN_PEAK_RATIO = 10.0
ALIAS_WARN_DB = -10.0
MIN_PART_S = 2.0
#: Edge of the anti-alias low-pass, as a fraction of the new Nyquist frequency.
CUTOFF_FRACTION = 0.8


@dataclass(frozen=True)
class ChannelSampling:
    """The sampling checks of one channel (frequencies in Hz at the native rate).

    Attributes
    ----------
    rhythm_hz : float or None
        The seizure rhythm (see :mod:`eegctl.preprocess.sampling`); None where no clear peak.
    rhythm_ratio : float or None
        Its PSD over the median PSD of 1-30 Hz.
    rhythm_source : str
        ``"ictal"`` (ictal part, against the pre-ictal part) or ``"window"`` (no onset known).
    aliased_db : float or None
        Aliased power over in-band power after the downsampling, dB (None: nothing aliases,
        e.g. no downsampling).
    alias_from_hz, alias_to_hz, alias_gain_db : float or None
        The strongest aliased component: its frequency, where it lands, and the gain of the
        block average (and low-pass) there.
    """

    rhythm_hz: float | None
    rhythm_ratio: float | None
    rhythm_source: str
    aliased_db: float | None
    alias_from_hz: float | None = None
    alias_to_hz: float | None = None
    alias_gain_db: float | None = None


@dataclass(frozen=True)
class SamplingCheck:
    """Recording-level sampling and aliasing checks of the downsampling.

    Attributes
    ----------
    sfreq : float
        Native sampling rate, Hz.
    downsample : int
        Block length N.
    nyquist_hz : float
        The new Nyquist frequency ``sfreq / (2 N)``.
    antialias : bool
        Whether the low-pass of :func:`antialias_lowpass` ran before the averaging.
    cutoff_hz : float or None
        Its edge frequency (None without it).
    channels : dict of str to ChannelSampling
    max_downsample : int or None
        Largest factor that keeps every channel's rhythm below ``(1 - margin)`` of the new
        Nyquist frequency (None: no rhythm found).
    warnings : tuple of str
        One sentence per problem found.
    """

    sfreq: float
    downsample: int
    nyquist_hz: float
    antialias: bool
    cutoff_hz: float | None
    channels: dict[str, ChannelSampling] = field(default_factory=dict)
    max_downsample: int | None = None
    warnings: tuple[str, ...] = ()


def block_transfer(f: np.ndarray, sfreq: float, n: int) -> np.ndarray:
    """Amplitude response of the mean of ``n`` consecutive samples at ``sfreq`` Hz, at ``f`` Hz."""
    f = np.asarray(f, dtype=float)
    num = np.sin(np.pi * f * n / sfreq)
    den = n * np.sin(np.pi * f / sfreq)
    with np.errstate(invalid="ignore", divide="ignore"):
        h = np.where(np.abs(den) > 1e-12, num / den, 1.0)
    return h


def _lowpass_sos(sfreq: float, n: int) -> np.ndarray:
    from scipy.signal import cheby1

    return cheby1(8, 0.05, CUTOFF_FRACTION / n, output="sos")


def antialias_lowpass(data: np.ndarray, sfreq: float, downsample: int) -> np.ndarray:
    """Zero-phase low-pass of ``data`` (n_times, n_channels) at ``sfreq`` Hz before averaging
    blocks of ``downsample`` samples (edge at 0.8 of the new Nyquist frequency); a copy.
    ``downsample == 1`` returns ``data`` unchanged (nothing aliases)."""
    if downsample <= 1:
        return data
    from scipy.signal import sosfiltfilt

    return sosfiltfilt(_lowpass_sos(sfreq, downsample), data, axis=0)


def max_downsample(rhythm_hz: float, sfreq: float) -> int:
    """Largest block length N that keeps ``rhythm_hz`` at most ``(1 - margin)`` of the new
    Nyquist frequency ``sfreq / (2 N)`` (at least 1)."""
    return max(1, int(np.floor((1.0 - NYQUIST_MARGIN) * sfreq / (2.0 * rhythm_hz))))


def _welch(x: np.ndarray, sfreq: float) -> tuple[np.ndarray, np.ndarray]:
    from scipy.signal import welch

    nper = int(min(x.shape[0], round(4 * sfreq)))
    return welch(x, fs=sfreq, nperseg=nper, axis=0)


def _peak(f, p, allowed) -> tuple[float | None, float | None]:
    band = (f >= RHYTHM_BAND[0]) & (f <= RHYTHM_BAND[1])
    med = np.median(p[band]) if band.any() else 0.0
    ok = band & allowed
    if not ok.any() or med <= 0:
        return None, None
    k = np.flatnonzero(ok)[np.argmax(p[ok])]
    ratio = float(p[k] / med)
    return (float(f[k]), ratio) if ratio >= MIN_PEAK_RATIO else (None, None)


def _rhythms(raw: np.ndarray, sfreq: float, onset: int | None) -> tuple[list, list, str, tuple]:
    """Per channel (rhythm Hz or None, peak ratio or None), the source, and the PSD of the
    whole window ``(f, p)`` (with an onset: the segment-weighted mean of the two parts' PSDs,
    so each sample is transformed once)."""
    part = int(MIN_PART_S * sfreq)
    if onset is not None and part <= onset <= raw.shape[0] - part:
        f, p_ict = _welch(raw[onset:], sfreq)
        f_pre, p_pre = _welch(raw[:onset], sfreq)
        with np.errstate(divide="ignore", invalid="ignore"):
            gain = p_ict / p_pre
        out = [_peak(f, p_ict[:, j], gain[:, j] >= MIN_ICTAL_GAIN) for j in range(raw.shape[1])]
        window = (f, p_ict)
        if f_pre.shape == f.shape:  # the pre-ictal part holds a full segment
            w = onset / raw.shape[0]
            window = (f, w * p_pre + (1 - w) * p_ict)
        return [o[0] for o in out], [o[1] for o in out], "ictal", window
    f, p = _welch(raw, sfreq)
    not_alpha = (f < ALPHA_BAND[0]) | (f > ALPHA_BAND[1])
    out = [_peak(f, p[:, j], not_alpha) for j in range(raw.shape[1])]
    return [o[0] for o in out], [o[1] for o in out], "window", (f, p)


def _aliasing(f: np.ndarray, p: np.ndarray, sfreq: float, n: int, antialias: bool) -> list[tuple]:
    """Per channel (aliased dB, from Hz, to Hz, gain dB), from the window's PSD ``p``
    (n_freqs, n_channels) at the frequencies ``f``."""
    h2 = block_transfer(f, sfreq, n) ** 2
    if antialias:
        from scipy.signal import sosfreqz

        _, hl = sosfreqz(_lowpass_sos(sfreq, n), worN=f, fs=sfreq)
        h2 = h2 * np.abs(hl) ** 4  # forward and backward
    fn = sfreq / (2.0 * n)
    above = f > fn
    out: list[tuple] = []
    for j in range(p.shape[1]):
        pw = p[:, j] * h2
        inband, aliased = float(pw[~above].sum()), float(pw[above].sum())
        if not above.any() or aliased <= 0 or inband <= 0:
            out.append((None, None, None, None))
            continue
        k = np.flatnonzero(above)[np.argmax(pw[above])]
        to = float(abs(((f[k] + fn) % (2 * fn)) - fn))
        out.append((float(10 * np.log10(aliased / inband)), float(f[k]), to, float(10 * np.log10(h2[k]))))
    return out


def check_sampling(raw: np.ndarray, sfreq: float, downsample: int, ch_names, *,
                   onset: int | None = None, antialias: bool = False) -> SamplingCheck:
    """The sampling and aliasing checks of averaging blocks of ``downsample`` samples.

    Parameters
    ----------
    raw : ndarray, shape (n_times, n_channels)
        The window at the native rate (finite values; any unit: the checks are scale-free).
    sfreq : float
        Native rate, Hz.
    downsample : int
        Block length N.
    ch_names : sequence of str
    onset : int, optional
        Native-rate sample of the seizure onset in ``raw`` (None: no seizure known).
    antialias : bool
        Whether :func:`antialias_lowpass` runs before the averaging (for the aliasing estimate).
    """
    n = int(downsample)
    fn = sfreq / (2.0 * n)
    rhythms, ratios, source, (f, p) = _rhythms(raw, sfreq, onset)
    aliasing = _aliasing(f, p, sfreq, n, antialias) if n > 1 else [(None, None, None, None)] * raw.shape[1]
    channels = {
        name: ChannelSampling(rhythms[j], ratios[j], source, *aliasing[j]) for j, name in enumerate(ch_names)
    }
    found = [r for r in rhythms if r is not None]
    keep = max_downsample(max(found), sfreq) if found else None
    warnings = []
    close = {name: c.rhythm_hz for name, c in channels.items()
             if c.rhythm_hz is not None and c.rhythm_hz >= (1.0 - NYQUIST_MARGIN) * fn}
    if close:
        fastest = max(close.values())
        where = "above" if fastest > fn else f"within {NYQUIST_MARGIN:.0%} of"
        what = "seizure rhythm (ictal part)" if source == "ictal" else "dominant rhythm of the window"
        names = ", ".join(f"{k} {v:.2f} Hz" for k, v in close.items())
        warnings.append(
            f"the {what} at the native rate lies {where} the Nyquist frequency {fn:.3g} Hz of "
            f"downsample {n} ({names}); the largest downsample factor that keeps it is "
            f"{max_downsample(fastest, sfreq)}."
        )
    loud = {name: c for name, c in channels.items() if c.aliased_db is not None and c.aliased_db >= ALIAS_WARN_DB}
    if loud:
        worst = max(loud.values(), key=lambda c: c.aliased_db or 0.0)
        warnings.append(
            f"block averaging by {n} aliases power from above {fn:.3g} Hz into the band below it: "
            f"up to {worst.aliased_db:.1f} dB of the in-band power, on {len(loud)} of {len(channels)} "
            f"channel(s); the strongest component, {worst.alias_from_hz:.3g} Hz, lands on "
            f"{worst.alias_to_hz:.3g} Hz at {worst.alias_gain_db:.1f} dB. --antialias low-passes "
            "before averaging."
            if not antialias else
            f"after the anti-alias low-pass, {worst.aliased_db:+.1f} dB of power still folds into the "
            f"band below {fn:.3g} Hz on {len(loud)} of {len(channels)} channel(s)."
        )
    return SamplingCheck(
        sfreq=float(sfreq), downsample=n, nyquist_hz=float(fn), antialias=bool(antialias),
        cutoff_hz=float(CUTOFF_FRACTION * fn) if antialias and n > 1 else None, channels=channels,
        max_downsample=keep, warnings=tuple(warnings),
    )
