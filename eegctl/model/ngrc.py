"""Next generation reservoir computing (NG-RC) and its stochastic variant (S-NGRC).

Cheng, Gao, Duan 2025, "Adaptive control for multi-scale stochastic dynamical systems with
stochastic next generation reservoir computing", arXiv 2505.09327; Gauthier et al. 2021,
Nat. Commun. 12:5564. The one-step model is ``X_{i+1} = W_out O_total,i`` with the feature
vector of :mod:`eegctl.model.features`; ``W_out`` is a ridge (Tikhonov) regression whose
penalty is chosen on a held-out contiguous tail of the training data. The conventional NG-RC
is the same model without the noise feature (``noise_feature=False``).

Choices the paper leaves open (documented here, see METHOD.md section 3):

- **Target.** The regression is fitted to the increment ``X_{i+1} - X_i`` and the identity is
  added back, so ``coef_`` maps ``O_total,i`` to ``X_{i+1}`` exactly as in the paper. Fitting
  the increment keeps the ridge penalty from shrinking the trivial ``X_i -> X_{i+1}`` part.
- **Scaling.** Each feature column is divided by its root mean square over the training rows
  before the penalty is applied (so one alpha means the same for u, noise and cubic terms);
  the learned coefficients are reported in the original units.
- **Alpha selection.** One SVD of the scaled training design matrix gives the ridge solution
  for every alpha of the grid; the alpha with the smallest validation RMSE on the tail
  (``val_fraction`` of the rows) is kept (the smallest alpha among ties). The final weights
  are those fitted on the training rows (no refit), so one decomposition serves everything.
- **Optimum on the grid's lower edge.** When the smallest alpha of the grid is the best, the
  optimum may lie below the grid, so the grid is continued downward in its own log steps, a
  decade of alpha at a time, for as long as each decade lowers the validation RMSE by more than
  that RMSE's standard error, down to at most ``(eps s_1)^2`` (``s_1`` the largest singular
  value of the scaled design, ``eps`` the double-precision resolution), below which the ridge
  solution is the least-squares one to rounding; alpha is then the continuation's last value
  (``alphas_[0]``). ``n_alphas_continued_`` says how many values were added. Going below the
  configured range needs evidence, and an improvement within the standard error is none (the
  spirit of the one-standard-error rule of cross-validation, Hastie, Tibshirani & Friedman,
  *The Elements of Statistical Learning*, 2nd ed., section 7.10: the rule itself, the most
  penalized alpha within one standard error of the minimum, would take the second case below).
  Both sides were measured:

  - an exact model (S-NGRC on an Euler-simulated SDE with its true noise feature) needs the
    continuation. The smallest singular values of the lag features ``(X_i, X_{i-1})`` and their
    monomials fall as the step shrinks (the lags become collinear), so a fixed bottom shrinks
    real coefficients at a small dt, and the shrunk model is wrong off the training manifold,
    where a controller's jump puts ``X_i - X_{i-1}`` (paper's low-noise VdP at dt = 1/256 s:
    oracle tracking error 1.6e-6 with the bottom 1e-12, 8e-12 continued; the validation RMSE
    falls tenfold per decade of alpha, down to rounding);
  - a model whose lag features are collinear up to model error (S-NGRC of a sampled
    oscillator, ``(x, v)``) must not get it. Its validation RMSE creeps down by 0.1 % per decade
    below 1e-12 (standard error 5 %), then falls by 17 % near 1e-24, where the fit takes up
    directions with singular values 1e-14 of ``s_1``: coefficients of 1e5 that are right on the
    manifold and make the two-step law diverge off it. Validation rows lie on the same manifold,
    so they cannot tell.

  A grid of one value is a fixed penalty and is never continued.
"""

from __future__ import annotations

import numpy as np
from sklearn.base import BaseEstimator
from sklearn.utils.validation import check_is_fitted
from threadpoolctl import threadpool_limits

from eegctl.errors import ConfigError, InputError

from .features import feature_names, n_features, n_state_features, state_features

__all__ = ["NGRC", "DEFAULT_ALPHAS", "design_matrix"]

#: Default ridge grid: 141 log-spaced values from 1e-12 to 1e2.
DEFAULT_ALPHAS = np.logspace(-12, 2, 141)


def _as_2d(a, name: str) -> np.ndarray:
    a = np.asarray(a, dtype=float)
    if a.ndim == 1:
        a = a[:, None]
    if a.ndim != 2:
        raise InputError(f"{name} must be 2-D (n_samples, n_dim), got shape {a.shape}.")
    return a


