"""Oscillator plants with a known truth for the oscillator-control tests (importable as ``tests.osc_helpers``)."""

from __future__ import annotations

import numpy as np

from eegctl.simulate.oscillator import OscillatorSDE


def vdp_lienard(mu: float = 1.0, omega: float = 1.0, sigma: float = 0.3, b: float = 1.0, *,
                multiplicative: bool = False) -> OscillatorSDE:
    """Van der Pol in Liénard form with velocity noise, an exact member of the oscillator class:
    ``dv = (mu (1 - x^2) v - omega^2 x + b u) dt + G dW`` with ``G^2 = sigma^2`` or ``sigma^2 (1 + x^2)``."""
    diff2 = (np.array([sigma**2, sigma**2]), ((0, 0), (2, 0))) if multiplicative else (np.array([sigma**2]), ((0, 0),))
    return OscillatorSDE(np.array([-omega**2, mu, -mu]), ((1, 0), (0, 1), (2, 1)), *diff2, input_gain=b)
