"""The identify result: per-channel Kramers-Moyal SDE models of one recording.

``IdentifyResult`` (the run) holds one :class:`ChannelFit` per identified channel: the chosen
estimator's drift f and squared diffusion g^2 (polynomials in the normalized amplitude x),
their Lasso penalties and RMSEs, the finite-dt corrections applied, the simulation diagnostics
and the other estimator's fit for comparison, plus :class:`RegimeFits` (pre-ictal and ictal
parts fitted separately) when asked. Units: x in normalized units (the configured
normalization), time in s, so f in x/s and g^2 in x^2/s. Schema in the README ("identify
output"); the plotted series are in ``arrays.npz`` under ``ch<index>/...``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar, Literal

from eegctl.identify import ChannelIdentification
from eegctl.identify.diagnostics import DiagnosticsSummary
from eegctl.io.annotations import Seizure
from eegctl.preprocess.sampling import SamplingCheck
from eegctl.preprocess.window import Window
from eegctl.simulate import PolynomialSDE

from .base import SCHEMA_VERSION, Result, from_json, register, to_json
from .checks import ModelChecks
from .oscillator import Alternative, ClassSelection, OscillatorFit

__all__ = [
    "IdentifyResult",
    "IdentifiedRecording",
    "ChannelFit",
    "SeriesFit",
    "RegimeFits",
    "CoefChange",
    "Regression",
    "OtherFit",
    "Corrections",
    "CorrectionStep",
    "ConstrainedFit",
    "DiffusionCorrection",
    "upgrade_v1",
    "NO_ONSET",
]

REGIMES = ("pre-ictal", "ictal")

NO_ONSET = "no seizure onset inside the window"
"""Why no regime is fitted when the window holds no known seizure onset."""


@dataclass(frozen=True)
class Regression:
    """One cross-validated Lasso regression of a Kramers-Moyal target on the polynomial basis.

    Attributes
    ----------
    coef : tuple of float
        Coefficients of the basis ``1, x, x^2, ...`` (f: x/s per x^k; g^2: x^2/s per x^k).
    alpha : float
        Lasso penalty chosen by cross-validation.
    rmse_train, rmse_test : float or None
        RMSE of the fit on the training and held-out rows (target units; None if undefined).
    ci_low, ci_high : tuple of float
        95 % block-bootstrap interval of each coefficient (``--intervals N``;
        :mod:`eegctl.identify.bootstrap`); empty when not computed.
    selected_frac : tuple of float
        Fraction of the bootstrap resamples in which each term was kept (stability
        selection); empty when not computed.
    """

    coef: tuple[float, ...]
    alpha: float
    rmse_train: float | None
    rmse_test: float | None
    ci_low: tuple[float, ...] = ()
    ci_high: tuple[float, ...] = ()
    selected_frac: tuple[float, ...] = ()

    @property
    def has_intervals(self) -> bool:
        """True when the bootstrap intervals were computed."""
        return len(self.ci_low) == len(self.coef) > 0

    def uncertain_terms(self) -> tuple[bool, ...]:
        """Per term: its interval contains 0, or it was kept in fewer than half the resamples
        (empty without intervals)."""
        if not self.has_intervals:
            return ()
        return tuple(lo <= 0.0 <= hi or sel < 0.5
                     for lo, hi, sel in zip(self.ci_low, self.ci_high, self.selected_frac, strict=True))


@dataclass(frozen=True)
class DiffusionCorrection:
    """How g^2 was corrected for the finite dt.

    Attributes
    ----------
    method : str
        In words.
    z_max : float or None
        Largest local stiffness ``theta dt`` the OU variance factor may use (None: unbounded
        or not used).
    reason : str or None
        Why only a limited correction was possible.
    """

    method: str
    z_max: float | None = None
    reason: str | None = None


@dataclass(frozen=True)
class CorrectionStep:
    """One step of the fit and what it gave (issue 19: which step makes a model ill-posed).

    Attributes
    ----------
    step : str
        The step in words (``"drift: OU log correction ..."``, ``"g^2: Lasso ..."``).
    drift_coef, diffusion_coef : tuple of float
        The drift or g^2 coefficients after the step (the other one empty).
    g2_min : float or None
        Minimum of g^2 on the data range after a g^2 step.
    """

    step: str
    drift_coef: tuple[float, ...] = ()
    diffusion_coef: tuple[float, ...] = ()
    g2_min: float | None = None


@dataclass(frozen=True)
class ConstrainedFit:
    """What the well-posedness constraints (:func:`eegctl.identify.wellposed.project_well_posed`)
    changed: whether f and g^2 moved, by how much (RMS over the training data, x/s and x^2/s),
    and why a constrained fit failed (None: it holds)."""

    drift_changed: bool = False
    drift_change_rms: float = 0.0
    diffusion_changed: bool = False
    diffusion_change_rms: float = 0.0
    drift_failure: str | None = None
    diffusion_failure: str | None = None


@dataclass(frozen=True)
class Corrections:
    """Finite-dt corrections applied to the drift and diffusion, and the ones that fell back.

    Attributes
    ----------
    drift : str
        ``"multi-lag"``, ``"lag-1"`` or ``"naive"`` (the drift estimate used).
    instrument : str or None
        Instrument of the block-average regression (``"none (OLS)"``, ``"previous sample (2SLS)"``).
    fallbacks : tuple of str
        Corrections that were ill-posed for these data, each with the reason.
    summary : str
        One sentence for the report.
    diffusion : DiffusionCorrection
    first_stage_cd : float or None
        Cragg-Donald first-stage statistic of the instrument (corrected estimator, blocks only).
    map_factors, map_factor_se : tuple of float
        Lag-k map factors ``exp(-theta k dt)`` and their standard errors (log corrections).
    steps : tuple of CorrectionStep
        The coefficients after each step of the fit, in order (empty in older results).
    constrained : ConstrainedFit or None
        What the well-posedness constraints changed (None in older results).
    """

    drift: str
    instrument: str | None
    fallbacks: tuple[str, ...]
    summary: str
    diffusion: DiffusionCorrection
    first_stage_cd: float | None = None
    map_factors: tuple[float, ...] = ()
    map_factor_se: tuple[float, ...] = ()
    steps: tuple[CorrectionStep, ...] = ()
    constrained: ConstrainedFit | None = None


@dataclass(frozen=True)
class OtherFit:
    """The other estimator's fit of the same series (side-by-side comparison, not diagnosed)."""

    estimator: str
    drift: Regression
    diffusion: Regression
    equations: tuple[str, str]


