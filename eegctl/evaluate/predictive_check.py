"""Predictive check: one-step predictive log-likelihood on held-out blocks (issue 13, item 1).

Blocked cross-validation over the window (not a plain 80/20 split: in the paper's layout the
last 20 % is entirely ictal). The window's transitions are cut into :data:`N_FOLDS`
contiguous folds. Baselines are refitted by least squares on the other folds (lagged rows
never straddle a held-out fold) and scored on the held-out one:

- white noise: ``x[t] ~ N(mu, s^2)``;
- AR(1): ``x[t] = c + a1 x[t-1] + e``;
- AR(2): ``x[t] = c + a1 x[t-1] + a2 x[t-2] + e``, the minimal linear oscillator (beating
  AR(1) alone is trivial for a rhythm).

The identified models score their own one-step Gaussian transition
(:meth:`CheckableModel.one_step_loglik`). They are not refitted per fold (the protocol
holds a fitted model; refitting every class five times would break the speed budget); their
in-sample advantage is about ``n_params / (2 n)`` nats per sample (0.003 for 8 parameters
over 1500 samples), small against the differences reported. All models are scored on the
same transitions (``t >= 2`` and finite for every model).
"""

from __future__ import annotations

import numpy as np

from .check_types import PredictiveCheck

__all__ = ["predictive_check", "predictive_baselines", "ar_loglik", "N_FOLDS"]

N_FOLDS = 5
IMPOSSIBLE_LL = -50.0  # nats: a transition the model all but excludes
_LOG2PI = float(np.log(2 * np.pi))


def _gauss_ll(resid: np.ndarray, var: float) -> np.ndarray:
    return -0.5 * (_LOG2PI + np.log(var) + resid**2 / var)


def ar_loglik(x: np.ndarray, order: int, folds: np.ndarray) -> np.ndarray:
    """Held-out log-likelihood of each transition ``t`` (NaN for ``t < order``) of an AR(order)
    model with a constant, refitted by least squares on the rows of the other folds.

    ``folds``: fold label of each sample (shape (n,)); a row ``t`` uses ``x[t-order .. t]``
    and is a training row of fold k only when none of them is in fold k.
    """
    n = x.size
    out = np.full(n, np.nan)
    t = np.arange(order, n)
    design = np.column_stack([np.ones(t.size)] + [x[t - k] for k in range(1, order + 1)])
    y = x[t]
    lags = np.column_stack([folds[t - k] for k in range(order + 1)])
    # normal equations per fold: the full Gram minus the rows that touch fold k (contiguous:
    # the fold's own rows and the `order` rows after it), from cumulative sums
    rows = np.column_stack([design, y])
    cum = np.concatenate([np.zeros((1, rows.shape[1] ** 2)),
                          np.cumsum((rows[:, :, None] * rows[:, None, :]).reshape(t.size, -1), axis=0)])
    total = cum[-1].reshape(rows.shape[1], rows.shape[1])
    k_dim = design.shape[1]
    for k in range(int(folds.max()) + 1):
        test = folds[t] == k
        touch = np.flatnonzero(np.any(lags == k, axis=1))
        if touch.size:
            g = total - (cum[touch[-1] + 1] - cum[touch[0]]).reshape(total.shape)
        else:
            g = total
        n_train = t.size - touch.size
        coef = np.linalg.solve(g[:k_dim, :k_dim] + 1e-12 * np.trace(g) * np.eye(k_dim), g[:k_dim, k_dim])
        sse = g[k_dim, k_dim] - coef @ g[:k_dim, k_dim]  # residual sum of squares of the training rows
        var = max(float(sse) / max(n_train, 1), np.finfo(float).tiny)
        out[t[test]] = _gauss_ll(y[test] - design[test] @ coef, var)
    return out


