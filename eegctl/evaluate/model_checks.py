"""Model checks on the recording, for every model class (issue 13, item 1).

Every class is checked through one protocol, :class:`CheckableModel` (the 1-D Kramers-Moyal
SDE through :class:`OneDModel`; the oscillator class through its own adapter), by
:func:`run_checks`: the spectrum (:mod:`.spectrum_check`), the one-step predictive
log-likelihood against white-noise / AR(1) / AR(2) baselines (:mod:`.predictive_check`), the
Markov test and the Pawula check (:mod:`.langevin_checks`), and, for the 1-D class, the
binned conditional moments of the Langevin approach's standard figure.

Cost: one simulation of ``n_paths`` paths per model, one step per observed sample
(:func:`eegctl.evaluate.block_simulation.simulate_blocks` for the 1-D class, the oscillator's
substeps for the other); :func:`run_checks_many` simulates all models of a class that offers
``simulate_many`` (both classes do) in one vectorized run, which is what keeps the checks of 23
channels cheap. The oscillator's one-step transition needs a simulation of its own; the
pipeline computes it once for all channels
(:meth:`eegctl.identify.oscillator_model.OscillatorCheckable.with_predictors`), so that both
classes' predictive checks use it without simulating again.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from eegctl.identify.simulation import path_bound
from eegctl.seeds import RandomState, spawn

from .block_simulation import simulate_blocks
from .check_types import ModelChecks
from .langevin_checks import N_BOOT, block_weights, conditional_moments, markov_check, pawula_check
from .predictive_check import predictive_baselines, predictive_check
from .spectrum_check import segment_length, spectrum_check, welch_psd

__all__ = ["CheckableModel", "OneDModel", "run_checks", "run_checks_many", "run_checks_pairs", "N_PATHS"]

N_PATHS = 12
_VAR_FLOOR = 1e-8  # x the data's increment variance


@runtime_checkable
class CheckableModel(Protocol):
    """What the checks need of a fitted model of one observed series."""

    @property
    def model_class(self) -> str:
        """``"1d"`` or ``"oscillator"`` (a plain attribute or dataclass field satisfies it)."""
        ...

    def simulate_observed(self, x_data: np.ndarray, dt: float, n_paths: int, rng: np.random.Generator, *,
                          block_size: int = 1) -> np.ndarray:
        """Paths of the observed x, shape (n_paths, len(x_data)), at step dt, started from the
        data's initial state, with stable substeps. block_size > 1: observed as block averages
        of block_size native samples, as the data were made."""
        ...

    def one_step_loglik(self, x: np.ndarray, dt: float) -> np.ndarray:
        """log p(x[t+1] | past) for each transition t (shape (len(x) - 1,); NaN where the past
        is too short), the model's Gaussian one-step transition."""
        ...