@dataclass(frozen=True)
class SeriesFit:
    """The identified SDE ``dX = f(X) dt + g(X) dW`` of one series (a channel or a regime).

    Attributes
    ----------
    dt : float
        Sampling interval of the series, s.
    basis : tuple of str
        Names of the basis terms (``"1", "x", "x^2", ...``), the order of every ``coef``.
    estimator : str
        ``"corrected"`` (dt-aware) or ``"paper"`` (naive).
    block_size : int
        Samples averaged per point (the downsampling factor the corrections account for).
    drift, diffusion : Regression
        f and g^2.
    equations : (str, str)
        ``"f(x) = ..."`` and ``"g^2(x) = ..."``.
    corrections : Corrections
    diagnostics : DiagnosticsSummary
        Is the model usable as a generator? (:class:`eegctl.identify.Diagnostics` without the
        simulated paths, which are in ``arrays.npz``.)
    other : OtherFit
        The other estimator on the same series.
    """

    dt: float
    basis: tuple[str, ...]
    estimator: Literal["corrected", "paper"]
    block_size: int
    drift: Regression
    diffusion: Regression
    equations: tuple[str, str]
    corrections: Corrections
    diagnostics: DiagnosticsSummary
    other: OtherFit

    def sde(self) -> PolynomialSDE:
        """The identified SDE as a plant: ``PolynomialSDE(f coef, g^2 coef)`` (g^2 clipped at 0)."""
        return PolynomialSDE(self.drift.coef, self.diffusion.coef)

    @classmethod
    def from_identification(cls, fit: ChannelIdentification) -> SeriesFit:
        """From :func:`eegctl.identify.identify_series` output (validated like a loaded file)."""
        return from_json(cls, to_json(_fit_v2(fit.to_dict())), where="identify")


