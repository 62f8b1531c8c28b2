"""The oscillator as a checkable model, and the one-step predictors of ``--model-class auto``.

:class:`OscillatorCheckable` implements the ``CheckableModel`` protocol of
:mod:`eegctl.evaluate.model_checks` (INTERFACE_13.md section 2): simulated paths of the
observed x sampled as the data were, and the model's Gaussian one-step transition.

The one-step transition of a second-order model given the observed past is not closed-form
(v is not observed). It is computed from the model itself: simulated paths of the model,
sampled as the data are, are regressed (least squares) on the cubic monomials of
``(x_t, (x_t - x_{t-1}) / dt)``; the fitted regression is the model's predictor of
``x_{t+1}`` from the last two samples and its residual variance the predictive variance. No
data enter it. In the model checks the paths are the checks' own
(:meth:`OscillatorCheckable.with_paths`); elsewhere :func:`one_step_gaussians` simulates
:data:`PREDICTOR_SAMPLES` samples for it. The held-out choice of ``auto`` that uses them is in
:mod:`eegctl.identify.model_select`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from eegctl.simulate.oscillator import OscillatorSDE, monomials_2d, simulate_many

from .basis import polyval
from .lasso_cv import solve_lstsq
from .oscillator import SIM_BURN_IN, observed_substeps, simulate_observed

__all__ = ["OscillatorCheckable", "one_step_gaussian", "one_step_gaussians", "gaussian_loglik", "loglik_1d",
           "simulate_observed_many"]

PREDICTOR_TERMS = monomials_2d(3)
PREDICTOR_SAMPLES = 8192


def gaussian_loglik(resid: np.ndarray, var: float) -> np.ndarray:
    """Gaussian log-density of residuals with variance ``var``."""
    var = max(float(var), 1e-300)
    return -0.5 * (np.log(2 * math.pi * var) + resid**2 / var)


def _lag_design(x: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Design (rows t = 1..n-2) of (x_t, (x_t - x_{t-1}) / dt) over :data:`PREDICTOR_TERMS` and
    the targets x_{t+1} (the values of :func:`~eegctl.identify.oscillator_aux.design`, each
    power computed once)."""
    x0 = np.ravel(x[..., 1:-1])
    v = np.ravel((x[..., 1:-1] - x[..., :-2]) / dt)
    top = max(max(t) for t in PREDICTOR_TERMS)
    xp, vp = [np.ones_like(x0), x0], [np.ones_like(v), v]
    for _ in range(2, top + 1):
        xp.append(xp[-1] * x0)
        vp.append(vp[-1] * v)
    return np.stack([xp[px] * vp[pv] for px, pv in PREDICTOR_TERMS], axis=1), np.ravel(x[..., 2:])


def simulate_observed_many(models: Sequence[OscillatorSDE], x0: Sequence[float], v0: Sequence[float], n: int,
                           dt: float, rngs: Sequence[np.random.Generator], *, block_size: int = 1,
                           n_paths: int = 1) -> list[np.ndarray]:
    """:func:`~eegctl.identify.oscillator.simulate_observed` of several models in one vectorized
    run per number of substeps (:func:`eegctl.simulate.oscillator.simulate_many`): model k gets
    its own ``simulate_observed(models[k], x0[k], v0[k], n, dt, rngs[k], block_size=block_size,
    n_paths=n_paths)``, shape (n_paths, n) each."""
    subs = [observed_substeps(m, dt, block_size) for m in models]
    sims = simulate_many(models, x0, v0, n, dt, rngs, n_paths=n_paths, substeps=subs, mean_x=int(block_size) > 1)
    return [xs[1:].T.copy() for xs, _ in sims]


def one_step_gaussian(model: OscillatorSDE, dt: float, block_size: int, rng: np.random.Generator,
                      *, x0: float = 0.0, v0: float = 0.0) -> tuple[np.ndarray, float]:
    """The model's one-step predictor: coefficients over :data:`PREDICTOR_TERMS` of
    ``(x_t, (x_t - x_{t-1})/dt)`` and the residual variance, from simulated paths."""
    ((coef, var),) = one_step_gaussians([model], dt, block_size, [rng], x0=np.array([x0]))
    return coef, var


