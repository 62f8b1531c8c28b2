"""Comparison of simulated and data distributions for the diagnostics of identified SDEs.

Wasserstein-1 distance and overlap of Gaussian kernel density estimates, both computed on one
linear-binned grid (all samples, O(n + G log G)); used by :mod:`eegctl.identify.diagnostics`
to judge the Kramers-Moyal models of Cheng, Gao, Duan (2025), arXiv 2505.09327.
"""

from __future__ import annotations

import numpy as np
from scipy import fft as sp_fft
from scipy import stats

__all__ = ["KDE_GRID"]  # the helpers are internal to eegctl.identify.diagnostics

KDE_GRID = 512  # grid points of the binned KDE


def _std01(x: np.ndarray) -> tuple[float, float]:
    """``(np.std(x), np.std(x, ddof=1))`` from one sum of squares (the same operations)."""
    d = x - np.mean(x)
    ss = np.sum(d * d)
    return float(np.sqrt(ss / x.size)), float(np.sqrt(ss / (x.size - 1)))


def _bin(s: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """Linear binning of the samples ``s`` onto the uniform ``grid`` (weights sum to n)."""
    step = grid[1] - grid[0]
    pos = s - grid[0]
    pos /= step
    i = pos.astype(np.intp)  # = floor(pos) once clipped at 0
    np.clip(i, 0, grid.size - 2, out=i)
    frac = np.subtract(pos, i, out=pos)
    np.clip(frac, 0.0, 1.0, out=frac)
    out = np.bincount(i, 1.0 - frac, grid.size)
    out[1:] += np.bincount(i, frac, grid.size)[:-1]  # the upper neighbours, i + 1
    return out


def _binned_kde(
    s: np.ndarray, grid: np.ndarray, counts: np.ndarray | None = None, sd: float | None = None
) -> np.ndarray:
    """Gaussian KDE of ``s`` on the uniform ``grid``, Scott's bandwidth (as
    :class:`scipy.stats.gaussian_kde`): linear binning of all samples onto the grid, then
    convolution with the sampled Gaussian kernel (FFT). Cost O(n + G log G) instead of
    O(n G); the binning error is O((grid step / bandwidth)^2)."""
    step = grid[1] - grid[0]
    counts = _bin(s, grid) if counts is None else counts
    bw = (float(np.std(s, ddof=1)) if sd is None else sd) * s.size ** (-1.0 / 5.0)
    half = int(min(grid.size - 1, np.ceil(5.0 * bw / step)))
    k = np.exp(-0.5 * (np.arange(-half, half + 1) * step / bw) ** 2)
    dens = _convolve_same(counts, k / (k.sum() * step))
    return np.clip(dens, 0.0, None) / s.size


def _convolve_same(a: np.ndarray, k: np.ndarray) -> np.ndarray:
    """``scipy.signal.fftconvolve(a, k, mode="same")`` of 1-D real arrays (the same FFT
    lengths and operations, without its general-purpose overhead)."""
    n = a.size + k.size - 1
    nf = sp_fft.next_fast_len(n, True)
    full = sp_fft.irfft(sp_fft.rfft(a, nf) * sp_fft.rfft(k, nf), nf)[:n]
    start = (n - a.size) // 2
    return full[start : start + a.size]


def _kde_grid(a: np.ndarray, b: np.ndarray, sds=None) -> np.ndarray | None:
    """Common grid: >= KDE_GRID points, step <= half the smaller bandwidth, <= 2^16 points;
    None when one sample is (numerically) a point mass. ``sds``: the samples' standard
    deviations (ddof=1) if known."""
    lo, hi = min(a.min(), b.min()), max(a.max(), b.max())
    span = hi - lo
    if a.size < 2 or b.size < 2:
        return None
    if sds is None:
        sds = (float(np.std(a, ddof=1)), float(np.std(b, ddof=1)))
    for s, sd in zip((a, b), sds, strict=True):
        if sd * np.sqrt((s.size - 1) / s.size) < 1e-12 * max(1.0, span):  # population std
            return None
    bw = min(sd * s.size ** (-0.2) for s, sd in zip((a, b), sds, strict=True))
    n_grid = int(min(2**16, max(KDE_GRID, np.ceil(1.2 * span / (0.5 * bw)) + 1)))
    return np.linspace(lo - 0.1 * span, hi + 0.1 * span, n_grid)


def _kde_overlap(a: np.ndarray, b: np.ndarray) -> float:
    """``integral min(p_a, p_b)`` of the two binned Gaussian KDEs (all samples), in [0, 1]."""
    return _compare(a, b)[1]


def _compare(a: np.ndarray, b: np.ndarray, b_sd: float | None = None) -> tuple[float, float]:
    """(Wasserstein-1, KDE overlap) of the samples ``a`` and ``b`` on one binned grid.

    W1 is ``integral |F_a - F_b|`` of the linear-binned empirical CDFs (error at most about
    one grid step, i.e. a quarter of the smaller KDE bandwidth); a point mass gives the exact
    :func:`scipy.stats.wasserstein_distance` and overlap 0. ``b_sd``: ``np.std(b, ddof=1)``
    if known.
    """
    sds = None
    if min(a.size, b.size) > 1:
        sds = (_std01(a)[1], _std01(b)[1] if b_sd is None else b_sd)
    grid = _kde_grid(a, b, sds)
    if grid is None:
        return float(stats.wasserstein_distance(a, b)), 0.0
    step = grid[1] - grid[0]
    ca, cb = _bin(a, grid), _bin(b, grid)
    w1 = float(np.sum(np.abs(np.cumsum(ca) / a.size - np.cumsum(cb) / b.size)) * step)
    pa, pb = _binned_kde(a, grid, ca, sds[0]), _binned_kde(b, grid, cb, sds[1])
    return w1, float(np.clip(np.trapezoid(np.minimum(pa, pb), grid), 0.0, 1.0))
