"""Identification of the oscillator model class: a second-order Langevin model of each series.

Model (issue 13, item 5): ``dx = v dt, dv = F(x, v) dt + G(x, v) dW``, F a polynomial in
``(x, v)`` up to cubic, G^2 a low-order polynomial in x. Only x is observed; v is a coordinate
of the embedding (it is the derivative of the observed, normalized x), not a physiological
quantity.

Estimator, in three steps:

1. **Selection** (:func:`eegctl.identify.oscillator_aux.select_terms`): the finite-difference
   acceleration is regressed on the 10 cubic monomials of (x, v) (v the backward difference)
   by the 1-D class's exact cross-validated Lasso on contiguous folds, small terms dropped with
   its relative threshold.
2. **Auxiliary fit**: least squares of the finite-difference acceleration on the kept terms,
   and of the scaled squared residual on G^2's basis (Lehle & Peinke 2018), with differences
   over ``lag`` samples: the nearest integer to an eighth of the period of the lag-1 estimate's
   natural frequency, 1 to :data:`~eegctl.identify.oscillator_aux.MAX_LAG` (:func:`~eegctl.identify.oscillator_aux.aux_lag`; 2 for a 1 Hz rhythm at 16 Hz, 1
   for 4.4 Hz at 25 Hz). At finite dt the fit is biased (for a harmonic oscillator the second
   difference sees ``2 (1 - cos w h) / h^2`` instead of ``w^2``, h = lag dt; the backward
   velocity lags by h/2) and block averaging biases it further. The longer lag is what the
   model's rhythm is judged on: for a system outside the class (the Stuart-Landau oscillator,
   noise on both coordinates) the lag-1 statistics are dominated by the sub-cycle roughness
   the class cannot reproduce, and matching them put the cycle 7 % fast.
3. **Indirect inference** (Gourieroux, Monfort & Renault 1993; Smith 1993): the model's
   coefficients are moved until the *same* auxiliary fit on the model's own simulated paths,
   sampled exactly as the data were (every dt, or as means of ``block_size`` fine samples),
   returns the data's auxiliary coefficients. Quasi-Newton (Broyden) steps from the auxiliary
   estimate, common random numbers across iterations. This is consistent at finite dt for any
   member of the class, whatever the finite-difference bias, as long as the auxiliary map is
   invertible (it is for ``w h < pi``; near Nyquist the auxiliary statistics flatten and the
   correction becomes noisy, see the README's limits). A series that does not converge keeps
   its best point, is marked ``converged=False`` and is logged.

**Linear F: the exact likelihood.** When the kept force terms are linear (1, x, v), the
sampled model is an exact Gaussian ARMA(2, 2) process (ARMA(2, 1) for direct samples), and its
likelihood replaces steps 2-3 (:mod:`eegctl.identify.oscillator_linear`; ``method`` says so):
no Monte Carlo, at the efficiency bound, a millisecond per series. The indirect inference
remains for nonlinear F.

**Rhythm anchoring.** Where the window has a clear spectral peak (the spectrum check's
thresholds, :func:`eegctl.identify.oscillator_aux.rhythm_peak`) and the auxiliary estimate's
linear resonance ``sqrt(k - c^2/2)`` is absent or more than :data:`~eegctl.identify.oscillator_aux.RHYTHM_TOL` of the peak
frequency away from it, the one-step statistics are describing broadband content, not the
rhythm (measured on the Ombao ictal EEG at 25 Hz: every corrected model was overdamped with no
peak, or blew up). Such a series gets instead the *linear* oscillator of the rhythm's band:
k and c by a Whittle fit of ``A / ((k - w^2)^2 + c^2 w^2)`` to the mean periodogram of the
window's segments over 0.7-1.3 times the peak frequency, the constant that keeps the mean, and
``G^2 = 2 k c var(x)``. Its spectral peak is the data's; its short-lag statistics and the
nonlinear terms are not fitted (``method`` says which estimator produced the model).

Every series is simulated with its own noise (drawn from its own seed at the integrator's fine
step) and its own substep count, fixed for its whole correction: a series' model does not
depend on which other series are fitted in the same call. Series that share substeps are
simulated in one vectorized run (one model per path), each for as long as it iterates.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from eegctl.errors import EegctlError, InputError
from eegctl.seeds import spawn
from eegctl.simulate.oscillator import OscillatorSDE, monomials_2d

from .km_data import validate_series
from .oscillator_aux import (
    aux_lag,
    aux_statistics,
    design,
    rates_hz,
    reconstruct,
    rhythm_band,
    rhythm_model,
    select_terms,
)
from .oscillator_linear import LINEAR_TERMS, linear_model

__all__ = [
    "DIFF2_TERMS",
    "OscillatorIdentification",
    "fit_oscillators",
    "simulate_observed",
]

logger = logging.getLogger("eegctl")

MIN_MEAN_POINTS = 8
"""Fewest substeps over which a simulated block mean is taken (see :func:`simulate_observed`)."""

SIM_LENGTH = 256
"""Samples per simulated path of the binding function (after :data:`SIM_BURN_IN`)."""

SIM_BURN_IN = 64
"""Samples dropped at the start of each simulated path: it starts from a data state whose
velocity is a finite difference, and relaxes to the model's own law first."""