def _fold_labels(n: int, n_folds: int) -> np.ndarray:
    return np.minimum((np.arange(n) * n_folds) // n, n_folds - 1)


def predictive_baselines(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Held-out log-likelihood of each sample of ``x`` (n,) under the white-noise, AR(1) and
    AR(2) baselines on the blocked folds (:func:`ar_loglik`): what :func:`predictive_check`
    compares every model of the series with."""
    x = np.asarray(x, dtype=float)
    folds = _fold_labels(x.size, N_FOLDS)
    return ar_loglik(x, 0, folds), ar_loglik(x, 1, folds), ar_loglik(x, 2, folds)


def predictive_check(x: np.ndarray, model_ll: np.ndarray, *, other_ll: np.ndarray | None = None,
                     other_class: str | None = None, n_params: int = 8,
                     baselines: tuple[np.ndarray, ...] | None = None) -> PredictiveCheck:
    """Compare the model's one-step log-likelihoods ``model_ll`` (shape (n,): entry t scores
    ``x[t+1]``, as :meth:`CheckableModel.one_step_loglik`) with the baselines on blocked folds
    (``baselines``: :func:`predictive_baselines` of ``x`` if already computed)."""
    x = np.asarray(x, dtype=float)
    n = x.size
    folds = _fold_labels(n, N_FOLDS)
    # entry t of the models scores x[t+1]: shift to index the scored sample
    ll_model = np.full(n, np.nan)
    ll_model[1:] = np.asarray(model_ll, dtype=float)[: n - 1]
    ll_other = None
    if other_ll is not None:
        ll_other = np.full(n, np.nan)
        ll_other[1:] = np.asarray(other_ll, dtype=float)[: n - 1]
    white, ar1, ar2 = predictive_baselines(x) if baselines is None else baselines
    scored = np.isfinite(ll_model) & np.isfinite(ar2) & (np.arange(n) >= 2)
    if ll_other is not None:
        scored &= np.isfinite(ll_other)

    def mean(v: np.ndarray) -> float:
        return float(np.mean(v[scored])) if scored.any() else float("nan")

    per_fold = [(float(np.mean(ll_model[scored & (folds == k)])), float(np.mean(ar2[scored & (folds == k)])))
                for k in range(N_FOLDS) if np.any(scored & (folds == k))]
    fm, fa = (tuple(v) for v in zip(*per_fold, strict=True)) if per_fold else ((), ())
    diff = np.subtract(fm, fa)
    se = float(np.std(diff, ddof=1) / np.sqrt(diff.size)) if diff.size > 1 else float("nan")
    m, w, a1, a2 = mean(ll_model), mean(white), mean(ar1), mean(ar2)
    o = mean(ll_other) if ll_other is not None else None
    verdict = "beats AR(2)" if m > a2 else "between AR(1) and AR(2)" if m > a1 else "worse than AR(1)"
    msg = (f"Predictive (one-step log-likelihood per sample, {N_FOLDS} blocked folds, {int(scored.sum())} "
           f"transitions): model {m:.3f}, white noise {w:.3f}, AR(1) {a1:.3f}, AR(2) {a2:.3f} nats; the model "
           f"{verdict} (model - AR(2) = {m - a2:+.3f} +- {se:.3f} over folds).")
    bad = int(np.sum(ll_model[scored] < IMPOSSIBLE_LL))
    if bad:
        msg += (f" The model gives {bad} transitions ({100 * bad / max(int(scored.sum()), 1):.1f} %) less than "
                f"{IMPOSSIBLE_LL:g} nats: its noise vanishes (g^2 <= 0) where the data move.")
    if o is not None:
        msg += f" The {other_class} model scores {o:.3f}."
    msg += (f" The identified model was fitted on the whole window (in-sample advantage about "
            f"{n_params / (2 * max(n, 1)):.3f} nats); the baselines are refitted per fold.")
    return PredictiveCheck(model=m, other=o, other_class=other_class if o is not None else None,
                           white_noise=w, ar1=a1, ar2=a2, model_minus_ar2_se=se, fold_model=fm, fold_ar2=fa,
                           n_folds=N_FOLDS, n_scored=int(scored.sum()), verdict=verdict, message=msg)
