"""Exact likelihood estimator of the oscillator class when F is linear.

For ``dx = v dt, dv = (a - k x - c v) dt + G dW`` (k, c > 0) the observed x is a stationary
Gaussian process whose autocovariance is known in closed form: with ``p(s) = s^2 + c s + k``
and its roots ``lam`` (Re < 0),

    gamma(tau) = s2 * sum_lam exp(lam |tau|) / ((2 lam + c) (-2 c lam)),   s2 = E[G^2].

Sampled every ``dt`` it is gamma(j dt); as means of ``B`` point samples ``delta = dt / B``
apart (the block averaging of the preprocessing) it is the double sum of gamma over the two
blocks, which for lags ``j >= 1`` is again a sum of two exponentials in ``j dt`` (the block
means are an exact ARMA(2, 2), the direct samples an ARMA(2, 1)). Nothing about sampling or
aliasing is approximated.

The parameters (k, c) maximize the exact Gaussian likelihood of ``y = AR(L) x``, the samples
filtered by the AR polynomial whose roots are ``exp(lam dt)``: y is an MA(2) series (MA(1)
for direct samples), whose banded Toeplitz covariance is factorized in one pass (the
innovations algorithm, compiled by numba). Only the information of the first two samples is
left out. The level ``s2`` is profiled out. The estimator is deterministic (no Monte Carlo)
and efficient, and costs about a millisecond per series.

Measured on the damped hidden truth (1500 samples at 16 Hz, 20 paths, seed 13): the median
damping error is 9.1 % (direct) and 7.9 % (block means), against 10.4 % and 14.7 % for the
indirect inference, whose figures moved by up to 9 points with the seed of its simulations
alone. The continuous-time Cramer-Rao bound for this window (x and v observed) is a 14.6 %
standard deviation of c, that is a median absolute error of about 9.8 %: the exact likelihood
is at the bound. A debiased Whittle likelihood (Sykulski et al. 2019, Biometrika 106:251) was
tried first and rejected: with a spectrum falling as f^-4, the untapered periodogram's high
frequencies are leakage from the window's ends (one random number shared by most Fourier
frequencies), and it put four of the 20 damping estimates below 0.3 (truth 1.0).

Only the second-order structure enters, and for a linear F that structure depends on G^2 only
through its stationary mean (the covariance obeys ``dP/dt = A P + P A' + E[G^2] e2 e2'``
whatever the state dependence of G), so k, c and E[G^2] are consistent for any G^2 (a
quasi-likelihood when G^2 is not constant). The state dependence of G^2 is taken from the
auxiliary regression's G^2, rescaled to that mean.
"""

from __future__ import annotations

import cmath
import functools
import math

import numpy as np

__all__ = ["LINEAR_TERMS", "observed_acov", "linear_mle", "linear_model"]


def _roots(k: float, c: float) -> tuple[np.ndarray, np.ndarray]:
    """Roots of ``s^2 + c s + k`` and the residue weights of gamma (unit level)."""
    disc = complex(c * c / 4 - k)
    if abs(disc) < 1e-9 * k:  # critical damping: a double root; split it by a negligible amount
        disc = complex(1e-9 * k)
    r = np.sqrt(disc)
    lam = np.array([-c / 2 + r, -c / 2 - r])
    return lam, 1.0 / ((2 * lam + c) * (-2 * c * lam))


def observed_acov(k: float, c: float, dt: float, block: int, n: int) -> np.ndarray:
    """Autocovariance (lags 0..n-1, unit ``E[G^2]``) of x sampled every ``dt`` (``block = 1``)
    or as means of ``block`` point samples ``dt / block`` apart."""
    lam, w = _roots(k, c)
    b = int(block)
    j = np.arange(n)
    if b == 1:
        return np.real(np.exp(np.outer(j * dt, lam)) @ w)
    d = dt / b
    a = np.arange(b) * d
    kernel = np.exp(np.outer(a, lam)).sum(axis=0) * np.exp(-np.outer(a, lam)).sum(axis=0)
    # lag j >= 1: sum over a, a' of gamma(j dt + (a - a') delta) = sum_lam w exp(lam j dt) * kernel
    out = np.real(np.exp(np.outer(j * dt, lam)) @ (w * kernel)) / (b * b)
    lags = np.abs(np.subtract.outer(np.arange(b), np.arange(b))) * d
    out[0] = float(np.real(np.exp(np.multiply.outer(lags, lam)) @ w).mean())
    return out


