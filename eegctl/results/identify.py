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
from eegctl.preprocess.window import Window
from eegctl.simulate import PolynomialSDE

from .base import SCHEMA_VERSION, Result, from_json, register, to_json
from .checks import ModelChecks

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
    """

    coef: tuple[float, ...]
    alpha: float
    rmse_train: float | None
    rmse_test: float | None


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
    """

    drift: str
    instrument: str | None
    fallbacks: tuple[str, ...]
    summary: str
    diffusion: DiffusionCorrection
    first_stage_cd: float | None = None
    map_factors: tuple[float, ...] = ()
    map_factor_se: tuple[float, ...] = ()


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
    checks : ModelChecks or None
        The model checks on the recording (spectrum, predictive, Markov, Pawula; issue 13).
    """

    index: int
    window: Window
    regimes: RegimeFits | None = None
    checks: ModelChecks | None = None

    @classmethod
    def of(cls, fit: SeriesFit, *, index: int, window: Window, regimes: RegimeFits | None = None,
           checks: ModelChecks | None = None) -> ChannelFit:
        """A :class:`SeriesFit` placed in a run."""
        parts = {name: getattr(fit, name) for name in SeriesFit.__dataclass_fields__}
        return cls(**parts, index=index, window=window, regimes=regimes, checks=checks)

    @property
    def overall_verdict(self) -> str:
        """The diagnostics' verdict, with ``", misses the rhythm"`` when the spectrum check
        finds a clear rhythm in the data that the model does not reproduce."""
        verdict = self.diagnostics.verdict
        if self.checks is not None and self.checks.misses_rhythm:
            verdict += ", " + self.checks.spectrum.verdict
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
    """

    KIND: ClassVar[str] = "identify"

    recording: IdentifiedRecording
    channels: dict[str, ChannelFit]
    skipped: dict[str, str]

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
