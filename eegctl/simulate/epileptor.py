"""The stochastic Epileptor as a true plant with a stimulation input (issue 14, item 6b).

The Epileptor (Jirsa, Stacey, Quilichini, Ivanov & Bernard 2014, *On the nature of seizure
dynamics*, Brain 137:2210) in the six-dimensional two-population form of The Virtual Brain
(TVB, ``tvb/simulator/models/epileptor.py``, class ``Epileptor``), written here from its
equations. In the model's own time unit ``t'``::

    dx1/dt' = y1 - f1(x1, x2, z) - z + Iext1 + input_gain * s
    dy1/dt' = c - d x1^2 - y1
    dz/dt'  = r (s_z (x1 - x0) - z - 0.1 z^7 [z < 0])
    dx2/dt' = -y2 + x2 - x2^3 + Iext2 + bb g - 0.3 (z - 3.5) + x2_input_weight * input_gain * s
    dy2/dt' = (-y2 + f2(x2)) / tau
    dg/dt'  = -0.01 (g - 0.1 x1)

    f1 = a x1^3 - b x1^2                      if x1 < 0
         (x2 - 0.6 (z - 4)^2 - slope) x1       if x1 >= 0
    f2 = 0 if x2 < -0.25, else aa (x2 + 0.25)

``g`` is TVB's low-pass of ``x1`` (``bb g`` with bb = 2 equals the paper's ``0.002 g(x1)``).
Parameters are TVB's defaults (= Jirsa 2014, Table 1): a = 1, b = 3, c = 1, d = 5,
r = 0.00035, s_z = 4 (TVB's ``s``), x0 = -1.6, Iext1 = 3.1, slope = 0, Iext2 = 0.45, tau = 10,
aa = 6, bb = 2, and all couplings Kvf = Kf = Ks = 0 (one region, no network).

**Noise** (TVB's additive noise, as in its Epileptor demos): ``nsig = (0.003, 0.003, 0, 0.003,
0.003, 0)`` on ``(x1, y1, z, x2, y2, g)``, entering as ``sqrt(2 nsig) dW(t')``; z and g get
none. Only the noisy variables take noise rows: ``n_noise = 4 * substeps``.

**Time.** TVB integrates in "ms". In that unit a seizure would last about a second and the
fast discharges would run near 150 Hz, which aliases at the 16 Hz analysis rate. Here
``time_scale`` = 20 model units per second (1 unit = 50 ms). Seizure duration fixes the
choice: it puts seizures in Jirsa 2014's "tens of seconds". The project's recorded seizures
are of that length (CHB-MIT chb01: 27 and 40 s; the bundled sample: 80 s). It also fits one
uncontrolled cycle into the paper's analysis layout: 37.5 s before onset inside one
interictal interval, then the seizure inside the remaining 56.25 s.

Measured at this mapping (16 lanes x 200 s, seed 2026; tests/unit/test_epileptor.py checks
the bands):

- seizures last 42.5 +- 4.2 s, with 40.3 +- 2.5 s between them (noise-free: 51.5 s and 47.9 s;
  noise advances both transitions);
- x1's fast discharges run at 3.04 +- 0.18 Hz (zero up-crossings; x1's PSD peaks at 3.5 Hz);
- x2's spike-wave events run at 0.57 +- 0.06 Hz;
- the observation's ictal PSD peaks at 1.25 Hz (a broad 0.75-1.5 Hz hump, with a second
  hump at 3-3.75 Hz from x1), and only 3.2 % of its power lies above 8 Hz.

All of this is well below the 8 Hz Nyquist frequency of the 16 Hz analysis rate.

**Integration.** Euler-Maruyama in model time, with ``substeps`` (default 2) fixed substeps
per native step ``1 / fs``: h = time_scale / fs / substeps = 0.039 units at 256 Hz. The fast
subsystem is stiff. Its Jacobian reaches -24 per unit near x1 = -2, so explicit Euler needs
h < 0.083. One substep per native step (h = 0.078, |J| h up to 1.87) stays finite but distorts
the cycle: the noise-free seizure lasts 55.4 s with 1 substep, 51.5 s with 2 and 50.1 s with 4.
The default of 2 is the cost/accuracy compromise (about 75 us per native step for 1-32 lanes).

**Observation**: the LFP-like ``obs_scale * (-x1 + x2)`` in ``obs_units`` "a.u." (obs_scale 1:
the model's own units; the pipeline normalizes by min-max anyway). **Exogenous part**: white
measurement noise of std ``exo_std`` (default 0).

**Stimulation**: a current ``s`` (in units of Iext1, "a.u.") added to the x1 equation with
``input_gain`` (default 1), i.e. a change of Iext1 by ``input_gain * s``. Per second,
``dx1/dt = time_scale * input_gain * s``, so ``response = -obs_scale * time_scale * input_gain``
(a.u. / s per input unit): a positive s lowers the observation. That is the instantaneous rate.
Over a whole 16 Hz control step the observation moves much less, because x1 relaxes fast
(about 300 /s between seizures). Measured with constant s over one block of 16 samples (16
lanes, seed 7): the block mean moves by 0.065 x ``response * s * dt`` between seizures and by
0.26-0.71 x during them (5-95 %). During seizures the input also shifts the discharge phase.
A calibration that probes the plant finds the effective gain, not ``response``.

**Reach of the input.** In the x1 equation the input reaches population 2 (x2, y2: the
spike-wave) only through the slow z (rate r) and the filter g (0.001 bb per unit). A full-state
discrete LQR at 16 Hz on :meth:`EpileptorPlant.linearization` (Q = I, R = 1, 8 lanes, seed 3,
control over the paper window's 56 s after onset) holds x1 (its std falls from 1.0 to 0.03).
x2 keeps oscillating (std 0.37 uncontrolled, 0.45 controlled), so the observation's
0.3-5 Hz power falls by only 1.3 dB (2.5 dB with Q = C'C + 1e-3 I). ``x2_input_weight = 1``
lets the same current also enter x2's equation (a stimulus that reaches both populations).
The same LQR then reduces the power by 14 dB, but the first-order ``response`` is 0 (the two
effects cancel in -x1 + x2). The default stays the issue's input, x1 only.

**Seizure times**: :func:`seizure_events` finds onsets and offsets in a recording from ``x1``.
A sample is ictal when ``x1 > -1``. Measured at 256 Hz (8 lanes x 200 s, seed 2026): during a
seizure x1 dips below -1 only briefly within a discharge (to -1.06 at most; such gaps are
shorter than the 2 s merged over). Between seizures, 1 s away from the transitions, it stays
below -1.16. :meth:`EpileptorPlant.initial_state` starts every lane at the noise-free
trajectory's state ``onset_s`` seconds before one of its onsets
(:meth:`EpileptorPlant.cycle`). The first onset is therefore at ``onset_s`` (37.5 s by
default, the paper's layout) up to the jitter noise adds, which :func:`seizure_events`
measures: 37.1 +- 0.7 s, range 36.3-39.1 s (16 lanes, seed 2026).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field, fields

import numpy as np

from eegctl.errors import InputError
from eegctl.simulate.plants import PlantRecording

__all__ = ["EpileptorCycle", "EpileptorPlant", "seizure_events"]

#: a sample is ictal when x1 exceeds this (see the module docstring)
ICTAL_X1 = -1.0


@dataclass(frozen=True)
class EpileptorCycle:
    """The noise-free Epileptor's seizure cycle (model time converted to seconds).

    Attributes
    ----------
    start_state : ndarray, shape (6,)
        The state ``lead_s`` seconds before an onset of the noise-free trajectory.
    lead_s : float
        Time from ``start_state`` to that onset, s.
    seizure_s, interictal_s : float
        Duration of that seizure, and of the interval before it, s.
    equilibrium : ndarray, shape (6,)
        The zero-input fixed point (unstable: the model cycles around it).
    """

    start_state: np.ndarray
    lead_s: float
    seizure_s: float
    interictal_s: float
    equilibrium: np.ndarray


@dataclass(frozen=True)
class EpileptorPlant:
    """The stochastic 6-D Epileptor as a :class:`~eegctl.simulate.plants.StimulatedPlant`.

    State ``(x1, y1, z, x2, y2, g)``; one input (a current added to x1's equation); one
    observation ``obs_scale * (-x1 + x2)``. See the module docstring for the equations,
    the source of the parameters, the time mapping and the measured frequencies.

    Parameters
    ----------
    fs : float
        Native rate, Hz.
    time_scale : float
        Model time units per second.
    substeps : int
        Euler-Maruyama substeps per native step.
    onset_s : float
        Time of the first onset of the noise-free trajectory from :meth:`initial_state`, s.
    input_gain, obs_scale, exo_std : float
        Stimulation gain on dx1/dt' (per input unit), observation scale, std of the exogenous
        white measurement noise (obs_units).
    x2_input_weight : float
        The input's weight on dx2/dt' relative to dx1/dt' (default 0: the input enters x1 only;
        module docstring, "Reach of the input").
    x0, iext1, iext2, r, s_z, slope, a, b, c, d, tau, aa, bb : float
        Model parameters (TVB defaults).
    nsig : tuple of 6 floats
        Noise dispersions on (x1, y1, z, x2, y2, g); diffusion ``sqrt(2 nsig)`` per sqrt(unit).
    """

    fs: float = 256.0
    time_scale: float = 20.0
    substeps: int = 2
    onset_s: float = 37.5
    input_gain: float = 1.0
    x2_input_weight: float = 0.0
    obs_scale: float = 1.0
    exo_std: float = 0.0
    x0: float = -1.6
    iext1: float = 3.1
    iext2: float = 0.45
    r: float = 0.00035
    s_z: float = 4.0
    slope: float = 0.0
    a: float = 1.0
    b: float = 3.0
    c: float = 1.0
    d: float = 5.0
    tau: float = 10.0
    aa: float = 6.0
    bb: float = 2.0
    nsig: tuple[float, float, float, float, float, float] = (0.003, 0.003, 0.0, 0.003, 0.003, 0.0)
    name: str = "epileptor"
    n_state: int = 6
    n_in: int = 1
    n_obs: int = 1
    input_units: str = "a.u. (Iext1 current)"
    obs_units: str = "a.u."
    _noisy: np.ndarray = field(init=False, repr=False, compare=False)  # derived constants of the step
    _h: float = field(init=False, repr=False, compare=False)
    _amp: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not (self.fs > 0 and self.time_scale > 0 and self.substeps >= 1):
            raise InputError(f"fs and time_scale must be > 0 and substeps >= 1, got fs={self.fs!r}, "
                             f"time_scale={self.time_scale!r}, substeps={self.substeps!r}.")
        if len(self.nsig) != 6 or min(self.nsig) < 0:
            raise InputError(f"nsig must be 6 values >= 0 (x1, y1, z, x2, y2, g), got {self.nsig!r}.")
        noisy = np.flatnonzero(np.asarray(self.nsig) > 0)
        h = self.time_scale / self.fs / self.substeps
        object.__setattr__(self, "_noisy", noisy)
        object.__setattr__(self, "_h", h)
        object.__setattr__(self, "_amp", np.sqrt(2.0 * np.asarray(self.nsig)[noisy] * h))

    # ---- the StimulatedPlant protocol -------------------------------------------------------
    @property
    def noisy(self) -> np.ndarray:
        """Indices of the state variables that get noise (TVB demo: x1, y1, x2, y2)."""
        return self._noisy.copy()

    @property
    def n_noise(self) -> int:
        return int(self.noisy.size) * self.substeps

    @property
    def h(self) -> float:
        """Integration substep in model time units."""
        return self._h

    @property
    def response(self) -> np.ndarray:
        return np.array([[self.obs_scale * self.time_scale * self.input_gain * (self.x2_input_weight - 1.0)]])

    def drift(self, x: np.ndarray, s: np.ndarray | None = None) -> np.ndarray:
        """Right-hand side in model time, ``(n_lanes, 6)`` -> ``(n_lanes, 6)`` (per unit)."""
        out = np.empty_like(x)
        for k, rate in enumerate(_rates(self, *x.T, where=np.where, maximum=np.maximum)):
            out[:, k] = rate
        if s is not None:
            out[:, 0] += self.input_gain * s[:, 0]
            if self.x2_input_weight:
                out[:, 3] += self.x2_input_weight * self.input_gain * s[:, 0]
        return out

    def step(self, x: np.ndarray, i: int, s: np.ndarray | None, xi: np.ndarray) -> np.ndarray:
        """One native step ``1 / fs``: ``substeps`` Euler-Maruyama steps in model time."""
        h, idx = self._h, self._noisy
        kick = np.zeros((x.shape[0], self.substeps, 6))  # the noise increments, 0 on the variables without noise
        kick[:, :, idx] = self._amp * np.asarray(xi).reshape(x.shape[0], self.substeps, idx.size)
        s_arr = None if s is None else np.asarray(s, dtype=float).reshape(x.shape[0], 1)
        for k in range(self.substeps):
            x = x + h * self.drift(x, s_arr)
            x += kick[:, k]
        return x

    def observe(self, x: np.ndarray) -> np.ndarray:
        return self.obs_scale * (x[:, 3:4] - x[:, 0:1])

    def exogenous(self, rng: np.random.Generator, n_times: int, n_lanes: int) -> np.ndarray:
        if self.exo_std > 0:
            return self.exo_std * rng.standard_normal((n_times, n_lanes, 1))
        return np.zeros((n_times, n_lanes, 1))

    def initial_state(self, rng: np.random.Generator, n_lanes: int) -> np.ndarray:
        """Every lane at the noise-free state ``onset_s`` before an onset (draws nothing)."""
        return np.tile(self.cycle().start_state, (n_lanes, 1))

    # ---- what the transfer validation needs besides --------------------------------------
    def cycle(self) -> EpileptorCycle:
        """The noise-free seizure cycle of these parameters (integrated once per set of dynamics)."""
        return _cycle(self)

    @property
    def offset_s(self) -> float:
        """Offset of the first noise-free seizure from :meth:`initial_state`, s."""
        return self.onset_s + self.cycle().seizure_s

    @property
    def hold_state(self) -> np.ndarray:
        """The state a full-state reference controller holds: the zero-input fixed point (6,)."""
        return self.cycle().equilibrium

    def linearization(self, i: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """Continuous-time ``(A, B)`` about :attr:`hold_state`, per second (native time units).

        ``d(x - hold_state)/dt = A (x - hold_state) + B s`` to first order; A (6, 6), B (6, 1).
        The model is autonomous, so ``i`` is ignored.
        """
        return self.time_scale * self.jacobian(self.hold_state), self.time_scale * self._b_model()

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        """The drift's Jacobian at one state ``x`` (6,), in model time (per unit)."""
        x1, _, z, x2, _, _ = np.asarray(x, dtype=float)
        jac = np.zeros((6, 6))
        if x1 < 0:
            jac[0, 0] = -(3 * self.a * x1**2 - 2 * self.b * x1)
        else:
            jac[0, 0] = -(x2 - 0.6 * (z - 4.0) ** 2 - self.slope)
            jac[0, 2] = 1.2 * (z - 4.0) * x1
            jac[0, 3] = -x1
        jac[0, 1], jac[0, 2] = 1.0, jac[0, 2] - 1.0
        jac[1, 0], jac[1, 1] = -2 * self.d * x1, -1.0
        jac[2, 0] = self.r * self.s_z
        jac[2, 2] = -self.r * (1.0 + (0.7 * z**6 if z < 0 else 0.0))
        jac[3, 2], jac[3, 3], jac[3, 4], jac[3, 5] = -0.3, 1.0 - 3 * x2**2, -1.0, self.bb
        jac[4, 3] = (self.aa if x2 >= -0.25 else 0.0) / self.tau
        jac[4, 4] = -1.0 / self.tau
        jac[5, 0], jac[5, 5] = 0.001, -0.01
        return jac

    def _b_model(self) -> np.ndarray:
        return self.input_gain * np.array([[1.0], [0.0], [0.0], [self.x2_input_weight], [0.0], [0.0]])