@dataclass(frozen=True)
class OneDModel:
    """The 1-D SDE ``dX = f(X) dt + g(X) dW`` (polynomials in x) as a :class:`CheckableModel`.

    Attributes
    ----------
    drift_coef, diffusion_coef : tuple of float
        Coefficients of f and g^2 in ``1, x, x^2, ...`` (g^2 clipped at 0 where negative).
    block_size : int
        Native samples averaged per observed sample of the series it models (the one-step
        transition of :meth:`one_step_loglik` is that of the block averages).
    """

    drift_coef: tuple[float, ...]
    diffusion_coef: tuple[float, ...]
    block_size: int = 1
    model_class: str = "1d"

    @property
    def n_params(self) -> int:
        return len(self.drift_coef) + len(self.diffusion_coef)

    def simulate_observed(self, x_data: np.ndarray, dt: float, n_paths: int, rng: np.random.Generator, *,
                          block_size: int = 1) -> np.ndarray:
        """Paths by the local-linearization scheme per observed sample, with the block average
        drawn jointly with the end state when ``block_size > 1``
        (:func:`~eegctl.evaluate.block_simulation.simulate_blocks`)."""
        (paths,) = OneDModel.simulate_many([self], [x_data], dt, n_paths, [rng], block_size=block_size)
        return paths

    @staticmethod
    def simulate_many(models: Sequence[OneDModel], xs: Sequence[np.ndarray], dt: float, n_paths: int,
                      rngs: Sequence[np.random.Generator], *, block_size: int = 1) -> list[np.ndarray]:
        """:meth:`simulate_observed` of several models in one vectorized run (series of one
        length n); model m gets exactly its own ``simulate_observed(..., rngs[m])``."""
        n = len(xs[0])
        width = max(max(len(m.drift_coef), len(m.diffusion_coef)) for m in models)

        def rows(cs: list[tuple[float, ...]]) -> np.ndarray:
            return np.repeat(np.array([np.pad(np.asarray(c, float), (0, width - len(c))) for c in cs]), n_paths, axis=0)

        xi = np.concatenate([g.standard_normal((n, 2, n_paths)) for g in rngs], axis=2)
        x0 = np.repeat([float(x[0]) for x in xs], n_paths)
        bound = np.repeat([path_bound(np.asarray(x, float)) for x in xs], n_paths)
        paths = simulate_blocks(rows([m.drift_coef for m in models]), rows([m.diffusion_coef for m in models]),
                                x0, dt, xi, averaged=block_size > 1, bound=bound)
        return [paths[k * n_paths:(k + 1) * n_paths] for k in range(len(models))]

    def one_step_loglik(self, x: np.ndarray, dt: float) -> np.ndarray:
        """Gaussian one-step transition ``x[t] -> x[t+1]`` of the model linearized at ``x[t]``
        (``J = f'(x[t])``, ``z = -J dt``, floored at 1e-3: no local restoring force is treated
        as a vanishing one).

        Point samples (``block_size == 1``): the local-linearization transition, mean
        ``x + f dt phi1(-z)``, variance ``g^2 dt phi1(-2z)``. Block averages: the stationary
        Gaussian law of successive time averages of the linearized (Ornstein-Uhlenbeck) process
        given the current one, ``rho = (1 - e^-z)^2 / (2 (z - 1 + e^-z))``, mean
        ``x + (1 - rho) f dt / z``, variance ``g^2 dt (z - 1 + e^-z) / z^3 (1 - rho^2)`` (for
        Brownian motion: mean ``x + 2/3 f dt``, variance ``2/3 g^2 dt``).
        """
        x = np.asarray(x, dtype=float)
        x0, x1 = x[:-1], x[1:]
        fc = np.asarray(self.drift_coef, dtype=float)
        f = np.polyval(fc[::-1], x0)
        df = np.polyval((fc[1:] * np.arange(1, fc.size))[::-1], x0) if fc.size > 1 else np.zeros_like(x0)
        g2dt = np.maximum(np.polyval(np.asarray(self.diffusion_coef, float)[::-1], x0), 0.0) * dt
        z = np.maximum(-df * dt, 1e-3)
        if self.block_size > 1:
            q = -np.expm1(-z)
            d = z - q
            rho = q * q / (2.0 * d)
            mean = x0 + (1.0 - rho) * f * dt / z
            var = g2dt * d / z**3 * (1.0 - rho * rho)
        else:
            mean = x0 + f * dt * (-np.expm1(-z) / z)
            var = g2dt * (-np.expm1(-2.0 * z) / (2.0 * z))
        # where g^2 <= 0 the model allows no move: floor far below the data's increment variance
        var = np.maximum(var, _VAR_FLOOR * max(float(np.var(np.diff(x))), np.finfo(float).tiny))
        return -0.5 * (np.log(2 * np.pi * var) + (x1 - mean) ** 2 / var)


def _order(model: CheckableModel) -> int:
    return 1 if model.model_class == "1d" else 2


def _finish(model: CheckableModel, x: np.ndarray, dt: float, paths: np.ndarray, rng: np.random.Generator,
            model_ll: np.ndarray, other: tuple[str, np.ndarray] | None, seed: int | None,
            psd: tuple[np.ndarray, ...] | None, baselines: tuple[np.ndarray, ...]) -> ModelChecks:
    order = _order(model)
    weights = block_weights(x.size - 1, rng, N_BOOT)  # one bootstrap for Pawula and the moments
    moments = None
    if isinstance(model, OneDModel):
        moments = conditional_moments(x, dt, model.drift_coef, model.diffusion_coef, rng, weights=weights)
    return ModelChecks(
        model_class=model.model_class,
        spectrum=spectrum_check(x, paths, dt, psd=psd),  # type: ignore[arg-type]
        predictive=predictive_check(x, model_ll, other_ll=None if other is None else other[1],
                                    other_class=None if other is None else other[0],
                                    n_params=int(getattr(model, "n_params", 8)), baselines=baselines),
        markov=markov_check(x, paths, order=order),
        pawula=pawula_check(x, rng, order=order, weights=weights),
        moments=moments,
        seed=seed,
    )