MAX_STEP = 0.5
"""Largest quasi-Newton step, per coefficient, in units of its scale (the largest term's
RMS contribution over the coefficient's own RMS)."""

STALL, MAX_STALLS = 0.05, 3
"""A series stops after ``MAX_STALLS`` accepted steps that each improved the mismatch by less
than ``STALL`` (relative): the class cannot reach the data's auxiliary statistics."""

MAX_BACKTRACKS = 4
"""Consecutive rejected steps after which a series stops at its best point."""

MAX_SUBSTEPS = 64
"""Most integrator substeps per sample: a model stiffer than that at the sampling step is
outside what the samples resolve (its paths are then rejected as blown up)."""

DIFF2_TERMS: tuple[tuple[int, int], ...] = ((0, 0), (1, 0), (2, 0))
"""G^2's basis: 1, x, x^2 (low order, in the observed coordinate only)."""


@dataclass(frozen=True, eq=False)
class OscillatorIdentification:
    """One series' identified oscillator.

    Attributes
    ----------
    model : OscillatorSDE
        The corrected model (indirect inference), coefficients of all candidate terms (0 where
        not selected).
    naive : OscillatorSDE
        The auxiliary finite-difference least-squares fit on the same terms (biased; kept for
        comparison).
    dt : float
        Sampling interval, s.
    block_size : int
        Fine samples averaged per observed sample.
    selected : ndarray of bool, shape (n_force,)
        Force terms kept by the Lasso step.
    lasso_alpha : float
        Penalty chosen by cross-validation.
    iterations : int
        Indirect-inference iterations run.
    converged : bool
        Whether the simulated auxiliary statistics matched the data's within ``tol``.
    mismatch : float
        Final relative mismatch of the auxiliary statistics (NaN for the rhythm's band fit; 0
        for the exact linear likelihood, whose estimating equations, the likelihood's score,
        are solved exactly).
    n_samples : int
    method : str
        How the model was obtained (indirect inference and its lag, or the rhythm's band fit).
    """

    model: OscillatorSDE
    naive: OscillatorSDE
    dt: float
    block_size: int
    selected: np.ndarray
    lasso_alpha: float
    iterations: int
    converged: bool
    mismatch: float
    n_samples: int
    method: str = ""

    def equations(self) -> tuple[str, str]:
        """``F(x, v) = ...`` and ``G^2(x, v) = ...`` of the corrected model."""
        return self.model.equations()


