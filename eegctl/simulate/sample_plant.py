"""The bundled sample's own generator as a true plant with a stimulation input (issue 14, 6a).

:class:`SampleSeizurePlant` is :mod:`eegctl.simulate.eeg_model` (the generator of
``data/chb00_01.edf``) observed on one bipolar channel, stepped at the sample's native rate
(256 Hz), with the same code: :func:`~eegctl.simulate.eeg_model.ictal_traces`,
:func:`~eegctl.simulate.eeg_model.sl_step`, :func:`~eegctl.simulate.eeg_model.ictal_source`,
:func:`~eegctl.simulate.eeg_model.lead_fields`, :func:`~eegctl.simulate.eeg_model.background`
and :func:`~eegctl.simulate.eeg_model.sensor_noise`.

Input (stated gain and units)
    The stimulus ``s`` (dimensionless "stimulus units") enters the real part of the ictal
    oscillator: ``d Re z += input_gain * s dt`` (explicit, like the cubic term, in the
    exponential Euler step), with ``input_gain`` in 1/s per stimulus unit (z is dimensionless;
    its limit-cycle radius is ``sqrt(lambda)``: 2 at the onset, 4 at the offset). The default
    75 /s is the speed of the onset limit cycle, ``omega_on sqrt(lambda_on) = 2 pi 6 Hz x 2``:
    a stimulus of order 1 is comparable with the oscillator's own drive.
    The observation's first-order response (:attr:`SampleSeizurePlant.response`, uV/s per
    stimulus unit) is ``ictal_scale * g_focus[channel] * sqrt(2) * input_gain``: exact for the
    sinusoidal waveform of the onset (b = 0, where the source is ``sqrt(2) Re z``); as
    spike-and-wave grows the local gain varies over the cycle. The mirror site sees the input
    ``spread_lag_s`` later, through the same z.

State, observation, exogenous part
    State ``(Re z, Im z, n, src_n, src_{n-1}, ..., src_{n-lag})``: the oscillator, the native
    sample index n (the generator's parameters and waveform change with time), the waveform
    ``src_n = |z| w(arg z)`` now and its delay line, which the mirror site repeats ``lag``
    samples later (5 at 256 Hz; zero before the recording starts, as in the generator). :meth:`observe` is the
    ictal part of the channel (uV); the exogenous part (background 1/f + alpha with its
    postictal envelope, and amplifier noise) is drawn whole by :meth:`exogenous` and is not
    touched by the input. Noise rows: 2 standard normals per step (Re, Im of the ictal noise).

Calibration
    The generator scales its ictal field per recording so that the most involved channel's
    ictal RMS is ``seizure_rms_uv``; a plant needs one fixed gain, ``ictal_scale`` (uV per unit
    of the source), by default that of the bundled sample (seed :data:`DEFAULT_SEED`, same
    parameters and timing), so that :func:`sample_recording` reproduces the bundled recording.

Ceiling
    The input moves only the ictal part, so suppression in the seizure band is capped by the
    in-band ictal-to-background power ratio of the channel
    (:func:`eegctl.evaluate.suppression.ceiling_db`). Measured on the bundled sample over the
    seizure (100-180 s) with the suppression metric's own PSD and band (256 Hz, Welch segments
    of 16 s, dominant band 2.8-3.8 Hz): 22.1 dB on P8-O2, the most involved channel, and
    20.4 dB on F8-T8 (the issue's "about 22" and "about 20 dB"; tests/unit/test_sample_plant.py).
    The cap depends on the samples: over the paper's analysis window (62.5-156.25 s, pre-ictal
    part included) it is 18.4 dB on P8-O2, and over the first 100 control steps at 16 Hz from
    the onset (the rhythm still growing, 6 Hz) 18-20 dB
    (tests/integration/test_state_feedback_acceptance.py).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np

from eegctl.errors import InputError
from eegctl.simulate import eeg_model as em
from eegctl.simulate.plants import PlantRecording, observe_all

__all__ = ["DEFAULT_INPUT_GAIN", "SampleSeizurePlant", "sample_recording"]

#: Default input gain [1/s per stimulus unit]: the onset limit cycle's speed (module docstring).
DEFAULT_INPUT_GAIN = 75.0


@functools.lru_cache(maxsize=8)
def _reference_scale(p: em.SampleModelParams, duration_s: float, sfreq: float, onset: float, offset: float) -> float:
    _, _, meta = em.generate_sample(em.DEFAULT_SEED, duration_s, sfreq, onset, offset, p)
    return float(meta["ictal_scale"])


@dataclass(frozen=True)
class SampleSeizurePlant:
    """The bundled sample's generator on one channel, with a stimulation input on Re z.

    Parameters
    ----------
    channel : str
        Observed bipolar channel (default ``"P8-O2"``, the most involved; ``"F8-T8"`` next).
    duration_s, sfreq, onset_s, offset_s : float
        Timing as :func:`~eegctl.simulate.eeg_model.generate_sample` (defaults 240 s, 256 Hz,
        onset 100 s, offset 180 s). The plant is defined on samples ``0 .. n_times``.
    params : SampleModelParams
        Generator parameters.
    input_gain : float
        1/s per stimulus unit (module docstring).
    ictal_scale : float, optional
        uV per unit of the ictal source; default the bundled sample's calibration.
    """

    channel: str = "P8-O2"
    duration_s: float = 240.0
    sfreq: float = 256.0
    onset_s: float | None = None
    offset_s: float | None = None
    params: em.SampleModelParams = field(default_factory=em.SampleModelParams)
    input_gain: float = DEFAULT_INPUT_GAIN
    ictal_scale: float | None = None
    name: str = field(default="sample-seizure", init=False)
    n_in: int = field(default=1, init=False)
    n_obs: int = field(default=1, init=False)
    n_noise: int = field(default=2, init=False)
    input_units: str = field(default="stimulus units", init=False)
    obs_units: str = field(default="uV", init=False)
    _scale: float = field(default=0.0, init=False, repr=False, compare=False)
    _gains: tuple[float, float] = field(default=(0.0, 0.0), init=False, repr=False, compare=False)
    _traces: dict[str, np.ndarray] = field(default_factory=dict, init=False, repr=False, compare=False)
    _noise_sd: float = field(default=0.0, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.channel not in em.CHBMIT_CHANNELS:
            raise InputError(f"channel must be one of the sample's channels {list(em.CHBMIT_CHANNELS)}, "
                             f"got {self.channel!r}. Use e.g. 'P8-O2'.")
        onset, offset = em.seizure_times(self.duration_s, self.sfreq, self.onset_s, self.offset_s)
        object.__setattr__(self, "onset_s", onset)
        object.__setattr__(self, "offset_s", offset)
        if self.ictal_scale is None:
            object.__setattr__(self, "ictal_scale",
                               _reference_scale(self.params, float(self.duration_s), float(self.sfreq), onset, offset))
        object.__setattr__(self, "_scale", float(self.ictal_scale))  # type: ignore[arg-type]
        t = np.arange(self.n_times + 1) / float(self.sfreq)
        traces = em.ictal_traces(t, onset, offset, self.params)
        traces["growth_re"], traces["growth_im"] = traces["growth"].real.copy(), traces["growth"].imag.copy()
        object.__setattr__(self, "_traces", traces)
        object.__setattr__(self, "_noise_sd", em.ictal_noise_scale(self.params, 1.0 / self.fs))
        _, g_focus, g_mirror = em.lead_fields(self.params)
        c = em.CHBMIT_CHANNELS.index(self.channel)
        object.__setattr__(self, "_gains", (float(g_focus[c]), float(g_mirror[c])))

    # --- StimulatedPlant -------------------------------------------------------------------
    @property
    def fs(self) -> float:
        return float(self.sfreq)

    @property
    def n_times(self) -> int:
        """Native samples of the recording, ``round(duration_s * sfreq)``."""
        return int(round(self.duration_s * self.sfreq))

    @property
    def lag(self) -> int:
        return em.spread_lag(self.params, self.sfreq)

    @property
    def n_state(self) -> int:
        return 4 + self.lag

    @property
    def response(self) -> np.ndarray:
        """(1, 1) d obs/dt per stimulus unit [uV/s] at the onset waveform (module docstring)."""
        return np.array([[self._scale * self._gains[0] * np.sqrt(2.0) * self.input_gain]])

    def initial_state(self, rng: np.random.Generator, n_lanes: int) -> np.ndarray:
        """z at sample 0 drawn like one step of the ictal noise (the generator's start); no history."""
        return self.state_at_start(rng.standard_normal((n_lanes, 2)) * em.ictal_noise_scale(self.params, 1.0 / self.fs))

    def state_at_start(self, z0: np.ndarray) -> np.ndarray:
        """(n_lanes, n_state) state at sample 0 with z = z0[:, 0] + i z0[:, 1] and no history."""
        x = np.zeros((z0.shape[0], self.n_state))
        x[:, :2] = z0
        x[:, 3] = em.ictal_source(x[:, 0], x[:, 1], self._traces["spike"][0], self.params)
        return x

    def exogenous(self, rng: np.random.Generator, n_times: int, n_lanes: int) -> np.ndarray:
        """(n_times, n_lanes, 1) background + amplifier noise on the channel [uV], each lane its own
        (the generator's per-recording background calibration is per lane)."""
        if n_times > self.n_times + 1:
            raise InputError(f"the plant covers {self.n_times + 1} samples ({self.duration_s} s); asked for {n_times}.")
        t = np.arange(n_times) / self.fs
        c = em.CHBMIT_CHANNELS.index(self.channel)
        out = np.empty((n_times, n_lanes, 1))
        for lane in range(n_lanes):  # one whole-recording draw per lane (not per step)
            out[:, lane, 0] = self._exogenous_lane(rng, t)[:, c]
        return out

    def _exogenous_lane(self, rng: np.random.Generator, t: np.ndarray) -> np.ndarray:
        return em.background(rng, t, self.onset_s, self.offset_s, self.params) + em.sensor_noise(rng, t.size, self.params)  # type: ignore[arg-type]

    def step(self, x: np.ndarray, i: int, s: np.ndarray | None, xi: np.ndarray) -> np.ndarray:
        tr, c = self._traces, self._noise_sd
        ar, ai = em.sl_step(x[:, 0], x[:, 1], tr["growth_re"][i], tr["growth_im"][i], 1.0 / self.fs, xi[:, 0] * c,
                            xi[:, 1] * c)
        if s is not None:
            ar = ar + self.input_gain * s[:, 0] / self.fs
        out = np.empty_like(x)
        out[:, 0], out[:, 1], out[:, 2] = ar, ai, i + 1
        out[:, 4:] = x[:, 3:-1]
        out[:, 3] = em.ictal_source(ar, ai, tr["spike"][i + 1], self.params)
        return out

    def observe(self, x: np.ndarray) -> np.ndarray:
        """(n_lanes, 1) ictal part of the channel [uV] (focus now + mirror site ``lag`` samples ago)."""
        spread = self._traces["spread"][x[:, 2].astype(int)]
        g_focus, g_mirror = self._gains
        return (((x[:, 3] * g_focus) + ((spread * x[:, -1]) * g_mirror)) * self._scale)[:, None]

    # --- references ----------------------------------------------------------------------
    def linearization(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """Continuous-time ``(A, B)`` of (Re z, Im z) about z = 0 (no rhythm: the state to hold) at
        native sample ``i``: ``A = [[lambda, -omega], [omega, lambda]]`` [1/s],
        ``B = [[input_gain], [0]]``. They act on the first two state components."""
        lam = float(self._traces["lambda"][i])
        om = 2.0 * np.pi * float(self._traces["freq_hz"][i])
        return np.array([[lam, -om], [om, lam]]), np.array([[self.input_gain], [0.0]])


def sample_recording(plant: SampleSeizurePlant, seed: int = em.DEFAULT_SEED) -> PlantRecording:
    """One lane recorded with :func:`~eegctl.simulate.eeg_model.generate_sample`'s draws.

    Draws in the generator's order (background, ictal noise, amplifier noise) from
    ``default_rng(seed)``, so the observed channel equals ``generate_sample(seed, ...)``'s (to
    rounding: the sum is taken in another order) when ``plant.ictal_scale`` is that recording's
    calibration (the default plant and seed: the bundled sample). ``noise`` and ``exogenous``
    drive :func:`eegctl.control.device.run_device` from any sample on.
    """
    n = plant.n_times
    t = np.arange(n) / plant.fs
    rng = np.random.default_rng(seed)
    bg = em.background(rng, t, plant.onset_s, plant.offset_s, plant.params)  # type: ignore[arg-type]
    xi = np.stack([rng.standard_normal(n), rng.standard_normal(n)], axis=-1)[:, None, :]
    c = em.CHBMIT_CHANNELS.index(plant.channel)
    exo = (bg + em.sensor_noise(rng, n, plant.params))[:, c][:, None, None]
    x = plant.state_at_start(xi[0] * em.ictal_noise_scale(plant.params, 1.0 / plant.fs))  # the generator's start
    states = np.empty((n, 1, plant.n_state))
    for i in range(n):
        states[i] = x
        if i + 1 < n:
            x = plant.step(x, i, None, xi[i])
    return PlantRecording(observed=observe_all(plant, states) + exo, states=states, noise=xi, exogenous=exo, fs=plant.fs)

