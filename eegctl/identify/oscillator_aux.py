"""The auxiliary (finite-difference) regression of the oscillator class, and its term selection.

From the observed ``x`` at step ``dt`` the velocity and acceleration are reconstructed by
finite differences, ``v_i = (x_i - x_{i-1}) / dt`` (backward) and ``a_i = (x_{i+1} - 2 x_i +
x_{i-1}) / dt^2``, and ``a`` is regressed on monomials of ``(x_i, v_i)``: a second-order
Kramers-Moyal estimate in the spirit of Lehle & Peinke (2018, Phys. Rev. E 97:012113). The
backward velocity makes it a one-step *predictive* regression (x_{i+1} on functions of x_i,
x_{i-1}): its noise is independent of the regressors. With the centred velocity
``(x_{i+1} - x_{i-1}) / (2 dt)`` the noise of ``a_i`` is correlated with ``v_i`` by about as
much as the damping term contributes, so the damping is nearly unidentified (measured: the
damped oscillator's estimate had no information on c at 16 Hz). The squared residual gives
``G^2`` with the Brownian-limit factor ``3/2 dt``.

These estimates are biased at finite ``dt`` (the backward velocity lags by dt/2; the second
difference of a harmonic oscillator sees ``2 (1 - cos w dt) / dt^2`` instead of ``w^2``; block
averaging smooths both). They are not the model: they are the auxiliary statistics that
:mod:`eegctl.identify.oscillator` matches by indirect inference, at a lag of one or a few
samples (differences over ``h = lag * dt``). :func:`rhythm_peak` and :func:`band_whittle`
serve the rhythm anchoring of that module (a window's clear spectral peak and the linear
oscillator of its band).
"""

from __future__ import annotations

import math

import numpy as np

from .basis import threshold_terms
from .lasso_cv import LassoRequest, fold_stats, lasso_cv_batch, solve_lstsq

__all__ = ["reconstruct", "design", "aux_statistics", "select_terms", "aux_lag", "rates_hz", "rhythm_peak", "band_whittle",
           "rhythm_band", "rhythm_model", "RHYTHM_TOL", "G2_FACTOR",
           "RHYTHM_RATIO", "RHYTHM_PROMINENCE", "RHYTHM_BAND", "MAX_LAG"]

MAX_LAG = 4
"""Longest lag (samples) of the auxiliary differences (see :func:`aux_lag`)."""

G2_FACTOR = 1.5
"""``G^2 ~ G2_FACTOR * dt * E[residual^2]`` for a once-integrated white noise (Brownian limit)."""


def aux_lag(f0_hz: float, dt: float) -> int:
    """Lag (samples) of the auxiliary differences for a rhythm near ``f0_hz``: the nearest
    integer to an eighth of its period, between 1 and :data:`MAX_LAG` (1 without a rhythm)."""
    if not (f0_hz > 0 and math.isfinite(f0_hz)):
        return 1
    return int(min(max(round(1.0 / (8.0 * f0_hz * dt)), 1), MAX_LAG))


def rates_hz(coef_f: np.ndarray, kept: tuple[tuple[int, int], ...]) -> tuple[float, float]:
    """Natural frequency (Hz, 0 without a restoring force) and ``|damping|`` of kept-term coefficients."""
    k = -float(coef_f[kept.index((1, 0))]) if (1, 0) in kept else 0.0
    c = -float(coef_f[kept.index((0, 1))]) if (0, 1) in kept else 0.0
    return (math.sqrt(k) / (2 * math.pi) if k > 0 else 0.0), abs(c)


def reconstruct(x: np.ndarray, dt: float, lag: int = 1) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(x_i, v_i, a_i)`` at the interior samples (backward velocity, centred second
    difference, both over ``lag`` samples: ``h = lag * dt``); the last axis is time (paths, if
    any, first)."""
    x = np.asarray(x, dtype=float)
    L = int(lag)
    xm, x0, xp = x[..., : -2 * L], x[..., L:-L], x[..., 2 * L :]
    h = L * dt
    return x0, (x0 - xm) / h, (xp - 2.0 * x0 + xm) / (h * h)


def design(terms: tuple[tuple[int, int], ...], x: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Monomial design matrix, shape (x.size, len(terms)), of flattened ``x`` and ``v``."""
    x, v = np.ravel(np.asarray(x, dtype=float)), np.ravel(np.asarray(v, dtype=float))
    top = max((max(t) for t in terms), default=0)
    xp, vp = [np.ones_like(x), x], [np.ones_like(v), v]
    for _ in range(2, top + 1):  # powers by repeated products, as eval_monomials
        xp.append(xp[-1] * x)
        vp.append(vp[-1] * v)
    out = np.empty((x.size, len(terms)))
    for k, (px, pv) in enumerate(terms):
        np.multiply(xp[px], vp[pv], out=out[:, k])
    return out


