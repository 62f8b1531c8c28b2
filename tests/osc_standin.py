"""A minimal stand-in for ``eegctl.simulate.oscillator.OscillatorSDE`` (INTERFACE_13.md section 1).

Used by the oscillator-control tests until the oscillator class lands (then
:func:`oscillator_class` returns the real one). Van der Pol in Liénard form with velocity noise,
``dx = v dt, dv = (mu (1 - x^2) v - w^2 x + b u) dt + sigma dW``, is an exact member.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class StandInOscillatorSDE:
    """``dx = v dt, dv = (F(x, v) + b u) dt + G(x, v) dW`` with polynomial F and G^2 (Euler substeps)."""

    force_coef: np.ndarray
    force_terms: tuple[tuple[int, int], ...]
    diff2_coef: np.ndarray
    diff2_terms: tuple[tuple[int, int], ...]
    input_gain: float = 1.0

    @staticmethod
    def _poly(coef, terms, x, v):
        x, v = np.asarray(x, dtype=float), np.asarray(v, dtype=float)
        out = np.zeros(np.broadcast_shapes(x.shape, v.shape))
        for c, (px, pv) in zip(coef, terms, strict=True):
            out = out + c * x**px * v**pv
        return out

    def force(self, x, v) -> np.ndarray:
        return self._poly(self.force_coef, self.force_terms, x, v)

    def diff2(self, x, v) -> np.ndarray:
        return self._poly(self.diff2_coef, self.diff2_terms, x, v)

    def term_names(self) -> tuple[list[str], list[str]]:
        def name(px, pv):
            parts = [f"x^{px}" if px > 1 else "x"] * (px > 0) + [f"v^{pv}" if pv > 1 else "v"] * (pv > 0)
            return " ".join(parts) or "1"
        return [name(*t) for t in self.force_terms], [name(*t) for t in self.diff2_terms]

    def simulate(self, x0, v0, n_steps, dt, rng, *, n_paths=1, substeps=None, u=None, noise=None):
        m = int(substeps) if substeps is not None else max(1, int(np.ceil(dt / 0.002)))
        h = dt / m
        x = np.broadcast_to(np.asarray(x0, dtype=float), (n_paths,)).copy()
        v = np.broadcast_to(np.asarray(v0, dtype=float), (n_paths,)).copy()
        if noise is None:
            noise = np.random.default_rng(rng).standard_normal((n_steps, n_paths))
        xs, vs = np.empty((n_steps + 1, n_paths)), np.empty((n_steps + 1, n_paths))
        xs[0], vs[0] = x, v
        for i in range(n_steps):
            ui = 0.0 if u is None else np.asarray(u, dtype=float)[i]
            dw = np.asarray(noise, dtype=float)[i] * np.sqrt(dt) / m  # the step's draw spread over its substeps
            for _ in range(m):
                g = np.sqrt(np.clip(self.diff2(x, v), 0.0, None))
                x, v = x + v * h, v + (self.force(x, v) + self.input_gain * ui) * h + g * dw
            xs[i + 1], vs[i + 1] = x, v
        return xs, vs


def vdp_lienard(mu: float = 1.0, omega: float = 1.0, sigma: float = 0.3, b: float = 1.0, *, multiplicative: bool = False):
    """Van der Pol in Liénard form with velocity noise (sigma^2 constant, or sigma^2 (1 + x^2))."""
    cls = oscillator_class()
    force = cls(np.array([-omega**2, mu, -mu]), ((1, 0), (0, 1), (2, 1)),
                np.array([sigma**2, sigma**2]) if multiplicative else np.array([sigma**2]),
                ((0, 0), (2, 0)) if multiplicative else ((0, 0),), input_gain=b)
    return force


def oscillator_class():
    """The package's OscillatorSDE when it exists, else the stand-in."""
    try:
        from eegctl.simulate.oscillator import OscillatorSDE
    except ImportError:
        return StandInOscillatorSDE
    return OscillatorSDE
