"""``--model-class``: the oscillator fits of a recording's channels, the ``auto`` choice, and
the model checks of every fitted class.

Called by :mod:`eegctl.pipeline.identify` after the 1-D fits (which are always computed):
:func:`class_fields` returns, per channel, the extra :class:`~eegctl.results.identify.ChannelFit`
fields; :func:`check_classes` the checks of both classes' models.
"""

from __future__ import annotations

import logging
from typing import Any

import numpy as np
from threadpoolctl import threadpool_limits

from eegctl.evaluate.model_checks import OneDModel, run_checks_pairs
from eegctl.identify.model_select import choose_class, heldout_halves, heldout_scores
from eegctl.identify.oscillator import OscillatorIdentification, fit_oscillators
from eegctl.results.checks import ModelChecks
from eegctl.results.oscillator import Alternative, ClassSelection, OscillatorFit
from eegctl.seeds import channel_seed

from .eeg_config import EEGConfig

__all__ = ["check_classes", "class_fields"]

logger = logging.getLogger("eegctl")


def class_fields(series: dict[str, np.ndarray], dt: float, block_size: int, cfg: EEGConfig) -> dict[str, dict[str, Any]]:
    """Per channel, ``{"model_class", "oscillator", "selection", "alternatives"}`` for
    ``cfg.identify.model_class`` (empty for ``1d``)."""
    ic = cfg.identify
    if ic.model_class == "1d" or not series:
        return {}
    seeds: dict[str, Any] = {n: channel_seed(cfg.seed, n) for n in series}
    todo = dict(series)
    if ic.model_class == "auto":  # the held-out halves are fitted in the same (vectorized) call
        halves, half_seeds = heldout_halves(series, cfg.seed)
        todo.update(halves)
        seeds.update(half_seeds)
    every = fit_oscillators(todo, dt, block_size=block_size, random_state=seeds, degree=3, cv=ic.cv,
                            n_alphas=ic.n_alphas)
    fits = {n: every[n] for n in series}
    out: dict[str, dict[str, Any]] = {}
    for name, fit in fits.items():
        if isinstance(fit, OscillatorIdentification):
            out[name] = {"model_class": "oscillator", "oscillator": OscillatorFit.from_identification(fit)}
        else:
            logger.info("oscillator class not fitted for %s: %s", name, fit)
            out[name] = {"model_class": "1d"}
    if ic.model_class == "auto":
        scores = heldout_scores(series, dt, block_size=block_size, seed=cfg.seed, estimator=ic.estimator,
                                degree=ic.degree, half_fits=every)
        for name, sc in scores.items():
            kept, why = choose_class(sc) if "oscillator" in out[name] else ("1d", "the oscillator could not be fitted")
            loglik = {"1d": sc.one_d, "oscillator": sc.oscillator}
            other = "1d" if kept == "oscillator" else "oscillator"
            out[name].update(model_class=kept,
                             selection=ClassSelection(kept=kept, reason=why, heldout_loglik=loglik, method=sc.method),
                             alternatives={other: Alternative(model_class=other, heldout_loglik=loglik[other])})
    return out


def check_classes(models: dict[str, Any], series: dict[str, np.ndarray], dt: float, block_size: int, seed: int,
                  classes: dict[str, dict[str, Any]]) -> tuple[dict[str, ModelChecks], dict[str, ModelChecks]]:
    """The model checks of every channel's 1-D model (``models``: name -> fitted
    ``KramersMoyal``) and, where :func:`class_fields` fitted it (``classes``), of its
    oscillator, each class's predictive check scored against the other's model, in one pass
    (:func:`~eegctl.evaluate.model_checks.run_checks_pairs`: simulations batched per class,
    the oscillator's one-step predictor fitted on its checks' own paths). Streams of channel
    ``name``: ``channel_seed(seed, name).spawn(1)[0]`` (1-D; apart from the diagnostics') and
    ``.spawn(2)[1]`` (oscillator). Returns the checks of the 1-D models and of the oscillators."""
    if not models:
        return {}, {}
    from eegctl.identify.oscillator_model import OscillatorCheckable

    names = list(models)
    one_d = [OneDModel(tuple(models[n].drift_coef_), tuple(models[n].diffusion_coef_), block_size=block_size)
             for n in names]
    osc = [OscillatorCheckable(f.sde(), block_size=block_size, seed=seed)
           if (f := classes.get(n, {}).get("oscillator")) is not None else None for n in names]
    with threadpool_limits(limits=1, user_api="blas"):
        first, second = run_checks_pairs(one_d, osc, [series[n] for n in names], dt,
                                         [channel_seed(seed, n).spawn(1)[0] for n in names],
                                         [channel_seed(seed, n).spawn(2)[1] if o is not None else None
                                          for n, o in zip(names, osc, strict=True)],
                                         block_size=block_size, seed=seed)
    return (dict(zip(names, first, strict=True)),
            {n: c for n, c in zip(names, second, strict=True) if c is not None})
