"""The two-step inverse law's equation as a cubic in u, and its root on the cubic's monotone branch.

The law of :mod:`eegctl.control.oscillator` chooses u_i so that::

    R(u) = xhat_{i+2}(u) - xd_{i+2} - k (xhat_{i+1}(u) - xd_{i+1}) = 0,
    Xhat_{i+1}(u) = P + w_u u,   P = W_X O_X(X_i, X_{i-1}) + w_n On_i + c,
    xhat_{i+2}(u) = W_X[0] O_X(Xhat_{i+1}(u), X_i) + c_0.

The S-NGRC's state features are all monomials of degree <= 3 of ``(Xhat_{i+1}, X_i)``, and only
``Xhat_{i+1}`` depends on u, affinely; so R is exactly a cubic ``a0 + a1 u + a2 u^2 + a3 u^3``
(:class:`TwoStepCubic`). With ``z = (1, Xhat_{i+1}, X_i) = p + q u`` (q = (0, w_u, 0, 0), the same
for every state) and T the symmetric cubic form with ``T(z, z, z) = xhat_{i+2}``::

    a3 = T(q, q, q),  a2 = 3 T(p, q, q),  a1 = 3 T(p, p, q) - k w_u[0],
    a0 = xhat_{i+2}(0) - xd_{i+2} - k (P_x - xd_{i+1}).

**The root taken** (:func:`branch_root`). On the maximal interval through u = 0 on which R' keeps
the sign of R'(0) (the *monotone branch*, between the critical points of R nearest to 0 on each
side, or unbounded), more input moves x_{i+2} one way. Beyond it the cubic is the model's
extrapolation (more input moving x *back*), and a root there is no steering (identified models
with a stiff v^3 damping put one at |u| ~ 50 at 16 Hz). So, per lane:

- if R has a root on the branch (it has at most one) u is that root;
- else (the target is out of the model's two-step reach) u is the branch's end on the side toward
  the target: the critical point where |R| is smallest on the branch, the closest reachable
  x_{i+2}.

The root is found by Newton's method on the exact cubic inside a bracket on which R is monotone
and of one convexity (the branch split at R's inflection point when that lies between 0 and the
end), started from the bracket's end where ``R R'' > 0``: from there the iterates approach the
root from one side and never leave the bracket (a half-unbounded bracket is closed by a bound on
the cubic's roots). The iterations are vectorized over lanes and stop per lane at rounding level.
"""

from __future__ import annotations

from itertools import permutations

import numpy as np

from eegctl.model.features import StateFeatureMap, monomial_index

__all__ = ["TwoStepCubic", "branch_root", "cubic_form"]

_MAX_ITER = 100  # Newton from the Fourier end converges monotonically; this only caps rounding stalls


def cubic_form(w: np.ndarray, c0: float) -> np.ndarray:
    """The symmetric tensor T (5, 5, 5) with ``T(z, z, z) = w . O_X(a, b) + c0`` for ``z = (1, a, b)``.

    ``w`` (n_state_features(2),) weighs the state features of :class:`~eegctl.model.features.StateFeatureMap`
    (2) of ``a = X_i``, ``b = X_{i-1}`` (each (x, v)); a monomial's weight is spread over the
    distinct orderings of its indices (z[0] = 1 pads the orders below 3).
    """
    quad, cub = monomial_index(2)
    terms = [(0, 0, j + 1) for j in range(4)] + [(0, a + 1, b + 1) for a, b in quad]
    terms += [(a + 1, b + 1, d + 1) for a, b, d in cub]
    T = np.zeros((5, 5, 5))
    T[0, 0, 0] = c0
    for wf, idx in zip(w, terms, strict=True):
        perms = set(permutations(idx))
        for p in perms:
            T[p] += wf / len(perms)
    return T


class TwoStepCubic:
    """The law's R(u) per lane as cubic coefficients (module docstring).

    Parameters
    ----------
    W_X : ndarray (2, n_state_features)
    w_u, w_n, c : ndarray (2,)
        The S-NGRC's weights (as :class:`~eegctl.control.oscillator.TwoStepInverse`).
    """

    def __init__(self, W_X: np.ndarray, w_u: np.ndarray, w_n: np.ndarray, c: np.ndarray) -> None:
        self.W_X, self.w_u, self.w_n, self.c = (np.asarray(a, dtype=float) for a in (W_X, w_u, w_n, c))
        T = cubic_form(self.W_X[0], float(self.c[0]))
        q = np.array([0.0, self.w_u[0], self.w_u[1], 0.0, 0.0])
        Tq = T @ q  # (5, 5): T(., ., q)
        Tqq = Tq @ q
        self._Tq3, self._Tqq3, self._Tqqq = 3.0 * Tq, 3.0 * Tqq, float(Tqq @ q)
        self._fm = StateFeatureMap(2)

    def coefficients(self, X: np.ndarray, Xp: np.ndarray, xd1, xd2, k, eta=0.0) -> np.ndarray:
        """``(a0, a1, a2, a3)`` as an (4, n) array for states ``X = X_i``, ``Xp = X_{i-1}`` (n, 2), targets
        ``xd1 = xd_{i+1}``, ``xd2 = xd_{i+2}``, gains k and noise feature ``eta`` (each a number or (n,))."""
        fm = self._fm
        X, Xp = np.atleast_2d(X), np.atleast_2d(Xp)
        P = fm(X, Xp) @ self.W_X.T + np.multiply.outer(np.asarray(eta, dtype=float), self.w_n) + self.c
        P = np.broadcast_to(P, X.shape)
        z = np.concatenate((np.ones((X.shape[0], 1)), P, X), axis=1)  # (n, 5): z at u = 0
        k = np.asarray(k, dtype=float)
        out = np.empty((4, X.shape[0]))
        out[0] = fm(P, X) @ self.W_X[0] + self.c[0] - xd2 - k * (P[:, 0] - xd1)
        out[1] = np.einsum("ni,ij,nj->n", z, self._Tq3, z) - k * self.w_u[0]
        out[2] = z @ self._Tqq3
        out[3] = self._Tqqq
        return out


