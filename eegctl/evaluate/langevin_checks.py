"""Validity checks of a Langevin description, as the Langevin-approach literature does them
(Friedrich et al. 2011, Phys. Rep. 506:87; Rinn et al. 2016, J. Open Res. Softw. 4:e34), and
the binned conditional moments of its standard figure (issue 13, items 1 and 3).

- :func:`markov_check`: the Markov property at the sampling lag. Equivalent to the first
  moment of the Chapman-Kolmogorov test: for a Markov process of order p,
  ``E[x[t+1] | x[t], ..., x[t-p]]`` does not depend on ``x[t-p]``. Statistic: the
  least-squares coefficient ``b`` of ``x[t-p]`` beside ``1, x[t], x[t]^2, x[t]^3`` (and
  ``x[t-1] .. x[t-p+1]``). Block averaging makes a true diffusion non-Markov at lag 1
  (increments correlated by about 0.25), so ``b`` of the data is calibrated against ``b``
  of the model's own paths, simulated at the native rate and block averaged as the data were.
- :func:`pawula_check`: ``M4(x) = 3 M2(x)^2`` for the conditional central moments of the
  increments (Gaussian increments; Pawula's theorem makes the Kramers-Moyal expansion stop
  at the diffusion term), pooled over equal-count bins (each bin's small-sample bias
  ``3 (n - 1) / (n + 1)`` of the Gaussian removed), with +- 2.576 moving-block bootstrap
  standard deviations (99 %) as tolerance. Jumps and heavy-tailed increments push the ratio above 1. The
  increments are taken about a cubic least-squares fit of their conditional mean (else the
  drift's variation across a bin would pass for light tails).
- :func:`conditional_moments`: binned ``E[dX | x] / dt`` and ``Var[dX | x] / dt`` with
  standard errors, and the fitted polynomials with a bootstrap band.
"""

from __future__ import annotations

import numpy as np

from eegctl.identify.basis import polyval

from .check_types import ConditionalMoments, MarkovCheck, PawulaCheck

__all__ = ["markov_check", "markov_statistic", "pawula_check", "conditional_moments", "block_weights",
           "MARKOV_Z", "N_BOOT"]

MARKOV_Z = 3.0
N_BOOT = 50  # moving-block resamples (the issue asks >= 20 for intervals)
PAWULA_Z = 2.576  # tolerance: ratio +- this x its block-bootstrap standard deviation (99 %)
PAWULA_BINS = 10  # equal-count bins of x (order 1); 5 x 5 of (x, v) for order 2


def markov_statistic(series: np.ndarray, order: int = 1) -> np.ndarray:
    """``b`` of each row of ``series`` (shape (n_series, n) or (n,)): the coefficient of
    ``x[t-order]`` in the regression of ``x[t+1]`` on ``1, x[t], x[t]^2, x[t]^3, x[t-1] ..
    x[t-order]`` (x standardized by the first row's mean and std; ``b`` is invariant to it)."""
    s = np.atleast_2d(np.asarray(series, dtype=float))
    mu, sd = float(np.mean(s[0])), float(np.std(s[0])) or 1.0
    s = (s - mu) / sd
    n = s.shape[1]
    t = np.arange(order, n - 1)
    xt = s[:, t]
    cols = [np.ones_like(xt), xt, xt**2, xt**3] + [s[:, t - k] for k in range(1, order + 1)]
    design = np.stack(cols, axis=-1)  # (n_series, rows, k)
    y = s[:, t + 1]
    gram = np.matmul(design.transpose(0, 2, 1), design)
    rhs = np.matmul(design.transpose(0, 2, 1), y[..., None])
    try:
        coef = np.linalg.solve(gram, rhs)[..., 0]
    except np.linalg.LinAlgError:  # a path that settled on a point: least-norm solution
        coef = (np.linalg.pinv(gram) @ rhs)[..., 0]
    return coef[:, -1]


