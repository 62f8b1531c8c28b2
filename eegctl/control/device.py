"""A controller run as a device would run it: on a true plant, through its observation, causally.

:func:`run_device` drives a :class:`~eegctl.simulate.plants.StimulatedPlant` (stepped at its
native rate ``fs``) with a :class:`Policy` that acts at the control rate ``fs / block``:

1. At control step ``j`` the policy sees the *block mean* of the native observation over the
   last ``block`` samples (the pipeline's downsampling, done causally), normalized with a
   :class:`Normalizer` whose statistics come from before control starts (the pipeline's
   min-max normalization uses the whole window, future samples included; a device cannot).
2. Its output ``u`` (controller units: normalized units / s for a law designed on the
   identified 1-D model) is clipped elementwise at ``u_max`` (per lane; saturated steps are
   counted) and converted to the plant's input with the *assumed* actuator gain:
   ``s = u / b_assumed``. The plant's true response is its own; their ratio
   ``b_true / b_assumed`` is the actuator ratio of the transfer validation.
3. ``s`` is held for the next ``block`` native steps (zero-order hold).

Everything is vectorized over lanes (paths, or settings x paths flattened): a sweep is one
call. With ``policy=None`` (no control) and the recording's own noise rows and exogenous part,
the run reproduces the uncontrolled recording from the start sample exactly (common random
numbers), so the uncontrolled baseline is the recording itself.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from eegctl.errors import InputError
from eegctl.simulate.plants import StimulatedPlant, observe_all

__all__ = ["DeviceRun", "Normalizer", "Policy", "run_device"]


@dataclass(frozen=True)
class Normalizer:
    """``y_norm = (y - center) / scale``: arrays broadcasting against ``(n_lanes, n_obs)``."""

    center: np.ndarray
    scale: np.ndarray

    @classmethod
    def min_max(cls, y: np.ndarray) -> Normalizer:
        """The pipeline's min-max normalization to [-0.5, 0.5] from samples ``y`` (axis 0: time).

        Give it only samples from before control starts (causal). A flat segment gets scale 1.
        """
        y = np.asarray(y, dtype=float)
        lo, hi = np.nanmin(y, axis=0), np.nanmax(y, axis=0)
        scale = hi - lo
        return cls(center=(hi + lo) / 2.0, scale=np.where(scale > 0, scale, 1.0))

    def __call__(self, y: np.ndarray) -> np.ndarray:
        return (np.asarray(y, dtype=float) - self.center) / self.scale


class Policy(Protocol):
    """A control law at the control rate.

    ``act(j, y, x)`` returns ``u`` of shape ``(n_lanes, n_in)`` in controller units for control
    step ``j``, given ``y`` ``(n_lanes, n_obs)``, the normalized block-mean observation the device
    has just measured (``y`` of step 0 is the last block before control), and ``x``
    ``(n_lanes, n_state)``, the plant's true state at that moment. Only a full-state reference
    controller may read ``x``; a law designed from a recording must not. A policy keeps the
    history it needs itself.
    """

    def act(self, j: int, y: np.ndarray, x: np.ndarray) -> np.ndarray: ...


@dataclass(frozen=True)
class DeviceRun:
    """Outcome of :func:`run_device` over ``n_lanes`` lanes (NaN after a lane diverged).

    Attributes
    ----------
    observed : ndarray, shape (n_control * block + 1, n_lanes, n_obs)
        The native observation from the start sample on (obs_units).
    measured : ndarray, shape (n_control + 1, n_lanes, n_obs)
        The normalized block means the policy saw (index 0: the block before control).
    u : ndarray, shape (n_control, n_lanes, n_in)
        Controller output after saturation (controller units).
    s : ndarray, shape (n_control, n_lanes, n_in)
        Plant input ``u / b_assumed`` (the plant's input units).
    n_saturated : ndarray of int, shape (n_lanes,)
        Control steps on which some component of u was clipped.
    diverged_at : ndarray of int, shape (n_lanes,)
        First control step after which the lane was non-finite or beyond ``bound``; -1 never.
    block : int
        Native steps per control step; ``fs`` the native rate (Hz).
    """

    observed: np.ndarray
    measured: np.ndarray
    u: np.ndarray
    s: np.ndarray
    n_saturated: np.ndarray
    diverged_at: np.ndarray
    block: int
    fs: float

    @property
    def control_dt(self) -> float:
        return self.block / self.fs

    @property
    def diverged(self) -> np.ndarray:
        return self.diverged_at >= 0


def _lanes(a, n_lanes: int, n: int, name: str) -> np.ndarray:
    """``a`` (a number, one value per lane, or an (n_lanes, n) array) as an (n_lanes, n) array."""
    out = np.asarray(a, dtype=float)
    if out.ndim == 1 and out.shape[0] == n_lanes:
        out = out[:, None]
    try:
        return np.broadcast_to(out, (n_lanes, n))
    except ValueError:
        raise InputError(f"{name} must be a number or broadcast to ({n_lanes}, {n}), got shape {out.shape}.") from None


def run_device(
    plant: StimulatedPlant,
    x0: np.ndarray,
    i0: int,
    noise: np.ndarray,
    exogenous: np.ndarray,
    policy: Policy | None,
    *,
    block: int,
    n_control: int,
    normalizer: Normalizer,
    y_before: np.ndarray,
    b_assumed=1.0,
    u_max=np.inf,
    bound: float = 1e3,
    progress: Callable[[int, int], None] | None = None,
) -> DeviceRun:
    """Run ``policy`` on ``plant`` for ``n_control`` control steps of ``block`` native steps.

    Parameters
    ----------
    plant : StimulatedPlant
    x0 : ndarray, shape (n_lanes, n_state)
        Plant state at native sample ``i0`` (control start).
    i0 : int
        Native sample index of the control start (the plant's parameters may depend on time).
    noise : ndarray, shape (>= n_control * block, n_lanes, n_noise)
        Standard normal rows; row k drives native step ``i0 + k``.
    exogenous : ndarray, shape (>= n_control * block + 1, n_lanes, n_obs)
        The observation's exogenous part from sample ``i0`` on.
    policy : Policy or None
        None: no control (u = 0).
    block : int
        Native steps per control step (``fs / control rate``).
    n_control : int
        Control steps.
    normalizer : Normalizer
        Causal normalization of the measured observation.
    y_before : ndarray, shape (block, n_lanes, n_obs)
        The native observation of the ``block`` samples ending at ``i0`` (inclusive): the
        measurement the policy acts on at step 0.
    b_assumed : float or array broadcasting to (n_lanes, n_in)
        Assumed actuator gain: controller units per plant input unit (``s = u / b_assumed``).
    u_max : float or array broadcasting to (n_lanes, n_in)
        Saturation bound on |u| (controller units); inf for none.
    bound : float
        A lane whose normalized measurement leaves ``[-bound, bound]`` (or is non-finite)
        diverged: it is stopped and NaN from then on.
    progress : callable(done, total), optional
        Called every 100 control steps and at the end.
    """
    x = np.array(x0, dtype=float)
    n_lanes = x.shape[0]
    n_in, n_obs = plant.n_in, plant.n_obs
    n_native = n_control * block
    if block < 1 or n_control < 1:
        raise InputError(f"block and n_control must be >= 1, got {block} and {n_control}.")
    if noise.shape[0] < n_native or exogenous.shape[0] < n_native + 1:
        raise InputError(f"noise needs {n_native} rows and exogenous {n_native + 1}, got {noise.shape[0]} "
                         f"and {exogenous.shape[0]}.")
    inv_b = 1.0 / _lanes(b_assumed, n_lanes, n_in, "b_assumed")
    umax = _lanes(u_max, n_lanes, n_in, "u_max")
    clip = bool(np.isfinite(umax).any())
    observed = np.full((n_native + 1, n_lanes, n_obs), np.nan)
    measured = np.full((n_control + 1, n_lanes, n_obs), np.nan)
    us = np.full((n_control, n_lanes, n_in), np.nan)
    ss = np.full((n_control, n_lanes, n_in), np.nan)
    n_sat = np.zeros(n_lanes, dtype=int)
    diverged_at = np.full(n_lanes, -1, dtype=int)
    alive = np.ones(n_lanes, dtype=bool)
    observed[0] = plant.observe(x) + exogenous[0]
    measured[0] = normalizer(np.mean(np.asarray(y_before, dtype=float), axis=0))
    zero = np.zeros((n_lanes, n_in))
    acc = np.empty((n_lanes, n_obs))
    block_states = np.empty((block, n_lanes, x.shape[1]))
    with np.errstate(over="ignore", invalid="ignore"):
        for j in range(n_control):
            if policy is None:
                u = zero
            else:
                u = np.array(policy.act(j, measured[j], x), dtype=float).reshape(n_lanes, n_in)
                u[~alive] = 0.0
                if clip:
                    sat = np.any(np.abs(u) > umax, axis=1)
                    n_sat += sat & alive
                    np.clip(u, -umax, umax, out=u)
            s = u * inv_b
            us[j, alive], ss[j, alive] = u[alive], s[alive]
            n0 = j * block
            for k in range(block):
                x = plant.step(x, i0 + n0 + k, s, noise[n0 + k])
                block_states[k] = x
            y = observe_all(plant, block_states) + exogenous[n0 + 1 : n0 + block + 1]
            observed[n0 + 1 : n0 + block + 1] = y
            acc[:] = 0.0
            for k in range(block):  # the block mean, summed in time order
                acc += y[k]
            m = normalizer(acc / block)
            ok = np.all(np.isfinite(m) & (np.abs(m) <= bound), axis=1) & np.all(np.isfinite(x), axis=1)
            bad = alive & ~ok
            if bad.any():
                diverged_at[bad] = j
                alive &= ok
                x = np.where(alive[:, None], x, 0.0)
            m[~alive] = np.nan
            measured[j + 1] = m
            if progress is not None and (j + 1) % 100 == 0:
                progress(j + 1, n_control)
    if progress is not None:
        progress(n_control, n_control)
    # a diverged lane keeps its samples up to the start of the block it diverged in
    observed[:, ~alive] = np.where(np.arange(n_native + 1)[:, None, None] <= block * diverged_at[~alive][None, :, None],
                                   observed[:, ~alive], np.nan)
    return DeviceRun(observed=observed, measured=measured, u=us, s=ss, n_saturated=n_sat, diverged_at=diverged_at,
                     block=int(block), fs=float(plant.fs))