def design_matrix(
    X: np.ndarray,
    u: np.ndarray,
    noise: np.ndarray | None,
    *,
    constant: bool = False,
) -> np.ndarray:
    """Feature rows for steps i = 1 .. N-2 of a trajectory.

    Parameters
    ----------
    X : ndarray, shape (N, n_dim)
        States X_0 .. X_{N-1} (time step dt between rows).
    u : ndarray, shape (N - 1, n_dim) or (N, n_dim)
        ``u[i]`` is the control held over step i (X_i -> X_{i+1}); extra rows are ignored.
    noise : ndarray, shape like ``u``, or None
        ``noise[i] = g(X_i) dW_i``, the noise increment of step i (None: no noise feature).
    constant : bool
        Append a constant column.

    Returns
    -------
    ndarray, shape (N - 2, n_features)
        Row r holds the features of step i = r + 1 and predicts ``X[r + 2]``.
    """
    n = X.shape[0]
    parts = [state_features(X[1 : n - 1], X[0 : n - 2]), u[1 : n - 1]]
    if noise is not None:
        parts.append(noise[1 : n - 1])
    if constant:
        parts.append(np.ones((n - 2, 1)))
    return np.concatenate(parts, axis=1)


def _val_sq_errors(F: np.ndarray, AvV: np.ndarray, UtY: np.ndarray, Y_val: np.ndarray) -> np.ndarray:
    """Squared validation errors of the ridge solutions ``V diag(F[a]) U^T Y``: (n_alpha, n_val, d)."""
    pred = np.einsum("vp,ap,pd->avd", AvV, F, UtY)  # one contraction for every alpha and output
    return (pred - Y_val[None]) ** 2


def _val_rmse(F: np.ndarray, AvV: np.ndarray, UtY: np.ndarray, Y_val: np.ndarray) -> np.ndarray:
    """Validation RMSE of the ridge solutions ``V diag(F[a]) U^T Y`` for each row a of F."""
    sq = np.zeros(F.shape[0])
    for j in range(Y_val.shape[1]):
        pred_j = AvV @ (F * UtY[:, j]).T  # (n_val, n_alpha): one product for every alpha
        sq += np.sum((pred_j - Y_val[:, j : j + 1]) ** 2, axis=0)
    return np.sqrt(sq / Y_val.size)


def _best(val_rmse: np.ndarray) -> int:
    """Index of the smallest finite validation RMSE (the first among ties)."""
    return int(np.argmin(np.where(np.isfinite(val_rmse), val_rmse, np.inf)))


def _continue_down(alphas, F, val_rmse, s, AvV, UtY, Y_val):
    """Continue a grid whose smallest alpha was chosen downward, a decade of alpha at a time, while
    each decade lowers the validation RMSE by more than that RMSE's standard error (module docstring).

    The values added are the grid's own log steps at its bottom (a factor 10 if the grid has one
    value there), down to the last decade that helped and to ``(eps s_1)^2`` at most. The standard
    error of a validation RMSE ``R`` over N squared errors ``e^2`` is ``std(e^2) / (2 R sqrt(N))``
    (delta method).

    Returns the grid with the kept continuation first (ascending), F and the validation path.
    """
    order = np.unique(alphas)  # ascending
    step = order[1] / order[0] if order.size > 1 else 10.0
    per_decade = max(int(round(np.log(10.0) / np.log(step))), 1)
    floor = max((np.finfo(float).eps * s[0]) ** 2, np.finfo(float).tiny)
    n_more = max(int(np.floor(np.log(order[0] / floor) / np.log(step))), 0)
    path = order[0] / step ** np.arange(n_more + 1)  # the bottom, then descending
    F_path = s[None, :] / (s[None, :] ** 2 + path[:, None])
    sq = _val_sq_errors(F_path, AvV, UtY, Y_val).reshape(path.size, -1)
    rmse = np.sqrt(np.mean(sq, axis=1))
    with np.errstate(invalid="ignore", divide="ignore"):
        se = np.std(sq, axis=1, ddof=1) / (2.0 * rmse * np.sqrt(sq.shape[1]))
    k = 0
    while k + per_decade <= n_more and rmse[k + per_decade] < rmse[k] - se[k]:
        k += per_decade
    keep = np.arange(k, 0, -1)  # ascending alphas below the bottom
    return (np.concatenate((path[keep], alphas)), np.concatenate((F_path[keep], F)),
            np.concatenate((rmse[keep], val_rmse)))