def _rates(p: EpileptorPlant, x1, y1, z, x2, y2, g, *, where, maximum) -> tuple:
    """The six input-free rates of change (model time) of component values: arrays over lanes
    (``where=np.where, maximum=np.maximum``) or floats (:func:`_pick`, :func:`max`), same arithmetic."""
    x1sq, zm = x1 * x1, z - 4.0
    f1 = where(x1 < 0.0, x1sq * (p.a * x1 - p.b), (x2 - 0.6 * zm * zm - p.slope) * x1)
    dz = p.s_z * (x1 - p.x0) - z
    negative = z < 0.0
    if negative if isinstance(negative, bool) else negative.any():
        dz = dz - where(negative, 0.1 * z**7, 0.0)
    return (y1 - f1 - z + p.iext1,
            p.c - p.d * x1sq - y1,
            p.r * dz,
            x2 * (1.0 - x2 * x2) - y2 + (p.iext2 + 1.05) + p.bb * g - 0.3 * z,  # -0.3 (z - 3.5)
            (p.aa * maximum(x2 + 0.25, 0.0) - y2) / p.tau,  # f2 = aa (x2 + 0.25)^+
            0.001 * x1 - 0.01 * g)  # -0.01 (g - 0.1 x1)


def _pick(condition: bool, a: float, b: float) -> float:
    return a if condition else b