def markov_check(x: np.ndarray, paths: np.ndarray, *, order: int = 1) -> MarkovCheck:
    """Markov test of ``x`` (n,) calibrated by the model's ``paths`` (n_paths, n), observed
    as the data were."""
    ok = paths[np.all(np.isfinite(paths), axis=1)]
    ok = ok[np.std(ok, axis=1) > 1e-9 * (np.std(x) or 1.0)]  # a path settled on a point tells nothing
    b = markov_statistic(np.vstack([x[None, :], ok]), order)
    bd, bm = float(b[0]), b[1:]
    what = f"x[t+1] on x[t] (cubic){' and x[t-1]' if order > 1 else ''}"
    if bm.size < 3:
        return MarkovCheck(order=order, statistic=bd, model_mean=float("nan"), model_sd=float("nan"),
                           z=float("nan"), threshold=MARKOV_Z, verdict="not testable",
                           message=f"Markov test: only {bm.size} finite, fluctuating model paths; not testable.")
    mean, sd = float(np.mean(bm)), float(np.std(bm, ddof=1))
    z = (bd - mean) / sd if sd > 0 else float("inf") * np.sign(bd - mean)
    passed = bool(abs(z) <= MARKOV_Z)
    verdict = "consistent with the model" if passed else "not Markov at this order"
    state = "x" if order == 1 else "(x, v)"
    msg = (f"Markov test (order {order}, regression of {what}; coefficient of x[t-{order}]): data {bd:.3f}, "
           f"model paths {mean:.3f} +- {sd:.3f} (block averaged as the data), z = {z:.1f}: "
           + ("the data's memory is what the model's observation produces." if passed else
              f"the data depend on x[t-{order}] beyond what a Markov process in {state} observed this way "
              "shows: the model misses memory of the recording."))
    return MarkovCheck(order=order, statistic=bd, model_mean=mean, model_sd=sd, z=float(z), threshold=MARKOV_Z,
                       verdict=verdict, message=msg)


