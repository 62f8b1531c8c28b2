"""Kramers-Moyal identification of a 1-D SDE ``dX = f(X) dt + g(X) dW`` from one series.

Method of Cheng, Gao & Duan (2025), "Adaptive control for multi-scale stochastic dynamical
systems with stochastic next generation reservoir computing", arXiv 2505.09327 (METHOD.md
section 2): ``f`` and ``g^2`` are polynomials in the basis ``[1, x, x^2, x^3]``, fitted by
Lasso (penalty by contiguous K-fold cross-validation, no separate intercept) to the targets
``y1 = (X_{i+1} - X_i) / dt`` and ``y2 = (X_{i+1} - X_i)^2 / dt``; coefficients whose
contribution is below ``threshold`` are zeroed. The first ``1 - test_size`` of the samples
train, the rest test (the paper's 1200/300).

Two estimators
--------------
``estimator="paper"``
    Exactly the above (raw, unscaled basis). Biased at finite ``dt``: for OU with
    ``theta dt = 0.37`` the drift slope is ``(1 - e^{-theta dt}) / dt``, 16 % short, and
    ``E[y2] = g^2 + dt f^2 + ...``; block-averaged data make ``g^2`` about a third low.

``estimator="corrected"`` (default)
    Columns are scaled to unit RMS before the Lasso (scale-free penalty; coefficients are
    mapped back). Then:

    1. *Drift as a one-step map.* For lags ``k = 1, 2, 3`` the rate
       ``a_k(x) = E[X_{i+k} - X_i | X_i = x] / (k dt)`` is fitted (alpha chosen by CV on
       lag 1, reused for lags 2, 3). ``a_k = f + (k dt)/2 L f + O((k dt)^2)``
       (``L`` the generator), so the Richardson combination ``3 a_1 - 3 a_2 + a_3`` removes
       the ``O(dt)`` and ``O(dt^2)`` bias. The linear coefficient is first mapped through the
       exact OU relation ``ln(1 + a dt_k) / dt_k`` (``dt_k = k dt``), which makes the result
       exact for any linear drift at any ``dt``.
    2. *Block averages* (``block_size = B > 1``: each sample is the mean of ``B`` fine
       samples). Then ``X_i`` is correlated with the noise of the next step, and ordinary
       regression is biased (for OU at 16 Hz the one-step slope comes out as if
       ``theta = 3.8`` instead of 5.9). The lag-``k`` regressions use ``X_{i+1}`` as regressor,
       ``X_{i+1+k} - X_{i+1}`` as increment and ``Theta(X_i)`` as instrument (two-stage least
       squares, Lasso in the second stage). For OU, ``Cov(X_{i+1+k} - X_{i+1}, X_i) /
       Cov(X_{i+1}, X_i) = e^{-k theta dt} - 1`` exactly, as for plain samples.
    3. *Diffusion from the conditional variance.* The residual after the fitted lag-1 map,
       ``e_i = X_{i+1} - X_i - dt a_1(X_i)``, removes the ``dt f^2`` term. Its variance is
       ``g^2 dt R(theta dt, B)`` with ``R`` the exact OU factor
       (:func:`eegctl.identify.corrections.ou_variance_factor`: ``(1 - e^{-2 z}) / (2 z)``
       for plain samples, a closed form in ``e^{-z/B}`` for block means, ``2/3`` in the
       Brownian limit). Each squared residual is divided by ``dt R`` evaluated at the local
       stiffness ``theta = -f'(X_i)`` of the corrected drift, then regressed on the basis.

Computation: the monomials of the series are computed once and shared by both estimators
(:func:`eegctl.identify.identify_series`); every regression is solved from per-fold Gram
statistics (``A_f^T A_f`` of the instrument basis, regressor basis and lag rates, one pass
over the training rows), including the 2SLS projection and the Cragg-Donald statistic; the
targets for plotting are kept from the fit instead of being recomputed.

Limits of ``corrected``: exact (up to sampling noise) for linear drift with constant
diffusion; for nonlinear drift the lag extrapolation leaves ``O(dt^3)`` bias and the diffusion
factor is a local linearisation; state-dependent ``g^2`` under block averaging is corrected
only through the local OU factor; the instrumental step (``B > 1``) is noisier than plain
regression and assumes the series really are block means of a Markov diffusion. Measurement
noise or filtering other than block averaging is not modelled.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from sklearn.base import BaseEstimator
from sklearn.utils.validation import check_is_fitted

from eegctl.errors import ConfigError, InputError, check_option
from eegctl.options import ESTIMATORS

from .basis import basis_names, format_polynomial, polyder, polyval, polyval_finite
from .corrected_drift import _fit_corrected_drift_gen, fold_gram_blocks
from .corrections import MIN_MAP_T, ou_variance_factor
from .lasso_cv import MAX_EXACT_FEATURES, contiguous_folds, run_one

__all__ = ["KramersMoyal", "KMTargets", "MIN_SAMPLES", "ESTIMATORS", "DEFAULT_THRESHOLD"]

MIN_SAMPLES = 50
_N_LAGS = 3
#: Default relative sparsity threshold per estimator (``threshold=None``). ``paper``: 1e-3,
#: practically no thresholding (the paper does not state its threshold). ``corrected``: 0.1,
#: with a least-squares refit on the support; chosen on exploration data (16 double-well
#: series, seeds 1000-1015, none used by the tests: 16/16 recover the true support
#: {x, x^3} at 0.1, 15/16 at 0.05, 3/16 at 0.01) and checked on OU series.
DEFAULT_THRESHOLD = {"corrected": 0.1, "paper": 1e-3}


@dataclass(frozen=True)
class KMTargets:
    """Regression targets of a fitted :class:`KramersMoyal` on one series, for plotting.

    Attributes
    ----------
    index : ndarray of int, shape (n_rows,)
        Sample index (into the series) of the state each row is regressed on.
    x : ndarray, shape (n_rows,)
        That state.
    y1, y1_fit : ndarray, shape (n_rows,)
        Drift target ``(X_{j+1} - X_j) / dt`` (``j = index``) and its fitted value: the
        fitted one-step rate (corrected) or ``f(x)`` (paper). Units of x per second.
    f : ndarray, shape (n_rows,)
        The identified drift ``f(x)``.
    y2, y2_fit : ndarray, shape (n_rows,)
        Diffusion target (``(dX)^2 / dt`` for paper, the corrected squared residual for
        corrected) and the fitted ``g^2(x)``. Units of x^2 per second.
    n_train : int
        Rows ``[:n_train]`` are the training part, the rest the test part.
    """

    index: np.ndarray
    x: np.ndarray
    y1: np.ndarray
    y1_fit: np.ndarray
    f: np.ndarray
    y2: np.ndarray
    y2_fit: np.ndarray
    n_train: int


def _lstsq_gram(gram: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Solve the normal equations ``gram w = b`` (least squares from Gram statistics)."""
    try:
        return np.linalg.solve(gram, b)
    except np.linalg.LinAlgError:
        return np.linalg.lstsq(gram, b, rcond=None)[0]


