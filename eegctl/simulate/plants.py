"""Ground-truth generators with a stimulation input: the "true plants" of the transfer validation.

A controller designed from a recording is judged on the system that *produced* the recording
(issue 14). Such a system is a :class:`StimulatedPlant`: a stochastic state stepped at its
native sampling rate ``fs`` (the recording's rate, e.g. 256 Hz), one or more stimulation inputs
``s`` (in the plant's own ``input_units``), and an observation map to the recorded signal (in
``obs_units``, e.g. microvolts) plus an exogenous part the input cannot touch (background EEG,
amplifier noise).

Conventions every plant follows, so that :func:`eegctl.control.device.run_device` can drive
any of them, vectorized over *lanes* (independent paths, or settings x paths flattened):

- ``x`` has shape ``(n_lanes, n_state)``; ``s`` ``(n_lanes, n_in)``; an observation
  ``(n_lanes, n_obs)``; noise rows ``xi`` ``(n_lanes, n_noise)`` of standard normals.
- ``step(x, i, s, xi)`` advances one native step ``1 / fs`` from native sample ``i`` (time
  ``i / fs``; parameters may depend on it, e.g. a seizure's onset) with ``s`` held over the
  step. The same ``xi`` gives the same path (common random numbers: the uncontrolled
  baseline reuses the controlled run's noise).
- ``observe(x)`` is the input-driven part of the observation; the recorded signal is
  ``observe(x) + exogenous[i]``.
- ``response`` is the documented input gain as the observation sees it: the rate of change of
  the observation per unit input, ``d obs / dt = response * s`` to first order, in
  ``obs_units / s`` per ``input_units``. A controller is never given it (it assumes its own
  ``b_assumed``); the validation uses it to set actuator ratios ``b_true / b_assumed``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

__all__ = ["PlantRecording", "StimulatedPlant", "observe_all", "record"]


@runtime_checkable
class StimulatedPlant(Protocol):
    """A true plant with a stimulation input (module docstring for the conventions)."""

    @property
    def name(self) -> str: ...
    @property
    def fs(self) -> float: ...  # native rate, Hz
    @property
    def n_state(self) -> int: ...
    @property
    def n_in(self) -> int: ...
    @property
    def n_obs(self) -> int: ...
    @property
    def n_noise(self) -> int: ...
    @property
    def input_units(self) -> str: ...
    @property
    def obs_units(self) -> str: ...
    @property
    def response(self) -> np.ndarray: ...  # (n_obs, n_in), obs_units / s per input unit

    def initial_state(self, rng: np.random.Generator, n_lanes: int) -> np.ndarray: ...
    def exogenous(self, rng: np.random.Generator, n_times: int, n_lanes: int) -> np.ndarray: ...
    def step(self, x: np.ndarray, i: int, s: np.ndarray | None, xi: np.ndarray) -> np.ndarray: ...
    def observe(self, x: np.ndarray) -> np.ndarray: ...


@dataclass(frozen=True)
class PlantRecording:
    """An uncontrolled recording of a plant: what the EEG pipeline is given, and its hidden truth.

    Attributes
    ----------
    observed : ndarray, shape (n_times, n_lanes, n_obs)
        The recorded signal ``observe(x_i) + exogenous[i]`` (obs_units).
    states : ndarray, shape (n_times, n_lanes, n_state)
        The hidden state at every native sample.
    noise : ndarray, shape (n_times, n_lanes, n_noise)
        The standard normal rows that drove each step (row i: step i -> i + 1; the last row is
        drawn but unused), so a controlled run from sample i0 reuses ``noise[i0:]``.
    exogenous : ndarray, shape (n_times, n_lanes, n_obs)
        The part of the observation the input cannot touch.
    fs : float
        Native rate, Hz.
    """

    observed: np.ndarray
    states: np.ndarray
    noise: np.ndarray
    exogenous: np.ndarray
    fs: float

    @property
    def n_times(self) -> int:
        return self.observed.shape[0]


def record(plant: StimulatedPlant, n_times: int, n_lanes: int, rng: np.random.Generator) -> PlantRecording:
    """Simulate ``n_times`` native samples of the uncontrolled plant on ``n_lanes`` lanes.

    Draws, in this order from ``rng``: the initial state, the exogenous part, the noise rows.
    """
    x = np.asarray(plant.initial_state(rng, n_lanes), dtype=float)
    exo = np.asarray(plant.exogenous(rng, n_times, n_lanes), dtype=float)
    xi = rng.standard_normal((n_times, n_lanes, plant.n_noise))
    states = np.empty((n_times, n_lanes, plant.n_state))
    for i in range(n_times):
        states[i] = x
        if i + 1 < n_times:
            x = plant.step(x, i, None, xi[i])
    return PlantRecording(observed=observe_all(plant, states) + exo, states=states, noise=xi, exogenous=exo,
                          fs=float(plant.fs))


def observe_all(plant: StimulatedPlant, states: np.ndarray) -> np.ndarray:
    """``plant.observe`` of states ``(..., n_lanes, n_state)`` -> ``(..., n_lanes, n_obs)`` in one call (an
    observation is a function of each state alone, so the leading axes are lanes to it)."""
    flat = states.reshape(-1, states.shape[-1])
    return np.asarray(plant.observe(flat)).reshape(*states.shape[:-1], -1)