def seizure_events(recording: PlantRecording | np.ndarray, fs: float | None = None, *, merge_s: float = 2.0,
           min_s: float = 5.0) -> list[tuple[np.ndarray, np.ndarray]]:
    """Seizure onsets and offsets per lane, in seconds, from the Epileptor's ``x1``.

    A sample is ictal when ``x1 > -1`` (module docstring). Ictal runs separated by less than
    ``merge_s`` are merged; runs shorter than ``min_s`` are dropped unless they last to the end
    of the recording (a seizure that has just begun). An onset is the first ictal sample of a
    run; an offset the first sample after it (NaN if the run lasts to the end).

    Parameters
    ----------
    recording : PlantRecording, or ndarray of states (n_times, n_lanes, 6)
    fs : float
        Rate of the states, Hz (taken from the recording if given one).

    Returns
    -------
    list of (onsets, offsets), one per lane, each an ndarray of seconds.
    """
    if isinstance(recording, PlantRecording):
        states, fs = recording.states, recording.fs
    else:
        states = np.asarray(recording, dtype=float)
    if fs is None or states.ndim != 3 or states.shape[2] != 6:
        raise InputError(f"events needs states of shape (n_times, n_lanes, 6) and fs, got shape "
                         f"{getattr(states, 'shape', None)} and fs={fs!r}.")
    ictal = states[:, :, 0] > ICTAL_X1
    out = []
    for lane in range(states.shape[1]):  # per-lane run bookkeeping, on indices only
        edges = np.diff(np.concatenate([[0], ictal[:, lane].astype(np.int8), [0]]))
        starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
        if starts.size:
            keep = np.concatenate([[True], (starts[1:] - stops[:-1]) >= merge_s * fs])
            starts, stops = starts[keep], np.concatenate([stops[:-1][keep[1:]], stops[-1:]])
            long = ((stops - starts) >= min_s * fs) | (stops >= states.shape[0])
            starts, stops = starts[long], stops[long]
        off = np.where(stops >= states.shape[0], np.nan, stops / fs)
        out.append((starts / fs, off))
    return out


