"""NG-RC feature map (Cheng, Gao, Duan 2025, arXiv 2505.09327, section 2; Gauthier et al. 2021).

For a state ``X_i`` in R^n the feature vector of step ``i`` is

``O_total,i = [O_lin, O_nonlin, O_u, O_n, (1)]`` with

- ``O_lin = (X_i, X_{i-1})`` (2n entries, current state first);
- ``O_nonlin``: all unique monomials of ``O_lin`` of order 2 then 3
  (``C(2n+1, 2)`` + ``C(2n+2, 3)`` entries, ordered as
  :func:`itertools.combinations_with_replacement`);
- ``O_u = u_i`` (n entries), the control/perturbation held over step i;
- ``O_n``: the noise increment of step i, ``g(X_i) dW_i`` (n entries; for state-dependent
  noise it carries the state factor), present only for the stochastic NG-RC;
- optionally a constant 1.

For n = 2: 4 + 10 + 20 = 34 state features, + 2 control + 2 noise (+ 1).
"""

from __future__ import annotations

from itertools import combinations_with_replacement
from math import comb

import numpy as np

__all__ = [
    "n_state_features", "n_features", "monomial_index", "StateFeatureMap", "state_features",
    "feature_names",
]


def n_state_features(n_dim: int) -> int:
    """Number of state features ``2n + C(2n+1, 2) + C(2n+2, 3)`` for state dimension n."""
    m = 2 * n_dim
    return m + comb(m + 1, 2) + comb(m + 2, 3)


def n_features(n_dim: int, *, noise_feature: bool = True, constant: bool = False) -> int:
    """Total feature count: state features + n (control) [+ n (noise)] [+ 1]."""
    return n_state_features(n_dim) + n_dim + (n_dim if noise_feature else 0) + int(constant)


def monomial_index(n_dim: int) -> tuple[np.ndarray, np.ndarray]:
    """Index arrays of the order-2 (shape (q, 2)) and order-3 (shape (c, 3)) monomials of O_lin."""
    m = 2 * n_dim
    quad = np.array(list(combinations_with_replacement(range(m), 2)), dtype=np.intp)
    cub = np.array(list(combinations_with_replacement(range(m), 3)), dtype=np.intp)
    return quad, cub


class StateFeatureMap:
    """The state part ``[O_lin, O_nonlin]`` of the feature vector for state dimension ``n_dim``.

    The monomial index arrays are built once, so a control loop can call the map every step
    (into a buffer it reuses). An order-3 monomial ``(a, b, c)`` is computed as the order-2
    monomial ``(a, b)`` times ``O_lin[c]``: the same product as ``O_lin[a] O_lin[b] O_lin[c]``.

    Attributes
    ----------
    n_dim : int
    n_features : int
        ``n_state_features(n_dim)``.
    """

    def __init__(self, n_dim: int) -> None:
        quad, cub = monomial_index(n_dim)
        position = {(int(a), int(b)): j for j, (a, b) in enumerate(quad)}
        self.n_dim = n_dim
        self.n_features = n_state_features(n_dim)
        self._qa, self._qb = quad[:, 0], quad[:, 1]
        self._cq = np.array([position[(int(a), int(b))] for a, b, _ in cub], dtype=np.intp)
        self._cl = cub[:, 2]

    def __call__(
        self, x_cur: np.ndarray, x_prev: np.ndarray, out: np.ndarray | None = None
    ) -> np.ndarray:
        """Features of ``X_i = x_cur`` and ``X_{i-1} = x_prev``.

        Parameters
        ----------
        x_cur, x_prev : ndarray, shape (..., n_dim)
            Any leading shape (samples, paths).
        out : ndarray, shape (..., n_features), optional
            Buffer to write into (a view works), else a new array.

        Returns
        -------
        ndarray, shape (..., n_features)
        """
        n, m = self.n_dim, 2 * self.n_dim
        if out is None:
            out = np.empty((*np.broadcast_shapes(x_cur.shape, x_prev.shape)[:-1], self.n_features))
        out[..., :n] = x_cur
        out[..., n:m] = x_prev
        lin = out[..., :m]
        quad = out[..., m : m + self._qa.size]
        np.multiply(lin[..., self._qa], lin[..., self._qb], out=quad)
        np.multiply(quad[..., self._cq], lin[..., self._cl], out=out[..., m + self._qa.size :])
        return out


def state_features(x_cur: np.ndarray, x_prev: np.ndarray) -> np.ndarray:
    """State part ``[O_lin, O_nonlin]`` of the feature vector (see :class:`StateFeatureMap`).

    Parameters
    ----------
    x_cur, x_prev : ndarray, shape (..., n_dim)
        ``X_i`` and ``X_{i-1}`` (any leading shape: samples, paths).

    Returns
    -------
    ndarray, shape (..., n_state_features(n_dim))
    """
    return StateFeatureMap(x_cur.shape[-1])(x_cur, x_prev)


def feature_names(
    n_dim: int, *, noise_feature: bool = True, constant: bool = False, names: list[str] | None = None
) -> list[str]:
    """Human-readable names of the features, in the order of the feature vector."""
    base = names or (["x", "y"] if n_dim == 2 else [f"x{j}" for j in range(n_dim)])
    lin = [f"{b}[i]" for b in base] + [f"{b}[i-1]" for b in base]
    quad_idx, cub_idx = monomial_index(n_dim)
    out = list(lin)
    out += ["*".join(lin[k] for k in row) for row in quad_idx]
    out += ["*".join(lin[k] for k in row) for row in cub_idx]
    out += [f"u_{b}[i]" for b in base]
    if noise_feature:
        out += [f"noise_{b}[i]" for b in base]
    if constant:
        out.append("1")
    return out
