"""Paths of identified 1-D SDEs observed as block averages, one step per observed sample.

The data the 1-D models are fitted to are averages of ``block_size`` native samples
(METHOD.md section 1). A check that compares the model with the data must observe the model
the same way: block averaging low-passes the spectrum and correlates successive increments
(lag-1 correlation about 0.25 for a diffusion), which the Markov test must not mistake for
memory. Simulating the native rate step by step costs ``block_size`` steps per sample; this
module instead draws, per block, the end state and the time average over the block jointly,
from the local linearization of the SDE at the block's start (Ozaki 1992; the scheme of
:func:`eegctl.identify.simulation.local_linear`, extended by the integral of the path):

with ``J = f'(y)``, ``z = J h`` (``h = dt``, the block duration),

- end state: ``y' = y + f h phi1(z) + e1``, ``Var e1 = g^2 h phi1(2z)``,
- block average: ``a = y + f h phi2(z) + e2``, ``Var e2 = g^2 h psi(z)``,
  ``Cov(e1, e2) = g^2 h chi(z)``,

where ``phi1(z) = (e^z - 1)/z``, ``phi2(z) = (e^z - 1 - z)/z^2``,
``psi(z) = (phi1(2z) - 2 phi1(z) + 1)/z^2`` and ``chi(z) = (phi1(2z) - phi1(z))/z``
(limits 1, 1/2, 1/3, 1/2 at z = 0: Brownian motion's). Exact for Ornstein-Uhlenbeck at any
step; stable for every ``J < 0`` (no spurious Nyquist peak, unlike explicit Euler with
``|1 + f' dt| > 1``). The continuous time average stands in for the mean of ``block_size``
discrete samples (their difference vanishes as ``block_size`` grows; at ``block_size = 4``
the lag-1 increment correlation of a diffusion is 0.23 instead of 0.25).
"""

from __future__ import annotations

import numpy as np

__all__ = ["simulate_blocks"]

_Z_MIN = 1e-3  # |z| below this is set to -1e-3: the coefficients then err by < 1e-3 relative
_CHECK_EVERY = 32  # samples between divergence checks (a stopped path is NaN from where it left)


def _first_bad(out: np.ndarray, bound: np.ndarray) -> np.ndarray:
    """Index of the first sample of each path (column) that is non-finite or beyond its bound
    (the chunk's end when its last state, not yet written, is the first bad one)."""
    with np.errstate(invalid="ignore"):
        bad = ~(np.isfinite(out) & (np.abs(out) <= bound))
    return np.where(bad.any(axis=0), bad.argmax(axis=0), out.shape[0])


def _stacked(fc: np.ndarray, gc: np.ndarray) -> list[np.ndarray]:
    """Per-degree coefficient rows ``[f', f, g^2]`` (each (3, n_paths)), lowest degree first, so
    that one Horner pass evaluates all three (f' padded with a top 0: ``0 * x + c = c``)."""
    n_paths, n = fc.shape
    coef = np.zeros((n, 3, n_paths))
    coef[: n - 1, 0] = (fc[:, 1:] * np.arange(1, n)).T
    coef[:, 1] = fc.T
    coef[:, 2] = gc.T
    return list(coef)


def _horner(coef: list[np.ndarray], x: np.ndarray, out: np.ndarray) -> np.ndarray:
    """``[f', f, g^2]`` at x into ``out`` (3, n_paths)."""
    np.multiply(coef[-1], x, out=out)
    out += coef[-2]
    for c in coef[-3::-1]:
        out *= x
        out += c
    return out


def simulate_blocks(fc, gc, x0, dt: float, xi: np.ndarray, *, averaged: bool = True,
                    bound: float | np.ndarray = np.inf) -> np.ndarray:
    """Simulate 1-D polynomial SDEs, one observed sample per step.

    Parameters
    ----------
    fc, gc : array_like, shape (n_paths, n_coef)
        Per-path coefficients of f and g^2 in the basis ``1, x, x^2, ...`` (g^2 clipped at 0).
    x0 : array_like, shape (n_paths,)
        Initial states.
    dt : float
        Observed sampling interval (the block duration), s.
    xi : ndarray, shape (n_samples, 2, n_paths)
        Standard normal draws (two per observed sample: end state and block average).
    averaged : bool
        True: each sample is the time average of the path over its block (the data were block
        averaged); False: the state at the block's start (point sampling).
    bound : float or array of shape (n_paths,)
        Paths leaving ``|x| <= bound`` (or non-finite) are stopped: NaN afterwards.

    Returns
    -------
    ndarray, shape (n_paths, n_samples)
    """
    fc, gc = (np.atleast_2d(np.asarray(c, dtype=float)) for c in (fc, gc))
    width = max(2, fc.shape[1], gc.shape[1])  # zero top coefficients leave Horner's values unchanged
    fc, gc = (np.pad(c, ((0, 0), (0, width - c.shape[1]))) for c in (fc, gc))
    n_paths = fc.shape[0]
    y = np.asarray(x0, dtype=float).copy()
    bound = np.broadcast_to(np.asarray(bound, dtype=float), (n_paths,))
    n_samples = xi.shape[0]
    out = np.full((n_samples, n_paths), np.nan)
    alive = np.isfinite(y) & (np.abs(y) <= bound)
    died_at = np.zeros(n_paths, dtype=int)
    y[~alive] = 0.0
    h = float(dt)
    i0 = 0
    with np.errstate(over="ignore", invalid="ignore"):
        coef = _stacked(fc, gc)
        work = np.empty((3, n_paths))
        for i in range(n_samples):
            df, f, g2 = _horner(coef, y, work)
            z = df * h
            z[np.abs(z) < _Z_MIN] = -_Z_MIN  # sign immaterial at this size
            e1 = np.expm1(z)
            p1 = e1 / z
            p1_2 = e1 * (e1 + 2.0)  # expm1(2 z)
            p1_2 /= 2.0 * z
            np.maximum(g2, 0.0, out=g2)
            g2 *= h
            s1 = np.sqrt(g2 * p1_2)
            fh = f * h
            if averaged:
                # beta = Cov / Var(e1) = chi / phi1(2z); residual variance g^2 h (psi - chi beta)
                chi = (p1_2 - p1) / z
                psi = (p1_2 - 2.0 * p1 + 1.0) / (z * z)
                beta = chi / p1_2
                resid = np.sqrt(np.maximum(g2 * (psi - chi * beta), 0.0))
                e_1 = s1 * xi[i, 0]
                out[i] = y + fh * ((e1 - z) / (z * z)) + beta * e_1 + resid * xi[i, 1]
                y = y + fh * p1 + e_1
            else:
                out[i] = y
                y = y + fh * p1 + s1 * xi[i, 0]
            if i % _CHECK_EVERY == _CHECK_EVERY - 1 or i == n_samples - 1:
                ok = np.isfinite(y) & (np.abs(y) <= bound)
                chunk = out[i0:i + 1]
                new_dead = alive & ~(ok & np.all(np.isfinite(chunk) & (np.abs(chunk) <= bound), axis=0))
                if new_dead.any():
                    died_at[new_dead] = i0 + _first_bad(chunk[:, new_dead], bound[new_dead])
                    alive &= ~new_dead
                y[~alive] = 0.0
                i0 = i + 1
    for p in np.flatnonzero(~alive):
        out[died_at[p]:, p] = np.nan
    return out.T
