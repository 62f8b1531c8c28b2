"""``--model-class auto``: keep, per series, the class with the better held-out prediction.

Interim rule until the model checks' ``predictive`` check (issue 13, item 1) is wired in:
two blocked folds (the first and second half of the window). Each class is fitted on one
half and scored on the other by its mean one-step Gaussian log-likelihood per sample; the
score is the mean over the two directions. Both classes use the same predictive form: the
model's one-step mean and the residual variance of that mean on the training half. With the
paper's layout the second half holds most of the seizure, so each direction scores a model
on a regime it was not fitted on; both classes face the same split.

:func:`choose_class` takes the scores and returns the winner; swapping in another score (the
checks' ``predictive``) needs only other scores.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from eegctl.errors import EegctlError
from eegctl.seeds import channel_seed

from .km_batch import fit_drift_maps, km_statistics
from .km_data import KMSeries, KMSettings
from .oscillator import OscillatorIdentification, fit_oscillators
from .oscillator_model import _lag_design, gaussian_loglik, loglik_1d, one_step_gaussians

__all__ = ["ClassScores", "choose_class", "heldout_halves", "heldout_scores"]


@dataclass(frozen=True)
class ClassScores:
    """Mean held-out one-step log-likelihood per sample of each class (None: not fitted)."""

    oscillator: float | None
    one_d: float | None
    method: str = "2 blocked folds (window halves), one-step Gaussian log-likelihood per sample"


def choose_class(scores: ClassScores) -> tuple[str, str]:
    """``("1d" | "oscillator", why)`` from the held-out scores (ties keep 1d, the paper's class)."""
    o, d = scores.oscillator, scores.one_d
    if o is None or not np.isfinite(o):
        return "1d", "the oscillator could not be scored on held-out data"
    if d is None or not np.isfinite(d) or o > d:
        return "oscillator", f"better held-out one-step log-likelihood ({o:.3f} vs {d if d is not None else float('nan'):.3f} per sample)"
    return "1d", f"better or equal held-out one-step log-likelihood ({d:.3f} vs {o:.3f} per sample)"


def _osc_score(coef: np.ndarray, train: np.ndarray, test: np.ndarray, dt: float) -> float:
    a_tr, y_tr = _lag_design(train, dt)
    var = float(np.mean((y_tr - a_tr @ coef) ** 2))
    a_te, y_te = _lag_design(test, dt)
    return float(np.mean(gaussian_loglik(y_te - a_te @ coef, var)))


def heldout_halves(series: Mapping[str, np.ndarray], seed: int) -> tuple[dict[str, np.ndarray],
                                                                         dict[str, np.random.SeedSequence]]:
    """The two halves of every series (keys ``name + "\\0a"`` and ``"\\0b"``) and the seed of
    each half's oscillator fit: children 0 and 1 of :func:`eegctl.seeds.channel_seed` ``(seed,
    name)`` (children 2 and 3 seed the halves' predictors in :func:`heldout_scores`)."""
    halves: dict[str, np.ndarray] = {}
    seeds: dict[str, np.random.SeedSequence] = {}
    for name, x in series.items():
        x = np.asarray(x, dtype=float)
        m = x.size // 2
        streams = channel_seed(seed, name).spawn(2)
        for j, (key, part) in enumerate((("a", x[:m]), ("b", x[m:]))):
            halves[f"{name}\0{key}"], seeds[f"{name}\0{key}"] = part, streams[j]
    return halves, seeds


def heldout_scores(series: Mapping[str, np.ndarray], dt: float, *, block_size: int, seed: int,
                   estimator: str = "corrected", degree: int = 3, osc_kwargs: Mapping | None = None,
                   half_fits: Mapping[str, OscillatorIdentification | EegctlError] | None = None,
                   ) -> dict[str, ClassScores]:
    """Held-out scores of both classes for every series.

    The draws of series ``name`` come from :func:`eegctl.seeds.channel_seed` ``(seed, name)``
    (:func:`heldout_halves`), so a series' scores depend only on the series and ``seed``, not
    on its position or on the other series fitted with it. ``half_fits``: the oscillator fits
    of :func:`heldout_halves`' halves with its seeds, if the caller has made them (the
    pipeline fits them in one call with the whole windows); otherwise they are fitted here
    (``osc_kwargs``: options of :func:`~eegctl.identify.oscillator.fit_oscillators`).
    """
    halves, fit_seeds = heldout_halves(series, seed)
    if half_fits is None:
        half_fits = fit_oscillators(halves, dt, block_size=block_size, random_state=fit_seeds,
                                    **dict(osc_kwargs or {}))
    pred_seeds = {f"{name}\0{key}": channel_seed(seed, name).spawn(4)[2 + j]
                  for name in series for j, key in enumerate("ab")}
    ok = {k: f for k in halves if isinstance(f := half_fits.get(k), OscillatorIdentification)}
    preds = dict(zip(ok, one_step_gaussians([f.model for f in ok.values()], dt, block_size,
                                            [np.random.default_rng(pred_seeds[k]) for k in ok],
                                            x0=np.array([halves[k][0] for k in ok])), strict=True)) if ok else {}
    one_d = _fit_1d(halves, dt, KMSettings(estimator=estimator, degree=degree, block_size=block_size))
    out: dict[str, ClassScores] = {}
    for name in series:
        a, b = halves[f"{name}\0a"], halves[f"{name}\0b"]
        osc, one = [], []
        for tr, te, key in ((a, b, "a"), (b, a, "b")):
            if f"{name}\0{key}" in preds:
                osc.append(_osc_score(preds[f"{name}\0{key}"][0], tr, te, dt))
            drift_map = one_d.get(f"{name}\0{key}")
            if drift_map is not None:
                one.append(loglik_1d(drift_map, tr, te, dt))
        out[name] = ClassScores(oscillator=float(np.mean(osc)) if len(osc) == 2 else None,
                                one_d=float(np.mean(one)) if len(one) == 2 else None)
    return out


def _fit_1d(series: Mapping[str, np.ndarray], dt: float, settings: KMSettings) -> dict[str, np.ndarray]:
    """The fitted lag-1 rate map (``KramersMoyal(**settings).fit(x, dt).drift_map_coef_``, all
    the 1-D class's held-out predictor needs) of every series that can be fitted, all Lasso
    problems batched (:func:`~eegctl.identify.km_batch.fit_drift_maps`: each fit as alone)."""
    stats, names = [], []
    for name, x in series.items():
        try:
            stats.append(km_statistics(KMSeries.from_array(x, dt, settings.degree), settings))
            names.append(name)
        except EegctlError:
            continue
    return dict(zip(names, fit_drift_maps(stats), strict=True)) if stats else {}