_PREDICTOR_PATHS = 8


def one_step_gaussians(models: list[OscillatorSDE], dt: float, block_size: int,
                       rng: np.random.Generator | Sequence[np.random.Generator],
                       *, x0: np.ndarray | None = None) -> list[tuple[np.ndarray, float]]:
    """:func:`one_step_gaussian` of many models in one vectorized simulation.

    ``rng``: one generator for all (one run at the largest model's substeps), or one per model
    (model k then gets exactly its own ``one_step_gaussian(models[k], ..., rng[k])``)."""
    n = PREDICTOR_SAMPLES // _PREDICTOR_PATHS + SIM_BURN_IN
    start = np.zeros(len(models)) if x0 is None else np.asarray(x0, dtype=float)
    if isinstance(rng, np.random.Generator):
        force = np.repeat(np.stack([np.broadcast_to(m.force_coef, (len(m.force_terms),)) for m in models]),
                          _PREDICTOR_PATHS, 0)
        diff2 = np.repeat(np.stack([np.broadcast_to(m.diff2_coef, (len(m.diff2_terms),)) for m in models]),
                          _PREDICTOR_PATHS, 0)
        many = OscillatorSDE(force, models[0].force_terms, diff2, models[0].diff2_terms)
        sims = simulate_observed(many, np.repeat(start, _PREDICTOR_PATHS), 0.0, n, dt, rng, block_size=block_size,
                                 n_paths=force.shape[0])
        parts = [sims[i * _PREDICTOR_PATHS:(i + 1) * _PREDICTOR_PATHS] for i in range(len(models))]
    else:
        parts = simulate_observed_many(models, list(start), [0.0] * len(models), n, dt, list(rng),
                                       block_size=block_size, n_paths=_PREDICTOR_PATHS)
    return [_predictor(part, dt) for part in parts]


def _predictor(paths: np.ndarray, dt: float) -> tuple[np.ndarray, float]:
    """The one-step predictor regressed on simulated ``paths`` (n_paths, n) of the model, the
    first :data:`SIM_BURN_IN` samples of each and the paths that diverged left out:
    coefficients over :data:`PREDICTOR_TERMS` and residual variance (inf without paths)."""
    part = paths[np.all(np.isfinite(paths), axis=1), SIM_BURN_IN:]
    if part.shape[0] == 0 or part.shape[1] < 3:
        return np.zeros(len(PREDICTOR_TERMS)), float("inf")
    a, y = _lag_design(part, dt)
    coef = solve_lstsq(a.T @ a, a.T @ y)
    return coef, float(np.mean((y - a @ coef) ** 2))