def _horner(a: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """R(u) and R'(u) of the cubics ``a`` (4, n) at u (n,)."""
    r = a[3] * u + a[2]
    d = 3.0 * a[3] * u + 2.0 * a[2]
    r = r * u + a[1]
    d = d * u + a[1]
    return r * u + a[0], d


def _critical_points(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The branch through 0: ``(lo, hi)`` the critical points of R nearest to 0 below and above (+-inf if none).

    Roots of ``R' = 3 a3 u^2 + 2 a2 u + a1`` (a1 != 0, so 0 is not one), in the cancellation-free form
    ``q = -(B + sign(B) sqrt(B^2 - 4 A C)) / 2``, roots ``C / q`` and ``q / A``.
    """
    A, B, C = 3.0 * a[3], 2.0 * a[2], a[1]
    disc = B * B - 4.0 * A * C
    q = -0.5 * (B + np.copysign(np.sqrt(np.maximum(disc, 0.0)), B))
    real = (disc >= 0) & (q != 0)
    safe_q = np.where(real, q, 1.0)
    r1 = np.where(real, C / safe_q, np.nan)
    r2 = np.where(real & (A != 0), q / np.where(A != 0, A, 1.0), np.nan)
    roots = np.stack((r1, r2))
    roots = np.where(np.isfinite(roots), roots, np.nan)
    hi = np.min(np.where(roots > 0, roots, np.inf), axis=0)
    lo = np.max(np.where(roots < 0, roots, -np.inf), axis=0)
    return lo, hi


def _root_bound(a: np.ndarray) -> np.ndarray:
    """Fujiwara's bound on |roots| of each cubic (of its leading non-zero degree): all real roots lie within."""
    a3, a2, a1, a0 = (np.abs(c) for c in a[::-1])
    with np.errstate(divide="ignore", invalid="ignore"):
        cubic = 2.0 * np.maximum.reduce([a2 / a3, np.sqrt(a1 / a3), np.cbrt(a0 / (2.0 * a3))])
        quadratic = 2.0 * np.maximum(a1 / a2, np.sqrt(a0 / (2.0 * a2)))
        linear = a0 / a1
    return np.where(a3 > 0, cubic, np.where(a2 > 0, quadratic, linear))


def branch_root(a: np.ndarray, *, max_iter: int = _MAX_ITER) -> tuple[np.ndarray, np.ndarray]:
    """The law's u per lane: the root of R on its monotone branch through 0, else the branch's end (module docstring).

    Parameters
    ----------
    a : ndarray, shape (4, n)
        Cubic coefficients ``(a0, a1, a2, a3)`` (:meth:`TwoStepCubic.coefficients`), finite, with
        ``a1 = R'(0) != 0``.
    max_iter : int
        Cap on the Newton iterations (they converge well before it).

    Returns
    -------
    u : ndarray (n,)
    reachable : ndarray of bool (n,)
        False where the target is beyond the branch (u is the branch's end).
    """
    a = np.asarray(a, dtype=float)
    lo, hi = _critical_points(a)
    with np.errstate(over="ignore", invalid="ignore"):
        d = -np.sign(a[0]) * np.sign(a[1])  # direction of the root from 0 (0: u = 0 is the root)
        end = np.where(d > 0, hi, lo)
        r_end = _horner(a, np.where(np.isfinite(end), end, 0.0))[0]
        reach = ~np.isfinite(end) | (np.sign(r_end) != np.sign(a[0])) | (d == 0)
        # split at the inflection point when it lies between 0 and the end: R keeps one convexity on each part
        infl = np.where(a[3] != 0, -a[2] / (3.0 * np.where(a[3] != 0, a[3], 1.0)), np.nan)
        inside = reach & (d * infl > 0) & (d * (end - infl) > 0)
        r_infl = _horner(a, np.where(inside, infl, 0.0))[0]
        beyond = inside & (np.sign(r_infl) == np.sign(a[0]))
        near = np.where(beyond, infl, 0.0)
        far = np.where(inside & ~beyond, infl, end)
        open_end = ~np.isfinite(far)
        far = np.where(open_end, d * _root_bound(a), far)
        # Newton from the end where R R'' > 0 approaches the root from one side (R'' is linear in u); on
        # an unbounded part the first step from the near end may overshoot, onto that side
        r_near = np.where(beyond, r_infl, a[0])
        curv = 6.0 * a[3] * (0.5 * (near + far)) + 2.0 * a[2]
        start = np.where((r_near * curv >= 0) | open_end, near, far)
        left, right = np.minimum(near, far), np.maximum(near, far)
        u = np.where(reach, start, end)
        live = reach & (d != 0)
        u = np.where(d == 0, 0.0, u)
        prev = np.zeros_like(u)
        for i in range(max_iter):
            if not live.any():
                break
            r, dr = _horner(a, u)
            step = np.where(live & (dr != 0), r / np.where(dr != 0, dr, 1.0), 0.0)
            # after the first (possibly overshooting) step every step has the same sign; a reversal is rounding
            turned = (i >= 2) & (np.sign(step) != np.sign(prev))
            new = np.clip(u - step, left, right)
            live &= (new != u) & (np.abs(step) > 1e-15 * np.abs(u)) & (r != 0) & ~turned
            u = np.where(live, new, u)
            prev = step
    return u, reach
