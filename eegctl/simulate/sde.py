"""Euler-Maruyama integration of Ito SDEs with diagonal noise, vectorized over paths.

The SDE is ``dX = (f(X) + u) dt + g(X) dW`` with ``X`` in R^n, ``g`` diagonal (one Wiener
process per component). A *system* is any object with

- ``n_dim`` (int): state dimension;
- ``drift(x, u)``: ``x`` of shape (n_paths, n_dim), ``u`` of the same shape or ``None``,
  returns the drift (n_paths, n_dim);
- ``diffusion(x)``: returns the diagonal of g(x), shape (n_paths, n_dim).

Arrays are time-first: trajectories are (n_steps + 1, n_paths, n_dim).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

__all__ = ["SDESystem", "SDEPaths", "euler_maruyama", "em_step"]


class SDESystem(Protocol):
    """What :func:`euler_maruyama` needs of a system."""

    @property
    def n_dim(self) -> int: ...

    def drift(self, x: np.ndarray, u: np.ndarray | None) -> np.ndarray: ...

    def diffusion(self, x: np.ndarray) -> np.ndarray: ...


@dataclass(frozen=True)
class SDEPaths:
    """Simulated paths.

    Attributes
    ----------
    x : ndarray, shape (n_steps + 1, n_paths, n_dim)
        States; ``x[0]`` is the initial state. After a path diverges its later states are NaN.
    noise : ndarray, shape (n_steps, n_paths, n_dim)
        The noise increment applied at each step, ``g(X_i) dW_i`` (summed over substeps).
        This is the S-NGRC noise feature.
    dw : ndarray, shape (n_steps, n_paths, n_dim)
        The Wiener increments of each step (variance ``dt``).
    dt : float
        Output time step in seconds.
    diverged_at : ndarray of int, shape (n_paths,)
        First step index (1-based state index) whose state was non-finite or beyond the bound;
        -1 for paths that never diverged.
    """

    x: np.ndarray
    noise: np.ndarray
    dw: np.ndarray
    dt: float
    diverged_at: np.ndarray

    @property
    def n_steps(self) -> int:
        return self.noise.shape[0]

    @property
    def diverged(self) -> np.ndarray:
        """Boolean mask (n_paths,) of diverged paths."""
        return self.diverged_at >= 0

    def finite_path(self, i: int = 0) -> np.ndarray:
        """States of path ``i`` up to (excluding) its divergence, shape (n, n_dim)."""
        stop = self.diverged_at[i] if self.diverged_at[i] >= 0 else self.x.shape[0]
        return self.x[:stop, i, :]


def em_step(
    system: SDESystem, x: np.ndarray, u: np.ndarray | None, dt: float, dw: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """One Euler-Maruyama step. Returns ``(x_next, noise)`` with ``noise = g(x) * dw``."""
    noise = system.diffusion(x) * dw
    return x + system.drift(x, u) * dt + noise, noise


def _broadcast_u(u, n_steps: int, n_paths: int, n_dim: int) -> np.ndarray | None:
    if u is None:
        return None
    u = np.asarray(u, dtype=float)
    if u.ndim == 1 and n_dim == 1:
        u = u[:, None]
    if u.ndim == 2:
        u = u[:, None, :]
    if u.shape[0] != n_steps:
        raise ValueError(f"u must have n_steps={n_steps} rows, got {u.shape[0]}")
    return np.broadcast_to(u, (n_steps, n_paths, n_dim))


def _check_bound(bound, n_paths: int) -> np.ndarray | float:
    b = np.asarray(bound, dtype=float)
    if b.ndim == 0:
        return float(b)
    if b.shape != (n_paths,):
        raise ValueError(f"bound must be a number or have shape ({n_paths},), got {b.shape}")
    return b[:, None]


def euler_maruyama(
    system: SDESystem,
    x0: np.ndarray,
    dt: float,
    n_steps: int,
    *,
    u: np.ndarray | None = None,
    rng: int | np.random.Generator | None = None,
    dw: np.ndarray | None = None,
    substeps: int = 1,
    bound: float = 1e6,
) -> SDEPaths:
    """Integrate ``system`` from ``x0`` with Euler-Maruyama.

    Parameters
    ----------
    system : SDESystem
        Drift and diagonal diffusion (see module docstring).
    x0 : array_like, shape (n_dim,) or (n_paths, n_dim)
        Initial state(s). A 1-D ``x0`` with ``n_dim`` entries is one path.
    dt : float
        Output time step in seconds.
    n_steps : int
        Number of output steps.
    u : array_like, optional
        Control / perturbation held over each output step: shape (n_steps, n_dim) (same for
        every path) or (n_steps, n_paths, n_dim).
    rng : int or numpy.random.Generator, optional
        Source of the Wiener increments (ignored when ``dw`` is given).
    dw : ndarray, optional
        Wiener increments to use, shape (n_steps * substeps, n_paths, n_dim), variance
        ``dt / substeps`` (common random numbers across runs).
    substeps : int
        Fine Euler steps per output step (``dt / substeps`` each); states are sampled every
        ``substeps`` fine steps.
    bound : float or ndarray of shape (n_paths,)
        A path whose state leaves ``|x| <= bound`` or becomes non-finite is stopped; its
        step is recorded in ``diverged_at`` and its later states are NaN. An array gives
        each path its own bound.

    Notes
    -----
    Systems that define ``em_step_inplace(x, u, h, dw, noise, buf)`` (e.g.
    :class:`eegctl.simulate.systems.PolynomialSDE`) are stepped in place with preallocated
    buffers; others through :func:`em_step`. Both give the same numbers.

    Returns
    -------
    SDEPaths
    """
    if dt <= 0 or not np.isfinite(dt):
        raise ValueError(f"dt must be a positive number of seconds, got {dt!r}")
    if substeps < 1:
        raise ValueError(f"substeps must be >= 1, got {substeps!r}")
    n_dim = int(system.n_dim)
    x0 = np.asarray(x0, dtype=float)
    x = np.atleast_2d(x0.reshape(-1, n_dim)).copy()
    n_paths = x.shape[0]
    h = dt / substeps
    if dw is None:
        gen = np.random.default_rng(rng)
        dw = gen.standard_normal((n_steps * substeps, n_paths, n_dim)) * np.sqrt(h)
    else:
        dw = np.asarray(dw, dtype=float)
        if dw.shape != (n_steps * substeps, n_paths, n_dim):
            raise ValueError(
                f"dw must have shape {(n_steps * substeps, n_paths, n_dim)}, got {dw.shape}"
            )
    u = _broadcast_u(u, n_steps, n_paths, n_dim)
    bound_arr = _check_bound(bound, n_paths)

    xs = np.empty((n_steps + 1, n_paths, n_dim))
    noise = np.zeros((n_steps, n_paths, n_dim))
    xs[0] = x
    diverged_at = np.full(n_paths, -1, dtype=int)
    alive = np.all(np.isfinite(x), axis=1)
    diverged_at[~alive] = 0
    x[~alive] = 0.0
    # in-place stepping when the system offers it (no per-step allocation)
    inplace = getattr(system, "em_step_inplace", None)
    buf = np.empty_like(x)
    eta = np.empty_like(x)
    absx = np.empty_like(x)
    within = np.empty(x.shape, dtype=bool)
    stop = n_steps
    with np.errstate(over="ignore", invalid="ignore"):
        for i in range(n_steps):
            ui = None if u is None else u[i]
            acc = noise[i]
            for s in range(substeps):
                dwi = dw[i * substeps + s]
                if inplace is not None:
                    inplace(x, ui, h, dwi, eta if substeps > 1 else acc, buf)
                else:
                    x, e = em_step(system, x, ui, h, dwi)
                    (eta if substeps > 1 else acc)[...] = e
                if substeps > 1:
                    acc += eta
            # |x| <= bound is False for NaN too; dead paths are held at 0 (always within)
            np.abs(x, out=absx)
            np.less_equal(absx, bound_arr, out=within)
            if not within.all():
                bad = alive & ~within.all(axis=1)
                diverged_at[bad] = i + 1
                alive &= ~bad
                x[bad] = 0.0  # keep arithmetic finite; the recorded states stay NaN
            xs[i + 1] = x
            if not alive.all():
                dead = ~alive
                xs[i + 1, dead] = np.nan
                acc[dead] = 0.0
                if not alive.any():
                    stop = i + 1
                    break
    xs[stop + 1 :] = np.nan
    dw_out = dw.reshape(n_steps, substeps, n_paths, n_dim).sum(axis=1)
    return SDEPaths(x=xs, noise=noise, dw=dw_out, dt=float(dt), diverged_at=diverged_at)