def simulate_observed(
    model: OscillatorSDE,
    x0: np.ndarray | float,
    v0: np.ndarray | float,
    n: int,
    dt: float,
    rng: int | np.random.Generator | None,
    *,
    block_size: int = 1,
    n_paths: int = 1,
    noise: np.ndarray | None = None,
    min_points: int = MIN_MEAN_POINTS,
) -> np.ndarray:
    """Paths of the observed x, shape (n_paths, n), sampled as data are: every ``dt``
    (``block_size = 1``) or as block means (``block_size > 1``).

    The model is integrated with its stable substeps (:meth:`OscillatorSDE.default_substeps`).
    A block mean is the mean of x at the substep ends inside each ``dt``, with at least
    ``min(block_size, min_points)`` substeps: the exact mean of ``block_size`` equally spaced
    samples when the substeps are ``block_size``; with fewer, a Riemann mean of the smooth
    (once-integrated) x, whose second-difference variance differs from the 16-sample mean's by
    well under 1 % at 8 points. ``noise`` (shape (n, n_paths)) fixes the draws per ``dt``.
    """
    m = observed_substeps(model, dt, block_size, min_points)
    xs, _ = model.simulate(x0, v0, n, dt, rng, n_paths=n_paths, substeps=m, noise=noise, mean_x=int(block_size) > 1)
    return xs[1:].T.copy()


def observed_substeps(model: OscillatorSDE, dt: float, block_size: int = 1, min_points: int = MIN_MEAN_POINTS) -> int:
    """Integrator substeps per ``dt`` of :func:`simulate_observed`."""
    m = min(model.default_substeps(dt), MAX_SUBSTEPS)
    return max(m, min(int(block_size), int(min_points))) if int(block_size) > 1 else m


@dataclass
class _Problem:
    """Working state of one series during the indirect inference."""

    x: np.ndarray
    keep: np.ndarray
    alpha: float
    target: np.ndarray  # packed auxiliary statistics of the data
    scale: np.ndarray  # per packed component, for the mismatch
    theta: np.ndarray
    h_inv: np.ndarray
    starts: tuple[np.ndarray, np.ndarray]
    best: tuple[float, np.ndarray] | None = None
    backtracks: int = 0
    stalls: int = 0
    prev: tuple[np.ndarray, np.ndarray] | None = None
    iterations: int = 0
    done: bool = False
    lag: int = 1
    substeps: int = 1
    seed: int = 0
    band: tuple[float, float] | None = None
    exact: bool = False  # linear F: the exact likelihood, no indirect inference


def fit_oscillators(
    series: Mapping[str, np.ndarray],
    dt: float,
    *,
    block_size: int = 1,
    random_state=None,
    degree: int = 3,
    threshold: float = 0.1,
    cv: int = 5,
    n_alphas: int = 100,
    sim_factor: float = 2.0,
    max_sim: int = 20000,
    iterations: int = 10,
    tol: float = 0.01,
) -> dict[str, OscillatorIdentification | EegctlError]:
    """Fit the oscillator class to every series (all sampled every ``dt`` s).

    Parameters
    ----------
    series : mapping name -> array of shape (n_samples,)
    dt : float
        Sampling interval, s.
    block_size : int
        Fine samples averaged per observed sample (the downsampling factor).
    random_state : int, Generator, None or mapping name -> seed
        Seeds the simulations of the indirect inference (one stream per series).
    degree : int
        Highest total degree of F's monomials (3: the 10 cubic terms).
    threshold, cv, n_alphas
        Term selection as for the 1-D class (relative threshold, folds, alpha grid length).
    sim_factor, max_sim : float, int
        The binding function is computed on ``min(sim_factor * n, max_sim)`` simulated samples
        per series, as paths of :data:`SIM_LENGTH` samples started at data states spread over
        the window (short paths vectorize well; the states come from the attractor).
    iterations, tol
        Indirect-inference budget and tolerance (relative mismatch of the auxiliary fit).

    Returns
    -------
    dict name -> OscillatorIdentification, or the EegctlError that made the series unusable.
    """
    candidates = monomials_2d(degree)
    names = list(series)
    if isinstance(random_state, Mapping):
        gens = [np.random.default_rng(random_state[n]) for n in names]
    else:
        gens = spawn(random_state, len(names))
    out: dict[str, OscillatorIdentification | EegctlError] = {}
    valid: dict[str, np.ndarray] = {}
    for name in names:
        try:
            x, _ = validate_series(series[name], dt)
            if np.ptp(x) == 0:
                raise InputError("the series is flat (max = min): nothing to model.")
            valid[name] = x
        except EegctlError as exc:
            out[name] = exc
    picks = select_terms(list(valid.values()), dt, candidates, threshold=threshold, cv=cv,
                         n_alphas=n_alphas) if valid else []
    seeds = {n: int(g.integers(2**63)) for n, g in zip(names, gens, strict=True)}
    problems = {
        name: _start(x, dt, int(block_size), candidates, keep, alpha, _n_paths(x.size, sim_factor, max_sim),
                     seeds[name])
        for (name, x), (keep, alpha) in zip(valid.items(), picks, strict=True)
    }
    groups: dict[int, list[_Problem]] = {}
    for p in problems.values():
        if p.done:  # anchored to its rhythm, or linear: no indirect inference
            continue
        groups.setdefault(p.substeps, []).append(p)
    for group in groups.values():
        _iterate(group, SIM_LENGTH, dt, int(block_size), candidates, iterations, tol)
    for name in names:
        if name in problems:
            fit = out[name] = _finish(problems[name], candidates, dt, int(block_size), tol)
            if not fit.converged and fit.iterations:
                logger.info("oscillator correction of %s did not converge (relative mismatch %.3g after %d "
                            "iterations, tolerance %g): the best point is kept", name, fit.mismatch,
                            fit.iterations, tol)
    return {n: out[n] for n in names}


