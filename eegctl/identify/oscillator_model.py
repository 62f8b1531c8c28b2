"""The oscillator as a checkable model, and the held-out predictive choice of ``--model-class auto``.

:class:`OscillatorCheckable` implements the ``CheckableModel`` protocol of
:mod:`eegctl.evaluate.model_checks` (INTERFACE_13.md section 2): simulated paths of the
observed x sampled as the data were, and the model's Gaussian one-step transition.

The one-step transition of a second-order model given the observed past is not closed-form
(v is not observed). It is computed from the model itself: a long simulation of the model,
sampled as the data are, is regressed (least squares) on the cubic monomials of
``(x_t, (x_t - x_{t-1}) / dt)``; the fitted regression is the model's predictor of
``x_{t+1}`` from the last two samples and its residual variance the predictive variance. No
data enter it.

:func:`heldout_loglik` is the interim selection rule of ``auto`` until the model checks'
``predictive`` check is available: two blocked folds (the window's halves), each class
fitted on one half and scored on the other (mean one-step log-likelihood per sample).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from eegctl.simulate.oscillator import OscillatorSDE, monomials_2d

from .basis import polyval
from .lasso_cv import solve_lstsq
from .oscillator import SIM_BURN_IN, simulate_observed
from .oscillator_aux import design

__all__ = ["OscillatorCheckable", "one_step_gaussian", "one_step_gaussians", "gaussian_loglik", "loglik_1d"]

PREDICTOR_TERMS = monomials_2d(3)
PREDICTOR_SAMPLES = 8192


def gaussian_loglik(resid: np.ndarray, var: float) -> np.ndarray:
    """Gaussian log-density of residuals with variance ``var``."""
    var = max(float(var), 1e-300)
    return -0.5 * (np.log(2 * math.pi * var) + resid**2 / var)


def _lag_design(x: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Design (rows t = 1..n-2) of (x_t, (x_t - x_{t-1}) / dt) and the targets x_{t+1}."""
    x0, xm = x[..., 1:-1], x[..., :-2]
    return design(PREDICTOR_TERMS, x0, (x0 - xm) / dt), np.ravel(x[..., 2:])


def one_step_gaussian(model: OscillatorSDE, dt: float, block_size: int, rng: np.random.Generator,
                      *, x0: float = 0.0, v0: float = 0.0) -> tuple[np.ndarray, float]:
    """The model's one-step predictor: coefficients over :data:`PREDICTOR_TERMS` of
    ``(x_t, (x_t - x_{t-1})/dt)`` and the residual variance, from simulated paths."""
    ((coef, var),) = one_step_gaussians([model], dt, block_size, rng, x0=np.array([x0]))
    return coef, var


def one_step_gaussians(models: list[OscillatorSDE], dt: float, block_size: int, rng: np.random.Generator,
                       *, x0: np.ndarray | None = None) -> list[tuple[np.ndarray, float]]:
    """:func:`one_step_gaussian` of many models (same terms) in one vectorized simulation."""
    n_paths = 8
    n = PREDICTOR_SAMPLES // n_paths + SIM_BURN_IN
    force = np.repeat(np.stack([np.broadcast_to(m.force_coef, (len(m.force_terms),)) for m in models]), n_paths, 0)
    diff2 = np.repeat(np.stack([np.broadcast_to(m.diff2_coef, (len(m.diff2_terms),)) for m in models]), n_paths, 0)
    many = OscillatorSDE(force, models[0].force_terms, diff2, models[0].diff2_terms)
    start = np.repeat(np.zeros(len(models)) if x0 is None else np.asarray(x0, dtype=float), n_paths)
    sims = simulate_observed(many, start, 0.0, n, dt, rng, block_size=block_size, n_paths=force.shape[0])
    out = []
    for i in range(len(models)):
        part = sims[i * n_paths : (i + 1) * n_paths]
        part = part[np.all(np.isfinite(part), axis=1), SIM_BURN_IN:]
        if part.size == 0:
            out.append((np.zeros(len(PREDICTOR_TERMS)), float("inf")))
            continue
        a, y = _lag_design(part, dt)
        coef = solve_lstsq(a.T @ a, a.T @ y)
        out.append((coef, float(np.mean((y - a @ coef) ** 2))))
    return out


@dataclass(frozen=True, eq=False)
class OscillatorCheckable:
    """An identified :class:`OscillatorSDE` seen through the ``CheckableModel`` protocol.

    ``block_size``: how the data were sampled (used by :meth:`one_step_loglik`).
    """

    model: OscillatorSDE
    block_size: int = 1
    seed: int = 0
    model_class: str = field(default="oscillator", init=False)

    def simulate_observed(self, x_data: np.ndarray, dt: float, n_paths: int, rng: np.random.Generator,
                          *, block_size: int = 1) -> np.ndarray:
        """Paths of x, shape (n_paths, len(x_data)), from the data's initial state (x_0 and the
        finite-difference velocity of the first two samples), sampled as the data were."""
        x_data = np.asarray(x_data, dtype=float)
        v0 = (x_data[1] - x_data[0]) / dt if x_data.size > 1 else 0.0
        sims = simulate_observed(self.model, x_data[0], v0, x_data.size - 1, dt, rng,
                                 block_size=block_size, n_paths=n_paths)
        return np.concatenate([np.full((n_paths, 1), x_data[0]), sims], axis=1)

    def one_step_loglik(self, x: np.ndarray, dt: float) -> np.ndarray:
        """log p(x[t+1] | x[t], x[t-1]) of the model's Gaussian one-step transition, shape
        (len(x) - 1,): NaN for t = 0 (the velocity needs two samples)."""
        x = np.asarray(x, dtype=float)
        coef, var = one_step_gaussian(self.model, dt, self.block_size, np.random.default_rng(self.seed),
                                      x0=float(x[0]), v0=0.0)
        out = np.full(x.size - 1, np.nan)
        if x.size >= 3:
            a, y = _lag_design(x, dt)
            out[1:] = gaussian_loglik(y - a @ coef, var)
        return out


def loglik_1d(drift_map_coef: np.ndarray, diffusion_coef: np.ndarray, x_train: np.ndarray,
              x_test: np.ndarray, dt: float) -> float:
    """Mean held-out one-step log-likelihood of a 1-D model: mean ``x + dt * map(x)`` (its
    fitted lag-1 rate), variance the training residual variance of that predictor."""
    del diffusion_coef  # the residual variance is used: comparable to the oscillator's

    def resid(x: np.ndarray) -> np.ndarray:
        return x[1:] - x[:-1] - dt * polyval(drift_map_coef, x[:-1])

    var = float(np.mean(resid(x_train) ** 2))
    return float(np.mean(gaussian_loglik(resid(x_test), var)))
