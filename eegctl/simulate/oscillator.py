"""Second-order Langevin model of one observed coordinate (the oscillator model class).

``dx = v dt,  dv = (F(x, v) + b u) dt + G(x, v) dW``: noise only in the velocity equation,
which is what makes the model identifiable from ``x`` alone (issue 13, item 5). ``F`` and
``G^2`` are polynomials in ``(x, v)`` over explicit monomial lists ``(px, pv)``.

Integration inside each output step ``dt`` uses ``substeps`` semi-implicit (symplectic)
Euler-Maruyama steps: ``v <- v + (F + b u) h + G dW``, then ``x <- x + v h``. The symplectic
update keeps a lightly damped oscillator on its orbit (explicit Euler spirals outwards and,
at ``omega h > 2``, diverges with a spurious Nyquist peak). The Wiener increment of every
output step is ``sqrt(dt) * noise[i]`` exactly, so the realized noise is known to a caller
that passes ``noise`` (S-NGRC noise feature, control); within a step the fine increments
are a Brownian bridge between those values, drawn from ``rng``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["OscillatorSDE", "monomials_2d", "eval_monomials"]


def monomials_2d(max_degree: int) -> tuple[tuple[int, int], ...]:
    """All monomials ``x^px v^pv`` with ``px + pv <= max_degree``, by degree then by ``pv``.

    Degree 3 gives 10 terms: 1, x, v, x^2, x v, v^2, x^3, x^2 v, x v^2, v^3.
    """
    return tuple((d - j, j) for d in range(max_degree + 1) for j in range(d + 1))


def _term_name(term: tuple[int, int]) -> str:
    parts = [f"{s}^{p}" if p > 1 else s for s, p in zip(("x", "v"), term, strict=True) if p]
    return " ".join(parts) if parts else "1"


def eval_monomials(
    coef: np.ndarray, terms: tuple[tuple[int, int], ...], x: np.ndarray, v: np.ndarray
) -> np.ndarray:
    """``sum_k coef[..., k] x^px_k v^pv_k``.

    ``coef`` of shape (n_terms,) is shared; of shape (n_paths, n_terms) it gives each path
    (the LAST axis of ``x`` and ``v``) its own polynomial.
    """
    x = np.asarray(x, dtype=float)
    v = np.asarray(v, dtype=float)
    coef = np.asarray(coef, dtype=float)
    out = np.zeros(np.broadcast_shapes(x.shape, v.shape), dtype=float)
    top = max((max(t) for t in terms), default=0)
    xp = [np.ones_like(x), x]
    vp = [np.ones_like(v), v]
    for _ in range(2, top + 1):
        xp.append(xp[-1] * x)
        vp.append(vp[-1] * v)
    for k, (px, pv) in enumerate(terms):
        c = coef[..., k]
        if np.ndim(c) == 0 and c == 0.0:
            continue
        out += c * (xp[px] * vp[pv])
    return out


def _plan(coef: np.ndarray, terms: tuple[tuple[int, int], ...]) -> list:
    """Non-zero terms as (coefficient or per-path column, (px, pv)) for the integrator."""
    out = []
    for k, t in enumerate(terms):
        c = coef[..., k]
        if np.any(c != 0.0):
            out.append((float(c) if c.ndim == 0 else np.ascontiguousarray(c), t))
    return out


def _powers(x: np.ndarray, top: int) -> list:
    p = [None, x]
    for _ in range(2, top + 1):
        p.append(p[-1] * x)
    return p


def _apply(plan: list, xp: list, vp: list) -> np.ndarray | float:
    out: np.ndarray | float = 0.0
    for c, (px, pv) in plan:
        if px and pv:
            out = out + c * (xp[px] * vp[pv])
        elif px:
            out = out + c * xp[px]
        elif pv:
            out = out + c * vp[pv]
        else:
            out = out + c
    return out


@dataclass(frozen=True)
class OscillatorSDE:
    """Second-order Langevin model of an observed x.

    ``dx = v dt,  dv = (F(x, v) + b*u) dt + G(x, v) dW`` (noise only in the velocity
    equation). ``F = sum_k force_coef[k] * x**px_k * v**pv_k`` over
    ``force_terms[k] = (px_k, pv_k)``; ``G^2`` likewise over ``diff2_terms`` (clipped at 0
    when evaluated for simulation).

    Attributes
    ----------
    force_coef : ndarray, shape (n_force,) or (n_paths, n_force)
        Coefficients of F [x-units / s^2]. A 2-D array gives each simulated path its own
        model (e.g. every channel of a recording in one vectorized run).
    force_terms : tuple of (int, int)
        Monomial exponents (px, pv) of F.
    diff2_coef : ndarray, shape (n_diff,) or (n_paths, n_diff)
        Coefficients of G^2 [x-units^2 / s^3].
    diff2_terms : tuple of (int, int)
        Monomial exponents of G^2.
    input_gain : float
        b: how the stimulator input u enters dv.

    Notes
    -----
    ``v`` is a coordinate of a delay/derivative embedding of the observed x, not a
    physiological quantity: F's coefficients in v are embedding coordinates.
    """

    force_coef: np.ndarray
    force_terms: tuple[tuple[int, int], ...]
    diff2_coef: np.ndarray
    diff2_terms: tuple[tuple[int, int], ...]
    input_gain: float = 1.0

    def __post_init__(self) -> None:
        for name, terms in (("force", self.force_terms), ("diff2", self.diff2_terms)):
            coef = np.array(getattr(self, f"{name}_coef"), dtype=float)
            terms = tuple((int(a), int(b)) for a, b in terms)
            if coef.ndim not in (1, 2) or coef.shape[-1] != len(terms):
                raise ValueError(
                    f"{name}_coef must have shape ({len(terms)},) or (n_paths, {len(terms)}) "
                    f"to match {name}_terms, got {coef.shape}"
                )
            if any(a < 0 or b < 0 for a, b in terms):
                raise ValueError(f"{name}_terms exponents must be >= 0, got {terms}")
            coef.setflags(write=False)
            object.__setattr__(self, f"{name}_coef", coef)
            object.__setattr__(self, f"{name}_terms", terms)

    @property
    def n_paths(self) -> int | None:
        """Number of per-path models, or None when one model is shared by all paths."""
        for c in (self.force_coef, self.diff2_coef):
            if c.ndim == 2:
                return int(c.shape[0])
        return None

    def force(self, x: np.ndarray, v: np.ndarray) -> np.ndarray:
        """F(x, v), elementwise (paths on the last axis for per-path models)."""
        return eval_monomials(self.force_coef, self.force_terms, x, v)

    def diff2(self, x: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Unclipped G^2(x, v), elementwise (may be negative)."""
        return eval_monomials(self.diff2_coef, self.diff2_terms, x, v)

    def term_names(self) -> tuple[list[str], list[str]]:
        """Names of the force and diff2 monomials, e.g. ``["x", "v", "x^2 v"]``."""
        return [_term_name(t) for t in self.force_terms], [_term_name(t) for t in self.diff2_terms]

    def equations(self, precision: int = 4) -> tuple[str, str]:
        """``F(x, v) = ...`` and ``G^2(x, v) = ...`` with the non-zero terms."""
        out = []
        for label, coef, names in zip(
            ("F(x, v)", "G^2(x, v)"),
            (self.force_coef, self.diff2_coef),
            self.term_names(),
            strict=True,
        ):
            c = coef if coef.ndim == 1 else np.median(coef, axis=0)
            parts = [
                f"{ck:+.{precision}g}" + ("" if n == "1" else f" {n}")
                for ck, n in zip(c, names, strict=True)
                if ck != 0.0
            ]
            out.append(f"{label} = " + (" ".join(parts) if parts else "0"))
        return out[0], out[1]

    def linear_rates(self) -> tuple[np.ndarray, np.ndarray]:
        """Stiffness ``-dF/dx`` and damping ``-dF/dv`` at the origin (per path if 2-D)."""
        idx = {t: k for k, t in enumerate(self.force_terms)}
        zero = np.zeros(self.force_coef.shape[:-1])
        kx = -self.force_coef[..., idx[(1, 0)]] if (1, 0) in idx else zero
        cv = -self.force_coef[..., idx[(0, 1)]] if (0, 1) in idx else zero
        return np.asarray(kx, dtype=float), np.asarray(cv, dtype=float)

    def default_substeps(self, dt: float, max_phase: float = 0.2) -> int:
        """Substeps so that the linear rates (``sqrt|k| + |c|/2``: rotation and decay) move at
        most ``max_phase`` rad per substep (at least 4, at most 512)."""
        kx, cv = self.linear_rates()
        rate = float(np.max(np.sqrt(np.abs(kx)) + np.abs(cv) / 2, initial=0.0))
        return int(min(max(4, math.ceil(dt * rate / max_phase)), 512))

    def simulate(
        self,
        x0: float | np.ndarray,
        v0: float | np.ndarray,
        n_steps: int,
        dt: float,
        rng: int | np.random.Generator | None,
        *,
        n_paths: int = 1,
        substeps: int | None = None,
        u: np.ndarray | None = None,
        noise: np.ndarray | None = None,
        bound: float = 1e6,
        mean_x: bool = False,
    ) -> tuple[np.ndarray, np.ndarray]:
        """(x, v), each shape (n_steps + 1, n_paths), at step dt.

        Parameters
        ----------
        x0, v0 : float or ndarray of shape (n_paths,)
            Initial state.
        n_steps : int
            Output steps.
        dt : float
            Output step [s].
        rng : int or numpy.random.Generator or None
            Source of the noise draws (``noise`` when not given, and the Brownian bridge
            inside each step when ``substeps > 1``).
        n_paths : int
            Paths (taken from the per-path coefficients when those are 2-D).
        substeps : int, optional
            Semi-implicit Euler steps per ``dt``; default :meth:`default_substeps`.
        u : ndarray, shape (n_steps,) or (n_steps, n_paths), optional
            Input held constant over each output step; enters dv with gain ``input_gain``.
        noise : ndarray, shape (n_steps, n_paths), optional
            Standard normal draws per output step: the Wiener increment of step i is exactly
            ``sqrt(dt) * noise[i]``.
        bound : float
            A path leaving ``|x|, |v| <= bound`` (or becoming non-finite) is NaN from then on.
        mean_x : bool
            Return as ``x[i + 1]`` the mean of x at the ``substeps`` substep ends of step i
            (block averaging by the integrator) instead of x at the end of the step.
        """
        if not (dt > 0 and math.isfinite(dt)):
            raise ValueError(f"dt must be a positive number of seconds, got {dt!r}")
        if self.n_paths is not None:
            n_paths = self.n_paths
        m = self.default_substeps(dt) if substeps is None else int(substeps)
        if m < 1:
            raise ValueError(f"substeps must be >= 1, got {substeps!r}")
        gen = np.random.default_rng(rng)
        if noise is None:
            noise = gen.standard_normal((n_steps, n_paths))
        noise = np.asarray(noise, dtype=float)
        if noise.shape != (n_steps, n_paths):
            raise ValueError(f"noise must have shape {(n_steps, n_paths)}, got {noise.shape}")
        if u is not None:
            u = np.asarray(u, dtype=float)
            u = np.broadcast_to(u[:, None] if u.ndim == 1 else u, (n_steps, n_paths))
        h = dt / m
        x = np.broadcast_to(np.asarray(x0, dtype=float), (n_paths,)).copy()
        v = np.broadcast_to(np.asarray(v0, dtype=float), (n_paths,)).copy()
        xs = np.full((n_steps + 1, n_paths), np.nan)
        vs = np.full((n_steps + 1, n_paths), np.nan)
        xs[0], vs[0] = x, v
        alive = np.isfinite(x) & np.isfinite(v)
        x[~alive] = 0.0
        v[~alive] = 0.0
        sq = math.sqrt(dt)
        f_plan = _plan(self.force_coef, self.force_terms)
        g_plan = _plan(self.diff2_coef, self.diff2_terms)
        top = max((max(t) for _, t in f_plan + g_plan), default=1)
        with np.errstate(over="ignore", invalid="ignore"):
            for i in range(n_steps):
                dw = self._step_increments(noise[i] * sq, m, h, gen)
                push = 0.0 if u is None else self.input_gain * u[i]
                acc = 0.0
                for j in range(m):
                    xp, vp = _powers(x, top), _powers(v, top)
                    g = np.sqrt(np.maximum(_apply(g_plan, xp, vp), 0.0))
                    v = v + (_apply(f_plan, xp, vp) + push) * h + g * dw[j]
                    x = x + v * h
                    if mean_x:
                        acc = acc + x
                ok = np.isfinite(x) & np.isfinite(v) & (np.abs(x) <= bound) & (np.abs(v) <= bound)
                alive &= ok
                x[~ok] = 0.0
                v[~ok] = 0.0
                xs[i + 1] = np.where(alive, acc / m if mean_x else x, np.nan)
                vs[i + 1] = np.where(alive, v, np.nan)
                if not alive.any():
                    break
        return xs, vs

    @staticmethod
    def _step_increments(
        total: np.ndarray, m: int, h: float, gen: np.random.Generator
    ) -> np.ndarray:
        """Fine Wiener increments (m, n_paths) of variance h that sum exactly to ``total``."""
        if m == 1:
            return total[None, :]
        z = gen.standard_normal((m, total.shape[0])) * math.sqrt(h)
        return z - z.mean(axis=0) + total / m