def _pairs(n: int, cv: int):
    e = contiguous_folds(n, cv)
    return list(zip(e[:-1], e[1:], strict=True))


class _Series:
    """A validated series and its monomials (shared by the two estimators of one series)."""

    def __init__(self, x: np.ndarray, degree: int) -> None:
        self.x = x
        self.degree = degree
        self._powers = None

    @property
    def rows(self) -> np.ndarray:
        """Monomials of every sample, shape (degree + 1, n_samples): row k = x**k (as
        :func:`eegctl.identify.basis.monomials`, transposed)."""
        if self._powers is None:
            rows = np.empty((self.degree + 1, self.x.size))
            rows[0] = 1.0
            for k in range(1, self.degree + 1):
                np.multiply(rows[k - 1], self.x, out=rows[k])
            self._powers = rows
        return self._powers


def _rmse_sq(sq: np.ndarray) -> float:
    return float(np.sqrt(np.mean(sq))) if sq.size else float("nan")


def _split_rmse(y: np.ndarray, fit: np.ndarray, n_train: int) -> dict:
    """``{"train", "test"}`` RMSE of ``y - fit`` on the rows before / from ``n_train``."""
    sq = y - fit
    sq *= sq
    return {"train": _rmse_sq(sq[:n_train]), "test": _rmse_sq(sq[n_train:])}