def _pack(p_keep: np.ndarray, coef_f: np.ndarray, coef_g: np.ndarray) -> np.ndarray:
    return np.concatenate([coef_f[p_keep] if coef_f.size == p_keep.size else coef_f, coef_g])


def _n_paths(n: int, sim_factor: float, max_sim: int) -> int:
    return max(2, math.ceil(min(sim_factor * n, max_sim) / SIM_LENGTH))


def _substeps(f0_hz: float, damping: float, dt: float, block: int) -> int:
    """Integrator substeps per sample of one series' simulations, fixed for its whole correction
    (so its common random numbers stay common): the power of 2 at or above the rule of
    :meth:`OscillatorSDE.default_substeps` (0.2 rad per substep) for the auxiliary estimate's
    rates, at least :data:`MIN_MEAN_POINTS`, at most :data:`MAX_SUBSTEPS`. The
    symplectic scheme stays stable up to 2 rad per substep, 10 times faster than that rule:
    far beyond what the samples resolve."""
    rate = 2 * math.pi * f0_hz + damping / 2
    m = max(MIN_MEAN_POINTS, math.ceil(dt * rate / 0.2))
    return int(min(2 ** math.ceil(math.log2(m)), MAX_SUBSTEPS))


def _start(x, dt, block, candidates, keep, alpha, sim_paths, seed) -> _Problem:
    kept = tuple(t for t, k in zip(candidates, keep, strict=True) if k)
    cf, cg = aux_statistics(x, dt, kept, DIFF2_TERMS)
    f0, damping = rates_hz(cf, kept)
    band = rhythm_band(x, dt, (2 * math.pi * f0) ** 2, damping, SIM_LENGTH)
    lag = aux_lag(f0, dt)
    if lag > 1:
        cf, cg = aux_statistics(x, dt, kept, DIFF2_TERMS, lag)
    target = np.concatenate([cf, cg])
    xi, vi, _ = reconstruct(x, dt)
    rms_f = np.sqrt(np.mean(design(kept, xi, vi) ** 2, axis=0))
    rms_g = np.sqrt(np.mean(design(DIFF2_TERMS, xi, vi) ** 2, axis=0))
    sf = np.full(cf.size, max(float(np.max(np.abs(cf) * rms_f)), 1e-300)) / np.maximum(rms_f, 1e-300)
    sg = np.full(cg.size, max(float(np.max(np.abs(cg) * rms_g)), 1e-300)) / np.maximum(rms_g, 1e-300)
    idx = np.linspace(0, xi.size - 1, sim_paths).astype(int)
    exact = band is None and set(kept) <= LINEAR_TERMS
    return _Problem(
        x=x, keep=keep, alpha=alpha, target=target, scale=np.concatenate([sf, sg]),
        theta=target.copy(), h_inv=np.eye(target.size), starts=(xi[idx], vi[idx]), lag=lag,
        substeps=_substeps(f0, damping, dt, block), seed=seed, band=band, done=band is not None or exact,
        exact=exact,
    )


