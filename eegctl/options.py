"""The enumerated options of eegctl, each defined once.

Library checks, configuration dataclasses and the CLI's choice types are all built from these
tuples, so a new estimator, noise mode or case is added in one place. This module imports
nothing, so the CLI can build its option types without loading any scientific library.
"""

from __future__ import annotations

__all__ = ["ESTIMATORS", "ESTIMATOR_LABELS", "MODEL_CLASSES", "NOISE_MODES", "NORMALIZATIONS", "SAMPLE_SEED", "VALIDATION_CASES",
           "VALIDATION_NOISE_MODES"]

ESTIMATORS = ("corrected", "paper")
"""Kramers-Moyal estimators: ``corrected`` (dt- and block-average-aware, the default) and
``paper`` (the naive method of the paper)."""

ESTIMATOR_LABELS = {"corrected": "corrected estimator", "paper": "naive estimator (the paper's method)"}
"""How reports and the CLI name each estimator: ``paper`` is the paper's *method* run by eegctl,
not the paper's published coefficients (those are labelled "paper, reported")."""

MODEL_CLASSES = ("1d", "oscillator", "auto")
"""Model classes per channel: ``1d`` (the paper's dX = f dt + g dW, the default), ``oscillator``
(dx = v dt, dv = F(x, v) dt + G dW: can carry a rhythm) and ``auto`` (both; keep the one with
the better held-out one-step prediction)."""

NOISE_MODES = ("causal", "oracle")
"""Controller noise modes: ``causal`` (what a device could run, the default) and ``oracle``
(the exact coming noise: the paper's idealization, simulation only)."""

VALIDATION_NOISE_MODES = (*NOISE_MODES, "both")
"""Noise modes of ``eegctl validate``: each mode alone, or both side by side (the default)."""

NORMALIZATIONS = ("minmax", "zscore", "none")
"""Per-channel normalizations of the analysis window (``minmax``: to [-0.5, 0.5])."""

VALIDATION_CASES = ("low-noise", "ngrc-vs-sngrc", "robustness", "multiplicative")
"""The stochastic Van der Pol cases of the paper (``pipelines/<case>.toml``)."""

SAMPLE_SEED = 2025
"""Default seed of the bundled synthetic recording (``eegctl sample-data --seed``; the
generator :mod:`eegctl.simulate.eeg_model` names it ``DEFAULT_SEED``)."""