def _equilibrium(p: EpileptorPlant) -> np.ndarray:
    """The zero-input fixed point, on the branch x1 < 0 (one real root of a cubic in x1)."""
    # z = s_z (x1 - x0), y1 = c - d x1^2, and dx1 = 0 give a x1^3 + (d - b) x1^2 + s_z x1 - (c + iext1 + s_z x0) = 0
    roots = np.roots([p.a, p.d - p.b, p.s_z, -(p.c + p.iext1 + p.s_z * p.x0)])
    real = np.sort(roots[np.abs(roots.imag) < 1e-9].real)
    neg = real[real < 0]
    if not neg.size:
        raise InputError("these Epileptor parameters have no fixed point with x1 < 0.")
    x1 = float(neg[-1])
    z = p.s_z * (x1 - p.x0)
    g = 0.1 * x1
    # x2: -y2 + x2 - x2^3 + iext2 + bb g - 0.3 (z - 3.5) = 0 with y2 = f2(x2)
    const = p.iext2 + p.bb * g - 0.3 * (z - 3.5)
    cands = [r.real for r in np.roots([-1.0, 0.0, 1.0 - p.aa, const - 0.25 * p.aa]) if abs(r.imag) < 1e-9 and r.real >= -0.25]
    cands += [r.real for r in np.roots([-1.0, 0.0, 1.0, const]) if abs(r.imag) < 1e-9 and r.real < -0.25]
    x2 = float(min(cands))
    y2 = p.aa * (x2 + 0.25) if x2 >= -0.25 else 0.0
    return np.array([x1, p.c - p.d * x1**2, z, x2, y2, g])