class KramersMoyal(BaseEstimator):
    """Polynomial Kramers-Moyal estimator of drift ``f`` and squared diffusion ``g^2``.

    See the module docstring for the method (paper: arXiv 2505.09327) and the corrections.

    Parameters
    ----------
    degree : int
        Polynomial degree of f and g^2 (1..5; basis ``[1, x, ..., x^degree]``).
    estimator : {"corrected", "paper"}
        ``paper`` reproduces the naive method; ``corrected`` removes finite-dt and
        block-average bias.
    threshold : float or None
        Relative sparsity threshold: a coefficient is set to 0 when its RMS contribution
        ``|c_k| * rms(x^k)`` over the training data is below ``threshold`` times the largest
        term's contribution. Scale-free (the same for normalised or raw data); 0 disables.
        None (default): :data:`DEFAULT_THRESHOLD` of the estimator (0.1 corrected, 1e-3 paper).
    n_alphas : int
        Length of the Lasso alpha grid (``geomspace(alpha_max, 1e-3 alpha_max)``).
    cv : int
        Contiguous cross-validation folds (>= 2).
    test_size : float
        Fraction (0 <= test_size < 1) of the rows at the end held out as the test part.
    block_size : int
        Fine samples averaged into each sample of the series (1 = plain samples; 16 for
        256 Hz -> 16 Hz). Used only by ``corrected``.
    refit : bool
        ``corrected`` only: after thresholding, refit the kept terms by (unpenalised) least
        squares on the same rows and threshold again until the support is stable
        (sequentially thresholded least squares, the debiasing step of STLSQ/SINDy). Removes
        the Lasso shrinkage of the kept terms. ``paper`` never refits.

    Attributes
    ----------
    drift_coef_, diffusion_coef_ : ndarray, shape (degree + 1,)
        Coefficients of f (x/s) and g^2 (x^2/s) in ``basis_names_``.
    drift_map_coef_ : ndarray, shape (degree + 1,)
        Fitted lag-1 rate ``E[dX | X = x] / dt`` (equals ``drift_coef_`` for paper).
    drift_alpha_, diffusion_alpha_ : float
        CV-chosen Lasso penalties (on the scaled basis for corrected).
    drift_rmse_, diffusion_rmse_ : dict
        ``{"train", "test"}`` RMSE of the drift and diffusion regression targets.
    n_train_, n_test_ : int
        Regression rows in the two parts.
    basis_names_ : list of str
    threshold_ : float
        The threshold used (``threshold`` or the estimator's default).
    dt_ : float
        Sampling interval of the fitted series, s.
    """

    def __init__(
        self,
        *,
        degree: int = 3,
        estimator: str = "corrected",
        threshold: float | None = None,
        n_alphas: int = 100,
        cv: int = 5,
        test_size: float = 0.2,
        block_size: int = 1,
        refit: bool = True,
    ) -> None:
        self.degree = degree
        self.estimator = estimator
        self.threshold = threshold
        self.n_alphas = n_alphas
        self.cv = cv
        self.test_size = test_size
        self.block_size = block_size
        self.refit = refit

    # ------------------------------------------------------------------ validation
    def _check_params(self) -> None:
        check_option("estimator", self.estimator, ESTIMATORS)
        d = self.degree
        if not isinstance(d, int | np.integer) or not 1 <= d <= MAX_EXACT_FEATURES - 1:
            raise ConfigError(
                f"degree must be an integer from 1 to {MAX_EXACT_FEATURES - 1}, got {d!r}. "
                "Use degree=3 for the paper's cubic basis."
            )
        if not isinstance(self.cv, int | np.integer) or self.cv < 2:
            raise ConfigError(f"cv must be an integer >= 2 (number of folds), got {self.cv!r}.")
        if not isinstance(self.n_alphas, int | np.integer) or self.n_alphas < 1:
            raise ConfigError(f"n_alphas must be a positive integer, got {self.n_alphas!r}.")
        if not 0.0 <= float(self.test_size) < 1.0:
            raise ConfigError(f"test_size must be in [0, 1), got {self.test_size!r}; e.g. 0.2.")
        th = self.threshold
        if th is not None and (
            not isinstance(th, int | float | np.integer | np.floating) or not np.isfinite(th) or th < 0
        ):
            raise ConfigError(f"threshold must be a number >= 0 or None, got {th!r}.")
        if not isinstance(self.refit, bool | np.bool_):
            raise ConfigError(f"refit must be True or False, got {self.refit!r}.")
        b = self.block_size
        if not isinstance(b, int | np.integer) or b < 1:
            raise ConfigError(
                f"block_size must be an integer >= 1 (fine samples per block), got {b!r}; "
                "use 1 for plain samples, 16 for 256 Hz averaged to 16 Hz."
            )

    @staticmethod
    def _check_series(x, dt) -> tuple[np.ndarray, float]:
        try:
            dt = float(dt)
        except (TypeError, ValueError):
            raise InputError(f"dt must be a positive number of seconds, got {dt!r}.") from None
        if not np.isfinite(dt) or dt <= 0:
            raise InputError(
                f"dt must be a positive, finite number of seconds, got {dt!r}; "
                "pass 1 / sfreq (e.g. 0.0625 for 16 Hz)."
            )
        x = np.asarray(x, dtype=float)
        if x.ndim != 1:
            raise InputError(
                f"x must be a 1-D series (n_samples,), got shape {x.shape}; fit one channel."
            )
        if x.size < MIN_SAMPLES:
            raise InputError(
                f"the series is too short: {x.size} samples, at least {MIN_SAMPLES} are needed "
                "for the train/test split and cross-validation; use a longer window."
            )
        bad = ~np.isfinite(x)
        if bad.any():
            raise InputError(
                f"the series has {int(bad.sum())} non-finite samples (NaN/inf), first at index "
                f"{int(np.flatnonzero(bad)[0])}; remove or interpolate them before fitting."
            )
        if np.ptp(x) == 0.0:
            raise InputError(
                f"the series is constant (every sample = {x[0]!r}); a flat channel has no "
                "dynamics to identify."
            )
        return x, dt

    # ------------------------------------------------------------------ design
    def _rows(self, x: np.ndarray, corrected: bool, block: bool):
        """Regressor index j, instrument index (or None) and number of rows."""
        lags = _N_LAGS if corrected else 1
        start = 1 if block else 0
        n_rows = x.size - lags - start
        j = np.arange(start, start + n_rows)
        return j, (j - 1 if block else None)

    def _resolved_threshold(self) -> float:
        if self.threshold is not None:
            return float(self.threshold)
        return DEFAULT_THRESHOLD[self.estimator]

    def _threshold(self, coef: np.ndarray, design: np.ndarray) -> np.ndarray:
        th = self._resolved_threshold()
        if th <= 0:
            return coef
        rms = design if design.ndim == 1 else np.sqrt(np.mean(design**2, axis=0))
        contrib = np.abs(coef) * rms
        out = coef.copy()
        if contrib.max() > 0:
            out[contrib < th * contrib.max()] = 0.0
        return out

    # ------------------------------------------------------------------ fit
    def fit(self, x, dt, y=None) -> KramersMoyal:
        """Fit f and g^2 to the series ``x`` (shape (n_samples,)) sampled every ``dt`` s."""
        self._check_params()
        x, dt = self._check_series(x, dt)
        return self._fit(_Series(x, int(self.degree)), dt)

    def _fit(self, s: _Series, dt: float, keep_targets: bool = False) -> KramersMoyal:
        """Fit on a validated series with its shared monomials (both estimators reuse them).

        Everything the regressions need is computed as per-fold Gram statistics in one pass
        over the training rows; with ``keep_targets`` the full-length targets and fitted values
        are kept for :meth:`_fit_targets` (what :func:`eegctl.identify.identify_series` plots).
        """
        return run_one(self._fit_gen(s, dt, keep_targets))

    def _fit_gen(self, s: _Series, dt: float, keep_targets: bool = False):
        """:meth:`_fit` as a generator that yields its Lasso requests, so that
        :func:`eegctl.identify.lasso_cv.drive` can solve those of many fits (channels,
        estimators) in one batched call; returns ``self``."""
        x = s.x
        corrected = self.estimator == "corrected"
        block = corrected and self.block_size > 1
        deg = int(self.degree)
        p = deg + 1
        n_lags = _N_LAGS if corrected else 1
        start = 1 if block else 0
        n_rows = x.size - n_lags - start
        n_train = int(np.floor((1.0 - float(self.test_size)) * n_rows))
        if n_train < 2 * self.cv:
            raise InputError(
                f"the training part has {n_train} rows, fewer than 2 per fold for cv={self.cv}; "
                "use a longer series or fewer folds."
            )
        cv = int(self.cv)
        rows = s.rows  # (p, n_samples): monomials of every sample, row-major
        xj = x[start : start + n_rows]
        rate = np.empty((n_lags if corrected else 2, n_rows))
        for k in range(1, n_lags + 1):  # (x_{j+k} - x_j) / (k dt)
            np.subtract(x[start + k : start + k + n_rows], xj, out=rate[k - 1])
            rate[k - 1] /= k * dt
        rates = list(rate[:n_lags])
        y1 = rates[0]
        phi_rows = rows[:, start : start + n_train]
        if corrected:
            blocks = ([rows[:, start - 1 : start - 1 + n_train]] if block else []) + [phi_rows]
        else:
            np.multiply(y1, y1, out=rate[1])  # y2 = y1^2 dt
            rate[1] *= dt
            y2 = rate[1]
            blocks = [phi_rows]
        s_f, counts = fold_gram_blocks(blocks + [rate[:, :n_train]], cv)
        xo = p if block else 0
        xs = slice(xo, xo + p)
        gxx = s_f[:, xs, xs].sum(0)
        col_rms = np.sqrt(np.diag(gxx) / n_train)  # threshold statistics, once
        scale = col_rms.copy() if corrected else np.ones(p)
        scale[scale == 0] = 1.0
        # statistics of the scaled basis phi / scale
        d = np.ones(s_f.shape[1])
        d[:xo + p] = np.tile(1.0 / scale, 2 if block else 1)
        s_f = s_f * d[None, :, None] * d[None, None, :]
        th = lambda c: self._threshold(c, col_rms)  # noqa: E731
        if corrected:
            dfit = yield from _fit_corrected_drift_gen(
                s_f, counts, p, block, n_lags, scale, dt, gxx / n_train, threshold=th,
                refit=bool(self.refit), n_alphas=int(self.n_alphas),
            )
            drift, map_coef, alpha1 = dfit.drift, dfit.map_coef, dfit.alpha
            corrections = dfit.corrections
            self.diffusion_z_max_, corrections["diffusion"] = self._diffusion_record(corrections)
            map_v = polyval_finite(map_coef, xj)
            y2 = self._diffusion_target_from(xj, dt, y1, map_v, drift)
            y2_tr = y2[:n_train]
            folds = _pairs(n_train, cv)
            xy2 = np.stack([phi_rows[:, a:b] @ y2_tr[a:b] for a, b in folds]) / scale
            yy2 = np.array([y2_tr[a:b] @ y2_tr[a:b] for a, b in folds])
            stats2 = (s_f[:, xs, xs], xy2, yy2, counts.astype(float))
        else:
            stats1 = (s_f[:, xs, xs], s_f[:, xs, p], s_f[:, p, p], counts.astype(float))
            stats2 = (s_f[:, xs, xs], s_f[:, xs, p + 1], s_f[:, p + 1, p + 1], counts.astype(float))
            nal = int(self.n_alphas)
            (res1, _), (res2, _) = yield [(stats1, nal, 1e-3, None), (stats2, nal, 1e-3, None)]
            drift = self._threshold(res1.coef / scale, col_rms)
            map_coef, alpha1 = drift, res1.alpha
            corrections = {
                "drift": "naive",
                "instrument": "none (OLS)",
                "fallbacks": [],
                "summary": "none: the paper's naive estimator",
                "diffusion": {"method": "raw second moment (dX)^2 / dt"},
            }
            map_v = polyval_finite(map_coef, xj)
        if corrected:
            ((res2, _),) = yield [(stats2, int(self.n_alphas), 1e-3, None)]
        diffusion = self._threshold(res2.coef / scale, col_rms)
        if corrected and self.refit:
            diffusion = self._refit_diffusion(
                diffusion, stats2[0].sum(0) / n_train, stats2[1].sum(0) / n_train, scale, col_rms
            )

        self.dt_ = dt
        self.threshold_ = self._resolved_threshold()
        self.basis_names_ = basis_names(deg)
        self.drift_coef_ = drift
        self.drift_map_coef_ = map_coef
        self.diffusion_coef_ = diffusion
        self.drift_alpha_ = alpha1
        self.corrections_ = corrections
        self.diffusion_alpha_ = res2.alpha
        self.n_train_ = n_train
        self.n_test_ = n_rows - n_train
        fit2 = polyval_finite(diffusion, xj)
        self.drift_rmse_ = _split_rmse(y1, map_v, n_train)
        self.diffusion_rmse_ = _split_rmse(y2, fit2, n_train)
        if keep_targets:
            self._kept = (start, x, y1, map_v, y2, fit2)
        return self

    def _fit_targets(self) -> KMTargets:
        """:meth:`targets` of the fitted series from the arrays kept by ``_fit(keep_targets=True)``
        (the same values without recomputing them); the kept arrays are released."""
        start, x, y1, map_v, y2, fit2 = self.__dict__.pop("_kept")
        n_rows = y1.size
        xj = x[start : start + n_rows].copy()
        f = map_v if self.estimator == "paper" else polyval_finite(self.drift_coef_, xj)
        return KMTargets(
            index=np.arange(start, start + n_rows),
            x=xj,
            y1=y1,
            y1_fit=map_v,
            f=f,
            y2=y2,
            y2_fit=fit2,
            n_train=int(np.floor((1.0 - float(self.test_size)) * n_rows)),
        )

    def _refit_diffusion(self, coef, gram, b, scale, design):
        """Least-squares refit of g^2 on its thresholded support (as for the drift), from the
        Gram statistics ``gram = Phi_s^T Phi_s / n`` and ``b = Phi_s^T y / n`` (scaled basis)."""
        for _ in range(coef.size):
            support = np.flatnonzero(coef != 0.0)
            if support.size == 0:
                return coef
            new = np.zeros_like(coef)
            new[support] = _lstsq_gram(gram[np.ix_(support, support)], b[support])
            new = self._threshold(new / scale, design)
            if np.array_equal(new != 0.0, coef != 0.0):
                return new
            coef = new
        return coef

    def _diffusion_target_from(self, xj, dt, y1, map_v, drift) -> np.ndarray:
        """:meth:`_diffusion_target` given the fitted lag-1 rate ``map_v`` at ``xj``."""
        if self.estimator == "paper":
            return y1**2 * dt
        resid = y1 - map_v  # in place below: the same operations as resid**2 / (dt * factor)
        resid *= dt
        resid *= resid
        den = self._variance_factor(xj, dt, drift)
        den *= dt
        resid /= den
        return resid

    def _diffusion_target(self, x, j, dt, y1, map_coef, drift) -> np.ndarray:
        if self.estimator == "paper":
            return y1**2 * dt
        resid = (y1 - polyval(map_coef, x[j])) * dt
        return resid**2 / (dt * self._variance_factor(x[j], dt, drift))

    def _variance_factor(self, xj, dt, drift) -> np.ndarray:
        """Exact OU residual-variance factor at the local stiffness, clipped to ``z_max``."""
        z = polyval_finite(polyder(drift), xj)
        z *= -dt
        np.clip(z, 0.0, self.diffusion_z_max_, out=z)
        return ou_variance_factor(z, int(self.block_size))

    @staticmethod
    def _diffusion_record(drift_record: dict) -> tuple[float, dict]:
        """Largest local stiffness ``z = theta dt`` the variance factor may use, and why.

        With a log-corrected drift the factor is trusted up to ``z_max = -ln(t_min se)``, the
        stiffest lag-1 map factor ``e^{-z}`` the data could still tell from 0 (the drift check
        of :mod:`eegctl.identify.corrected_drift`). With the naive drift the one-step map is
        not a contraction the OU relation can invert, so only the ``z -> 0`` (Brownian) limit
        is used: ``1`` for plain samples, ``2/3 + 1/(3 B^2)`` for block means.
        """
        if drift_record["drift"] == "naive":
            return 0.0, {
                "method": "conditional variance, Brownian-limit factor only",
                "reason": "the drift fell back to the naive lag-1 rate, so the local OU "
                "stiffness is not identified; g^2 may be biased low",
            }
        se = drift_record["map_factor_se"][0]
        floor = MIN_MAP_T * se
        z_max = float(-np.log(floor)) if floor > 0 else float("inf")
        return z_max, {
            "method": "conditional variance / exact OU factor at the local stiffness",
            "z_max": z_max,
        }

    # ------------------------------------------------------------------ use
    def predict_drift(self, x) -> np.ndarray:
        """Identified drift ``f(x)`` (x/s), same shape as ``x``."""
        check_is_fitted(self, "drift_coef_")
        return polyval(self.drift_coef_, x)

    def predict_diffusion(self, x) -> np.ndarray:
        """Identified ``g^2(x)`` (x^2/s), unclipped (may be negative), same shape as ``x``."""
        check_is_fitted(self, "diffusion_coef_")
        return polyval(self.diffusion_coef_, x)

    def targets(self, x, dt=None) -> KMTargets:
        """Regression targets and fitted values on the series ``x`` (the fitted one by default).

        ``dt`` defaults to the fitted ``dt_``. The train/test boundary uses ``test_size``.
        """
        check_is_fitted(self, "drift_coef_")
        x, dt = self._check_series(x, self.dt_ if dt is None else dt)
        corrected = self.estimator == "corrected"
        j, _ = self._rows(x, corrected, corrected and self.block_size > 1)
        y1 = (x[j + 1] - x[j]) / dt
        y2 = self._diffusion_target(x, j, dt, y1, self.drift_map_coef_, self.drift_coef_)
        n_train = int(np.floor((1.0 - float(self.test_size)) * j.size))
        return KMTargets(
            index=j,
            x=x[j],
            y1=y1,
            y1_fit=polyval(self.drift_map_coef_, x[j]),
            f=polyval(self.drift_coef_, x[j]),
            y2=y2,
            y2_fit=polyval(self.diffusion_coef_, x[j]),
            n_train=n_train,
        )

    def equations(self, precision: int = 4) -> list[str]:
        """``["f(x) = ...", "g^2(x) = ..."]`` with ``precision`` decimals."""
        check_is_fitted(self, "drift_coef_")
        return [
            format_polynomial("f(x)", self.drift_coef_, precision),
            format_polynomial("g^2(x)", self.diffusion_coef_, precision),
        ]

    def to_dict(self) -> dict:
        """JSON-ready ``{"basis", "estimator", "block_size", "drift": {...}, "diffusion": {...}}``."""
        check_is_fitted(self, "drift_coef_")

        def part(coef, alpha, rmse):
            return {
                "coef": [float(c) for c in coef],
                "alpha": float(alpha),
                "rmse_train": rmse["train"],
                "rmse_test": rmse["test"],
            }

        return {
            "basis": list(self.basis_names_),
            "estimator": self.estimator,
            "block_size": int(self.block_size),
            "drift": part(self.drift_coef_, self.drift_alpha_, self.drift_rmse_),
            "diffusion": part(self.diffusion_coef_, self.diffusion_alpha_, self.diffusion_rmse_),
            "corrections": self.corrections_,
        }
