"""Typed findings of the model checks (:func:`eegctl.evaluate.model_checks.run_checks`).

Frozen dataclasses with named fields, so that they serialize into ``result.json`` under
``channels.NAME.checks`` (re-exported by :mod:`eegctl.results.checks`, the results layer's
name for them). Every check has a ``verdict`` (one word group) and a plain-language
``message`` with the numbers.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = [
    "SpectrumCheck",
    "PredictiveCheck",
    "MarkovCheck",
    "PawulaCheck",
    "ConditionalMoments",
    "ModelChecks",
    "SPECTRUM_VERDICTS",
    "MISSES_RHYTHM",
]

MISSES_RHYTHM = "misses the rhythm"
SPECTRUM_VERDICTS = ("reproduces the rhythm", MISSES_RHYTHM, "no clear rhythm in the data", "model paths diverge")


@dataclass(frozen=True)
class SpectrumCheck:
    """Welch PSD of the data against the model's simulated paths (same length and dt).

    Attributes
    ----------
    data_peak_hz : float or None
        Frequency of the data's clear peak (None: no clear peak; see
        :data:`eegctl.evaluate.spectrum_check.PEAK_RATIO` and ``PEAK_PROMINENCE``).
    data_peak_ratio : float
        PSD at the data's largest interior local maximum (or at ``data_peak_hz``) over the
        median PSD of all frequencies above 0 Hz.
    data_max_hz : float
        Frequency of the data's largest interior local maximum (reported even when it is not
        clear; 0.0 when the PSD has none: it is largest at the lowest frequency).
    model_peak_hz : float
        Frequency of the model's median-PSD peak (its largest interior local maximum); 0.0
        when the model's PSD is largest at 0 Hz, as for every stationary 1-D diffusion.
    band_hz : (float, float)
        The data's dominant band: ``data_peak_hz`` (else ``data_max_hz``, else the lowest
        frequency) +- :data:`~eegctl.evaluate.spectrum_check.BAND_HALF_WIDTH_HZ`.
    band_power_error_db : float or None
        ``10 log10(model / data)`` power in ``band_hz`` (model: median over paths).
    verdict : str
        One of :data:`SPECTRUM_VERDICTS`.
    message : str
    freqs_hz, data_psd, model_median, model_p10, model_p90 : tuple of float
        The curves of the figure (PSD in x^2 / Hz, x the normalized amplitude).
    n_paths, nperseg : int
        Simulated paths used, Welch segment length (samples).
    """

    data_peak_hz: float | None
    data_peak_ratio: float
    data_max_hz: float
    model_peak_hz: float
    band_hz: tuple[float, float]
    band_power_error_db: float | None
    verdict: str
    message: str
    freqs_hz: tuple[float, ...] = ()
    data_psd: tuple[float, ...] = ()
    model_median: tuple[float, ...] = ()
    model_p10: tuple[float, ...] = ()
    model_p90: tuple[float, ...] = ()
    n_paths: int = 0
    nperseg: int = 0


@dataclass(frozen=True)
class PredictiveCheck:
    """One-step predictive log-likelihood per sample (nats) on held-out blocks.

    Blocked cross-validation over the window: ``n_folds`` contiguous folds; each baseline is
    fitted by least squares on the other folds and scored on the held-out fold. The
    identified models are NOT refitted per fold (they were fitted on the whole window; their
    in-sample advantage is of order ``n_params / (2 n)`` nats per sample, stated in
    ``message``).

    Attributes
    ----------
    model, other : float or None
        The model's (and the other model class's, when given) mean log-likelihood.
    other_class : str or None
    white_noise, ar1, ar2 : float
        Baselines: i.i.d. Gaussian, AR(1) and AR(2) (the minimal linear oscillator).
    model_minus_ar2_se : float
        Standard error of ``model - ar2`` over the folds.
    fold_model, fold_ar2 : tuple of float
        Per-fold values.
    n_folds, n_scored : int
        Folds, and transitions scored (common to every model).
    verdict : str
        ``"beats AR(2)"``, ``"between AR(1) and AR(2)"`` or ``"worse than AR(1)"``.
    message : str
    """

    model: float
    other: float | None
    other_class: str | None
    white_noise: float
    ar1: float
    ar2: float
    model_minus_ar2_se: float
    fold_model: tuple[float, ...]
    fold_ar2: tuple[float, ...]
    n_folds: int
    n_scored: int
    verdict: str
    message: str


@dataclass(frozen=True)
class MarkovCheck:
    """Markov property of the observed series at the sampling lag, calibrated by the model.

    Statistic: the coefficient ``b`` of ``x[t-order]`` in the least-squares regression of
    ``x[t+1]`` on ``1, x[t], x[t]^2, x[t]^3`` (and ``x[t-1] ... x[t-order+1]``): zero in
    expectation for a Markov process of that order observed exactly. Block averaging makes
    even a true 1-D diffusion non-Markov (``b != 0``), so ``b`` of the data is compared with
    its distribution over the model's own paths, simulated at the native rate and block
    averaged as the data were (``z = (b_data - mean b_model) / sd b_model``).

    Attributes
    ----------
    order : int
        1 for the 1-D model, 2 for the oscillator (Markov in (x, v)).
    statistic, model_mean, model_sd, z : float
    threshold : float
        ``|z|`` above which the verdict is "not Markov".
    verdict : str
        ``"consistent with the model"``, ``"not Markov at this order"`` or ``"not testable"``
        (fewer than 3 finite, fluctuating model paths).
    message : str
    """

    order: int
    statistic: float
    model_mean: float
    model_sd: float
    z: float
    threshold: float
    verdict: str
    message: str


@dataclass(frozen=True)
class PawulaCheck:
    """Pawula / Gaussian-increment check: conditional 4th moment against 3 x the squared
    conditional 2nd (central) moment of the one-step increments, pooled over x bins
    (``ratio = sum_bins n M4 / sum_bins n 3 M2^2``; 1 for Gaussian increments).

    Attributes
    ----------
    ratio : float
    ci_low, ci_high : float
        99 % tolerance: ``ratio`` +- 2.576 moving-block bootstrap standard deviations.
    n_boot, n_bins : int
    verdict : str
        ``"Gaussian increments"`` (the interval reaches 1) or ``"non-Gaussian increments"``
        (jumps or heavy tails: the whole interval above 1, or below 1).
    message : str
    """

    ratio: float
    ci_low: float
    ci_high: float
    n_boot: int
    n_bins: int
    verdict: str
    message: str


@dataclass(frozen=True)
class ConditionalMoments:
    """Binned Kramers-Moyal estimates at lag 1 (the standard figure of the Langevin approach)
    and the fitted polynomials with a pointwise 95 % band.

    Attributes
    ----------
    x : tuple of float
        Bin centres (mean x of the bin's samples), normalized units.
    count : tuple of int
    drift, drift_se : tuple of float
        ``E[dX | x] / dt`` and its standard error (x/s).
    diffusion, diffusion_se : tuple of float
        ``Var[dX | x] / dt`` (conditional variance: no ``dt f^2`` term) and its standard
        error from the bin's 4th moment (x^2/s). Standard errors assume independent
        increments (block averaging correlates successive ones by about 0.25).
    grid : tuple of float
        x values of the polynomial curves (the 1-99 % range of the data).
    drift_fit, drift_lo, drift_hi, diffusion_fit, diffusion_lo, diffusion_hi : tuple of float
        The identified f and g^2 on ``grid`` and their band: the pointwise 2.5-97.5 %
        spread of least-squares refits of the kept terms on moving-block bootstrap
        resamples of the lag-1 targets, centred on the fitted polynomial.
    n_boot : int
    """

    x: tuple[float, ...]
    count: tuple[int, ...]
    drift: tuple[float, ...]
    drift_se: tuple[float, ...]
    diffusion: tuple[float, ...]
    diffusion_se: tuple[float, ...]
    grid: tuple[float, ...] = ()
    drift_fit: tuple[float, ...] = ()
    drift_lo: tuple[float, ...] = ()
    drift_hi: tuple[float, ...] = ()
    diffusion_fit: tuple[float, ...] = ()
    diffusion_lo: tuple[float, ...] = ()
    diffusion_hi: tuple[float, ...] = ()
    n_boot: int = 0


@dataclass(frozen=True)
class ModelChecks:
    """The checks of one identified model against the recording it came from.

    Attributes
    ----------
    model_class : str
        ``"1d"`` or ``"oscillator"``.
    spectrum, predictive, markov, pawula
        The four checks.
    moments : ConditionalMoments or None
        The conditional-moment figure data (1-D class).
    seed : int or None
        The run's seed the checks' stream came from (their simulations and bootstraps). Their
        cost is measured by ``benchmarks/bench_checks.py``, not stored: a result depends on
        its inputs and seed only.
    """

    model_class: str
    spectrum: SpectrumCheck
    predictive: PredictiveCheck
    markov: MarkovCheck
    pawula: PawulaCheck
    moments: ConditionalMoments | None = None
    seed: int | None = None

    @property
    def misses_rhythm(self) -> bool:
        """True when the data have a clear rhythm the model does not reproduce."""
        return self.spectrum.verdict == MISSES_RHYTHM

    def messages(self) -> list[str]:
        """The plain-language lines of the four checks, in order."""
        return [c.message for c in (self.spectrum, self.predictive, self.markov, self.pawula)]
