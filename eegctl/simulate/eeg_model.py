"""Synthetic 23-channel scalp EEG with one focal seizure (the bundled sample recording).

The model is phenomenological but physiologically motivated; every part is a small stochastic
system integrated exactly (linear parts) or with an exponential Euler step (the nonlinear part).

Electrodes and montage
    21 scalp electrodes of the 10-20 system (plus FT9/FT10) on a flattened unit head. The 23
    channels are the CHB-MIT bipolar derivations (``V(A) - V(B)`` for channel ``A-B``), so
    channel 15 and channel 23 (``T8-P8``) are identical and ``P7-T7 = -(T7-P7)``, as in CHB-MIT.

Background (every electrode, all the time)
    * 1/f^beta activity: at each electrode a sum of ``n_ou`` Ornstein-Uhlenbeck processes with
      log-spaced time constants tau_k (2.5 ms ... 80 ms) and variances proportional to
      tau_k^(beta - 1); a log-spaced sum of Lorentzians tau/(1 + (2 pi f tau)^2) has a
      power spectrum close to 1/f^beta between 1/(2 pi tau_max) and 1/(2 pi tau_min).
      The electrode processes are mixed by a Gaussian spatial kernel (length ``bg_length``)
      so that neighbouring electrodes are correlated (volume conduction).
    * posterior alpha: two stochastic damped oscillators (complex OU processes)
      dz = (-gamma + i 2 pi f_alpha) z dt + sigma dW, near O1 and O2, gamma = 2 pi * HWHM,
      projected through a Gaussian lead field of width ``alpha_width``.
    * amplifier noise: white, at each electrode, ``sensor_noise_uv`` RMS per bipolar channel.
    * postictal suppression: after the offset the background is multiplied by
      1 - s exp(-(t - offset)/tau_post).

Seizure (one ictal generator, a noisy Stuart-Landau oscillator: the normal form of a
supercritical Hopf bifurcation, the "SupH" onset/offset class of Saggio et al. 2020,
eLife 9:e55632; cf. the Epileptor, Jirsa et al. 2014, Brain 137:2210)
    dz = [(lambda(t) + i omega(t)) z - |z|^2 z] dt + sigma_z dW   (z complex)
    lambda = lambda_pre < 0 before the onset and after the offset (a noisy fixed point, no
    rhythm); at the onset lambda jumps to lambda_on > 0 (a limit cycle of radius
    sqrt(lambda) appears within about a second) and grows linearly to lambda_peak at the
    offset (the amplitude grows by sqrt(lambda_peak / lambda_on)); the rhythm stops within a
    fraction of a second after the offset. omega(t) = 2 pi f(t) slows from f_on to f_end:
    f(t) = f_end + (f_on - f_end) exp(-(t - onset)/tau_f). The EEG waveform is
    |z| * w(arg z), w = cos(phi) - b(t) * (von Mises spike - its mean), normalised to unit
    RMS per cycle: a rhythmic onset that turns into spike-and-wave (b grows from 0 to
    ``spike_gain`` with time constant tau_f).
    The generator sits at ``focus`` (right posterior temporal, between T8, P8 and P4, by default) with a Gaussian lead field of
    width ``focus_width``; from ``spread_delay_s`` after onset the same rhythm, delayed by
    ``spread_lag_s``, also appears at the mirror-image (contralateral) site, ramping to
    ``spread_gain`` over ``spread_ramp_s`` (propagation). Channel involvement is therefore
    channel dependent, with phase reversals around the focus.

Shared with the true plant
    :class:`eegctl.simulate.sample_plant.SampleSeizurePlant` steps the same generator with a
    stimulation input, through the same functions (:func:`ictal_traces`, :func:`sl_step`,
    :func:`ictal_source`, :func:`lead_fields`, :func:`background`, :func:`sensor_noise`).

Amplitude calibration (microvolts)
    The background is scaled so that the median pre-ictal RMS over channels is
    ``background_rms_uv``; the ictal field so that the most involved channel's ictal RMS
    (over the seizure) is ``seizure_rms_uv``.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

import numpy as np
from scipy.signal import lfilter

from eegctl.options import SAMPLE_SEED

__all__ = [
    "CHBMIT_CHANNELS",
    "DEFAULT_SEED",
    "ELECTRODE_POSITIONS",
    "SampleModelParams",
    "default_seizure_times",
    "generate_sample",
]

#: Default seed of the bundled sample recording (chosen before looking at any output).
DEFAULT_SEED = SAMPLE_SEED

#: The 23 CHB-MIT bipolar channels in file order (METHOD.md section 1); T8-P8 appears twice.
CHBMIT_CHANNELS: tuple[str, ...] = (
    "FP1-F7", "F7-T7", "T7-P7", "P7-O1", "FP1-F3", "F3-C3", "C3-P3", "P3-O1",
    "FP2-F4", "F4-C4", "C4-P4", "P4-O2", "FP2-F8", "F8-T8", "T8-P8", "P8-O2",
    "FZ-CZ", "CZ-PZ", "P7-T7", "T7-FT9", "FT9-FT10", "FT10-T8", "T8-P8",
)  # fmt: skip


def _ring(angle_deg: float, radius: float = 0.8) -> tuple[float, float]:
    a = np.deg2rad(angle_deg)
    return (float(radius * np.cos(a)), float(radius * np.sin(a)))


#: Electrode positions on a flattened unit head (x to the right ear, y to the nose).
ELECTRODE_POSITIONS: dict[str, tuple[float, float]] = {
    "FP1": _ring(108), "FP2": _ring(72), "F7": _ring(144), "F8": _ring(36),
    "T7": _ring(180), "T8": _ring(0), "P7": _ring(216), "P8": _ring(324),
    "O1": _ring(252), "O2": _ring(288),
    "F3": (-0.34, 0.43), "F4": (0.34, 0.43), "C3": (-0.40, 0.0), "C4": (0.40, 0.0),
    "P3": (-0.34, -0.43), "P4": (0.34, -0.43), "FZ": (0.0, 0.40), "CZ": (0.0, 0.0),
    "PZ": (0.0, -0.40), "FT9": _ring(162, 1.0), "FT10": _ring(18, 1.0),
}  # fmt: skip


@dataclass(frozen=True)
class SampleModelParams:
    """Parameters of the synthetic EEG model (units in the field names or noted).

    Attributes
    ----------
    background_rms_uv : median pre-ictal RMS over channels [uV].
    seizure_rms_uv : ictal RMS of the most involved channel over the seizure [uV].
    sensor_noise_uv : white amplifier noise per channel [uV RMS].
    beta : exponent of the 1/f^beta background.
    n_ou, tau_min_s, tau_max_s : number and log-spaced time constants [s] of the OU processes.
    bg_length : spatial correlation length of the background (head radius = 1).
    alpha_freqs_hz : frequencies [Hz] of the two posterior alpha oscillators (left, right).
    alpha_hwhm_hz : half width at half maximum of the alpha peak [Hz].
    alpha_share : approximate fraction of background variance at an occipital electrode due to alpha.
    alpha_width : width of the alpha lead field.
    lambda_pre, lambda_on, lambda_peak : Hopf parameter [1/s] before, at onset, at offset.
    sigma_z : noise intensity of the ictal oscillator [1/sqrt(s)].
    f_on_hz, f_end_hz, tau_f_s : ictal frequency at onset, its asymptote [Hz], slowing time [s].
    spike_gain, spike_kappa : spike-and-wave spike size (relative) and von Mises width [rad^2].
    focus, focus_width : position and lead-field width of the ictal generator.
    spread_delay_s, spread_ramp_s, spread_gain, spread_lag_s : contralateral propagation.
    postictal_suppression, postictal_tau_s : background suppression after offset and its
        recovery time [s].
    """

    background_rms_uv: float = 30.0
    seizure_rms_uv: float = 150.0
    sensor_noise_uv: float = 1.0
    beta: float = 1.5
    n_ou: int = 7
    tau_min_s: float = 0.0025
    tau_max_s: float = 0.08
    bg_length: float = 0.2
    alpha_freqs_hz: tuple[float, float] = (9.8, 10.2)
    alpha_hwhm_hz: float = 1.0
    alpha_share: float = 0.8
    alpha_width: float = 0.6
    lambda_pre: float = -10.0
    lambda_on: float = 4.0
    lambda_peak: float = 16.0
    sigma_z: float = 0.3
    f_on_hz: float = 6.0
    f_end_hz: float = 3.0
    tau_f_s: float = 20.0
    spike_gain: float = 1.5
    spike_kappa: float = 0.1
    focus: tuple[float, float] = (0.70, -0.30)
    focus_width: float = 0.30
    spread_delay_s: float = 10.0
    spread_ramp_s: float = 20.0
    spread_gain: float = 0.5
    spread_lag_s: float = 0.02
    postictal_suppression: float = 0.5
    postictal_tau_s: float = 15.0


def default_seizure_times(duration_s: float) -> tuple[float, float]:
    """Default onset and offset [s]: round(5/12 * duration) and round(3/4 * duration).

    For the default 240 s this gives 100 s and 180 s, so the paper's 93.75 s window (onset at
    37.5 s) spans 62.5-156.25 s and ends well inside the seizure.
    """
    return float(round(duration_s * 5 / 12)), float(round(duration_s * 3 / 4))


def _bipolar_matrix(ch_names: tuple[str, ...], electrodes: list[str]) -> np.ndarray:
    """(n_channels, n_electrodes) matrix M with channel ``A-B`` = V(A) - V(B)."""
    idx = {e: i for i, e in enumerate(electrodes)}
    m = np.zeros((len(ch_names), len(electrodes)))
    for c, name in enumerate(ch_names):
        a, b = name.split("-")
        m[c, idx[a]] += 1.0
        m[c, idx[b]] -= 1.0
    return m


def _gauss_field(pos: np.ndarray, centre: tuple[float, float], width: float) -> np.ndarray:
    d2 = np.sum((pos - np.asarray(centre)) ** 2, axis=1)
    return np.exp(-d2 / (2.0 * width**2))


def _ou_sum(rng: np.random.Generator, n_times: int, n_el: int, dt: float, p: SampleModelParams):
    """(n_times, n_el) 1/f^beta-like noise: sum of exactly discretised OU processes."""
    taus = np.geomspace(p.tau_min_s, p.tau_max_s, p.n_ou)
    out = np.zeros((n_times, n_el))
    for tau in taus:
        a = np.exp(-dt / tau)
        var = tau ** (p.beta - 1.0)  # stationary variance of this component
        e = rng.standard_normal((n_times, n_el)) * np.sqrt(var * (1.0 - a * a))
        x0 = rng.standard_normal(n_el) * np.sqrt(var)
        y, _ = lfilter([1.0], [1.0, -a], e, axis=0, zi=(a * x0)[None, :])
        out += y
    return out


def _complex_ou(rng: np.random.Generator, n_times: int, dt: float, f_hz: float, hwhm_hz: float):
    """Real part of a stationary complex OU process with a Lorentzian peak at ``f_hz``."""
    gamma = 2.0 * np.pi * hwhm_hz
    a = np.exp((-gamma + 2j * np.pi * f_hz) * dt)
    s = np.sqrt((1.0 - np.exp(-2.0 * gamma * dt)) / 2.0)  # unit stationary variance of Re z
    e = (rng.standard_normal(n_times) + 1j * rng.standard_normal(n_times)) * s
    z0 = (rng.standard_normal() + 1j * rng.standard_normal()) / np.sqrt(2.0)
    z, _ = lfilter([1.0], [1.0, -a], e, zi=np.array([a * z0]))
    return z.real * np.sqrt(2.0)


def ictal_traces(t: np.ndarray, onset: float, offset: float, p: SampleModelParams) -> dict[str, np.ndarray]:
    """Time-varying parameters of the ictal generator at times ``t`` [s] (module docstring).

    Returns ``lambda`` [1/s], ``freq_hz``, ``growth`` (complex ``exp((lambda + i omega) dt)`` of
    the exponential Euler step, dt = t[1] - t[0]), ``spike`` (the spike-and-wave gain b) and
    ``spread`` (the mirror site's gain), each of shape ``t.shape``.
    """
    dt = t[1] - t[0]
    after = np.clip(t - onset, 0.0, None)
    ictal = (t >= onset) & (t < offset)
    frac = np.clip((t - onset) / (offset - onset), 0.0, 1.0)
    lam = np.where(ictal, p.lambda_on + (p.lambda_peak - p.lambda_on) * frac, p.lambda_pre)
    f = p.f_end_hz + (p.f_on_hz - p.f_end_hz) * np.exp(-after / p.tau_f_s)
    return {
        "lambda": lam,
        "freq_hz": f,
        "growth": np.exp((lam + 2j * np.pi * f) * dt),
        "spike": p.spike_gain * (1.0 - np.exp(-after / p.tau_f_s)),
        "spread": p.spread_gain * np.clip((t - onset - p.spread_delay_s) / p.spread_ramp_s, 0.0, 1.0),
    }


def sl_step(zr, zi, gr, gi, dt: float, nr, ni):
    """One exponential Euler step of the Stuart-Landau oscillator in real arithmetic.

    ``z' = z * growth - |z|^2 z dt + noise`` with ``z = zr + i zi``, ``growth = gr + i gi``
    (:func:`ictal_traces`) and ``noise = nr + i ni`` (already scaled): the exact linear part and
    an explicit cubic term. Works on floats and on arrays (lanes) alike; returns ``(zr', zi')``.
    """
    r2 = zr * zr + zi * zi
    return zr * gr - zi * gi - r2 * zr * dt + nr, zr * gi + zi * gr - r2 * zi * dt + ni


def ictal_noise_scale(p: SampleModelParams, dt: float) -> float:
    """Standard deviation of each of Re and Im of the ictal noise per step: ``sigma_z sqrt(dt / 2)``."""
    return float(p.sigma_z * np.sqrt(dt / 2))


@functools.lru_cache(maxsize=16)
def _spike_constants(kappa: float) -> tuple[float, float, float]:
    """Mean of the von Mises bump over a cycle, and the two cycle means (c1, c2) that give the
    mean square of ``cos(phi) - b (bump - mean)`` as ``0.5 - 2 b c1 + b^2 c2``."""
    grid = np.linspace(-np.pi, np.pi, 720, endpoint=False)
    bump = np.exp((np.cos(grid) - 1.0) / kappa)
    bump_mean = bump.mean()
    c1 = np.mean(np.cos(grid) * (bump - bump_mean))
    c2 = np.mean((bump - bump_mean) ** 2)
    return bump_mean, c1, c2


def ictal_source(zr: np.ndarray, zi: np.ndarray, spike: np.ndarray, p: SampleModelParams) -> np.ndarray:
    """The generator's EEG waveform ``|z| w(arg z)`` (module docstring), elementwise.

    ``w = (cos(phi) - b (von Mises spike - its mean)) / norm`` has unit RMS per cycle; at
    ``b = 0`` the source is ``sqrt(2) Re z``.
    """
    cos_phase = np.cos(np.arctan2(zi, zr))
    bump_mean, c1, c2 = _spike_constants(p.spike_kappa)
    spike_wave = np.exp((cos_phase - 1.0) / p.spike_kappa) - bump_mean
    norm = np.sqrt(0.5 - 2.0 * spike * c1 + spike**2 * c2)
    w = (cos_phase - spike * spike_wave) / norm
    return np.abs(zr + 1j * zi) * w  # numpy's complex abs (not hypot: the bundled sample's bits)


def spread_lag(p: SampleModelParams, sfreq: float) -> int:
    """Delay of the mirror site's copy of the rhythm, in samples."""
    return int(round(p.spread_lag_s * sfreq))


def _ictal_path(rng, traces: dict[str, np.ndarray], dt: float, p: SampleModelParams):
    """(Re z, Im z) of the generator over the traces' times (draws: all Re, then all Im noise)."""
    n = traces["growth"].size
    c = ictal_noise_scale(p, dt)
    nr = rng.standard_normal(n) * c
    ni = rng.standard_normal(n) * c
    gr, gi = traces["growth"].real, traces["growth"].imag
    zr, zi = np.empty(n), np.empty(n)
    a, b = nr[0], ni[0]
    for i in range(n):
        zr[i], zi[i] = a, b
        a, b = sl_step(a, b, gr[i], gi[i], dt, nr[i], ni[i])
    return zr, zi


def _montage() -> tuple[np.ndarray, np.ndarray]:
    """Electrode positions (21, 2) and the bipolar montage matrix (23, 21) of the CHB-MIT channels."""
    electrodes = list(ELECTRODE_POSITIONS)
    pos = np.array([ELECTRODE_POSITIONS[e] for e in electrodes])
    return pos, _bipolar_matrix(CHBMIT_CHANNELS, electrodes)


def lead_fields(p: SampleModelParams) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(bip, g_focus, g_mirror)``: the montage matrix (23, 21) and the two ictal lead fields
    per channel (23,) (focus, and its contralateral mirror image), before calibration."""
    pos, bip = _montage()
    mirror = (-p.focus[0], p.focus[1])
    return bip, bip @ _gauss_field(pos, p.focus, p.focus_width), bip @ _gauss_field(pos, mirror, p.focus_width)


def background(rng, t: np.ndarray, onset: float, offset: float, p: SampleModelParams) -> np.ndarray:
    """(n_times, 23) background EEG [uV]: spatially smoothed 1/f^beta + posterior alpha, scaled
    to ``background_rms_uv`` (median pre-ictal channel RMS), times the postictal envelope."""
    n_times, dt = t.size, t[1] - t[0]
    pos, bip = _montage()
    d2 = np.sum((pos[:, None, :] - pos[None, :, :]) ** 2, axis=2)
    kernel = np.exp(-d2 / (2.0 * p.bg_length**2))
    kernel /= np.sqrt(np.sum(kernel**2, axis=1, keepdims=True))
    pink = _ou_sum(rng, n_times, pos.shape[0], dt, p) @ kernel.T
    pink /= pink.std()
    alpha = np.zeros_like(pink)
    w_a = np.sqrt(p.alpha_share / (1.0 - p.alpha_share))
    for centre, f_a in zip(((-0.2, -0.85), (0.2, -0.85)), p.alpha_freqs_hz, strict=True):
        alpha += w_a * np.outer(
            _complex_ou(rng, n_times, dt, f_a, p.alpha_hwhm_hz),
            _gauss_field(pos, centre, p.alpha_width),
        )
    bg = (pink + alpha) @ bip.T
    pre = t < onset
    bg *= p.background_rms_uv / np.median(np.sqrt(np.mean(bg[pre] ** 2, axis=0)))
    post = np.clip(t - offset, 0.0, None)
    envelope = 1.0 - p.postictal_suppression * np.exp(-post / p.postictal_tau_s) * (t >= offset)
    bg *= envelope[:, None]
    return bg


def sensor_noise(rng, n_times: int, p: SampleModelParams) -> np.ndarray:
    """(n_times, 23) amplifier noise [uV], drawn at the electrodes (so P7-T7 = -(T7-P7) exactly);
    ``sensor_noise_uv`` RMS per channel."""
    _, bip = _montage()
    sensor = rng.standard_normal((n_times, bip.shape[1])) * (p.sensor_noise_uv / np.sqrt(2.0))
    return sensor @ bip.T


def seizure_times(duration_s: float, sfreq: float, onset_s: float | None, offset_s: float | None) -> tuple[float, float]:
    """Onset and offset [s] (defaults :func:`default_seizure_times`), validated."""
    d_on, d_off = default_seizure_times(duration_s)
    onset = float(d_on if onset_s is None else onset_s)
    offset = float(d_off if offset_s is None else offset_s)
    _validate(float(duration_s), float(sfreq), onset, offset)
    return onset, offset


def _validate(duration_s, sfreq, onset_s, offset_s) -> None:
    if not np.isfinite(sfreq) or sfreq < 64:
        raise ValueError(f"sfreq must be a number >= 64 Hz; got {sfreq!r}. Use e.g. 256.")
    if not np.isfinite(duration_s) or duration_s < 20:
        raise ValueError(
            f"duration_s must be at least 20 s; got {duration_s!r}. Use e.g. 240 (the default)."
        )
    if not (2.0 <= onset_s and onset_s + 2.0 <= offset_s <= duration_s):
        raise ValueError(
            "seizure times must satisfy 2 <= onset_s, onset_s + 2 <= offset_s <= duration_s; "
            f"got onset_s={onset_s!r}, offset_s={offset_s!r}, duration_s={duration_s!r}. "
            "Leave them unset for the defaults (5/12 and 3/4 of the duration)."
        )


def generate_sample(
    seed: int | np.random.Generator = DEFAULT_SEED,
    duration_s: float = 240.0,
    sfreq: float = 256.0,
    onset_s: float | None = None,
    offset_s: float | None = None,
    params: SampleModelParams | None = None,
) -> tuple[np.ndarray, list[str], dict]:
    """Generate a synthetic CHB-MIT-like recording with one seizure.

    Parameters
    ----------
    seed : int or numpy Generator
        Seed of ``numpy.random.default_rng`` (default :data:`DEFAULT_SEED`); same seed, same data.
    duration_s : float
        Length [s], at least 20; ``n_times = round(duration_s * sfreq)``.
    sfreq : float
        Sampling rate [Hz], at least 64.
    onset_s, offset_s : float, optional
        Seizure onset and offset [s]; default :func:`default_seizure_times` (100 s, 180 s for
        240 s).
    params : SampleModelParams, optional
        Model parameters (see the module docstring).

    Returns
    -------
    data : ndarray, shape (n_times, 23)
        Bipolar EEG in microvolts, samples first; columns 14 and 22 (T8-P8) are identical.
    ch_names : list of str
        :data:`CHBMIT_CHANNELS`.
    meta : dict
        ``onset_s``, ``offset_s``, ``duration_s``, ``sfreq``, ``seed`` (None for a Generator),
        ``model``, ``params`` (dict), per-channel ``background_rms_uv`` (pre-ictal) and
        ``ictal_rms_uv`` (the ictal component over the seizure), ``ictal_scale`` (uV per unit of
        the generator's waveform: the calibration), ``lambda`` and ``freq_hz``
        traces (n_times,) of the ictal oscillator.
    """
    p = params if params is not None else SampleModelParams()
    onset, offset = seizure_times(duration_s, sfreq, onset_s, offset_s)
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    n_times = int(round(duration_s * sfreq))
    dt = 1.0 / sfreq
    t = np.arange(n_times) * dt
    bg = background(rng, t, onset, offset, p)

    # seizure: Stuart-Landau generator at the focus, propagating to the mirror site
    traces = ictal_traces(t, onset, offset, p)
    zr, zi = _ictal_path(rng, traces, dt, p)
    src = ictal_source(zr, zi, traces["spike"], p)
    lag = spread_lag(p, sfreq)
    src_lag = np.concatenate([np.zeros(lag), src[: n_times - lag]])
    _, g_focus, g_mirror = lead_fields(p)
    ictal = np.outer(src, g_focus) + np.outer(traces["spread"] * src_lag, g_mirror)
    during = (t >= onset) & (t < offset)
    ictal_rms = np.sqrt(np.mean(ictal[during] ** 2, axis=0))
    scale = p.seizure_rms_uv / ictal_rms.max()
    ictal *= scale

    data = bg + ictal + sensor_noise(rng, n_times, p)
    dup = [i for i, c in enumerate(CHBMIT_CHANNELS) if c == "T8-P8"]
    data[:, dup[1]] = data[:, dup[0]]  # one physical derivation recorded twice, as in CHB-MIT

    meta = {
        "model": "eegctl.simulate.eeg_model (1/f + alpha background, Stuart-Landau seizure)",
        "seed": None if isinstance(seed, np.random.Generator) else int(seed),
        "sfreq": float(sfreq),
        "duration_s": n_times / sfreq,
        "onset_s": onset,
        "offset_s": offset,
        "params": dataclasses.asdict(p),
        "background_rms_uv": np.sqrt(np.mean(data[t < onset] ** 2, axis=0)),
        "ictal_rms_uv": ictal_rms * scale,
        "ictal_scale": float(scale),
        "lambda": traces["lambda"],
        "freq_hz": traces["freq_hz"],
    }
    return data, list(CHBMIT_CHANNELS), meta