def block_weights(n: int, rng: np.random.Generator, n_boot: int, block: int | None = None) -> np.ndarray:
    """Moving-block bootstrap as weights: (n_boot, n) counts of how often each of ``n``
    consecutive items is drawn (blocks of ``block`` items, default ``max(10, n // 50)``)."""
    block = max(2, min(n, block or max(10, n // 50)))
    n_blocks = int(np.ceil(n / block))
    starts = rng.integers(0, n - block + 1, size=(n_boot, n_blocks))
    idx = (starts[:, :, None] + np.arange(block)).reshape(n_boot, -1)[:, :n]
    flat = (idx + n * np.arange(n_boot)[:, None]).ravel()
    return np.bincount(flat, minlength=n_boot * n).reshape(n_boot, n).astype(float)


def _equal_count_bins(v: np.ndarray, n_bins: int) -> np.ndarray:
    edges = np.quantile(v, np.linspace(0, 1, n_bins + 1)[1:-1])
    return np.searchsorted(edges, v, side="right")


def _pawula_ratio(d: np.ndarray, bins: np.ndarray, n_bins: int, w: np.ndarray) -> np.ndarray:
    """Pooled ``sum n M4 / sum n 3 M2^2`` per weight row (central moments within bins)."""
    powers = d[:, None] ** np.arange(5)  # (n, 5): 1, d, d^2, d^3, d^4
    per_bin = np.zeros((bins.size, n_bins * 5))
    cols = bins[:, None] * 5 + np.arange(5)
    np.put_along_axis(per_bin, cols, powers, axis=1)
    sums = (w @ per_bin).reshape(w.shape[0], n_bins, 5)  # (B, bins, power)
    wn = sums[..., 0]
    with np.errstate(invalid="ignore", divide="ignore"):
        e1, e2, e3, e4 = (sums[..., k] / wn for k in range(1, 5))
        m2 = e2 - e1**2
        m4 = e4 - 4 * e1 * e3 + 6 * e1**2 * e2 - 3 * e1**4
        ok = wn >= 5
        num = np.where(ok, wn * m4, 0.0).sum(axis=1)
        # E[m4 / m2^2] = 3 (n - 1) / (n + 1) for n Gaussian samples: remove that bias per bin
        den = np.where(ok, 3 * wn * m2**2 * (wn - 1) / (wn + 1), 0.0).sum(axis=1)
        return num / den


def _cubic_fit(state: list[np.ndarray], y: np.ndarray) -> np.ndarray:
    """Least-squares fit of ``y`` by all monomials of the (standardized) state up to cubic."""
    from itertools import combinations_with_replacement

    z = [(s - s.mean()) / (s.std() or 1.0) for s in state]
    cols = [np.ones_like(y)]
    for deg in (1, 2, 3):
        cols += [np.prod([z[i] for i in combo], axis=0) for combo in combinations_with_replacement(range(len(z)), deg)]
    design = np.column_stack(cols)
    coef, *_ = np.linalg.lstsq(design, y, rcond=None)
    return design @ coef


def pawula_check(x: np.ndarray, rng: np.random.Generator, *, order: int = 1, n_boot: int = N_BOOT,
                 weights: np.ndarray | None = None) -> PawulaCheck:
    """Pawula / Gaussian-increment check of ``x`` (n,). Order 1: increments of x given x;
    order 2 (second-order Langevin, noise in the velocity): increments of the finite-difference
    velocity given (x, v) on a 5 x 5 equal-count grid. ``weights``: moving-block bootstrap
    weights of the ``n - 1`` increments (:func:`block_weights`; drawn from ``rng`` if None)."""
    x = np.asarray(x, dtype=float)
    if order == 1:
        d, bins, n_bins = np.diff(x), _equal_count_bins(x[:-1], PAWULA_BINS), PAWULA_BINS
        state = [x[:-1]]
    else:
        v = np.diff(x)
        d = np.diff(v)
        nb = 5
        bins = _equal_count_bins(x[1:-1], nb) * nb + _equal_count_bins(v[:-1], nb)
        n_bins = nb * nb
        state = [x[1:-1], v[:-1]]
    d = d - _cubic_fit(state, d)  # the drift's variation inside a bin is not noise
    ratio = float(_pawula_ratio(d, bins, n_bins, np.ones((1, d.size)))[0])
    if weights is None:
        weights = block_weights(x.size - 1, rng, n_boot)
    w = weights[:, -d.size:] if order == 1 else weights[:, 1:]
    boot = _pawula_ratio(d, bins, n_bins, w)
    n_boot = w.shape[0]
    half = PAWULA_Z * float(np.nanstd(boot, ddof=1))
    lo, hi = ratio - half, ratio + half
    gaussian = lo <= 1.0 <= hi
    verdict = "Gaussian increments" if gaussian else "non-Gaussian increments"
    what = "dx given x" if order == 1 else "dv given (x, v)"
    tail = ("consistent with a diffusion (Pawula: the Kramers-Moyal expansion stops at the diffusion term)."
            if gaussian else
            "heavier-tailed than Gaussian: jumps or non-Gaussian noise, which a diffusion cannot produce."
            if lo > 1.0 else "lighter-tailed than Gaussian (e.g. a deterministic cycle or bounded increments).")
    msg = (f"Pawula check ({what}, {n_bins} bins): M4 / (3 M2^2) = {ratio:.2f} (99 % block-bootstrap tolerance "
           f"[{lo:.2f}, {hi:.2f}], 1 for Gaussian increments): {tail}")
    return PawulaCheck(ratio=ratio, ci_low=lo, ci_high=hi, n_boot=n_boot, n_bins=n_bins, verdict=verdict, message=msg)


def _wls(design: np.ndarray, y: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Weighted least squares ``y ~ design`` per weight row of ``w`` (B, n); ``y`` is (n,) or
    (B, n). Coefficients (B, k)."""
    k = design.shape[1]
    outer = (design[:, :, None] * design[:, None, :]).reshape(-1, k * k)
    gram = (w @ outer).reshape(-1, k, k)
    gram += 1e-12 * np.trace(gram, axis1=1, axis2=2)[:, None, None] * np.eye(k)
    rhs = (w * y) @ design
    return np.linalg.solve(gram, rhs[..., None])[..., 0]


def conditional_moments(x: np.ndarray, dt: float, drift_coef, diffusion_coef, rng: np.random.Generator, *,
                        n_bins: int = 15, min_count: int = 10, n_boot: int = N_BOOT,
                        n_grid: int = 60, weights: np.ndarray | None = None) -> ConditionalMoments:
    """Binned lag-1 Kramers-Moyal estimates of ``x`` (n,) on equal-width bins of its 1-99 %
    range (bins with fewer than ``min_count`` samples dropped), and the fitted f and g^2
    (coefficients in ``1, x, x^2, ...``) on a grid with a pointwise 95 % band. ``weights``:
    moving-block bootstrap weights of the ``n - 1`` increments (drawn from ``rng`` if None)."""
    x = np.asarray(x, dtype=float)
    d, x0 = np.diff(x), x[:-1]
    lo, hi = np.percentile(x, [1, 99])
    edges = np.linspace(lo, hi, n_bins + 1)
    b = np.clip(np.searchsorted(edges, x0, side="right") - 1, 0, n_bins - 1)
    inside = (x0 >= lo) & (x0 <= hi)
    cnt = np.bincount(b[inside], minlength=n_bins)
    s = [np.bincount(b[inside], weights=v[inside], minlength=n_bins) for v in (x0, d, d**2, d**3, d**4)]
    keep = cnt >= min_count
    c = cnt[keep].astype(float)
    xm, m1 = s[0][keep] / c, s[1][keep] / c
    e2, e3, e4 = (v[keep] / c for v in s[2:])
    m2 = np.maximum(e2 - m1**2, 0.0)  # a variance: round-off below 0 (constant bins) is 0
    m4 = e4 - 4 * m1 * e3 + 6 * m1**2 * e2 - 3 * m1**4
    drift, drift_se = m1 / dt, np.sqrt(m2 / c) / dt
    diff, diff_se = m2 / dt, np.sqrt(np.maximum(m4 - m2**2, 0.0) / c) / dt
    fc, gc = np.asarray(drift_coef, dtype=float), np.asarray(diffusion_coef, dtype=float)
    grid = np.linspace(lo, hi, n_grid)
    powers = np.arange(max(fc.size, gc.size))
    design = x0[:, None] ** powers
    gdesign = grid[:, None] ** powers

    def kept(coef: np.ndarray) -> np.ndarray:
        mask = np.pad(coef != 0, (0, powers.size - coef.size))
        return mask if mask.any() else np.ones(powers.size, bool)

    kf, kg = kept(fc), kept(gc)
    w = block_weights(d.size, rng, n_boot) if weights is None else weights
    n_boot = w.shape[0]
    cf = _wls(design[:, kf], d / dt, w)
    resid = d[None, :] - (cf @ design[:, kf].T) * dt
    cg = _wls(design[:, kg], resid**2 / dt, w)

    def band(coef_fit: np.ndarray, boot: np.ndarray, mask: np.ndarray) -> tuple[np.ndarray, ...]:
        fit = polyval(coef_fit, grid)
        curves = boot @ gdesign[:, mask].T
        q_lo, q_mid, q_hi = np.percentile(curves, [2.5, 50, 97.5], axis=0)
        return fit, fit + (q_lo - q_mid), fit + (q_hi - q_mid)

    ff, fl, fh = band(fc, cf, kf)
    gf, gl, gh = band(gc, cg, kg)

    def tup(a: np.ndarray) -> tuple[float, ...]:
        return tuple(float(v) for v in a)

    return ConditionalMoments(
        x=tup(xm), count=tuple(int(v) for v in cnt[keep]), drift=tup(drift), drift_se=tup(drift_se),
        diffusion=tup(diff), diffusion_se=tup(diff_se), grid=tup(grid), drift_fit=tup(ff), drift_lo=tup(fl),
        drift_hi=tup(fh), diffusion_fit=tup(gf), diffusion_lo=tup(gl), diffusion_hi=tup(gh), n_boot=n_boot,
    )