def _profile(x: np.ndarray, k: float, c: float, dt: float, block: int) -> tuple[float, float]:
    """``(-2 log L + const, s2)`` of the centred series ``x`` for (k, c) with the level ``s2 =
    E[G^2]`` profiled out: the exact Gaussian likelihood of ``y = AR(L) x`` (t >= 2), an MA(2)
    series: the AR polynomial ``(1, -phi1, -phi2)`` (roots ``exp(lam dt)``), y's autocovariances
    (c0, c1, c2) from :func:`observed_acov`'s lags 0..4 (written out in scalars here), then the LDL' factorization
    of y's banded Toeplitz covariance (the innovations algorithm: ``l2_t = c2 / d_{t-2}``,
    ``l1_t = (c1 - l2_t l1_{t-1} d_{t-2}) / d_{t-1}``, ``d_t = c0 - l1_t^2 d_{t-1} - l2_t^2
    d_{t-2}``) and the forward substitution, in one pass. Infinite where the covariance is not
    positive definite or does not exist."""
    disc = complex(c * c / 4 - k)
    if abs(disc) < 1e-9 * k:
        disc = complex(1e-9 * k)
    r = cmath.sqrt(disc)
    lams = (-c / 2 + r, -c / 2 - r)
    ws = (1.0 / ((2 * lams[0] + c) * (-2 * c * lams[0])), 1.0 / ((2 * lams[1] + c) * (-2 * c * lams[1])))
    d = dt / block
    gam = np.zeros(5)  # lags 0..4
    for i in range(2):
        lam, w = lams[i], ws[i]
        kern = complex(1.0)
        if block > 1:  # sums of powers of exp(+-lam d), by repeated products
            z, zi = cmath.exp(lam * d), cmath.exp(-lam * d)
            sp, sm, za, zb = complex(0.0), complex(0.0), complex(1.0), complex(1.0)
            g0 = complex(block)  # sum over a, a' of exp(lam |a - a'| d) = block + 2 sum_l (block - l) z^l
            for a in range(block):
                sp += za
                sm += zb
                if a > 0:
                    g0 += 2 * (block - a) * za
                za *= z
                zb *= zi
            kern = sp * sm / (block * block)
            gam[0] += (w * g0).real / (block * block)
        else:
            gam[0] += w.real
        for j in range(1, 5):
            gam[j] += (w * kern * cmath.exp(lam * j * dt)).real
    z0, z1 = cmath.exp(lams[0] * dt), cmath.exp(lams[1] * dt)
    ar = np.array([1.0, -(z0 + z1).real, (z0 * z1).real])
    ma = np.zeros(3)
    for j in range(3):
        for a in range(3):
            for b in range(3):
                ma[j] += ar[a] * ar[b] * gam[abs(j + a - b)]
    quad, logdet = 0.0, 0.0
    d1, d2, l1p, e1, e2 = 1.0, 1.0, 0.0, 0.0, 0.0  # d_{t-1}, d_{t-2}, l1_{t-1}, e_{t-1}, e_{t-2}
    for t in range(x.size - 2):
        y = x[t + 2] + ar[1] * x[t + 1] + ar[2] * x[t]
        l2 = ma[2] / d2 if t >= 2 else 0.0
        l1 = (ma[1] - l2 * l1p * d2) / d1 if t >= 1 else 0.0
        dt_ = ma[0] - l1 * l1 * d1 - l2 * l2 * d2
        if not dt_ > 0.0:
            return np.inf, np.nan
        e = y - l1 * e1 - l2 * e2
        quad += e * e / dt_
        logdet += np.log(dt_)
        d2, d1, l1p, e2, e1 = d1, dt_, l1, e1, e
    m = x.size - 2
    if not (quad > 0.0 and np.isfinite(quad + logdet)):
        return np.inf, np.nan
    return m * np.log(quad / m) + logdet, quad / m


@functools.cache
def _profile_kernel():  # numba: compiled on first use, cached on disk
    import numba

    return numba.njit(cache=True)(_profile)


