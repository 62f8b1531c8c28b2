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
       the ``O(dt)`` and ``O(dt^2)`` bias. The slope ``b`` of each rate's best affine
       approximation over the data is first mapped through the exact OU relation
       ``ln(1 + b dt_k) / dt_k`` (``dt_k = k dt``), the change added about the data mean
       (:func:`eegctl.identify.corrections.ou_affine_correction`), which makes the result
       exact for any OU process (any mean) at any ``dt``.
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
       Brownian limit). Each squared residual is divided by ``dt R`` evaluated at the
       stiffness ``theta = -b`` of the corrected drift's best affine approximation (one
       factor for all rows: the OU relation is exact for the affine part only), then
       regressed on the basis.
    4. *Well-posedness constraints* (both estimators,
       :func:`eegctl.identify.wellposed.project_well_posed`): a drift that does not point
       back into the data range outside it, or a g^2 below its margin on the data range, is
       replaced by the closest model (in the data's metric) that satisfies these linear
       inequalities; an estimate that satisfies them is unchanged. Every step's
       coefficients are recorded in ``corrections_["steps"]``.

Computation (:mod:`eegctl.identify.km_batch`, which :meth:`KramersMoyal.fit` and
:func:`eegctl.identify.identify_many` both call): the monomials of the series are computed
once and shared by both estimators (:func:`eegctl.identify.identify_series`); every
regression is solved from per-fold Gram statistics (``A_f^T A_f`` of the instrument basis,
regressor basis and lag rates, one pass over the training rows), including the 2SLS
projection and the Cragg-Donald statistic; the Lasso problems of many fits are solved in a
few batched calls.

Limits of ``corrected``: exact (up to sampling noise) for linear drift with constant
diffusion; for nonlinear drift the lag extrapolation leaves ``O(dt^3)`` bias and the OU
corrections act on the affine part only; state-dependent ``g^2`` under block averaging is
corrected by one OU factor; the instrumental step (``B > 1``) is noisier than plain
regression and assumes the series really are block means of a Markov diffusion. Measurement
noise or filtering other than block averaging is not modelled.
"""

from __future__ import annotations

from dataclasses import fields

import numpy as np
from sklearn.base import BaseEstimator
from sklearn.utils.validation import check_is_fitted

from eegctl.options import ESTIMATORS

from .basis import basis_names, format_polynomial, polyval
from .km_batch import KMFit, fit_statistics, km_statistics, series_targets
from .km_data import DEFAULT_THRESHOLD, MIN_SAMPLES, KMSeries, KMSettings, KMTargets

__all__ = ["KramersMoyal", "KMTargets", "MIN_SAMPLES", "ESTIMATORS", "DEFAULT_THRESHOLD"]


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
    corrections_ : dict
        JSON-ready record of the corrections applied and the fallbacks taken.
    diffusion_z_max_ : float or None
        Largest stiffness ``theta dt`` the corrected diffusion factor used (None for
        paper).

    A refit replaces every fitted attribute (none of an earlier fit is left); a fit that
    raises leaves the estimator unfitted.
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

    # ------------------------------------------------------------------ fit
    def fit(self, x, dt, y=None) -> KramersMoyal:
        """Fit f and g^2 to the series ``x`` (shape (n_samples,)) sampled every ``dt`` s.

        Validates the parameters (:class:`eegctl.errors.ConfigError`) and the series
        (:class:`eegctl.errors.InputError`); the computation is
        :func:`eegctl.identify.km_batch.fit_statistics` on this one series. Returns ``self``.
        """
        for name in [k for k in vars(self) if k.endswith("_") and not k.startswith("_")]:
            delattr(self, name)  # no attribute of an earlier fit survives this one
        settings = self._settings
        stats = km_statistics(KMSeries.from_array(x, dt, settings.degree), settings)
        (fit,) = fit_statistics([stats])
        return self._store(fit)

    @classmethod
    def from_fit(cls, fit: KMFit) -> KramersMoyal:
        """The fitted estimator of a :func:`eegctl.identify.km_batch.fit_statistics` result
        (its parameters are those the fit used), as :meth:`fit` would have left it."""
        return cls(**fit.settings.params())._store(fit)

    def _store(self, fit: KMFit) -> KramersMoyal:
        self.dt_ = fit.dt
        self.threshold_ = fit.settings.resolved_threshold
        self.basis_names_ = basis_names(int(fit.settings.degree))
        self.drift_coef_ = fit.drift_coef
        self.drift_map_coef_ = fit.drift_map_coef
        self.diffusion_coef_ = fit.diffusion_coef
        self.drift_alpha_ = fit.drift_alpha
        self.diffusion_alpha_ = fit.diffusion_alpha
        self.drift_rmse_ = fit.drift_rmse
        self.diffusion_rmse_ = fit.diffusion_rmse
        self.n_train_ = fit.n_train
        self.n_test_ = fit.n_test
        self.corrections_ = fit.corrections
        self.diffusion_z_max_ = fit.diffusion_z_max
        return self

    @property
    def _settings(self) -> KMSettings:
        """The parameters, validated (:class:`eegctl.identify.km_data.KMSettings`)."""
        return KMSettings(**{f.name: getattr(self, f.name) for f in fields(KMSettings)})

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
        return series_targets(
            x, self.dt_ if dt is None else dt, self._settings, self.drift_coef_,
            self.drift_map_coef_, self.diffusion_coef_, self.diffusion_z_max_,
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