def _unpack(p: _Problem, theta: np.ndarray, n_cand: int) -> tuple[np.ndarray, np.ndarray]:
    nk = int(p.keep.sum())
    coef_f = np.zeros(n_cand)
    coef_f[p.keep] = theta[:nk]
    return coef_f, theta[nk:]


def _iterate(problems: list[_Problem], n_sim: int, dt: float, block: int, candidates, iterations: int,
             tol: float) -> None:
    """The indirect inference of series that share substeps, in one vectorized
    simulation per iteration of the series still iterating (a finished series is not simulated
    again). Every series draws its own noise (from its own seed, at the fine step), so its
    result does not depend on which other series are in the group."""
    n_cand = len(candidates)
    m = problems[0].substeps
    n_steps = n_sim + SIM_BURN_IN
    # common random numbers: the same draws for every iteration of a series, (n_steps, m, its paths) each
    noise = [np.random.default_rng(p.seed).standard_normal((n_steps * m, p.starts[0].size)).reshape(n_steps, m, -1)
             for p in problems]
    for it in range(iterations):
        live = [p for p in problems if not p.done]
        if not live:
            return
        rows = [_unpack(p, p.theta, n_cand) for p in live]
        paths = [p.starts[0].size for p in live]
        force = np.repeat(np.stack([r[0] for r in rows]), paths, axis=0)
        diff2 = np.repeat(np.stack([r[1] for r in rows]), paths, axis=0)
        model = OscillatorSDE(force, candidates, diff2, DIFF2_TERMS)
        x0 = np.concatenate([p.starts[0] for p in live])
        v0 = np.concatenate([p.starts[1] for p in live])
        draws = np.concatenate([noise[j] for j, p in enumerate(problems) if not p.done], axis=2)
        sims = _simulate_fine(model, x0, v0, n_steps, dt, m, draws, block)[:, SIM_BURN_IN:]
        ends = np.cumsum(paths)
        for p, end, k in zip(live, ends, paths, strict=True):
            _update(p, sims[end - k : end], dt, candidates, tol, it)


def _simulate_fine(model: OscillatorSDE, x0: np.ndarray, v0: np.ndarray, n: int, dt: float, m: int,
                   noise: np.ndarray, block: int) -> np.ndarray:
    """Observed paths (n_paths, n) from ``m`` integrator steps per sample, every fine Wiener
    increment given (``noise`` shape (n, m, n_paths)): x at the end of each sample, or
    (``block > 1``) the mean of x at its m step ends, as :func:`simulate_observed`."""
    xs, _ = model.simulate(x0, v0, n, dt, None, n_paths=noise.shape[2], substeps=m, noise=noise, mean_x=block > 1)
    return xs[1:].T


