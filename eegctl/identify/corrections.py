"""Finite-dt and block-average corrections used by the ``corrected`` Kramers-Moyal estimator.

All formulas are exact for the Ornstein-Uhlenbeck process ``dX = -theta X dt + g dW`` sampled
every ``dt`` seconds, either as plain samples (``block_size = 1``) or as means of
``block_size`` consecutive fine samples spaced ``dt / block_size`` (the EEG downsampling).
For a nonlinear drift they are applied with the *local* stiffness ``theta(x) = -f'(x)``
(local linearisation); see :mod:`eegctl.identify.kramers_moyal` for the limits.
"""

from __future__ import annotations

import numpy as np

from .lasso_cv import solve_lstsq

__all__ = [
    "ou_variance_factor",
    "log_rate",
    "ou_affine_correction",
    "affine_projector",
    "richardson3",
    "cragg_donald",
    "cragg_donald_gram",
    "map_factor_problem",
    "MIN_FIRST_STAGE_F",
    "MIN_MAP_T",
]

#: Weak-instrument threshold on the Cragg-Donald first-stage statistic (the Staiger-Stock
#: "F >= 10" rule of thumb): below it the two-stage least squares slope is not trusted.
MIN_FIRST_STAGE_F = 10.0
#: A lag-k one-step map factor must be at least this many standard errors above 0 for its
#: logarithm (the OU correction) to be used: then the relative error of the factor, hence the
#: absolute error of ``ln(m) / (k dt)`` times ``k dt``, is at most 1/4.
MIN_MAP_T = 4.0

_Z_MIN = 1e-4


def _block_factor_exact(z: np.ndarray, block_size: int) -> np.ndarray:
    """Residual variance ratio for block means, ``z = theta dt > 0`` (array)."""
    b = block_size
    rho = np.exp(-z[:, None] / b)  # fine-step correlation
    d = np.arange(1, b)
    # V / sigma^2 = (1/B^2) [B + 2 sum_{d=1}^{B-1} (B - d) rho^d]
    v = (b + 2.0 * np.sum((b - d) * rho**d, axis=1)) / b**2
    # C1 / sigma^2 = (1/B^2) sum_{d=-(B-1)}^{B-1} (B - |d|) rho^(B + d)
    dd = np.arange(-(b - 1), b)
    c1 = np.sum((b - np.abs(dd)) * rho ** (b + dd), axis=1) / b**2
    r = np.exp(-z)
    # Var(Y_{i+1} - e^{-z} Y_i) / (g^2 dt), with sigma^2 / (g^2 dt) = 1 / (2 z)
    return (v * (1.0 + r**2) - 2.0 * r * c1) / (2.0 * z)


def _interp_uniform(x: np.ndarray, xp: np.ndarray, fp: np.ndarray) -> np.ndarray:
    """``np.interp(x, xp, fp)`` for a (numerically) uniform grid ``xp`` with ``x`` inside it:
    the segment index is computed, not searched (equal to ``np.interp`` up to rounding)."""
    t = x - xp[0]
    t *= (xp.size - 1) / (xp[-1] - xp[0])
    i = t.astype(np.intp)
    np.clip(i, 0, xp.size - 2, out=i)
    slope = np.diff(fp) / np.diff(xp)
    # slope[i] (x - xp[i]) + fp[i], in two buffers
    out = np.take(xp, i, out=t)
    np.subtract(x, out, out=out)
    table = np.take(slope, i)
    out *= table
    out += np.take(fp, i, out=table)
    return out