@dataclass(frozen=True)
class CoefChange:
    """Ictal minus pre-ictal coefficients (same basis)."""

    drift_coef: tuple[float, ...]
    diffusion_coef: tuple[float, ...]


@dataclass(frozen=True)
class RegimeFits:
    """The pre-ictal and ictal parts of a channel's window, fitted separately.

    Attributes
    ----------
    pre_ictal, ictal : SeriesFit or None
        None where the part was not fitted (reason in ``skipped``).
    change : CoefChange or None
        ``ictal - pre_ictal`` coefficients when both were fitted.
    skipped : dict of str to str
        Regime label (``"pre-ictal"``, ``"ictal"``) -> why it was not fitted.
    """

    pre_ictal: SeriesFit | None
    ictal: SeriesFit | None
    change: CoefChange | None
    skipped: dict[str, str] = field(default_factory=dict)

    @classmethod
    def of(cls, fits: dict[str, SeriesFit], skipped: dict[str, str]) -> RegimeFits:
        """From the fitted regimes (by label) and the reasons of the others."""
        pre, ict = fits.get("pre-ictal"), fits.get("ictal")
        change = None
        if pre is not None and ict is not None:
            change = CoefChange(
                drift_coef=tuple(b - a for a, b in zip(pre.drift.coef, ict.drift.coef, strict=True)),
                diffusion_coef=tuple(b - a for a, b in zip(pre.diffusion.coef, ict.diffusion.coef, strict=True)),
            )
        return cls(pre_ictal=pre, ictal=ict, change=change, skipped=dict(skipped))

    def fits(self) -> dict[str, SeriesFit | None]:
        """``{"pre-ictal": ..., "ictal": ...}``."""
        return {"pre-ictal": self.pre_ictal, "ictal": self.ictal}


@dataclass(frozen=True)
class ChannelFit(SeriesFit):
    """One channel's identified model in a run (a :class:`SeriesFit`) and where it sits.

    Attributes
    ----------
    index : int
        Column of the channel in the run's ``recording.channels`` and in ``arrays.npz``
        (``overview[:, index]``, ``ch<index>/...``).
    window : Window
        The analysis window the channel was fitted on.
    regimes : RegimeFits or None
        With ``--regimes``: the pre-ictal and ictal parts fitted separately.
    model_class : str
        The channel's model: ``"1d"`` (the fields above; always computed) or ``"oscillator"``.
    oscillator : OscillatorFit or None
        The oscillator class's fit (``--model-class oscillator`` or ``auto``).
    selection : ClassSelection or None
        Under ``auto``: which class was kept and why.
    alternatives : dict of str to Alternative
        Under ``auto``: the class not kept.
    checks : ModelChecks or None
        The model checks on the recording (spectrum, predictive, Markov, Pawula; issue 13).
    """

    index: int
    window: Window
    regimes: RegimeFits | None = None
    model_class: str = "1d"
    oscillator: OscillatorFit | None = None
    selection: ClassSelection | None = None
    alternatives: dict[str, Alternative] = field(default_factory=dict)
    checks: ModelChecks | None = None

    @classmethod
    def of(cls, fit: SeriesFit, *, index: int, window: Window, regimes: RegimeFits | None = None,
           checks: ModelChecks | None = None, **oscillator_fields: Any) -> ChannelFit:
        """A :class:`SeriesFit` placed in a run (``oscillator_fields``: ``model_class``,
        ``oscillator``, ``selection``, ``alternatives``)."""
        parts = {name: getattr(fit, name) for name in SeriesFit.__dataclass_fields__}
        return cls(**parts, index=index, window=window, regimes=regimes, checks=checks, **oscillator_fields)

    @property
    def overall_verdict(self) -> str:
        """The verdict of the channel's model: for the 1-D class the diagnostics' verdict; for the
        oscillator class ``"oscillator"`` (it has no simulated verdict of its own), with
        ``(correction not converged)`` when its indirect-inference correction did not converge.
        Either gets ``", misses the rhythm"`` when the spectrum check of that model finds a clear
        rhythm in the data that the model does not reproduce."""
        checks = self.checks
        if self.model_class == "oscillator" and self.oscillator is not None:
            verdict = "oscillator" + ("" if self.oscillator.correction.converged else " (correction not converged)")
            checks = self.oscillator.checks
        else:
            verdict = self.diagnostics.verdict
        if checks is not None and checks.misses_rhythm:
            verdict += ", " + checks.spectrum.verdict
        return verdict