@dataclass(frozen=True, eq=False)
class OscillatorCheckable:
    """An identified :class:`OscillatorSDE` seen through the ``CheckableModel`` protocol.

    ``block_size``: how the data were sampled (used by :meth:`one_step_loglik`).
    """

    model: OscillatorSDE
    block_size: int = 1
    seed: int = 0
    model_class: str = field(default="oscillator", init=False)
    predictor: tuple[float, float, np.ndarray, float] | None = field(default=None, repr=False)
    """``(dt, x0, coef, var)``: :func:`one_step_gaussian` at that dt and start, computed once
    (:meth:`with_predictors`); :meth:`one_step_loglik` uses it when dt and ``x[0]`` match."""

    def simulate_observed(self, x_data: np.ndarray, dt: float, n_paths: int, rng: np.random.Generator,
                          *, block_size: int = 1) -> np.ndarray:
        """Paths of x, shape (n_paths, len(x_data)), from the data's initial state (x_0 and the
        finite-difference velocity of the first two samples), sampled as the data were."""
        (paths,) = OscillatorCheckable.simulate_many([self], [x_data], dt, n_paths, [rng], block_size=block_size)
        return paths

    @staticmethod
    def simulate_many(models: Sequence[OscillatorCheckable], xs: Sequence[np.ndarray], dt: float, n_paths: int,
                      rngs: Sequence[np.random.Generator], *, block_size: int = 1) -> list[np.ndarray]:
        """:meth:`simulate_observed` of several models in one vectorized run (series of one
        length n); model m gets exactly its own ``simulate_observed(..., rngs[m])``."""
        xs = [np.asarray(x, dtype=float) for x in xs]
        n = xs[0].size
        v0 = [(x[1] - x[0]) / dt if n > 1 else 0.0 for x in xs]
        sims = simulate_observed_many([m.model for m in models], [float(x[0]) for x in xs], v0, n - 1, dt, rngs,
                                      block_size=block_size, n_paths=n_paths)
        return [np.concatenate([np.full((n_paths, 1), x[0]), p], axis=1) for x, p in zip(xs, sims, strict=True)]

    @staticmethod
    def with_predictors(models: Sequence[OscillatorCheckable], x0: Sequence[float],
                        dt: float) -> list[OscillatorCheckable]:
        """The models with their one-step predictors for series starting at ``x0`` computed in
        one vectorized simulation (each from its own ``seed``: as :meth:`one_step_loglik`
        would compute it alone)."""
        groups: dict[int, list[int]] = {}
        for k, m in enumerate(models):
            groups.setdefault(m.block_size, []).append(k)
        out = list(models)
        for block, idx in groups.items():
            preds = one_step_gaussians([models[k].model for k in idx], dt, block,
                                       [np.random.default_rng(models[k].seed) for k in idx],
                                       x0=np.array([x0[k] for k in idx], dtype=float))
            for k, (coef, var) in zip(idx, preds, strict=True):
                out[k] = replace(models[k], predictor=(float(dt), float(x0[k]), coef, var))
        return out

    def with_paths(self, paths: np.ndarray, dt: float) -> OscillatorCheckable:
        """The model with its one-step predictor regressed on ``paths`` (n_paths, n): paths of
        this model sampled as the data at step dt, started from the series' first sample (the
        model checks' own, :meth:`simulate_many`), so that the checks and the predictor share
        one simulation. Used when they give at least :data:`PREDICTOR_SAMPLES` rows after the
        burn-in (the 1500-sample window's 12 paths give 17,000), else the model is returned
        unchanged (its predictor is then simulated on its own)."""
        finite = int(np.all(np.isfinite(paths), axis=1).sum())
        if finite * max(paths.shape[1] - SIM_BURN_IN - 2, 0) < PREDICTOR_SAMPLES:
            return self
        coef, var = _predictor(paths, dt)
        return replace(self, predictor=(float(dt), float(paths[0, 0]), coef, var))

    def one_step_loglik(self, x: np.ndarray, dt: float) -> np.ndarray:
        """log p(x[t+1] | x[t], x[t-1]) of the model's Gaussian one-step transition, shape
        (len(x) - 1,): NaN for t = 0 (the velocity needs two samples)."""
        x = np.asarray(x, dtype=float)
        p = self.predictor
        if p is not None and p[0] == float(dt) and p[1] == float(x[0]):
            coef, var = p[2], p[3]
        else:
            coef, var = one_step_gaussian(self.model, dt, self.block_size, np.random.default_rng(self.seed),
                                          x0=float(x[0]), v0=0.0)
        out = np.full(x.size - 1, np.nan)
        if x.size >= 3:
            a, y = _lag_design(x, dt)
            out[1:] = gaussian_loglik(y - a @ coef, var)
        return out


def loglik_1d(drift_map_coef: np.ndarray, x_train: np.ndarray, x_test: np.ndarray, dt: float) -> float:
    """Mean held-out one-step log-likelihood of a 1-D model: mean ``x + dt * map(x)`` (its
    fitted lag-1 rate), variance the training residual variance of that predictor (not the
    model's g^2: comparable to the oscillator's)."""

    def resid(x: np.ndarray) -> np.ndarray:
        return x[1:] - x[:-1] - dt * polyval(drift_map_coef, x[:-1])

    var = float(np.mean(resid(x_train) ** 2))
    return float(np.mean(gaussian_loglik(resid(x_test), var)))