#: fields that do not change the uncontrolled noise-free trajectory
_NOT_DYNAMICS = {"nsig", "onset_s", "input_gain", "x2_input_weight", "obs_scale", "exo_std", "name", "input_units",
                 "obs_units"}


def _cycle(p: EpileptorPlant) -> EpileptorCycle:
    """The cycle of ``p``: its start state ``onset_s`` before the second noise-free onset."""
    dyn = tuple((f.name, getattr(p, f.name)) for f in fields(p) if f.init and f.name not in _NOT_DYNAMICS)
    xs, onsets, offsets = _noise_free(dyn)
    on, prev_off = onsets[1], offsets[0]
    interictal = on - prev_off
    if p.onset_s > interictal:
        raise InputError(f"onset_s must not exceed the interictal interval ({interictal:.1f} s with these "
                         f"parameters), got {p.onset_s!r}.")
    start = xs[int(round((on - p.onset_s) * p.fs))]
    return EpileptorCycle(start_state=start.copy(), lead_s=float(p.onset_s), seizure_s=float(offsets[1] - on),
                          interictal_s=float(interictal), equilibrium=_equilibrium(p))


@functools.lru_cache(maxsize=8)
def _noise_free(dyn: tuple) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Integrate the noise-free model (same substep) until two seizures have ended.

    The first is the transient from an arbitrary interictal-like start; the cycle is measured
    on the second. Returns the states (n, 6) at the native rate, the onsets and offsets (s).
    """
    quiet = EpileptorPlant(**dict(dyn), nsig=(0.0,) * 6)
    chunk, h = int(round(10.0 * quiet.fs)), quiet.h
    xs = np.empty((0, 6))
    x = (-1.6, -10.0, 3.8, -0.9, 0.0, -0.16)
    onsets, offsets = np.empty(0), np.empty(0)
    while xs.shape[0] < 300.0 * quiet.fs:  # at the default mapping two cycles take about 190 s
        part = np.empty((chunk, 6))
        for k in range(chunk):  # quiet.step on one lane, in floats (the same Euler arithmetic, 10x faster)
            part[k] = x
            for _ in range(quiet.substeps):
                x = tuple(v + h * d for v, d in zip(x, _rates(quiet, *x, where=_pick, maximum=max), strict=True))
        xs = np.concatenate([xs, part])
        onsets, offsets = seizure_events(xs[:, None, :], quiet.fs)[0]
        if offsets.size >= 2 and np.all(np.isfinite(offsets[:2])):
            return xs, onsets, offsets
    raise InputError("these Epileptor parameters do not give recurrent seizures (fewer than 2 complete ones "
                     "in a noise-free run of 300 s); initial_state needs a seizure cycle.")
