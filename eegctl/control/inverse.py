"""Inverse (one-step deadbeat / geometric) controller built on a fitted NG-RC or S-NGRC model.

Cheng, Gao, Duan 2025 (arXiv 2505.09327), METHOD.md section 4. With the one-step model
``X_{i+1} = W_X O_X,i + W_u u_i + W_n O_n,i + c``, the control

``u_i = W_u^{-1} [Xdes_{i+1} - W_X O_X,i - W_n O_n,i - c + K e_i]``,  ``e_i = X_i - Xdes_i``

makes the predicted error obey ``e_{i+1} = K e_i`` (spectral radius of K below 1).

Noise feature at control time (``noise_mode``, named in every result):

- ``"oracle"``: ``O_n,i`` is the exact increment the plant is about to apply (only possible
  in simulation). With an exact model and K = 0 tracking is exact.
- ``"causal"``: ``O_n,i = 0`` (its expectation). No controller of this form beats the causal
  floor ``sigma sqrt(dt) / sqrt(1 - k^2)`` per component (see :mod:`eegctl.evaluate`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from eegctl.errors import ConfigError, ModelError
from eegctl.model.features import StateFeatureMap
from eegctl.options import NOISE_MODES

__all__ = ["InverseController", "NOISE_MODES", "check_gain"]


def check_gain(gain, n_dim: int) -> np.ndarray:
    """Return the gain matrix K (n_dim, n_dim) for a scalar k (K = k I) or a matrix.

    Raises :class:`ConfigError` unless the spectral radius of K is below 1.
    """
    K = np.asarray(gain, dtype=float)
    if K.ndim == 0:
        K = float(K) * np.eye(n_dim)
    if K.shape != (n_dim, n_dim) or not np.all(np.isfinite(K)):
        raise ConfigError(
            f"gain must be a number k (K = k I) or a finite {n_dim}x{n_dim} matrix, got {gain!r}."
        )
    rho = float(np.max(np.abs(np.linalg.eigvals(K))))
    if rho >= 1.0:
        raise ConfigError(
            f"gain K must have spectral radius < 1 for the tracking error to decay "
            f"(e_(i+1) = K e_i), got spectral radius {rho:.4g} (gain {gain!r}); use e.g. 0.5."
        )
    return K


@dataclass(frozen=True)
class InverseController:
    """Inverse controller for ``n_paths`` plants (one model per path, or one shared).

    Build it with :meth:`from_models`. Attributes hold the weights stacked per path.

    Attributes
    ----------
    W_X : ndarray, shape (n_paths, n_dim, n_state_features)
    W_u : ndarray, shape (n_paths, n_dim, n_dim)
    W_n : ndarray, shape (n_paths, n_dim, n_dim)  (zeros for the conventional NG-RC)
    intercept : ndarray, shape (n_paths, n_dim)
    K : ndarray, shape (n_dim, n_dim)
        Error gain (spectral radius < 1).
    noise_mode : {"oracle", "causal"}
    trigger : float
        Event-trigger threshold on ``||e_i||`` (Euclidean, state units); 0 updates every step.
    u_max : float
        Elementwise bound on |u| (np.inf: no bound).
    has_noise_feature : bool
        Whether the model(s) carry the noise feature (S-NGRC).
    """

    W_X: np.ndarray
    W_u: np.ndarray
    W_n: np.ndarray
    intercept: np.ndarray
    K: np.ndarray
    noise_mode: str
    trigger: float
    u_max: float
    has_noise_feature: bool

    @property
    def n_paths(self) -> int:
        return self.W_X.shape[0]

    @property
    def n_dim(self) -> int:
        return self.W_X.shape[1]

    @classmethod
    def from_models(
        cls,
        models,
        *,
        gain=0.0,
        noise_mode: str = "causal",
        trigger: float = 0.0,
        u_max: float = np.inf,
        max_cond: float = 1e6,
        min_singular: float = 1e-12,
    ) -> InverseController:
        """Stack fitted :class:`eegctl.model.NGRC` models (one, or one per path).

        Parameters
        ----------
        models : NGRC or sequence of NGRC
            Fitted models; all with the same n_dim and noise_feature.
        gain : float or ndarray (n_dim, n_dim)
            k of K = k I, or K itself; spectral radius must be < 1.
        noise_mode : {"oracle", "causal"}
            See the module docstring. "oracle" needs models with the noise feature.
        trigger : float
            Event-trigger threshold (>= 0, state units).
        u_max : float
            Saturation bound (> 0; np.inf for none).
        max_cond, min_singular : float
            W_u conditioning check: a W_u with condition number above ``max_cond`` or smallest
            singular value below ``min_singular`` raises :class:`ModelError`.
        """
        from sklearn.utils.validation import check_is_fitted

        if noise_mode not in NOISE_MODES:
            from eegctl.errors import check_option

            check_option("noise_mode", noise_mode, NOISE_MODES)
        if not (np.isfinite(trigger) and trigger >= 0):
            raise ConfigError(f"trigger must be a finite number >= 0, got {trigger!r}.")
        if not (u_max > 0):
            raise ConfigError(f"u_max must be > 0 (inf for no bound), got {u_max!r}.")
        models = [models] if hasattr(models, "fit") else list(models)
        if not models:
            raise ConfigError("from_models needs at least one fitted model.")
        for m in models:
            check_is_fitted(m, "coef_")
        n_dim = models[0].n_dim_
        noise_feat = [m.W_n_ is not None for m in models]
        if any(m.n_dim_ != n_dim for m in models) or len(set(noise_feat)) != 1:
            raise ConfigError("all models must share n_dim and noise_feature.")
        if noise_mode == "oracle" and not noise_feat[0]:
            raise ConfigError(
                "noise_mode 'oracle' needs a model with the noise feature (S-NGRC, "
                "noise_feature=True); the conventional NG-RC supports only 'causal'."
            )
        K = check_gain(gain, n_dim)
        W_u = np.stack([m.W_u_ for m in models])
        sv = np.linalg.svd(W_u, compute_uv=False)  # (P, n)
        smin, smax = sv[:, -1], sv[:, 0]
        cond = np.where(smin > 0, smax / np.where(smin > 0, smin, 1.0), np.inf)
        bad = (cond > max_cond) | (smin < min_singular)
        if bad.any():
            j = int(np.argmax(bad))
            raise ModelError(
                "training perturbation too weak: raise --perturbation-amplitude (pipeline key "
                "perturbation.amplitude). The learned "
                f"control matrix W_u of model {j} is ill-conditioned (condition number "
                f"{cond[j]:.3g}, limit {max_cond:.3g}; smallest singular value {smin[j]:.3g}, "
                f"limit {min_singular:.3g}), so inverting it would give huge controls."
            )
        W_n = np.stack([m.W_n_ if m.W_n_ is not None else np.zeros((n_dim, n_dim)) for m in models])
        return cls(
            W_X=np.stack([m.W_X_ for m in models]),
            W_u=W_u,
            W_n=W_n,
            intercept=np.stack([m.intercept_ for m in models]),
            K=K,
            noise_mode=noise_mode,
            trigger=float(trigger),
            u_max=float(u_max),
            has_noise_feature=bool(noise_feat[0]),
        )

    def broadcast(self, n_paths: int) -> InverseController:
        """The same controller with weights repeated for ``n_paths`` paths (from one model)."""
        if self.n_paths == n_paths:
            return self
        if self.n_paths != 1:
            raise ConfigError(f"controller has {self.n_paths} models, cannot serve {n_paths} paths.")
        def rep(a: np.ndarray) -> np.ndarray:
            return np.repeat(a, n_paths, axis=0)

        return replace(self, W_X=rep(self.W_X), W_u=rep(self.W_u), W_n=rep(self.W_n),
                       intercept=rep(self.intercept))

    def compiled(self) -> tuple[np.ndarray, np.ndarray, StateFeatureMap]:
        """Fused matrices for the control law.

        Returns ``(M, b, features)`` (the model's state feature map, :mod:`eegctl.model.features`) with ``u = M @ [O_X, O_n, Xdes_{i+1} + K e_i] - b``
        per path; M has shape (n_paths, n_dim, n_state_features + 2 n_dim).
        """
        Winv = np.linalg.inv(self.W_u)
        M = np.concatenate((-Winv @ self.W_X, -Winv @ self.W_n, Winv), axis=2)
        b = np.einsum("pij,pj->pi", Winv, self.intercept)
        return M, b, StateFeatureMap(self.n_dim)