class NGRC(BaseEstimator):
    """NG-RC / S-NGRC one-step model with validated ridge regression.

    Parameters
    ----------
    noise_feature : bool, default True
        Include the noise increment ``g(X_i) dW_i`` as a feature (S-NGRC). False gives the
        conventional NG-RC.
    constant : bool, default False
        Include a constant feature.
    alphas : array_like of float, optional
        Ridge penalties to try (>= 1 positive values); default :data:`DEFAULT_ALPHAS`
        (141 values, 1e-12 .. 1e2). If the smallest is the best, the grid is continued
        downward while each decade lowers the validation RMSE by more than its standard error
        (module docstring).
    val_fraction : float, default 0.2
        Fraction of the training rows (a contiguous tail) used to choose alpha.

    Attributes
    ----------
    coef_ : ndarray, shape (n_dim, n_features)
        ``W_out`` mapping the feature vector of step i to X_{i+1}.
    W_X_ : ndarray, shape (n_dim, n_state_features)
        Block of ``coef_`` on the state features (linear + nonlinear).
    W_u_ : ndarray, shape (n_dim, n_dim)
        Block on the control u_i.
    W_n_ : ndarray, shape (n_dim, n_dim) or None
        Block on the noise feature (None for the conventional NG-RC).
    intercept_ : ndarray, shape (n_dim,)
        Coefficient of the constant feature (zeros when ``constant=False``).
    alpha_ : float
        Selected ridge penalty.
    alphas_ : ndarray, shape (n_alphas,)
        The grid searched: the given grid, preceded (ascending) by its continuation below the
        smallest value when that was the best and going lower helped (module docstring).
    n_alphas_continued_ : int
        Number of values of ``alphas_`` below the given grid (0: not continued).
    val_rmse_path_ : ndarray, shape (n_alphas,)
        Validation one-step RMSE (state units) for each alpha.
    val_rmse_ : float
        Validation RMSE at ``alpha_``.
    train_rmse_ : float
        One-step RMSE on the fitting rows at ``alpha_``.
    n_dim_ : int
        State dimension.
    n_features_ : int
        Length of the feature vector.
    """

    def __init__(
        self,
        noise_feature: bool = True,
        constant: bool = False,
        alphas=None,
        val_fraction: float = 0.2,
    ) -> None:
        self.noise_feature = noise_feature
        self.constant = constant
        self.alphas = alphas
        self.val_fraction = val_fraction

    # ------------------------------------------------------------------ fitting
    def _check_inputs(self, X, u, noise):
        X = _as_2d(X, "X")
        n, d = X.shape
        u = _as_2d(u, "u")
        if u.shape[1] != d or u.shape[0] < n - 1:
            raise InputError(
                f"u must have shape ({n - 1} or {n}, {d}) to match X {X.shape}, got {u.shape}."
            )
        if self.noise_feature:
            if noise is None:
                raise InputError(
                    "noise is required for the stochastic NG-RC (noise_feature=True): pass the "
                    "noise increments g(X_i) dW_i (SDEPaths.noise), or use noise_feature=False."
                )
            noise = _as_2d(noise, "noise")
            if noise.shape[1] != d or noise.shape[0] < n - 1:
                raise InputError(
                    f"noise must have shape ({n - 1} or {n}, {d}) to match X {X.shape}, "
                    f"got {noise.shape}."
                )
        else:
            noise = None
        for name, a in (("X", X), ("u", u), ("noise", noise)):
            if a is not None and not np.all(np.isfinite(a)):
                raise InputError(f"{name} contains non-finite values; drop diverged paths first.")
        return X, u, noise

    def fit(self, X, u, noise=None) -> NGRC:
        """Fit ``W_out`` on one trajectory.

        Parameters
        ----------
        X : array_like, shape (N, n_dim)
            Trajectory X_0 .. X_{N-1}.
        u : array_like, shape (N - 1, n_dim) or (N, n_dim)
            Perturbation/control held over each step.
        noise : array_like, shape like ``u``, optional
            Noise increments ``g(X_i) dW_i`` (required when ``noise_feature=True``).

        Returns
        -------
        self
        """
        # small dense problems: one BLAS thread is much faster than several competing ones
        with threadpool_limits(limits=1, user_api="blas"):
            return self._fit(X, u, noise)

    def _fit(self, X, u, noise) -> NGRC:
        X, u, noise = self._check_inputs(X, u, noise)
        alphas = DEFAULT_ALPHAS if self.alphas is None else np.asarray(self.alphas, dtype=float)
        alphas = np.atleast_1d(alphas)
        if alphas.size < 1 or np.any(~np.isfinite(alphas)) or np.any(alphas < 0):
            raise ConfigError(f"alphas must be finite non-negative numbers, got {alphas!r}.")
        if not 0.0 < float(self.val_fraction) < 1.0:
            raise ConfigError(
                f"val_fraction must be in (0, 1), got {self.val_fraction!r}; e.g. 0.2."
            )
        n, d = X.shape
        A = design_matrix(X, u, noise, constant=self.constant)
        Y = X[2:] - X[1:-1]
        p = A.shape[1]
        n_val = int(round(self.val_fraction * A.shape[0]))
        n_tr = A.shape[0] - n_val
        if n_val < 1 or n_tr < p:
            raise InputError(
                f"too few samples to fit {p} features with a validation tail: {A.shape[0]} rows "
                f"({n_tr} train, {n_val} validation); need at least {p + 1} training rows."
            )
        scale = np.sqrt(np.mean(A[:n_tr] ** 2, axis=0))
        scale[scale == 0] = 1.0
        As = A / scale
        U, s, Vt = np.linalg.svd(As[:n_tr], full_matrices=False)
        UtY = U.T @ Y[:n_tr]  # (p, d)
        AvV = As[n_tr:] @ Vt.T  # (n_val, p)
        F = s[None, :] / (s[None, :] ** 2 + alphas[:, None])  # (n_alpha, p)
        val_rmse = _val_rmse(F, AvV, UtY, Y[n_tr:])
        best = _best(val_rmse)
        n_given = alphas.size
        if n_given > 1 and alphas[best] == alphas.min() > 0:
            alphas, F, val_rmse = _continue_down(alphas, F, val_rmse, s, AvV, UtY, Y[n_tr:])
            best = 0 if alphas.size > n_given else best  # the continuation's last value
        coef_s = Vt.T @ (F[best][:, None] * UtY)  # (p, d), scaled features -> increment
        coef = (coef_s / scale[:, None]).T  # (d, p) in original units
        coef[:, :d] += np.eye(d)  # increment -> X_{i+1}
        self.coef_ = coef
        ns = n_state_features(d)
        self.W_X_ = coef[:, :ns]
        self.W_u_ = coef[:, ns : ns + d]
        self.W_n_ = coef[:, ns + d : ns + 2 * d] if self.noise_feature else None
        self.intercept_ = coef[:, -1].copy() if self.constant else np.zeros(d)
        self.alphas_ = alphas
        self.n_alphas_continued_ = alphas.size - n_given
        self.val_rmse_path_ = val_rmse
        self.alpha_ = float(alphas[best])
        self.val_rmse_ = float(val_rmse[best])
        resid = As[:n_tr] @ coef_s - Y[:n_tr]
        self.train_rmse_ = float(np.sqrt(np.mean(resid**2)))
        self.n_dim_ = d
        self.n_features_ = p
        return self

    # --------------------------------------------------------------- prediction
    def predict(self, X, u, noise=None) -> np.ndarray:
        """One-step predictions along a trajectory.

        Parameters
        ----------
        X, u, noise : as in :meth:`fit` (true states are used as inputs: teacher forcing).

        Returns
        -------
        ndarray, shape (N - 2, n_dim)
            Predictions of ``X[2:]``.
        """
        check_is_fitted(self, "coef_")
        X, u, noise = self._check_inputs(X, u, noise)
        A = design_matrix(X, u, noise, constant=self.constant)
        return A @ self.coef_.T

    def predict_step(self, x_cur, x_prev, u, noise=None) -> np.ndarray:
        """Predict ``X_{i+1}`` from arrays of shape (..., n_dim) (any leading shape)."""
        check_is_fitted(self, "coef_")
        x_cur = np.asarray(x_cur, dtype=float)
        out = state_features(x_cur, np.asarray(x_prev, dtype=float)) @ self.W_X_.T
        out = out + np.asarray(u, dtype=float) @ self.W_u_.T + self.intercept_
        if self.W_n_ is not None:
            if noise is None:
                raise InputError("predict_step needs noise for the stochastic NG-RC.")
            out = out + np.asarray(noise, dtype=float) @ self.W_n_.T
        return out

    def one_step_errors(self, X, u, noise=None) -> np.ndarray:
        """Prediction errors ``pred - X[2:]``, shape (N - 2, n_dim)."""
        X2 = _as_2d(X, "X")
        return self.predict(X, u, noise) - X2[2:]

    def feature_names(self, names: list[str] | None = None) -> list[str]:
        """Names of the features in ``coef_`` column order."""
        check_is_fitted(self, "coef_")
        return feature_names(
            self.n_dim_, noise_feature=self.noise_feature, constant=self.constant, names=names
        )

    @staticmethod
    def expected_n_features(n_dim: int, noise_feature: bool = True, constant: bool = False) -> int:
        """Feature count from the combinatorial formula (see :func:`n_features`)."""
        return n_features(n_dim, noise_feature=noise_feature, constant=constant)
