"""Simulation of identified 1-D SDEs ``dX = f dt + g dW`` for the diagnostics.

Many models (polynomial ``f`` and ``g^2``, one set of coefficients per path) are simulated in
one vectorized run: Euler-Maruyama with fine substeps (:func:`eegctl.simulate.euler_maruyama`)
or the local-linearization scheme (:func:`local_linear`, one step per sample, stable for the
stiff drifts fitted to 16 Hz EEG). Used by :mod:`eegctl.identify.diagnostics` for the models
of the Kramers-Moyal method (Cheng, Gao, Duan 2025, arXiv 2505.09327).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from eegctl.simulate import PolynomialSDE, euler_maruyama

__all__ = ["Paths", "simulate_models", "local_linear", "path_bound"]

#: Local-linearization steps run between two checks for divergence; a chunk in which a path
#: diverges is run again step by step with the check, so the paths do not depend on this.
CHECK_EVERY = 64
_SMALL_J = 1e-8


@dataclass(frozen=True)
class Paths:
    """Simulated paths: ``x`` (n_steps + 1, n_paths, 1), NaN after divergence, and
    ``diverged_at`` (n_paths,), the step at which each path left its bound (-1 = never)."""

    x: np.ndarray
    diverged_at: np.ndarray


def path_bound(x: np.ndarray) -> float:
    """Bound of ``|x|`` beyond which a simulated path of the series ``x`` counts as diverged."""
    return 1e3 * max(abs(float(x.min())), abs(float(x.max())), float(np.std(x)))


def simulate_models(drifts, diffs, xs, rngs, dt, n_paths, horizon, substeps) -> Paths:
    """One vectorized run of all models' paths (each model's own noise, ``n_paths`` columns
    per model in order, all from the model's ``x[0]``, stopped beyond :func:`path_bound`):
    Euler-Maruyama with ``substeps`` fine steps, or (``substeps == 0``) the
    local-linearization scheme."""
    width = max(c.size for c in drifts + diffs)

    def rep(cs) -> Any:  # per-path coefficient rows (PolynomialSDE accepts arrays)
        return np.repeat(np.stack([np.pad(c, (0, width - c.size)) for c in cs]), n_paths, axis=0)

    bound: Any = np.repeat([path_bound(x) for x in xs], n_paths)  # one bound per path
    if substeps == 0:
        xi = np.concatenate([g.standard_normal((horizon, n_paths)) for g in rngs], axis=1)
        x0 = np.repeat([x[0] for x in xs], n_paths)
        return local_linear(rep(drifts), rep(diffs), x0, dt, xi, bound)
    h = dt / substeps
    dw = np.concatenate(
        [g.standard_normal((horizon * substeps, n_paths, 1)) * np.sqrt(h) for g in rngs], axis=1
    )
    x0 = np.repeat([x[0] for x in xs], n_paths)[:, None]
    system: Any = PolynomialSDE(rep(drifts), rep(diffs))
    p = euler_maruyama(system, x0, dt, horizon, dw=dw, bound=bound, substeps=substeps)
    return Paths(p.x, p.diverged_at)


class _LocalLinearStep:
    """One local-linearization step for all paths, in preallocated buffers.

    ``fc``, ``gc``: per-path coefficients (n_paths, n_coef); the paths from ``n_var`` on
    have a constant drift (``J = 0``, ``phi = 1`` exactly, the series form at 0). Work rows
    ``w = [f', f, g^2, phi1, phi2]`` with ``phi_k = (e^{k J dt} - 1) / (k J dt)``,
    ``J = f'(x)``.
    """

    def __init__(self, fc: np.ndarray, gc: np.ndarray, dt: float, n_var: int) -> None:
        n_paths, n_coef = fc.shape
        self.n_var = n_var
        dc = fc[:, 1:] * np.arange(1, n_coef)
        # f', f and g^2 evaluated together by Horner: coef[k] (3, n_paths) holds the k-th
        # coefficients; f' padded with a top 0 coefficient (0 * x + c = c exactly: the
        # values equal separate Horner sums)
        coef = np.zeros((n_coef, 3, n_paths))
        coef[: n_coef - 1, 0] = dc.T
        coef[:, 1] = fc.T
        coef[:, 2] = np.asarray(gc, dtype=float).T
        self.coef = list(coef)
        self.dt = dt
        self.dts = np.array([[dt], [2.0 * dt]])  # J = [f' dt, f' 2 dt] (2 (f' dt) exactly)
        self.halves = np.array([[0.5], [0.5]])  # series: 1 + [f' dt / 2, f' 2 dt / 2]
        self.w = np.empty((5, n_paths))
        self.j = np.empty((2, n_paths))

    def __call__(self, x: np.ndarray, xi: np.ndarray, out: np.ndarray) -> None:
        """Write the next state of the paths at ``x`` (noise ``xi``) into ``out``."""
        w, coef, j = self.w, self.coef, self.j
        r = w[0:3]
        np.multiply(coef[-1], x, out=r)
        r += coef[-2]
        for c in coef[-3::-1]:
            r *= x
            r += c
        np.multiply(w[0], self.dts, out=j)  # [f' dt, 2 f' dt]
        phi = w[3:5]
        np.expm1(j, out=phi)
        phi /= j
        nv = self.n_var
        if nv < phi.shape[1]:
            phi[:, nv:] = 1.0
        jz = np.abs(j[0, :nv])
        if nv and jz.min() < _SMALL_J:  # series form [1 + J dt / 2, 1 + J dt] where tiny
            series = self.halves * j[:, :nv]
            series += 1.0
            np.copyto(phi[:, :nv], series, where=jz < _SMALL_J)
        # g = sqrt(max(g^2, 0) dt phi2): phi2 = expm1(y) / y > 0 for every y (NaN at y = 0
        # stays NaN), so it needs no clipping
        np.maximum(w[2], 0.0, out=w[2])
        terms = w[1:3]  # [f dt phi1, max(g^2, 0) dt phi2]
        terms *= self.dt
        terms *= phi
        np.sqrt(w[2], out=w[2])
        w[2] *= xi
        np.add(x, w[1], out=out)  # x + f dt phi1 + g xi
        out += w[2]


def local_linear(fc, gc, x0, dt, xi, bound) -> Paths:
    """Local-linearization (Ozaki 1992; Shoji-Ozaki 1998) scheme, one step per sample.

    ``x' = x + f(x) (e^{J dt} - 1) / J + g(x) sqrt((e^{2 J dt} - 1) / (2 J)) xi`` with the
    local Jacobian ``J = f'(x)``, ``g = sqrt(max(g^2, 0))``, ``xi ~ N(0, 1)``. Exact for
    linear drift with constant diffusion (OU) at any ``dt`` and stable for any ``J < 0``,
    unlike explicit Euler, which blows up once ``|J| dt > 2`` (typical of drifts fitted to
    16 Hz EEG). ``fc``, ``gc``: per-path coefficients (n_paths, n_basis); ``xi`` (n_steps,
    n_paths); a path leaving ``|x| <= bound`` or becoming non-finite is stopped (NaN
    afterwards), as in :func:`eegctl.simulate.euler_maruyama`.

    ``phi_k = (e^{k J dt} - 1) / (k J dt)`` takes its series form ``1 + k J dt / 2`` where
    ``|J dt| < 1e-8``. The steps run in chunks of :data:`CHECK_EVERY` without the per-step
    divergence check; a chunk in which an alive path leaves its bound is run again step by
    step with the check, so the result is that of checking every step.
    """
    n_steps, n_paths = xi.shape
    fc, gc = (np.asarray(c, dtype=float) for c in (fc, gc))
    if fc.shape[1] < 2:  # a zero top coefficient leaves Horner's values unchanged
        fc, gc = (np.pad(c, ((0, 0), (0, 2 - c.shape[1]))) for c in (fc, gc))
    # paths are independent: those with a constant drift go last (see _LocalLinearStep)
    const = np.all(fc[:, 1:] == 0.0, axis=1)
    order = np.argsort(const, kind="stable")
    inverse = np.argsort(order)
    step = _LocalLinearStep(fc[order], gc[order], dt, int(np.sum(~const)))
    xi = xi[:, order]
    bound = np.broadcast_to(np.asarray(bound, dtype=float), (n_paths,))[order]
    x0 = np.asarray(x0, dtype=float)[order]
    out = np.full((n_steps + 1, n_paths), np.nan)
    x = np.asarray(x0, dtype=float).copy()
    out[0] = x
    alive = np.isfinite(x) & (np.abs(x) <= bound)
    diverged_at = np.where(alive, -1, 0)
    x[~alive] = 0.0
    # a path about to diverge can overflow; it is then non-finite and stopped
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        for i0 in range(0, n_steps, CHECK_EVERY):
            i1 = min(i0 + CHECK_EVERY, n_steps)
            if not _chunk_unchecked(step, x, xi, out, i0, i1, alive, bound):
                _chunk_checked(step, x, xi, out, i0, i1, alive, bound, diverged_at)
            x = np.where(alive, out[i1], 0.0)
    return Paths(x=out[:, inverse, None], diverged_at=diverged_at[inverse])


def _chunk_unchecked(step, x, xi, out, i0, i1, alive, bound) -> bool:
    """Steps ``i0 .. i1 - 1`` from state ``x`` into ``out[i0 + 1 .. i1]`` without the
    divergence check; False (and nothing usable written) if an alive path diverged."""
    src = x
    for i in range(i0, i1):
        step(src, xi[i], out[i + 1])
        src = out[i + 1]
    block, lim = out[i0 + 1 : i1 + 1], bound
    all_alive = bool(alive.all())
    if not all_alive:
        block, lim = block[:, alive], bound[alive]
    if not np.all(np.isfinite(block) & (np.abs(block) <= lim)):
        return False
    if not all_alive:
        out[i0 + 1 : i1 + 1, ~alive] = np.nan
    return True


def _chunk_checked(step, x, xi, out, i0, i1, alive, bound, diverged_at) -> None:
    """Steps ``i0 .. i1 - 1`` with the divergence check after every step (updates ``alive``
    and ``diverged_at`` in place)."""
    x = x.copy()
    nxt = np.empty_like(x)
    bound_finite = bool(np.all(np.isfinite(bound)))
    for i in range(i0, i1):
        step(x, xi[i], nxt)
        x, nxt = nxt, x
        ok = np.abs(x) <= bound
        if not bound_finite:
            ok &= np.isfinite(x)
        ok &= alive
        diverged_at[alive & ~ok] = i + 1
        alive[:] = ok
        x[~alive] = 0.0
        out[i + 1] = np.where(alive, x, np.nan)