def run_checks(model: CheckableModel, x: np.ndarray, dt: float, rng: RandomState, *, block_size: int,
               other: CheckableModel | None = None, n_paths: int = N_PATHS, seed: int | None = None) -> ModelChecks:
    """Check one fitted model against the series it was fitted to.

    Parameters
    ----------
    model : CheckableModel
    x : ndarray, shape (n,)
        The observed series (the channel's window), spacing ``dt`` s.
    dt : float
        Sampling interval, s.
    rng : int, SeedSequence, Generator or None
        Source of the simulations and bootstraps.
    block_size : int
        Native samples averaged per observed sample (the downsampling factor).
    other : CheckableModel, optional
        The other model class fitted to the same series (scored in the predictive check).
    n_paths : int
        Simulated paths for the spectrum band and the Markov calibration.
    seed : int, optional
        Recorded in the result (the run's seed the stream came from).

    Returns
    -------
    ModelChecks
    """
    return run_checks_many([model], [x], dt, [rng], block_size=block_size,
                           others=None if other is None else [other], n_paths=n_paths, seed=seed)[0]


def run_checks_many(models: Sequence[CheckableModel], xs: Sequence[np.ndarray], dt: float,
                    rngs: Sequence[RandomState], *, block_size: int,
                    others: Sequence[CheckableModel | None] | None = None, n_paths: int = N_PATHS,
                    seed: int | None = None) -> list[ModelChecks]:
    """:func:`run_checks` for several models (e.g. all channels), with the simulations of the
    models of one class batched when the class offers ``simulate_many`` (as
    :class:`OneDModel` and :class:`~eegctl.identify.oscillator_model.OscillatorCheckable` do)
    and their series have one length. Model m gets exactly ``run_checks(models[m], xs[m], dt,
    rngs[m])``."""
    checked = _check([list(models)], xs, dt, [list(rngs)], block_size, n_paths, seed, others)
    return [c for c in checked[0] if c is not None]


def run_checks_pairs(first: Sequence[CheckableModel], second: Sequence[CheckableModel | None],
                     xs: Sequence[np.ndarray], dt: float, rngs_first: Sequence[RandomState],
                     rngs_second: Sequence[RandomState | None], *, block_size: int, n_paths: int = N_PATHS,
                     seed: int | None = None) -> tuple[list[ModelChecks], list[ModelChecks | None]]:
    """The checks of two classes' models of the same series (``first[m]`` and ``second[m]`` of
    ``xs[m]``; ``second[m]`` None where that class was not fitted), each class's predictive
    check scored against the other's model: ``run_checks_many(first, ..., others=second)`` and
    ``run_checks_many(second, ..., others=first)`` in one pass, the data's PSD, the predictive
    baselines and every model's one-step log-likelihood computed once per series.

    A model that can fit its one-step predictor on its own simulated paths (``with_paths``,
    as :class:`~eegctl.identify.oscillator_model.OscillatorCheckable`) gets it from the paths
    of its checks before any likelihood is computed, in both calls alike."""
    firsts, seconds = _check([list(first), list(second)], xs, dt, [list(rngs_first), list(rngs_second)],
                             block_size, n_paths, seed, None)
    return [c for c in firsts if c is not None], seconds


