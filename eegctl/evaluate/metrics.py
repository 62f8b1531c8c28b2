"""Tracking and distribution metrics for controlled trajectories (generic: any n_dim).

All functions take time-first arrays. RMSEs are in state units.
"""

from __future__ import annotations

import numpy as np
from scipy import stats

from eegctl.errors import InputError

__all__ = [
    "rmse",
    "causal_floor",
    "causal_floor_additive",
    "wasserstein_1",
    "kde_overlap",
    "amplitude_ratio",
]


def rmse(e: np.ndarray, *, start: int = 1) -> dict:
    """Tracking RMSE over the states reached under control.

    Parameters
    ----------
    e : ndarray, shape (n_steps + 1, n_dim) or (n_steps + 1, n_paths, n_dim)
        Errors ``X - Xdes`` from the control start t0 (row 0) on.
    start : int
        First row used (default 1: X_{t0+1} .. X_end, the states the controller produced).

    Returns
    -------
    dict
        ``{"total": float or (n_paths,), "per_component": (n_dim,) or (n_paths, n_dim)}``:
        total = sqrt of the mean over time and components; per component = sqrt of the mean
        over time. Paths with NaN (diverged) give NaN.
    """
    e = np.asarray(e, dtype=float)
    if e.ndim not in (2, 3):
        raise InputError(f"e must be (n_times, n_dim) or (n_times, n_paths, n_dim), got {e.shape}.")
    sq = e[start:] ** 2
    per = np.sqrt(np.mean(sq, axis=0))
    total = np.sqrt(np.mean(sq, axis=(0, -1)))
    return {"total": total, "per_component": per}


def causal_floor_additive(sigma, dt: float, gain: float) -> np.ndarray:
    """Causal floor per component for additive noise: ``sigma sqrt(dt) / sqrt(1 - k^2)``.

    Parameters
    ----------
    sigma : array_like, shape (n_dim,)
        Noise amplitude per component (g, constant), state units / sqrt(s).
    dt : float
        Time step in seconds.
    gain : float
        k of K = k I (|k| < 1).
    """
    sigma = np.asarray(sigma, dtype=float)
    return np.abs(sigma) * np.sqrt(dt) / np.sqrt(1.0 - float(gain) ** 2)


def causal_floor(noise: np.ndarray, gain: float, *, axis_time: int = 0) -> dict:
    """Causal floor from the realized per-step noise increments.

    A causal controller of the form u = W_u^{-1}[...] with K = k I cannot remove the noise of
    the coming step, so the best error obeys ``e_{i+1} = k e_i + eta_i`` with
    ``eta_i = g(X_i) dW_i``. The stationary floor per component is
    ``sqrt(mean_i eta_i^2 / (1 - k^2))`` (for additive noise ``eta_i^2`` averages to
    ``sigma^2 dt``, giving :func:`causal_floor_additive`).

    Parameters
    ----------
    noise : ndarray, shape (n_steps, n_dim) or (n_steps, n_paths, n_dim)
        Realized noise increments of the controlled steps.
    gain : float
        k of K = k I.

    Returns
    -------
    dict
        ``{"total": sqrt(mean over components of floor^2), "per_component": floor}``.
    """
    noise = np.asarray(noise, dtype=float)
    ms = np.mean(noise**2, axis=axis_time) / (1.0 - float(gain) ** 2)
    return {"total": np.sqrt(np.mean(ms, axis=-1)), "per_component": np.sqrt(ms)}


def wasserstein_1(a: np.ndarray, b: np.ndarray) -> float:
    """1-Wasserstein distance between two 1-D samples (state units); NaNs dropped."""
    a = np.ravel(a)
    b = np.ravel(b)
    a, b = a[np.isfinite(a)], b[np.isfinite(b)]
    if a.size == 0 or b.size == 0:
        return float("nan")
    return float(stats.wasserstein_distance(a, b))


def kde_overlap(a: np.ndarray, b: np.ndarray, *, n_grid: int = 512) -> tuple[float, float]:
    """Overlap ``integral min(p_a, p_b)`` of Gaussian KDEs of two 1-D samples, in [0, 1].

    One bandwidth (Scott's rule on the pooled sample, state units) serves both densities,
    evaluated on ``n_grid`` points from 4 bandwidths below the smallest to 4 above the
    largest value (:func:`eegctl.identify.distributions.binned_kde`, the KDE of the
    identification diagnostics); NaNs dropped.

    Returns
    -------
    (overlap, bandwidth)
    """
    from eegctl.identify.distributions import binned_kde, scott_bandwidth  # identify is heavy

    a = np.ravel(a)
    b = np.ravel(b)
    a, b = a[np.isfinite(a)], b[np.isfinite(b)]
    if a.size < 2 or b.size < 2:
        return float("nan"), float("nan")
    pooled = np.concatenate([a, b])
    sd = float(np.std(pooled, ddof=1))
    bw = scott_bandwidth(sd, pooled.size) if sd > 0 else 1e-12
    grid = np.linspace(pooled.min() - 4 * bw, pooled.max() + 4 * bw, n_grid)
    if not grid[1] > grid[0]:  # all values equal up to rounding: one point mass
        return 1.0, float(bw)
    ov = np.trapezoid(np.minimum(binned_kde(a, grid, bw), binned_kde(b, grid, bw)), grid)
    return float(min(ov, 1.0)), float(bw)


def amplitude_ratio(x: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Ratio of RMS amplitudes (about the mean) of ``x`` to ``ref`` per component (time-first)."""
    x = np.asarray(x, dtype=float)
    ref = np.asarray(ref, dtype=float)
    return np.nanstd(x, axis=0) / np.nanstd(ref, axis=0)