def ou_variance_factor(z: np.ndarray | float, block_size: int = 1) -> np.ndarray:
    """Ratio ``E[e^2] / (g^2 dt)`` of the one-step residual variance of an OU process.

    The residual is ``e_i = Y_{i+1} - E-map(Y_i)`` with the exact one-step map slope
    ``e^{-theta dt}``.

    - ``block_size == 1`` (plain samples): ``(1 - e^{-2 z}) / (2 z)``, ``z = theta dt``
      (any sign of ``z``; 1 at ``z = 0``).
    - ``block_size = B > 1``: ``Y_i`` is the mean of ``B`` fine samples spaced ``dt / B``.
      With ``rho = e^{-z/B}``, ``sigma^2 = g^2 / (2 theta)``,
      ``Var Y = sigma^2 / B^2 [B + 2 sum_{d=1}^{B-1} (B-d) rho^d]`` and
      ``Cov(Y_{i+1}, Y_i) = sigma^2 / B^2 sum_{|d|<B} (B-|d|) rho^{B+d}``, the ratio is
      ``[Var Y (1 + e^{-2z}) - 2 e^{-z} Cov(Y_{i+1}, Y_i)] / (g^2 dt)``. Its ``z -> 0`` limit
      is ``2/3 + 1/(3 B^2)`` (block means of Brownian motion: diffusion "a third low").
      Non-stationary local dynamics (``z <= 0``) use that limit (``z`` clipped at 1e-4).

    Parameters
    ----------
    z : float or ndarray
        ``theta * dt`` (dimensionless).
    block_size : int
        Fine samples per block.

    Returns
    -------
    ndarray, same shape as ``z``.
    """
    z = np.asarray(z, dtype=float)
    shape = z.shape
    z = z.ravel()
    if block_size == 1:
        out = np.ones_like(z)
        nz = np.abs(z) > 1e-12
        out[nz] = -np.expm1(-2.0 * z[nz]) / (2.0 * z[nz])
        return out.reshape(shape)
    zc = np.clip(z, _Z_MIN, None)
    if zc.size > 256:  # interpolate on a log grid (the factor is smooth in log z)
        lo, hi = zc.min(), zc.max()
        grid = np.geomspace(lo, max(hi, lo * (1 + 1e-9)), 256)
        out = _interp_uniform(np.log(zc, out=zc), np.log(grid), _block_factor_exact(grid, block_size))
    else:
        out = _block_factor_exact(zc, block_size)
    return out.reshape(shape)


def log_rate(slope: float, lag_dt: float) -> float:
    """Exact OU drift rate from a one-step map slope: ``ln(1 + slope * lag_dt) / lag_dt``.

    ``slope`` is the naive rate ``(m - 1) / lag_dt`` of the map ``x -> m x``; the return value
    is ``-theta``. Falls back to ``slope`` when ``1 + slope * lag_dt <= 0``.
    """
    arg = 1.0 + slope * lag_dt
    if arg <= 0.0:
        return float(slope)
    return float(np.log(arg) / lag_dt)


def affine_projector(gram: np.ndarray) -> np.ndarray:
    """``A`` (2, p) with ``A c = (a, b)`` the least-squares affine approximation ``a + b x``
    over the data of the polynomial ``c`` (``gram = Phi^T Phi / n`` of the data, column 0
    the constant)."""
    return solve_lstsq(gram[:2, :2], gram[:2, :])


def ou_affine_correction(coef: np.ndarray, lag_dt: float, projector: np.ndarray,
                         x_mean: float) -> np.ndarray:
    """Exact OU correction of a lag rate's slope, in coordinates centred at the data mean.

    ``coef`` (p,) is a naive lag rate ``(E[X_{i+k} | X_i = x] - x) / lag_dt`` in the basis
    ``[1, x, ...]``; ``projector`` the :func:`affine_projector` of the data and ``x_mean``
    their mean. The slope ``b`` of the rate's best affine approximation over the data (least
    squares; for Gaussian data the mean slope, Stein's lemma) is the OU map slope
    ``m = 1 + b lag_dt``; the exact relation turns it into ``ln(m) / lag_dt``. The change,
    ``(ln(m) / lag_dt - b) (x - x_mean)``, is added about the data mean, so the rate at the
    mean (hence the OU mean, which the data mean estimates) is kept: the correction does not
    depend on where the origin of ``x`` lies. The nonlinear terms are left as estimated.
    Exact for any OU process up to the sampling error of ``x_mean``; for a centred linear
    drift it is :func:`log_rate` of the linear coefficient. Unchanged when ``m <= 0``.
    """
    coef = np.asarray(coef, dtype=float)
    slope = float(projector[1] @ coef)
    out = coef.copy()
    change = log_rate(slope, lag_dt) - slope
    out[0] -= change * x_mean
    out[1] += change
    return out


def richardson3(c1: np.ndarray, c2: np.ndarray, c3: np.ndarray) -> np.ndarray:
    """Extrapolate lag-1, 2, 3 estimates ``c(h) = c0 + a h + b h^2 + O(h^3)`` to ``h = 0``."""
    return 3.0 * c1 - 3.0 * c2 + c3


