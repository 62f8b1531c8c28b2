"""Closed-loop simulation of an SDE plant under the inverse controller, vectorized over paths.

The plant is any :class:`eegctl.simulate.SDESystem`, stepped with the Euler-Maruyama rule of
:func:`eegctl.simulate.em_step` (``x + (f(x) + u) dt + g(x) dW``). The Wiener increments are
passed in (drawn beforehand), so an uncontrolled baseline can reuse them (common random
numbers).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from eegctl.errors import InputError

from .inverse import InverseController

__all__ = ["ClosedLoopRun", "run_closed_loop"]


@dataclass(frozen=True)
class ClosedLoopRun:
    """Outcome of one closed-loop run over ``n_paths`` paths.

    Time index 0 is the control start t0; the controller acts on steps 0 .. n_steps-1.

    Attributes
    ----------
    x : ndarray, shape (n_steps + 1, n_paths, n_dim)
        States X_{t0} .. X_{t0+n_steps}; NaN after a path diverged.
    u : ndarray, shape (n_steps, n_paths, n_dim)
        Control applied over each step (after saturation); NaN after divergence.
    e : ndarray, shape (n_steps + 1, n_paths, n_dim)
        Tracking error ``x - x_des``; NaN after divergence.
    x_des : ndarray, shape (n_steps + 1, n_paths, n_dim)
        Desired states.
    noise : ndarray, shape (n_steps, n_paths, n_dim)
        Noise increments ``g(X_i) dW_i`` the plant applied (0 after divergence).
    n_updates : ndarray of int, shape (n_paths,)
        Control recomputations (event-triggered); equals the step count when trigger = 0.
    n_saturated : ndarray of int, shape (n_paths,)
        Steps on which at least one component of u was clipped at ``u_max``.
    diverged_at : ndarray of int, shape (n_paths,)
        First control step (1-based state index into ``x``) at which the state was non-finite
        or beyond ``bound``; -1 if never.
    noise_mode : str
        "oracle" or "causal" (see :mod:`eegctl.control.inverse`).
    gain : ndarray, shape (n_dim, n_dim)
        The gain matrix K used.
    dt : float
        Time step in seconds.
    """

    x: np.ndarray
    u: np.ndarray
    e: np.ndarray
    x_des: np.ndarray
    noise: np.ndarray
    n_updates: np.ndarray
    n_saturated: np.ndarray
    diverged_at: np.ndarray
    noise_mode: str
    gain: np.ndarray
    dt: float

    @property
    def diverged(self) -> np.ndarray:
        """Boolean mask (n_paths,) of diverged paths."""
        return self.diverged_at >= 0


def run_closed_loop(
    controller: InverseController,
    system,
    x_start: np.ndarray,
    x_prev: np.ndarray,
    x_des: np.ndarray,
    dt: float,
    dw: np.ndarray,
    *,
    bound: float = 1e3,
    progress: Callable[[int, int], None] | None = None,
) -> ClosedLoopRun:
    """Run the controlled plant from ``x_start`` for ``len(dw)`` steps.

    Parameters
    ----------
    controller : InverseController
        One model per path, or one shared by all paths.
    system : SDESystem
        The plant (drift, diagonal diffusion), n_dim as the controller.
    x_start, x_prev : ndarray, shape (n_paths, n_dim)
        X_{t0} and X_{t0-1} (the NG-RC features need the previous state).
    x_des : ndarray, shape (n_steps + 1, n_dim) or (n_steps + 1, n_paths, n_dim)
        Desired states for indices t0 .. t0 + n_steps.
    dt : float
        Time step in seconds.
    dw : ndarray, shape (n_steps, n_paths, n_dim)
        Wiener increments (variance dt) of each step.
    bound : float
        A path with a non-finite state or ``|x| > bound`` is stopped (diverged).
    progress : callable(done, total), optional
        Called every 100 steps.

    Returns
    -------
    ClosedLoopRun
    """
    x = np.array(x_start, dtype=float, ndmin=2)
    xp = np.array(x_prev, dtype=float, ndmin=2)
    dw = np.asarray(dw, dtype=float)
    n_steps, n_paths, n_dim = dw.shape
    if x.shape != (n_paths, n_dim) or xp.shape != (n_paths, n_dim):
        raise InputError(
            f"x_start and x_prev must have shape {(n_paths, n_dim)} to match dw {dw.shape}, "
            f"got {x.shape} and {xp.shape}."
        )
    xd = np.asarray(x_des, dtype=float)
    if xd.ndim == 2:
        xd = np.broadcast_to(xd[:, None, :], (xd.shape[0], n_paths, n_dim))
    if xd.shape != (n_steps + 1, n_paths, n_dim):
        raise InputError(f"x_des must have {n_steps + 1} rows of {n_dim} values, got {xd.shape}.")
    ctrl = controller.broadcast(n_paths)
    M, b, feat = ctrl.compiled()
    K = ctrl.K
    oracle = ctrl.noise_mode == "oracle"
    trig = ctrl.trigger
    umax = ctrl.u_max
    clip = np.isfinite(umax)

    xs = np.full((n_steps + 1, n_paths, n_dim), np.nan)
    us = np.full((n_steps, n_paths, n_dim), np.nan)
    noise_out = np.zeros((n_steps, n_paths, n_dim))
    xs[0] = x
    n_upd = np.zeros(n_paths, dtype=int)
    n_sat = np.zeros(n_paths, dtype=int)
    diverged_at = np.full(n_paths, -1, dtype=int)
    alive = np.all(np.isfinite(x), axis=1)
    diverged_at[~alive] = 0
    x = np.where(alive[:, None], x, 0.0)
    xp = np.where(alive[:, None], xp, 0.0)
    u_held = np.zeros((n_paths, n_dim))
    shared_M = bool(np.all(M == M[:1]))
    M0, Mt = M[0].T, np.swapaxes(M, 1, 2)  # views: one shared model, or one per path
    k_scalar = float(K[0, 0]) if np.allclose(K, K[0, 0] * np.eye(n_dim)) else None
    KT = K.T
    # feature buffer z = [X_i, X_{i-1}, quadratic, cubic, O_n, Xdes_{i+1} + K e_i]
    nsf = feat.n_features
    z = np.zeros((n_paths, nsf + 2 * n_dim))
    state = z[:, :nsf]
    on = z[:, nsf : nsf + n_dim]
    tgt = z[:, nsf + n_dim :]
    all_alive = bool(alive.all())
    with np.errstate(over="ignore", invalid="ignore"):
        for i in range(n_steps):
            e = x - xd[i]
            eta = system.diffusion(x) * dw[i]
            feat(x, xp, out=state)
            if oracle:
                on[:] = eta
            if k_scalar is not None:
                np.add(xd[i + 1], k_scalar * e, out=tgt)
            else:
                np.add(xd[i + 1], e @ KT, out=tgt)
            if shared_M:
                un = z @ M0 - b
            else:
                un = np.matmul(z[:, None, :], Mt)[:, 0, :] - b
            if trig > 0.0:
                upd = np.sqrt(np.einsum("pi,pi->p", e, e)) >= trig
                u = np.where(upd[:, None], un, u_held)
                n_upd += upd & alive
            else:
                u = un
                n_upd += alive
            if clip:
                sat = np.any(np.abs(u) > umax, axis=1)
                if sat.any():
                    u = np.clip(u, -umax, umax)
                    n_sat += sat & alive
            u_held = u
            x_new = x + system.drift(x, u) * dt + eta
            if all_alive and np.abs(x_new).max() <= bound:  # fast path (NaN compares False)
                us[i] = u
                noise_out[i] = eta
                xs[i + 1] = x_new
            else:
                ok = np.all(np.isfinite(x_new) & (np.abs(x_new) <= bound), axis=1)
                bad = alive & ~ok
                diverged_at[bad] = i + 1
                us[i, alive] = u[alive]
                noise_out[i, alive] = eta[alive]
                alive = alive & ok
                all_alive = bool(alive.all())
                x_new = np.where(alive[:, None], x_new, 0.0)
                u_held = np.where(alive[:, None], u_held, 0.0)
                xs[i + 1, alive] = x_new[alive]
                if not alive.any():
                    break
            xp, x = x, x_new
            if progress is not None and (i + 1) % 100 == 0:
                progress(i + 1, n_steps)
    if progress is not None:
        progress(n_steps, n_steps)
    return ClosedLoopRun(
        x=xs,
        u=us,
        e=xs - xd,
        x_des=np.array(xd),
        noise=noise_out,
        n_updates=n_upd,
        n_saturated=n_sat,
        diverged_at=diverged_at,
        noise_mode=ctrl.noise_mode,
        gain=K,
        dt=float(dt),
    )