def linear_mle(x: np.ndarray, dt: float, block: int, start: tuple[float, float]) -> tuple[float, float, float, bool, int]:
    """``(k, c, s2, success, iterations)``: maximum likelihood estimate of a linear oscillator
    from the series ``x`` (n,), sampled every ``dt`` s (``block`` fine samples per block mean;
    1 for direct sampling).

    The likelihood is the exact Gaussian likelihood of ``y = AR(L) (x - mean x)``, an MA(2)
    series with a banded Toeplitz covariance (:func:`_profile`, compiled by numba): only the
    first two samples' information is left out. ``s2`` is profiled out; Nelder-Mead on
    (log k, log c) within bounds (natural frequency up to Nyquist) from ``start`` (values <= 0
    are replaced by a natural frequency of a quarter of the sampling rate and a damping of
    0.2 sqrt(k)). Measured on the damped hidden truth and the sample's channels: about 90
    likelihood evaluations per series, 4 ms; Powell's method needed 60-320 and stopped short
    of the optimum on the bound, L-BFGS-B with numerical gradients took 3-5 times as long. A
    broadband window without a rhythm can put the optimum on the bound: k = (pi / dt)^2 with
    a large c, a first-order (OU-like) process with a fast second root."""
    from scipy.optimize import minimize

    xc = np.ascontiguousarray(np.asarray(x, dtype=float) - float(np.mean(x)))
    kernel = _profile_kernel()

    def profile(theta: np.ndarray) -> tuple[float, float]:
        k, c = np.exp(theta)
        return kernel(xc, float(k), float(c), float(dt), int(block))

    k0 = start[0] if start[0] > 0 and math.isfinite(start[0]) else (2 * math.pi * 0.25 / dt) ** 2
    c0 = start[1] if start[1] > 0 and math.isfinite(start[1]) else 0.2 * math.sqrt(k0)
    w_n = math.pi / dt  # bounds: natural frequency 0.001 to 1 times Nyquist (one alias: for direct samples
    # w and 2 w_n - w give the same ARMA), damping 1e-3 to 20 w_n /s
    bounds = [(math.log((1e-3 * w_n) ** 2), math.log(w_n**2)), (math.log(1e-3), math.log(20 * w_n))]
    theta0 = np.clip(np.log([k0, c0]), [b[0] for b in bounds], [b[1] for b in bounds])
    res = minimize(lambda th: profile(th)[0], theta0, method="Nelder-Mead", bounds=bounds,
                   options={"xatol": 1e-4, "fatol": 1e-6})
    theta, nit, ok = res.x, int(res.nit), bool(res.success)
    k, c = (float(v) for v in np.exp(theta))
    return k, c, profile(theta)[1], ok, nit


LINEAR_TERMS = frozenset({(0, 0), (1, 0), (0, 1)})
"""Force terms of a linear F (constant, x, v): the kept terms for which :func:`linear_model` applies."""


def linear_model(x: np.ndarray, dt: float, block: int, candidates: tuple[tuple[int, int], ...],
                 kept: tuple[tuple[int, int], ...], aux_force: np.ndarray,
                 aux_diff2: tuple[tuple[tuple[int, int], ...], np.ndarray]) -> tuple[np.ndarray, np.ndarray, bool, int]:
    """Coefficients (force over ``candidates``, G^2 over ``aux_diff2[0]``), success and
    iterations of the linear oscillator of kept terms ``kept`` (a subset of
    :data:`LINEAR_TERMS`) by :func:`linear_mle` from the auxiliary estimate ``aux_force``
    (over ``kept``): the constant (when kept) is the one that keeps the series' mean; G^2 is
    the auxiliary ``aux_diff2 = (terms, coef)`` rescaled so that its mean over the series is
    the fitted E[G^2] (a constant when that fit is not positive on average)."""
    from eegctl.simulate.oscillator import eval_monomials

    def aux(term: tuple[int, int]) -> float:
        return -float(aux_force[kept.index(term)]) if term in kept else 0.0

    k, c, s2, ok, nit = linear_mle(x, dt, block, (aux((1, 0)), aux((0, 1))))
    coef_f = np.zeros(len(candidates))
    coef_f[candidates.index((1, 0))], coef_f[candidates.index((0, 1))] = -k, -c
    if (0, 0) in kept:
        coef_f[candidates.index((0, 0))] = k * float(np.mean(x))
    terms, cg = aux_diff2
    mean_g2 = float(np.mean(eval_monomials(cg, terms, x, np.zeros_like(x))))
    coef_g = cg * (s2 / mean_g2) if mean_g2 > 0 and math.isfinite(mean_g2) else np.where(
        np.array([t == (0, 0) for t in terms]), s2, 0.0)
    return coef_f, coef_g, ok and math.isfinite(s2), nit