def _check(classes: list[list], xs: Sequence[np.ndarray], dt: float, rngs: list[list], block_size: int,
           n_paths: int, seed: int | None, others: Sequence[CheckableModel | None] | None,
           ) -> list[list[ModelChecks | None]]:
    """The checks of ``classes[c][m]`` (None: nothing to check) on ``xs[m]``; with two classes
    each is scored against the other's model of the series, with one against ``others[m]``."""
    xs = [np.asarray(x, dtype=float) for x in xs]
    gens: list[list] = []
    paths: list[list] = []
    for c, models in enumerate(classes):
        todo = [m for m, model in enumerate(models) if model is not None]
        streams = dict(zip(todo, (spawn(r, 2) for r in spawn([rngs[c][m] for m in todo], len(todo))), strict=True))
        gens.append([streams.get(m) for m in range(len(models))])  # (simulation, the rest) per model
        sims = _simulate([models[m] for m in todo], [xs[m] for m in todo], dt, n_paths,
                         [streams[m][0] for m in todo], block_size)
        paths.append([None] * len(models))
        for m, p in zip(todo, sims, strict=True):
            paths[c][m] = p
            adopt = getattr(models[m], "with_paths", None)
            if adopt is not None:  # its one-step predictor from these paths
                models[m] = adopt(p, dt)
    empty = np.empty(0)
    lls = [[empty if model is None else model.one_step_loglik(x, dt) for model, x in zip(models, xs, strict=True)]
           for models in classes]
    psds = _welch_all(xs, paths, dt)
    baselines = [predictive_baselines(x) if any(models[m] is not None for models in classes) else ()
                 for m, x in enumerate(xs)]
    out: list[list[ModelChecks | None]] = []
    for c, models in enumerate(classes):
        row: list[ModelChecks | None] = []
        for m, model in enumerate(models):
            if model is None:
                row.append(None)
                continue
            other: tuple[str, np.ndarray] | None = None
            if len(classes) == 2 and classes[1 - c][m] is not None:
                other = (classes[1 - c][m].model_class, lls[1 - c][m])
            elif len(classes) == 1 and others is not None and others[m] is not None:
                other = (others[m].model_class, others[m].one_step_loglik(xs[m], dt))  # type: ignore[union-attr]
            row.append(_finish(model, xs[m], dt, paths[c][m], gens[c][m][1], lls[c][m], other, seed,
                               None if psds is None else (psds[0], psds[1][m], psds[2][c][m]),
                               baselines[m]))
        out.append(row)
    return out


def _simulate(models: list, xs: list[np.ndarray], dt: float, n_paths: int, gens: list[np.random.Generator],
              block_size: int) -> list[np.ndarray]:
    """Each model's paths, the models of one class that offers ``simulate_many`` in one run."""
    paths: list[np.ndarray | None] = [None] * len(models)
    by_type: dict[type, list[int]] = {}
    for m, model in enumerate(models):
        by_type.setdefault(type(model), []).append(m)
    for cls, idx in by_type.items():
        many = getattr(cls, "simulate_many", None)
        if many is not None and len(idx) > 1 and len({xs[m].size for m in idx}) == 1:
            sims = many([models[m] for m in idx], [xs[m] for m in idx], dt, n_paths, [gens[m] for m in idx],
                        block_size=block_size)
            for m, p in zip(idx, sims, strict=True):
                paths[m] = p
        else:
            for m in idx:
                paths[m] = models[m].simulate_observed(xs[m], dt, n_paths, gens[m], block_size=block_size)
    return paths  # type: ignore[return-value]


def _welch_all(xs: list[np.ndarray], paths: list[list], dt: float) -> tuple | None:
    """Welch PSDs of all series and of every class's paths, in one call (per-call overhead
    paid once; rows series by series, each followed by its paths): ``(freqs, PSD of series m,
    [class][m] PSDs of its paths)``; None when the series differ in length (the spectrum
    check computes its own)."""
    n = xs[0].size
    if any(x.size != n for x in xs):
        return None
    rows = []
    for m, x in enumerate(xs):
        rows.append(x[None, :])
        rows += [np.where(np.all(np.isfinite(p), axis=1)[:, None], p, 0.0)
                 for p in (per_class[m] for per_class in paths) if p is not None]
    freqs, psd = welch_psd(np.vstack(rows), dt, segment_length(n))
    data = []
    out: list[list] = [[None] * len(xs) for _ in paths]
    start = 0
    for m in range(len(xs)):
        data.append(psd[start])
        start += 1
        for c, per_class in enumerate(paths):
            if per_class[m] is not None:
                out[c][m] = psd[start:start + per_class[m].shape[0]]
                start += per_class[m].shape[0]
    return freqs, data, out