@dataclass(frozen=True)
class IdentifiedRecording:
    """What part of the recording was analysed, and how.

    Attributes
    ----------
    channels : tuple of str
        The selected channels in order (identified or skipped); columns of ``overview``.
    seizures : tuple of Seizure
        Known seizures (s from the start of the recording) and their source.
    window : Window
        The analysis window (s) and how it was placed.
    dt : float
        Sampling interval after block averaging, s.
    downsample : int
        Samples averaged per block.
    normalization : str
        Per-channel normalization (``minmax``, ``zscore``, ``none``).
    onset_index : int or None
        Sample of the seizure onset in the window.
    """

    channels: tuple[str, ...]
    seizures: tuple[Seizure, ...]
    window: Window
    dt: float
    downsample: int
    normalization: str
    onset_index: int | None


@dataclass(frozen=True)
class IdentifyResult(Result):
    """Result of ``eegctl identify`` (:func:`eegctl.pipeline.identify.run_identify`).

    Attributes
    ----------
    schema_version, eegctl_version, config, input, provenance
        As every result (:class:`eegctl.results.base.Result`).
    recording : IdentifiedRecording
    channels : dict of str to ChannelFit
        The identified channels, in recording order.
    skipped : dict of str to str
        Channels not identified -> why.
    sampling : SamplingCheck or None
        Sampling and aliasing checks of the downsampling, with their warnings
        (:mod:`eegctl.preprocess.sampling`; None in results written before them).
    """

    KIND: ClassVar[str] = "identify"

    recording: IdentifiedRecording
    channels: dict[str, ChannelFit]
    skipped: dict[str, str]
    sampling: SamplingCheck | None = None

    def channel(self, name: str) -> ChannelFit | None:
        """The fit of ``name`` (exact label, else case-insensitive), or None."""
        if name in self.channels:
            return self.channels[name]
        return next((c for n, c in self.channels.items() if n.lower() == name.lower()), None)


# --------------------------------------------------------------------------- version 1
def _fit_v2(d: dict[str, Any]) -> dict[str, Any]:
    """A version-1 channel / regime entry (also ``ChannelIdentification.to_dict()``) as v2 fields."""
    keys = ("dt", "basis", "estimator", "block_size", "drift", "diffusion", "equations", "corrections", "diagnostics")
    return {**{k: d[k] for k in keys}, "other": d["other_estimator"]}


def _regimes_v2(reg: dict[str, Any]) -> dict[str, Any]:
    if set(reg) == {"skipped"}:  # no onset in the window: neither part was fitted
        return {"pre_ictal": None, "ictal": None, "change": None, "skipped": dict.fromkeys(REGIMES, reg["skipped"])}
    out: dict[str, Any] = {"change": reg.get("change"), "skipped": {}}
    for label in REGIMES:
        part = reg.get(label, {"skipped": "not fitted"})
        out[label.replace("-", "_")] = None if "skipped" in part else _fit_v2(part)
        if "skipped" in part:
            out["skipped"][label] = part["skipped"]
    return out


def upgrade_v1(d: dict[str, Any]) -> dict[str, Any]:
    """A version-1 identify ``result.json`` (eegctl <= 0.1, bb795c6) in the version-2 layout.

    Renamed: ``other_estimator`` -> ``other``; regimes ``"pre-ictal"``/``"ictal"`` ->
    ``pre_ictal``/``ictal`` with the skip reasons in ``skipped``. The per-channel window gains
    the recording window's ``placement`` and ``clipped``.
    """
    window = d["recording"]["window"]
    channels = {}
    for name, c in d["channels"].items():
        entry = _fit_v2(c)
        entry.update(index=c["index"], window={**window, **c.get("window", {})})
        if "regimes" in c:
            entry["regimes"] = _regimes_v2(c["regimes"])
        channels[name] = entry
    keep = ("eegctl_version", "input", "config", "provenance", "recording", "skipped")
    return {"schema_version": SCHEMA_VERSION, **{k: d[k] for k in keep}, "channels": channels}


register(IdentifyResult, upgrade_v1=upgrade_v1)
