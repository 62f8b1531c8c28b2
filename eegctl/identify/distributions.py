"""Comparison of simulated and data series for the diagnostics of identified SDEs.

Wasserstein-1 distance and overlap of Gaussian kernel density estimates, both computed on one
linear-binned grid (all samples, O(n + G log G)); used by :mod:`eegctl.identify.diagnostics`
to judge the Kramers-Moyal models of Cheng, Gao, Duan (2025), arXiv 2505.09327.
Lag-1 autocorrelations of data and simulated paths are here too.
:func:`binned_kde` is eegctl's one kernel density estimate (also behind
:func:`eegctl.evaluate.kde_overlap`).
"""

from __future__ import annotations

import warnings

import numpy as np
from scipy import fft as sp_fft
from scipy import stats

__all__ = [
    "KDE_GRID",
    "acf1",
    "acf1_paths",
    "binned_kde",
    "compare_distributions",
    "scott_bandwidth",
    "std01",
]

KDE_GRID = 512  # grid points of the binned KDE


def std01(x: np.ndarray) -> tuple[float, float]:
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


def scott_bandwidth(sd: float, n: int) -> float:
    """Scott's rule ``sd n^(-1/5)`` (as :class:`scipy.stats.gaussian_kde`), units of ``sd``."""
    return sd * n ** (-1.0 / 5.0)


def binned_kde(
    s: np.ndarray, grid: np.ndarray, bandwidth: float, counts: np.ndarray | None = None
) -> np.ndarray:
    """Gaussian KDE of the samples ``s`` on the uniform ``grid``, shape (n_grid,).

    Linear binning of all samples onto the grid, then convolution with the sampled Gaussian
    kernel of standard deviation ``bandwidth`` (FFT). Cost O(n + G log G) instead of
    O(n G); the binning error is O((grid step / bandwidth)^2). ``counts``: the binned
    samples, if already computed. Mass beyond the grid ends is lost.
    """
    step = grid[1] - grid[0]
    counts = _bin(s, grid) if counts is None else counts
    half = int(min(grid.size - 1, np.ceil(5.0 * bandwidth / step)))
    k = np.exp(-0.5 * (np.arange(-half, half + 1) * step / bandwidth) ** 2)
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


def _kde_grid(a: np.ndarray, b: np.ndarray, sds: tuple[float, float]) -> np.ndarray | None:
    """Common grid: >= KDE_GRID points, step <= half the smaller bandwidth, <= 2^16 points;
    None when one sample is (numerically) a point mass. ``sds``: the samples' standard
    deviations (ddof=1); both samples have at least 2 values."""
    lo, hi = min(a.min(), b.min()), max(a.max(), b.max())
    span = hi - lo
    for s, sd in zip((a, b), sds, strict=True):
        if sd * np.sqrt((s.size - 1) / s.size) < 1e-12 * max(1.0, span):  # population std
            return None
    bw = min(scott_bandwidth(sd, s.size) for s, sd in zip((a, b), sds, strict=True))
    n_grid = int(min(2**16, max(KDE_GRID, np.ceil(1.2 * span / (0.5 * bw)) + 1)))
    return np.linspace(lo - 0.1 * span, hi + 0.1 * span, n_grid)


def compare_distributions(
    a: np.ndarray, b: np.ndarray, b_sd: float | None = None
) -> tuple[float, float]:
    """(Wasserstein-1, KDE overlap) of the samples ``a`` and ``b`` on one binned grid.

    The overlap is ``integral min(p_a, p_b)`` of the two Gaussian KDEs (:func:`binned_kde`,
    each with its own Scott bandwidth, all samples), in [0, 1].

    W1 is ``integral |F_a - F_b|`` of the linear-binned empirical CDFs (error at most about
    one grid step, i.e. a quarter of the smaller KDE bandwidth); a point mass gives the exact
    :func:`scipy.stats.wasserstein_distance` and overlap 0. ``b_sd``: ``np.std(b, ddof=1)``
    if known.
    """
    if min(a.size, b.size) < 2:
        return float(stats.wasserstein_distance(a, b)), 0.0
    sds = (std01(a)[1], std01(b)[1] if b_sd is None else b_sd)
    grid = _kde_grid(a, b, sds)
    if grid is None:
        return float(stats.wasserstein_distance(a, b)), 0.0
    step = grid[1] - grid[0]
    ca, cb = _bin(a, grid), _bin(b, grid)
    w1 = float(np.sum(np.abs(np.cumsum(ca) / a.size - np.cumsum(cb) / b.size)) * step)
    pa = binned_kde(a, grid, scott_bandwidth(sds[0], a.size), ca)
    pb = binned_kde(b, grid, scott_bandwidth(sds[1], b.size), cb)
    return w1, float(np.clip(np.trapezoid(np.minimum(pa, pb), grid), 0.0, 1.0))


def acf1(x: np.ndarray, sd: float | None = None) -> float | None:
    """Lag-1 autocorrelation of the finite values of ``x``; ``sd``: ``np.std(x)`` of an
    all-finite ``x``, if known."""
    if sd is None:
        x = x[np.isfinite(x)]
        sd = np.std(x) if x.size else 0.0
    if x.size < 3 or sd == 0:
        return None
    xc = x - x.mean()
    return float(np.dot(xc[:-1], xc[1:]) / np.dot(xc, xc))

def acf1_paths(sim: np.ndarray) -> np.ndarray:
    """:func:`acf1` of every column of ``sim`` (horizon + 1, n_paths), vectorized; paths
    with NaN (diverged) use their finite values; undefined values are dropped."""
    out = []
    whole = np.isfinite(sim).all(axis=0)
    if whole.any():
        vc = sim[:, whole] - sim[:, whole].mean(axis=0)
        den = np.einsum("ij,ij->j", vc, vc)
        num = np.einsum("ij,ij->j", vc[:-1], vc[1:])
        ok = den > 0
        out.extend((num[ok] / den[ok]).tolist())
    for p in np.flatnonzero(~whole):
        a = acf1(sim[:, p])
        if a is not None:
            out.append(a)
    return np.asarray(out, dtype=float)


def _normality(z: np.ndarray) -> tuple[float, float, float]:
    """(skew, excess kurtosis, D'Agostino-Pearson p-value) of ``z`` (n >= 20).

    Skewness and kurtosis from one set of biased central moments (the definitions of
    :func:`scipy.stats.skew` and :func:`scipy.stats.kurtosis`, without their three passes of
    input checks); the p-value is :func:`scipy.stats.normaltest`'s. NaN for a numerically
    constant ``z``.
    """
    mean = float(np.mean(z))
    d = z - mean
    d2 = d * d
    m2 = float(np.mean(d2))
    m3 = float(np.mean(np.multiply(d2, d, out=d)))
    m4 = float(np.mean(np.multiply(d2, d2, out=d2)))
    if m2 <= (np.finfo(float).eps * mean) ** 2:
        return float("nan"), float("nan"), float("nan")
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        # nearly constant z (below scipy's own precision bound): NaN p-value, no warning
        warnings.filterwarnings("ignore", "Precision loss occurred", RuntimeWarning)
        pval = float(stats.normaltest(z).pvalue)
    return m3 / m2**1.5, m4 / m2**2.0 - 3.0, pval
