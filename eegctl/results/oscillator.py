"""The oscillator model class in an identify result (issue 13, item 5).

``ChannelFit.oscillator`` (an :class:`OscillatorFit`) holds the second-order Langevin model
``dx = v dt, dv = F(x, v) dt + G(x, v) dW`` of the channel: F's and G^2's coefficients with
their basis names, the equations, how the finite-dt bias was corrected and the invariants
(natural frequency, PSD peak of simulated paths). ``ChannelFit.model_class`` says which class
is the channel's model; under ``--model-class auto`` the held-out scores of both classes are in
``ChannelFit.selection`` and the loser's checks under ``ChannelFit.alternatives``. Units: x in
normalized units, t in s; F in x/s^2, G^2 in x^2/s^3. v is a coordinate of the embedding of the
observed x (its time derivative), not a physiological quantity.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from eegctl.simulate.oscillator import OscillatorSDE

from .checks import ModelChecks

__all__ = ["OscillatorFit", "OscillatorCorrection", "ClassSelection", "Alternative", "EMBEDDING_NOTE"]

EMBEDDING_NOTE = ("v is the time derivative of the observed, normalized x: a coordinate of the "
                  "embedding, not a physiological quantity; the coefficients of terms in v describe "
                  "the embedding")


def _parse_terms(names: tuple[str, ...]) -> tuple[tuple[int, int], ...]:
    out = []
    for name in names:
        px = pv = 0
        for part in name.split():
            sym, _, power = part.partition("^")
            p = int(power) if power else 1
            if sym == "x":
                px = p
            elif sym == "v":
                pv = p
        out.append((px, pv))
    return tuple(out)


@dataclass(frozen=True)
class OscillatorCorrection:
    """How the finite-dt bias of the finite-difference estimate was removed.

    Attributes
    ----------
    method : str
        In words.
    iterations : int
        Indirect-inference iterations run.
    converged : bool
        Whether the model's simulated auxiliary statistics matched the data's within tolerance.
    mismatch : float or None
        Final relative mismatch (0 = exact match; >= 0.1: the class does not reproduce the
        data's short-lag statistics). None for the rhythm's band fit, which matches no auxiliary
        statistics (``converged`` is then False by definition, not a failed iteration).
    naive_force, naive_diff2 : tuple of float
        The uncorrected finite-difference estimates, same terms.
    """

    method: str
    iterations: int
    converged: bool
    mismatch: float | None
    naive_force: tuple[float, ...]
    naive_diff2: tuple[float, ...]


@dataclass(frozen=True)
class OscillatorFit:
    """One channel's identified oscillator.

    Attributes
    ----------
    dt : float
        Sampling interval, s.
    block_size : int
        Samples averaged per point (the simulation samples alike).
    force_terms, diff2_terms : tuple of str
        Basis names of F and G^2 (``"x"``, ``"v"``, ``"x^2 v"``, ...), the order of the coefs.
    force_coef, diff2_coef : tuple of float
        Coefficients (0 for terms the Lasso dropped).
    selected : tuple of bool
        Force terms kept by the cross-validated Lasso.
    lasso_alpha : float
    equations : (str, str)
        ``"F(x, v) = ..."`` and ``"G^2(x, v) = ..."``.
    correction : OscillatorCorrection
    natural_hz : float or None
        ``sqrt(-dF/dx) / 2 pi`` at the origin (None when not a restoring force).
    damping_rate : float
        ``-dF/dv / 2`` at the origin, 1/s (negative: self-excited, a limit cycle is possible).
    embedding_note : str
    checks : ModelChecks or None
        The model checks of the oscillator on the recording (as ``ChannelFit.checks`` for the
        1-D model; serialized under ``channels.NAME.oscillator.checks``).
    """

    dt: float
    block_size: int
    force_terms: tuple[str, ...]
    diff2_terms: tuple[str, ...]
    force_coef: tuple[float, ...]
    diff2_coef: tuple[float, ...]
    selected: tuple[bool, ...]
    lasso_alpha: float
    equations: tuple[str, str]
    correction: OscillatorCorrection
    natural_hz: float | None
    damping_rate: float
    embedding_note: str = EMBEDDING_NOTE
    checks: ModelChecks | None = None

    def sde(self) -> OscillatorSDE:
        """The identified model as a plant (input gain 1)."""
        return OscillatorSDE(np.array(self.force_coef), _parse_terms(self.force_terms),
                             np.array(self.diff2_coef), _parse_terms(self.diff2_terms))

    @classmethod
    def from_identification(cls, fit) -> OscillatorFit:
        """From :class:`eegctl.identify.oscillator.OscillatorIdentification`."""
        m = fit.model
        fn, gn = m.term_names()
        k, c = m.linear_rates()
        kf = float(k)
        return cls(
            dt=float(fit.dt), block_size=int(fit.block_size), force_terms=tuple(fn), diff2_terms=tuple(gn),
            force_coef=tuple(float(v) for v in m.force_coef), diff2_coef=tuple(float(v) for v in m.diff2_coef),
            selected=tuple(bool(s) for s in fit.selected), lasso_alpha=float(fit.lasso_alpha),
            equations=m.equations(),
            correction=OscillatorCorrection(
                method=fit.method,
                iterations=int(fit.iterations), converged=bool(fit.converged), mismatch=float(fit.mismatch) if np.isfinite(fit.mismatch) else None,
                naive_force=tuple(float(v) for v in fit.naive.force_coef),
                naive_diff2=tuple(float(v) for v in fit.naive.diff2_coef),
            ),
            natural_hz=float(np.sqrt(kf) / (2 * np.pi)) if kf > 0 else None,
            damping_rate=float(c) / 2,
        )


@dataclass(frozen=True)
class ClassSelection:
    """Why ``auto`` kept the channel's class.

    Attributes
    ----------
    kept : str
        ``"1d"`` or ``"oscillator"``.
    reason : str
    heldout_loglik : dict of str to float or None
        Mean held-out one-step log-likelihood per sample of each class.
    method : str
        How the held-out score was computed.
    """

    kept: str
    reason: str
    heldout_loglik: dict[str, float | None]
    method: str


@dataclass(frozen=True)
class Alternative:
    """The class ``auto`` did not keep: its name and held-out score (the model checks of the
    other class go here once they are computed for every class)."""

    model_class: str
    heldout_loglik: float | None
