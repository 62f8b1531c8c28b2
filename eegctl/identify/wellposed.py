"""Analytic well-posedness of an identified SDE ``dX = f(X) dt + g(X) dW`` (issue 19).

A polynomial model (Cheng, Gao, Duan 2025, arXiv 2505.09327, METHOD.md section 2) can serve
as a generator only if

- the drift is **confining**: its highest nonzero power is odd with a negative coefficient
  (``f -> -inf`` as ``x -> +inf`` and ``+inf`` as ``x -> -inf``), so no path escapes however
  long it runs (a simulation of 1500 steps cannot show this: a positive cubic term far
  outside the data is an escape the horizon never reaches);
- the diffusion is **non-negative on the data range with a margin**: ``min g^2 >=``
  :data:`G2_MARGIN` times the mean of ``g^2`` over the data samples, on ``[min x, max x]``.
  A negative ``g^2`` is clipped in simulation and makes paths collapse onto its zeros.

:func:`check_well_posed` evaluates both from the coefficients alone (exact minimum of the
polynomial on the range, real roots of ``f`` beyond the range). :func:`project_well_posed`
is the constrained fit that guarantees them: the model closest to an estimate in the
metric of the data (``(c - c_hat)^T G (c - c_hat)`` with ``G = Phi^T Phi / n`` of the
training rows: for a least-squares estimate exactly the constrained least-squares fit),
subject to linear inequalities, solved exactly as a least-distance problem by scipy's
non-negative least squares (Lawson & Hanson):

- drift: the Taylor coefficients of ``f`` at ``max x`` are all <= 0 (the value <= -eps) and
  those of ``f(min x - t)`` in ``t`` all >= 0 (the value >= eps), with ``eps`` =
  :data:`DRIFT_MARGIN` times the RMS of the estimate over the data. Sufficient for ``f < 0``
  on ``(max x, inf)`` and ``f > 0`` on ``(-inf, min x)``: the drift points back into the data
  range everywhere outside it, and it implies a confining leading term (odd degree
  negative, or ``f`` linear decreasing). It is not necessary: a confining model whose drift
  points outward just beyond the data range is moved too;
- diffusion: ``g^2(x_k) >= 2 G2_MARGIN mean g^2`` on a grid of :data:`GRID_POINTS` points of
  the data range, refined by the exact minimiser until the check passes.

An estimate that already satisfies the constraints is returned unchanged (the constraints
are inactive, so nothing is biased where the estimate is well posed).
"""

from __future__ import annotations

from dataclasses import dataclass
from math import comb

import numpy as np

from .basis import polyval

__all__ = [
    "DRIFT_MARGIN",
    "G2_MARGIN",
    "GRID_POINTS",
    "Projection",
    "WellPosedness",
    "check_well_posed",
    "drift_confinement",
    "min_on_range",
    "negative_intervals",
    "project_well_posed",
]

#: g^2 must be at least this fraction of its mean over the data samples on the data range.
G2_MARGIN = 0.01
#: The constrained drift points inward by at least this fraction of the estimate's RMS at
#: the edges of the data range.
DRIFT_MARGIN = 0.01
#: Grid points of the data range carrying the g^2 inequalities (refined by the minimiser).
GRID_POINTS = 64
_REFINE = 8  # refinement rounds of the g^2 grid
_SNAP = 1e-9  # relative size (scaled basis) below which a solver's coefficient is zero