def cragg_donald(instruments: np.ndarray, regressors: np.ndarray) -> float:
    """Cragg-Donald weak-instrument statistic of a two-stage least squares design.

    Both arrays have shape (n_rows, p) and hold the basis ``[1, x, ...]`` (column 0 the
    constant, which is its own instrument and is partialled out by centring). The statistic is
    the smallest eigenvalue of ``S^{-1/2} (X^T P_Z X) S^{-1/2} / L`` with ``X``, ``Z`` the
    centred non-constant regressors and instruments, ``P_Z`` the projection on ``Z``, ``S``
    the first-stage residual covariance and ``L = p - 1`` instruments. With one regressor it
    is the first-stage F statistic. Returns 0 for a rank-deficient design, ``inf`` when the
    first stage is exact.
    """
    xz = np.asarray(regressors, dtype=float)
    zz = np.asarray(instruments, dtype=float)
    return cragg_donald_gram(zz.T @ zz, zz.T @ xz, xz.T @ xz, zz.shape[0])


def cragg_donald_gram(zz: np.ndarray, zx: np.ndarray, xx: np.ndarray, n: int) -> float:
    """:func:`cragg_donald` from the Gram statistics of the design (no pass over the rows).

    ``zz = Z^T Z``, ``zx = Z^T X``, ``xx = X^T X`` (each (p, p), sums over the ``n`` rows) of
    the instruments ``Z`` and regressors ``X``, column 0 of both a nonzero constant. Centring
    is done on the statistics (``C_ab = S_ab - S_0a S_0b / S_00``), the first-stage fit by the
    normal equations; equal to :func:`cragg_donald` on the rows up to rounding.
    """
    zz, zx, xx = (np.asarray(a, dtype=float) for a in (zz, zx, xx))
    L = zz.shape[0] - 1
    if L == 0 or n <= 2 * L + 1:
        return 0.0
    czz = zz[1:, 1:] - np.outer(zz[0, 1:], zz[0, 1:]) / zz[0, 0]
    czx = zx[1:, 1:] - np.outer(zz[0, 1:], zx[0, 1:]) / zz[0, 0]
    cxx = xx[1:, 1:] - np.outer(xx[0, 1:], xx[0, 1:]) / xx[0, 0]
    coef = solve_lstsq(czz, czx)
    fitted = czx.T @ coef  # (Z coef)^T (Z coef)
    fitted = 0.5 * (fitted + fitted.T)
    s = (cxx - fitted) / (n - L - 1)
    evals, evecs = np.linalg.eigh(s)
    if evals.min() <= 1e-14 * max(evals.max(), 1e-300):
        return float("inf") if evals.max() <= 0 else 0.0
    s_half_inv = evecs @ np.diag(evals**-0.5) @ evecs.T
    m = s_half_inv @ fitted @ s_half_inv / L
    return float(max(np.linalg.eigvalsh(m).min(), 0.0))


def map_factor_problem(m: float, se: float, k: int, t_min: float = MIN_MAP_T) -> str | None:
    """Why the OU log correction ``ln(m) / (k dt)`` of a lag-``k`` map factor is ill-posed.

    ``m = 1 + slope * k dt`` is the fitted lag-``k`` one-step map factor of the linear term
    (``e^{-k theta dt}`` for OU) and ``se`` its standard error. Returns None when ``m > 0``
    and ``m >= t_min * se``, else a plain-language reason. ``m > 1`` is allowed: it is a
    locally repelling linear term (the barrier of a double well, ``f = x - x^3``), for which
    ``ln(m) / (k dt)`` is as exact as for a contraction; only ``m <= 0`` has no logarithm.
    """
    if not np.isfinite(m):
        return f"lag-{k} map factor is not finite"
    if m <= 0.0:
        return (
            f"lag-{k} map factor {m:.3g} <= 0 (1 + theta k dt <= 0: the series oscillates "
            f"or decorrelates within {k} sample(s), which a 1-D SDE cannot represent)"
        )
    if not m >= t_min * se:
        return (
            f"lag-{k} map factor {m:.3g} is within {t_min:g} standard errors ({se:.2g}) of 0: "
            "its logarithm would be mostly noise"
        )
    return None