def _update(p: _Problem, sim: np.ndarray, dt: float, candidates, tol: float, it: int) -> None:
    """One safeguarded quasi-Newton step: a step that blows the model up or worsens the
    mismatch is halved back towards the best point so far (no Jacobian update); an accepted
    one updates the inverse Jacobian (Broyden) and the next step is clipped to
    :data:`MAX_STEP` times each coefficient's scale."""
    p.iterations = it + 1
    ok = np.all(np.isfinite(sim), axis=1)
    mismatch, g = float("inf"), None
    if ok.sum() >= max(1, sim.shape[0] // 2):
        kept = tuple(t for t, k in zip(candidates, p.keep, strict=True) if k)
        cf, cg = aux_statistics(sim[ok], dt, kept, DIFF2_TERMS, p.lag)
        g = np.concatenate([cf, cg]) - p.target
        mismatch = float(np.max(np.abs(g) / p.scale))
    if g is None or (p.best is not None and mismatch >= p.best[0]):
        if p.best is None:  # the auxiliary fit itself blows up: nothing to correct from
            p.done = True
            return
        p.theta = p.best[1] + 0.5 * (p.theta - p.best[1])
        p.backtracks += 1
        p.done = p.backtracks > MAX_BACKTRACKS
        return
    if p.best is not None and mismatch > (1 - STALL) * p.best[0]:
        p.stalls += 1
    p.best = (mismatch, p.theta.copy())
    p.backtracks = 0
    if p.stalls >= MAX_STALLS:  # the class cannot match these statistics: keep the best
        p.done = True
        return
    if mismatch < tol:
        p.done = True
        return
    if p.prev is not None:  # Broyden's ("good") update of the inverse Jacobian
        s, y = p.theta - p.prev[0], g - p.prev[1]
        hy = p.h_inv @ y
        den = float(s @ hy)
        if abs(den) > 1e-12 * float(np.linalg.norm(s) * np.linalg.norm(hy) + 1e-300):
            p.h_inv = p.h_inv + np.outer(s - hy, s @ p.h_inv) / den
    p.prev = (p.theta.copy(), g)
    step = -(p.h_inv @ g)
    big = float(np.max(np.abs(step) / p.scale))
    if big > MAX_STEP:
        step *= MAX_STEP / big
    p.theta = p.theta + step


METHOD_II = ("indirect inference on the finite-difference (backward-velocity) regression at lag {lag}, "
             "simulated paths sampled as the data (block means when block_size > 1)")
METHOD_EXACT = ("exact Gaussian likelihood of the linear oscillator (closed-form ARMA(2, 2) form of the samples "
                "as taken: every dt or block means; no Monte Carlo)")
METHOD_RHYTHM = ("linear oscillator of the rhythm's band {lo:.3g}-{hi:.3g} Hz (Whittle fit of the segments' "
                 "periodogram; the one-step regression misses the window's clear spectral peak)")


def _finish(p: _Problem, candidates, dt: float, block: int, tol: float) -> OscillatorIdentification:
    n_cand = len(candidates)
    nf, ng = _unpack(p, p.target, n_cand)
    if p.band is not None:
        cf, cg = rhythm_model(p.x, dt, p.band, candidates, DIFF2_TERMS, SIM_LENGTH)
        return OscillatorIdentification(
            model=OscillatorSDE(cf, candidates, cg, DIFF2_TERMS),
            naive=OscillatorSDE(nf, candidates, ng, DIFF2_TERMS),
            dt=float(dt), block_size=block, selected=cf != 0.0, lasso_alpha=float(p.alpha),
            iterations=0, converged=False, mismatch=float("nan"), n_samples=int(p.x.size),
            method=METHOD_RHYTHM.format(lo=p.band[0], hi=p.band[1]),
        )
    if p.exact:
        kept = tuple(t for t, k in zip(candidates, p.keep, strict=True) if k)
        cf, cg, ok, nit = linear_model(p.x, dt, block, candidates, kept, p.target[: len(kept)],
                                       (DIFF2_TERMS, p.target[len(kept):]))
        return OscillatorIdentification(
            model=OscillatorSDE(cf, candidates, cg, DIFF2_TERMS),
            naive=OscillatorSDE(nf, candidates, ng, DIFF2_TERMS),
            dt=float(dt), block_size=block, selected=p.keep.copy(), lasso_alpha=float(p.alpha),
            iterations=nit, converged=ok, mismatch=0.0, n_samples=int(p.x.size), method=METHOD_EXACT,
        )
    mismatch, theta = p.best if p.best is not None else (float("inf"), p.theta)
    cf, cg = _unpack(p, theta, n_cand)
    return OscillatorIdentification(
        model=OscillatorSDE(cf, candidates, cg, DIFF2_TERMS),
        naive=OscillatorSDE(nf, candidates, ng, DIFF2_TERMS),
        dt=float(dt), block_size=block, selected=p.keep.copy(), lasso_alpha=float(p.alpha),
        iterations=p.iterations, converged=bool(mismatch < tol),
        mismatch=float(mismatch), n_samples=int(p.x.size), method=METHOD_II.format(lag=p.lag),
    )