@dataclass(frozen=True)
class WellPosedness:
    """The analytic check of one model on its data range (:func:`check_well_posed`).

    Attributes
    ----------
    well_posed : bool
        Drift confining and g^2 above its margin on the data range.
    drift_confining : bool
        Highest nonzero drift power odd with a negative coefficient.
    drift_leading : str
        The leading drift term in words, e.g. ``"-20.3 x^3"`` (``"0"`` if f = 0).
    drift_sign_changes_beyond : tuple of float
        Real roots of f outside the data range (where f changes sign beyond it).
    drift_outward : bool
        f points away from the data range somewhere outside it (f > 0 beyond max x or
        f < 0 below min x): a confining drift may still push paths out up to its far root.
    g2_min : float
        Minimum of g^2 on the data range (x^2/s).
    g2_argmin : float
        Where it is reached.
    g2_margin : float
        The required minimum: :data:`G2_MARGIN` times the mean of g^2 over the data.
    g2_ok : bool
        ``g2_min >= g2_margin`` and ``g2_margin > 0``.
    data_range : (float, float)
        ``[min x, max x]`` of the series.
    problems : tuple of str
        Plain-language reasons the model is ill-posed (empty if well posed).
    """

    well_posed: bool
    drift_confining: bool
    drift_leading: str
    drift_sign_changes_beyond: tuple[float, ...]
    drift_outward: bool
    g2_min: float
    g2_argmin: float
    g2_margin: float
    g2_ok: bool
    data_range: tuple[float, float]
    problems: tuple[str, ...] = ()

    def message(self) -> str:
        """One sentence for the report."""
        lo, hi = self.data_range
        beyond = ", ".join(f"{r:.3g}" for r in self.drift_sign_changes_beyond)
        sign = f"; f changes sign beyond the data range at x = {beyond}" if beyond else ""
        head = "Well posed" if self.well_posed else "ILL-POSED: " + "; ".join(self.problems)
        return (
            f"{head}. Drift leading term {self.drift_leading} "
            f"({'confining' if self.drift_confining else 'not confining'}{sign}); "
            f"min g^2 on [{lo:.3g}, {hi:.3g}] = {self.g2_min:.3g} at x = {self.g2_argmin:.3g} "
            f"(margin {self.g2_margin:.3g})."
        )


def negative_intervals(coef: np.ndarray, lo: float, hi: float) -> list[list[float]]:
    """Sub-intervals of [lo, hi] where the polynomial ``sum coef[k] x^k`` is negative."""
    coef = np.asarray(coef, dtype=float)
    roots = np.roots(coef[::-1]) if np.any(coef[1:] != 0) else np.array([])
    real = np.sort(roots[np.abs(roots.imag) < 1e-9].real) if roots.size else np.array([])
    cuts = np.concatenate([[lo], real[(real > lo) & (real < hi)], [hi]])
    out: list[list[float]] = []
    for a, b in zip(cuts[:-1], cuts[1:], strict=True):
        if polyval(coef, np.array([(a + b) / 2]))[0] < 0:
            if out and np.isclose(out[-1][1], a):
                out[-1][1] = float(b)
            else:
                out.append([float(a), float(b)])
    return out


def min_on_range(coef, lo: float, hi: float) -> tuple[float, float]:
    """Exact ``(min, argmin)`` of the polynomial ``sum coef[k] x^k`` on ``[lo, hi]``."""
    coef = np.trim_zeros(np.asarray(coef, dtype=float), "b")
    cand = [lo, hi]
    if coef.size > 2:
        d = np.polynomial.polynomial.polyder(coef)
        r = np.polynomial.polynomial.polyroots(d)
        cand += [float(v.real) for v in np.atleast_1d(r) if abs(v.imag) < 1e-9 and lo < v.real < hi]
    xs = np.array(cand, dtype=float)
    vals = polyval(coef, xs) if coef.size else np.zeros_like(xs)
    i = int(np.argmin(vals))
    return float(vals[i]), float(xs[i])


