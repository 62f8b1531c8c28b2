"""SDE systems: the controlled stochastic Van der Pol oscillator and polynomial 1-D SDEs.

Both follow the :class:`eegctl.simulate.sde.SDESystem` protocol.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["VanDerPol", "PolynomialSDE"]


@dataclass(frozen=True)
class VanDerPol:
    """Controlled stochastic Van der Pol oscillator (METHOD.md section 5).

    ``dx = (-y + u1) dt + s1 dW1``,
    ``dy = ((1/eps)(y - y^3/3 + x) + u2) dt + (s2/sqrt(eps)) dW2``.
    With ``multiplicative=True`` the noise terms are ``s1 x dW1`` and
    ``(s2/sqrt(eps)) y dW2``.
    """

    s1: float = 0.1
    s2: float = 0.1
    eps: float = 1.0
    multiplicative: bool = False
    n_dim: int = field(default=2, init=False)

    def drift(self, x: np.ndarray, u: np.ndarray | None) -> np.ndarray:
        xx, yy = x[:, 0], x[:, 1]
        f = np.empty_like(x)
        f[:, 0] = -yy
        f[:, 1] = (yy - yy**3 / 3.0 + xx) / self.eps
        if u is not None:
            f = f + u
        return f

    def noise_scale(self) -> np.ndarray:
        """Constant factors (s1, s2/sqrt(eps)) of the two noise terms."""
        return np.array([self.s1, self.s2 / np.sqrt(self.eps)])

    def diffusion(self, x: np.ndarray) -> np.ndarray:
        scale = self.noise_scale()
        if self.multiplicative:
            return x * scale
        return np.broadcast_to(scale, x.shape)


@dataclass(frozen=True)
class PolynomialSDE:
    """1-D SDE ``dX = (f(X) + u) dt + g(X) dW`` with polynomial f and g^2.

    Parameters
    ----------
    drift_coef : sequence of float
        Coefficients of f in the monomial basis [1, x, x^2, ...].
    diffusion_coef : sequence of float
        Coefficients of g^2 in the same basis. Where g^2 < 0 it is clipped at 0
        (see :meth:`clipped`).
    """

    drift_coef: tuple[float, ...]
    diffusion_coef: tuple[float, ...]
    n_dim: int = field(default=1, init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "drift_coef", tuple(float(c) for c in self.drift_coef))
        object.__setattr__(self, "diffusion_coef", tuple(float(c) for c in self.diffusion_coef))

    @staticmethod
    def _poly(coef: tuple[float, ...], x: np.ndarray) -> np.ndarray:
        # Horner, highest power first
        out = np.zeros_like(x, dtype=float)
        for c in reversed(coef):
            out = out * x + c
        return out

    def f(self, x: np.ndarray) -> np.ndarray:
        """Drift f(x), elementwise."""
        return self._poly(self.drift_coef, np.asarray(x, dtype=float))

    def g2(self, x: np.ndarray) -> np.ndarray:
        """Unclipped g^2(x), elementwise (may be negative)."""
        return self._poly(self.diffusion_coef, np.asarray(x, dtype=float))

    def clipped(self, x: np.ndarray) -> np.ndarray:
        """Boolean mask of states where g^2 < 0 was clipped at 0."""
        return self.g2(x) < 0

    def drift(self, x: np.ndarray, u: np.ndarray | None) -> np.ndarray:
        f = self.f(x)
        return f if u is None else f + u

    def diffusion(self, x: np.ndarray) -> np.ndarray:
        return np.sqrt(np.clip(self.g2(x), 0.0, None))
