"""Hidden-truth oscillators for the accuracy of the oscillator model class (issue 13, item 6).

Four systems with a rhythm near 1 Hz, each integrated by the stochastic Heun scheme (exact to
second order in the deterministic part for additive noise; plain Euler-Maruyama adds a spurious
negative damping ``k h`` to an oscillator, 8 % of the damped system's damping at 512 Hz) on its
own 2-D state at a fine step (independent of :class:`eegctl.simulate.oscillator.OscillatorSDE`'s
integrator), observed in its first coordinate and sampled at 16 Hz both directly (every 16th
sample of 256 Hz) and as means of 16 samples at 256 Hz (the EEG preprocessing):

- ``vdp-lienard``: ``x'' = mu (1 - x^2) x' - w0^2 x + sigma xi``, an exact member of the class;
- ``vdp-paper``: the paper's stochastic Van der Pol (METHOD.md section 5, noise on both
  coordinates), time-scaled by ``rate`` so that its cycle is near 1 Hz; not a member;
- ``stuart-landau``: ``dz = ((lam + i w) z - |z|^2 z) dt + sigma dW`` (complex W), observed
  ``Re z``; not a polynomial member in (x, x');
- ``damped``: ``x'' = -k x - c x' + sigma xi``, a member without a limit cycle.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

__all__ = ["TRUTHS", "Truth", "TruthSample", "heun_step", "sample_truth"]

FINE_HZ = 256
OUT_HZ = 16


@dataclass(frozen=True)
class Truth:
    """A hidden-truth system.

    ``drift(s)`` and ``noise(s)`` map the state (2, n_paths) to the drift and the diagonal
    noise amplitude; ``observe`` is the index of the observed coordinate and ``velocity``
    maps the state to x' (None where x is not differentiable). ``force``: F(x, v) for exact
    members, else None. ``limit_cycle``: whether the noise-free system has one.
    """

    name: str
    drift: Callable[[np.ndarray], np.ndarray]
    noise: np.ndarray
    x0: tuple[float, float]
    limit_cycle: bool
    natural_hz: float
    force: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None
    velocity: Callable[[np.ndarray], np.ndarray] | None = None
    damping_rate: float | None = None


def _vdp_lienard(mu: float = 1.0, f0: float = 1.0, sigma: float = 2.0) -> Truth:
    w2 = (2 * math.pi * f0) ** 2

    def drift(s: np.ndarray) -> np.ndarray:
        return np.stack([s[1], mu * (1 - s[0] ** 2) * s[1] - w2 * s[0]])

    return Truth("vdp-lienard", drift, np.array([0.0, sigma]), (2.0, 0.0), True, f0,
                 force=lambda x, v: mu * (1 - x**2) * v - w2 * x, velocity=lambda s: s[1])


def _vdp_paper(s1: float = 0.1, s2: float = 0.1, eps: float = 1.0, rate: float = 2 * math.pi) -> Truth:
    def drift(s: np.ndarray) -> np.ndarray:
        return rate * np.stack([-s[1], (s[1] - s[1] ** 3 / 3 + s[0]) / eps])

    noise = np.sqrt(rate) * np.array([s1, s2 / math.sqrt(eps)])
    # linearization of x'' = rate^2 (x' / rate - (x'/rate)^3 / 3 - x) / eps at the origin
    return Truth("vdp-paper", drift, noise, (2.0, 0.0), True, rate / math.sqrt(eps) / (2 * math.pi))


def _stuart_landau(lam: float = 1.0, f0: float = 1.0, sigma: float = 0.5) -> Truth:
    w = 2 * math.pi * f0

    def drift(s: np.ndarray) -> np.ndarray:
        r2 = s[0] ** 2 + s[1] ** 2
        return np.stack([(lam - r2) * s[0] - w * s[1], w * s[0] + (lam - r2) * s[1]])

    return Truth("stuart-landau", drift, np.array([sigma, sigma]), (1.0, 0.0), True, f0)


def _damped(f0: float = 1.0, c: float = 1.0, sigma: float = 1.0) -> Truth:
    k = (2 * math.pi * f0) ** 2

    def drift(s: np.ndarray) -> np.ndarray:
        return np.stack([s[1], -k * s[0] - c * s[1]])

    return Truth("damped", drift, np.array([0.0, sigma]), (0.0, 0.0), False, f0,
                 force=lambda x, v: -k * x - c * v, velocity=lambda s: s[1], damping_rate=c / 2)


TRUTHS: dict[str, Truth] = {t.name: t for t in (_vdp_lienard(), _vdp_paper(), _stuart_landau(), _damped())}


def heun_step(drift: Callable[[np.ndarray], np.ndarray], s: np.ndarray, h: float,
              dw: np.ndarray | float) -> np.ndarray:
    """One stochastic Heun step for additive noise ``dw`` (already scaled)."""
    f0 = drift(s)
    pred = s + f0 * h + dw
    return s + 0.5 * (f0 + drift(pred)) * h + dw


@dataclass(frozen=True)
class TruthSample:
    """Observed series of ``n_paths`` paths at 16 Hz: ``direct`` (every 16th 256 Hz sample),
    ``block`` (means of 16), shapes (n_paths, n); ``v_direct``: the true x' at the direct
    samples (None when x is not differentiable)."""

    direct: np.ndarray
    block: np.ndarray
    v_direct: np.ndarray | None
    dt: float


def sample_truth(truth: Truth, n: int, n_paths: int, rng: np.random.Generator, *,
                 substeps: int = 2, burn_in: float = 20.0) -> TruthSample:
    """Simulate ``truth`` (stochastic Heun at 1 / (256 substeps) s, after ``burn_in`` s) and
    sample it at 16 Hz both ways."""
    h = 1.0 / (FINE_HZ * substeps)
    s = np.repeat(np.asarray(truth.x0, dtype=float)[:, None], n_paths, axis=1)
    s = s + 0.1 * rng.standard_normal(s.shape)
    amp = truth.noise[:, None] * math.sqrt(h)
    for _ in range(int(burn_in * FINE_HZ * substeps)):
        s = heun_step(truth.drift, s, h, amp * rng.standard_normal(s.shape))
    ratio = FINE_HZ // OUT_HZ
    direct = np.empty((n, n_paths))
    block = np.empty((n, n_paths))
    vel = np.empty((n, n_paths)) if truth.velocity is not None else None
    for i in range(n):
        acc = np.zeros(n_paths)
        for j in range(ratio):
            if j == 0:
                direct[i] = s[0]
                if vel is not None and truth.velocity is not None:
                    vel[i] = truth.velocity(s)
            acc += s[0]
            for _ in range(substeps):
                s = heun_step(truth.drift, s, h, amp * rng.standard_normal(s.shape))
        block[i] = acc / ratio
    return TruthSample(direct=direct.T.copy(), block=block.T.copy(),
                       v_direct=None if vel is None else vel.T.copy(), dt=1.0 / OUT_HZ)