def drift_confinement(coef, lo: float, hi: float) -> tuple[bool, str, tuple[float, ...], bool]:
    """``(confining, leading term, real roots beyond [lo, hi], points outward beyond)``."""
    coef = np.asarray(coef, dtype=float)
    nz = np.flatnonzero(coef != 0.0)
    if nz.size == 0:
        return False, "0", (), False
    k = int(nz[-1])
    lead = coef[k]
    term = f"{lead:.4g}" + ("" if k == 0 else " x" if k == 1 else f" x^{k}")
    confining = k % 2 == 1 and lead < 0
    roots = np.polynomial.polynomial.polyroots(coef[: k + 1]) if k > 0 else np.array([])
    real = sorted(float(r.real) for r in np.atleast_1d(roots) if abs(r.imag) < 1e-9)
    beyond = tuple(r for r in real if r < lo or r > hi)
    # outward: sample just beyond each edge and between/after the roots beyond it
    right = [hi + 1e-9 * max(1.0, abs(hi))] + [r + 1e-6 * max(1.0, abs(r)) for r in beyond if r > hi]
    left = [lo - 1e-9 * max(1.0, abs(lo))] + [r - 1e-6 * max(1.0, abs(r)) for r in beyond if r < lo]
    outward = bool(np.any(polyval(coef, np.array(right)) > 0) or np.any(polyval(coef, np.array(left)) < 0))
    if not confining:
        outward = True  # a non-confining drift points outward on one side at large |x|
    return bool(confining), term, beyond, outward


def _mean_monomials(x: np.ndarray, p: int) -> np.ndarray:
    """Mean of ``x^k`` over the samples, k = 0..p-1."""
    return np.array([np.mean(x**k) for k in range(p)])


def check_well_posed(drift_coef, diffusion_coef, x) -> WellPosedness:
    """The analytic well-posedness of ``(f, g^2)`` on the data range of the series ``x``."""
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    lo, hi = (float(x.min()), float(x.max())) if x.size else (0.0, 0.0)
    dcoef = np.asarray(diffusion_coef, dtype=float)
    confining, lead, beyond, outward = drift_confinement(drift_coef, lo, hi)
    g_min, g_at = min_on_range(dcoef, lo, hi)
    mean_g2 = float(_mean_monomials(x, dcoef.size) @ dcoef) if x.size else 0.0
    margin = G2_MARGIN * mean_g2
    g2_ok = bool(margin > 0 and g_min >= margin)
    problems = []
    if not confining:
        problems.append(f"drift not confining (leading term {lead})")
    if not g2_ok:
        problems.append(
            f"g^2 reaches {g_min:.3g} at x = {g_at:.3g}, below the margin {margin:.3g} "
            f"({G2_MARGIN:g} x its mean over the data)"
        )
    return WellPosedness(
        well_posed=confining and g2_ok, drift_confining=confining, drift_leading=lead,
        drift_sign_changes_beyond=beyond, drift_outward=outward, g2_min=g_min, g2_argmin=g_at,
        g2_margin=margin, g2_ok=g2_ok, data_range=(lo, hi), problems=tuple(problems),
    )


@dataclass(frozen=True)
class Projection:
    """Outcome of :func:`project_well_posed`: the coefficients, whether they changed, the RMS
    over the training data of the change, and a failure reason (None when the constraints
    hold)."""

    coef: np.ndarray
    changed: bool
    change_rms: float
    failure: str | None = None


def _taylor(x0: float, p: int) -> np.ndarray:
    """``T[j, k] = C(k, j) x0^(k-j)``: the Taylor coefficients of ``f`` at ``x0`` are ``T c``."""
    t = np.zeros((p, p))
    for k in range(p):
        for j in range(k + 1):
            t[j, k] = comb(k, j) * x0 ** (k - j)
    return t


def _drift_constraints(p: int, lo: float, hi: float, eps: float) -> tuple[np.ndarray, np.ndarray]:
    """``A c >= b`` of the inward drift (module docstring)."""
    sign = (-1.0) ** np.arange(p)
    a = np.vstack([-_taylor(hi, p), sign[:, None] * _taylor(lo, p)])
    b = np.zeros(2 * p)
    b[0] = b[p] = eps
    return a, b


