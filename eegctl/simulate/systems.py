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
    drift_coef : sequence of float, or array_like of shape (n_paths, n_coef)
        Coefficients of f in the monomial basis [1, x, x^2, ...]. A 2-D array gives every
        path its own polynomial (row ``p`` for path ``p``): one vectorized simulation of many
        identified models (e.g. all channels of a recording).
    diffusion_coef : sequence of float, or array_like of shape (n_paths, n_coef)
        Coefficients of g^2 in the same basis (per path if 2-D). Where g^2 < 0 it is clipped
        at 0 (see :meth:`clipped`).

    Notes
    -----
    1-D coefficients are stored as tuples of float, 2-D ones as tuples of row tuples. With
    per-path coefficients, ``f``, ``g2``, ``drift`` and ``diffusion`` take ``x`` whose first
    axis is the path axis (``(n_paths,)`` or ``(n_paths, 1)``).
    """

    drift_coef: tuple
    diffusion_coef: tuple
    n_dim: int = field(default=1, init=False)
    _drift_terms: tuple = field(default=(), init=False, repr=False, compare=False)
    _diffusion_terms: tuple = field(default=(), init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        arrays = []
        for name in ("drift_coef", "diffusion_coef"):
            a = np.asarray(getattr(self, name), dtype=float)
            if a.ndim not in (1, 2) or a.shape[-1] == 0:
                raise ValueError(
                    f"{name} must be a sequence of coefficients or an (n_paths, n_coef) array, "
                    f"got shape {a.shape}"
                )
            value = tuple(float(c) for c in a) if a.ndim == 1 else tuple(
                tuple(float(c) for c in row) for row in a
            )
            object.__setattr__(self, name, value)
            arrays.append(a)
        rows = {a.shape[0] for a in arrays if a.ndim == 2}
        if len(rows) > 1:
            raise ValueError(f"per-path drift and diffusion coefficients differ in rows: {rows}")
        # Horner terms, highest power first: floats, or (n_paths, 1) columns for per-path rows
        object.__setattr__(self, "_drift_terms", self._terms(arrays[0]))
        object.__setattr__(self, "_diffusion_terms", self._terms(arrays[1]))

    @property
    def n_paths(self) -> int | None:
        """Number of per-path polynomials, or None for one polynomial shared by all paths."""
        for c in (self.drift_coef, self.diffusion_coef):
            if c and isinstance(c[0], tuple):
                return len(c)
        return None

    @staticmethod
    def _terms(a: np.ndarray) -> tuple:
        if a.ndim == 1:
            return tuple(float(c) for c in a[::-1])
        return tuple(np.ascontiguousarray(a[:, k : k + 1]) for k in range(a.shape[1] - 1, -1, -1))

    @staticmethod
    def _horner(terms: tuple, x: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """``sum c_k x^k`` by Horner into ``out`` (allocated if None); ``terms`` highest first."""
        if out is None:
            out = np.empty(np.broadcast_shapes(x.shape, np.shape(terms[0])), dtype=float)
        out[...] = terms[0]
        for c in terms[1:]:
            out *= x
            out += c
        return out

    def _eval(self, terms: tuple, x) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        if isinstance(terms[0], np.ndarray):  # per-path: path axis first
            n = terms[0].shape[0]
            if x.ndim == 0 or x.shape[0] != n:
                raise ValueError(f"x must have n_paths={n} rows for per-path coefficients")
            terms = tuple(c.reshape((n,) + (1,) * (x.ndim - 1)) for c in terms)
        return self._horner(terms, x)

    @staticmethod
    def _poly(coef: tuple[float, ...], x: np.ndarray) -> np.ndarray:
        # Horner, highest power first (shared 1-D coefficients)
        out = np.zeros_like(x, dtype=float)
        for c in reversed(coef):
            out = out * x + c
        return out

    def f(self, x: np.ndarray) -> np.ndarray:
        """Drift f(x), elementwise."""
        return self._eval(self._drift_terms, x)

    def g2(self, x: np.ndarray) -> np.ndarray:
        """Unclipped g^2(x), elementwise (may be negative)."""
        return self._eval(self._diffusion_terms, x)

    def clipped(self, x: np.ndarray) -> np.ndarray:
        """Boolean mask of states where g^2 < 0 was clipped at 0."""
        return self.g2(x) < 0

    def drift(self, x: np.ndarray, u: np.ndarray | None) -> np.ndarray:
        f = self.f(x)
        return f if u is None else f + u

    def diffusion(self, x: np.ndarray) -> np.ndarray:
        return np.sqrt(np.clip(self.g2(x), 0.0, None))

    def em_step_inplace(
        self,
        x: np.ndarray,
        u: np.ndarray | None,
        h: float,
        dw: np.ndarray,
        noise: np.ndarray,
        buf: np.ndarray,
    ) -> None:
        """One Euler-Maruyama step of length ``h`` in place, without allocating.

        ``x`` (n_paths, 1) is advanced; ``noise`` receives ``g(x) dw``; ``buf`` is scratch of
        the same shape. Same arithmetic (and results) as :func:`eegctl.simulate.sde.em_step`.
        """
        g = self._horner(self._diffusion_terms, x, buf)
        np.maximum(g, 0.0, out=g)
        np.sqrt(g, out=g)
        np.multiply(g, dw, out=noise)
        f = self._horner(self._drift_terms, x, buf)
        if u is not None:
            f += u
        f *= h
        x += f
        x += noise