def _ols(a: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    coef = solve_lstsq(a.T @ a, a.T @ y) if a.shape[1] else np.zeros(0)
    return coef, y - a @ coef


def aux_statistics(
    x: np.ndarray,
    dt: float,
    force_terms: tuple[tuple[int, int], ...],
    diff2_terms: tuple[tuple[int, int], ...],
    lag: int = 1,
) -> tuple[np.ndarray, np.ndarray]:
    """Finite-difference least-squares estimates ``(force coef, diff2 coef)`` at ``lag``
    samples (differences over ``h = lag * dt``; all overlapping rows are used).

    ``x`` of shape (n,) or (n_paths, n): the rows of all paths are pooled (non-finite rows,
    e.g. after a simulated path diverged, are dropped).
    """
    xi, vi, ai = (np.ravel(r) for r in reconstruct(np.atleast_2d(x), dt, lag))
    ok = np.isfinite(xi) & np.isfinite(vi) & np.isfinite(ai)
    xi, vi, ai = xi[ok], vi[ok], ai[ok]
    coef_f, resid = _ols(design(force_terms, xi, vi), ai)
    coef_g, _ = _ols(design(diff2_terms, xi, vi), G2_FACTOR * lag * dt * resid**2)
    return coef_f, coef_g


def select_terms(
    xs: list[np.ndarray],
    dt: float,
    candidates: tuple[tuple[int, int], ...],
    *,
    threshold: float,
    cv: int,
    n_alphas: int,
) -> list[tuple[np.ndarray, float]]:
    """Which candidate force terms to keep, for each series of ``xs``: boolean mask
    (n_candidates,) and the Lasso penalty chosen by contiguous-fold cross-validation.

    The exact Lasso of the 1-D class (:func:`eegctl.identify.lasso_cv.lasso_cv_batch`, all
    series in one batch) handles at most 6 features, so the cubic library is split by parity:
    the odd monomials (x, v, x^3, x^2 v, x v^2, v^3: the restoring and damping forces of a
    symmetric oscillator) are selected first, the even ones (1, x^2, x v, v^2: asymmetry) on
    the residual. For a near-symmetric distribution of (x, v) the two groups are nearly
    orthogonal. Columns are scaled by their RMS; terms whose RMS contribution is below
    ``threshold`` times the largest are dropped. ``x`` and ``v`` are always kept: without them
    the model has no rhythm to correct.
    """
    groups = [[k for k, t in enumerate(candidates) if sum(t) % 2 == r] for r in (1, 0)]
    groups = [g for g in groups if g]
    rows = [reconstruct(x, dt) for x in xs]
    designs = [design(candidates, xi, vi) for xi, vi, _ in rows]
    rms = [np.sqrt(np.mean(a * a, axis=0)) for a in designs]
    resid = [r[2].copy() for r in rows]
    coefs = [np.zeros(len(candidates)) for _ in xs]
    alphas = [0.0 for _ in xs]
    for gi, g in enumerate(groups):
        reqs: list[LassoRequest] = []
        for a, r, y in zip(designs, rms, resid, strict=True):
            sc = np.where(r[g] > 0, r[g], 1.0)
            reqs.append((fold_stats(a[:, g] / sc, y, cv), n_alphas, 1e-3, None))
        for i, (res, _) in enumerate(lasso_cv_batch(reqs)):
            sc = np.where(rms[i][g] > 0, rms[i][g], 1.0)
            coefs[i][g] = res.coef / sc
            resid[i] = resid[i] - designs[i][:, g] @ coefs[i][g]
            if gi == 0:
                alphas[i] = float(res.alpha)
    out: list[tuple[np.ndarray, float]] = []
    for c, r in zip(coefs, rms, strict=True):
        keep = threshold_terms(c, r, threshold) != 0.0
        for t in ((1, 0), (0, 1)):
            if t in candidates:
                keep[candidates.index(t)] = True
        out.append((keep, alphas[len(out)]))
    return out


RHYTHM_RATIO, RHYTHM_PROMINENCE = 5.0, 6.0
"""A series has a rhythm to anchor to when a local maximum of its Welch PSD above the two
lowest bins stands at least ``RHYTHM_RATIO`` times above its median PSD and ``RHYTHM_PROMINENCE``
times above the higher of its neighbouring dips (the spectrum check's clear-peak thresholds;
``identify`` cannot import ``evaluate``)."""

RHYTHM_BAND = (0.7, 1.3)
"""Band of the rhythm's linear fit, as factors of the peak frequency."""


def rhythm_peak(x: np.ndarray, dt: float, nperseg: int) -> float | None:
    """Frequency (Hz) of the largest clear peak (see :data:`RHYTHM_RATIO`) of the Welch PSD of
    ``x`` (n,) (Hann segments of ``min(nperseg, n // 4)``, half overlap), or None."""
    from scipy.signal import find_peaks, welch

    seg = int(max(16, min(nperseg, x.size // 4)))
    f, p = welch(np.asarray(x, dtype=float), fs=1.0 / dt, nperseg=seg, noverlap=seg // 2)
    med = float(np.median(p[1:]))
    logp = np.log(np.maximum(p[2:], np.finfo(float).tiny))
    idx, _ = find_peaks(logp, prominence=np.log(RHYTHM_PROMINENCE))
    idx = idx[p[idx + 2] >= RHYTHM_RATIO * med]
    return float(f[2 + idx[np.argmax(logp[idx])]]) if idx.size and med > 0 else None


def band_whittle(x: np.ndarray, dt: float, band: tuple[float, float], seg: int,
                 start: tuple[float, float]) -> tuple[float, float]:
    """Stiffness k and damping c of the linear oscillator spectrum ``A / ((k - w^2)^2 + c^2 w^2)``
    fitted to the mean Hann periodogram of the segments (length ``seg``) of every row of ``x``
    over ``band`` (Hz): the Whittle likelihood with A profiled out, Nelder-Mead on (log k,
    log c) from ``start``. Non-finite rows are dropped. NaN when no segment is left."""
    from scipy.optimize import minimize
    from scipy.signal import periodogram

    x = np.atleast_2d(np.asarray(x, dtype=float))
    x = x[np.all(np.isfinite(x), axis=1)]
    n_seg = x.shape[1] // seg
    if x.shape[0] == 0 or n_seg == 0:
        return float("nan"), float("nan")
    segs = x[:, : n_seg * seg].reshape(-1, seg)
    f, pxx = periodogram(segs, fs=1.0 / dt, window="hann", detrend="constant", axis=-1)
    sel = (f >= band[0]) & (f <= band[1])
    w2, per = (2 * np.pi * f[sel]) ** 2, pxx.mean(axis=0)[sel]

    def objective(p: np.ndarray) -> float:
        k, c = np.exp(p)
        d = (k - w2) ** 2 + c * c * w2
        return float(np.log(np.mean(per * d)) - np.mean(np.log(d)))

    res = minimize(objective, np.log(np.maximum(start, 1e-6)), method="Nelder-Mead",
                   options={"xatol": 1e-4, "fatol": 1e-10})
    k, c = np.exp(res.x)
    return float(k), float(c)


RHYTHM_TOL = 0.25
"""The linear part is anchored to the data's rhythm (:mod:`eegctl.identify.oscillator`'s
docstring) when the auxiliary estimate's linear resonance is absent or further than this
fraction of the rhythm's frequency from it."""


def rhythm_band(x: np.ndarray, dt: float, k: float, c: float, nperseg: int) -> tuple[float, float] | None:
    """The band (Hz) of the rhythm the linear part is anchored to, or None: only when ``x`` has
    a clear peak (:func:`rhythm_peak`, segments of ``nperseg``) that the linear resonance
    ``sqrt(k - c^2 / 2)`` of the auxiliary estimate misses by more than :data:`RHYTHM_TOL` of
    its frequency."""
    f_d = rhythm_peak(x, dt, nperseg)
    if f_d is None or f_d * RHYTHM_BAND[1] >= 0.5 / dt:
        return None
    w2 = k - c * c / 2
    if w2 > 0 and abs(math.sqrt(w2) / (2 * math.pi) - f_d) <= RHYTHM_TOL * f_d:
        return None
    return (RHYTHM_BAND[0] * f_d, RHYTHM_BAND[1] * f_d)


def rhythm_model(x: np.ndarray, dt: float, band: tuple[float, float], candidates: tuple[tuple[int, int], ...],
                 diff2_terms: tuple[tuple[int, int], ...], seg: int) -> tuple[np.ndarray, np.ndarray]:
    """Coefficients (force over ``candidates``, G^2 over ``diff2_terms``) of the linear
    oscillator of the rhythm's band: k, c from :func:`band_whittle` on the window's segments
    (length ``seg``), the constant that keeps the window's mean, and G^2 = 2 k c var(x) (the
    linear oscillator's stationary variance)."""
    w0 = math.pi * (band[0] + band[1])
    k, c = band_whittle(x, dt, band, seg, (w0 * w0, 0.2 * w0))
    coef_f = np.zeros(len(candidates))
    coef_f[candidates.index((1, 0))], coef_f[candidates.index((0, 1))] = -k, -c
    coef_f[candidates.index((0, 0))] = k * float(np.mean(x))
    coef_g = np.zeros(len(diff2_terms))
    coef_g[diff2_terms.index((0, 0))] = 2 * k * c * float(np.var(x))
    return coef_f, coef_g