def _solve(c_hat, gram, a, b) -> tuple[np.ndarray, bool]:
    """``argmin (c - c_hat)^T G (c - c_hat)`` s.t. ``A c >= b``, exactly.

    With ``G = L L^T`` and ``v = L^T (c - c_hat)`` this is the least-distance problem
    ``min ||v|| s.t. E v >= f`` (``E = A L^-T``, ``f = b - A c_hat``), solved by
    non-negative least squares (Lawson & Hanson 1974, ch. 23; :func:`scipy.optimize.nnls`):
    with ``w >= 0`` minimising ``||[E^T; f^T] w - e_{n+1}||`` and ``r`` its residual,
    ``v = -r[:n] / r[n]``. On the unit-diagonal scaled basis for conditioning.
    """
    from scipy.linalg import cho_factor, solve_triangular
    from scipy.optimize import nnls

    d = np.sqrt(np.clip(np.diag(gram), 1e-300, None))
    gs = gram / np.outer(d, d)
    gs = 0.5 * (gs + gs.T) + 1e-12 * np.eye(gs.shape[0])
    low, _ = cho_factor(gs, lower=True)
    low = np.tril(low)
    u_hat = c_hat * d
    a_s = a / d[None, :]
    norm = np.linalg.norm(a_s, axis=1)
    norm[norm == 0] = 1.0
    a_s, b_s = a_s / norm[:, None], b / norm
    e = solve_triangular(low, a_s.T, lower=True).T  # A L^-T
    f = b_s - a_s @ u_hat
    m = np.vstack([e.T, f[None, :]])
    target = np.zeros(m.shape[0])
    target[-1] = 1.0
    w, _ = nnls(m, target, maxiter=50 * m.shape[1])
    r = m @ w - target
    if not abs(r[-1]) > 1e-12:
        return c_hat.copy(), False  # infeasible
    v = -r[:-1] / r[-1]
    u = u_hat + solve_triangular(low.T, v, lower=False)
    # terms left at rounding level of an active bound (e.g. a cubic at +1e-13) are exactly
    # zero: otherwise their sign would decide the leading term
    u[np.abs(u) <= _SNAP * np.max(np.abs(u), initial=0.0)] = 0.0
    ok = bool(np.all(np.isfinite(u)) and np.all(a_s @ u - b_s >= -1e-9))
    return u / d, ok


def project_well_posed(kind: str, c_hat, gram, x) -> Projection:
    """The well-posed model closest to the estimate ``c_hat`` (module docstring).

    Parameters
    ----------
    kind : {"drift", "diffusion"}
    c_hat : array_like, shape (p,)
        The estimate (original basis).
    gram : ndarray, shape (p, p)
        ``Phi^T Phi / n`` of the unscaled basis on the training rows (the metric).
    x : array_like, shape (n_samples,)
        The series (its range and mean monomials define the constraints).
    """
    c_hat = np.asarray(c_hat, dtype=float)
    x = np.asarray(x, dtype=float)
    lo, hi, p = float(x.min()), float(x.max()), c_hat.size
    if kind == "drift":
        eps = DRIFT_MARGIN * float(np.sqrt(max(c_hat @ gram @ c_hat, 0.0)))
        a, b = _drift_constraints(p, lo, hi, eps)
        if np.all(a @ c_hat >= b):
            return Projection(c_hat, False, 0.0)
        coef, ok = _solve(c_hat, gram, a, b)
        return _projection(c_hat, coef, gram, None if ok else "the constrained drift fit did not converge")
    mean_phi = _mean_monomials(x, p)
    if check_well_posed(np.array([0.0, -1.0]), c_hat, x).g2_ok:
        return Projection(c_hat, False, 0.0)
    grid = list(np.linspace(lo, hi, GRID_POINTS))
    coef = c_hat
    for _ in range(_REFINE):
        phi = np.vander(np.array(grid), p, increasing=True)
        a = phi - 2.0 * G2_MARGIN * mean_phi[None, :]
        coef, ok = _solve(c_hat, gram, a, np.zeros(len(grid)))
        chk = check_well_posed(np.array([0.0, -1.0]), coef, x)
        if ok and chk.g2_ok:
            return _projection(c_hat, coef, gram, None)
        grid.append(chk.g2_argmin)
    return _projection(c_hat, coef, gram, "the constrained g^2 fit did not reach its margin")


def _projection(c_hat, coef, gram, failure) -> Projection:
    dc = coef - c_hat
    return Projection(coef, True, float(np.sqrt(max(dc @ gram @ dc, 0.0))), failure)
