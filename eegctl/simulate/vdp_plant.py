"""The paper's stochastic Van der Pol oscillator as a true plant (issue 14, 6c; METHOD.md section 5).

``dx = (-y + u1) dt + s1 dW1``, ``dy = ((1/eps)(y - y^3/3 + x) + u2) dt + (s2/sqrt(eps)) dW2``
(:class:`~eegctl.simulate.systems.VanDerPol`; ``multiplicative=True`` for ``s1 x dW1`` and
``(s2/sqrt(eps)) y dW2``), stepped by Euler-Maruyama at the native rate ``fs``.

Time unit: the model's time unit is taken as one second, so the paper's dt = 0.02 is
``fs = 50`` Hz; the transfer validation's control rates (16, 64, 256 Hz) need ``fs`` a multiple
of them (e.g. 256 Hz: the step is 1/256 of a model time unit). The limit cycle's period at
eps = 1 is about 6.7 time units (0.15 Hz).

Inputs (``s`` enters the drift directly, in state units per time unit):

- ``inputs="x"``: one input on dx (``u1 = s``, ``u2 = 0``), observation ``x``;
- ``inputs="xy"``: the paper's two inputs (``u = s``), observation ``(x, y)``.

``response`` is the identity (d obs/dt = s). There is no exogenous part (zeros): the whole
observation is the state. :meth:`VdPPlant.linearization` is about the origin, the unstable
fixed point inside the limit cycle.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np

from eegctl.errors import InputError
from eegctl.simulate.systems import VanDerPol

__all__ = ["VdPPlant"]


@dataclass(frozen=True)
class VdPPlant:
    """Stochastic Van der Pol plant (module docstring).

    Parameters
    ----------
    inputs : {"x", "xy"}
    s1, s2, eps : float
        Noise intensities and time-scale parameter (METHOD.md section 5).
    multiplicative : bool
    fs : float
        Native rate [Hz = steps per model time unit].
    """

    inputs: str = "x"
    s1: float = 0.1
    s2: float = 0.1
    eps: float = 1.0
    multiplicative: bool = False
    fs: float = 50.0
    name: str = field(default="vdp", init=False)
    n_state: int = field(default=2, init=False)
    n_noise: int = field(default=2, init=False)
    input_units: str = field(default="state units / s", init=False)
    obs_units: str = field(default="a.u.", init=False)

    def __post_init__(self) -> None:
        if self.inputs not in ("x", "xy"):
            raise InputError(f"inputs must be 'x' or 'xy', got {self.inputs!r}.")
        if not (np.isfinite(self.fs) and self.fs > 0):
            raise InputError(f"fs must be a positive rate in Hz, got {self.fs!r}. Use e.g. 50 (dt = 0.02).")

    @functools.cached_property
    def system(self) -> VanDerPol:
        return VanDerPol(s1=self.s1, s2=self.s2, eps=self.eps, multiplicative=self.multiplicative)

    @functools.cached_property
    def _step_constants(self) -> tuple[float, float, np.ndarray]:
        """dt, sqrt(dt) and the noise factors (s1, s2 / sqrt(eps)) of :meth:`step`."""
        dt = 1.0 / self.fs
        return dt, float(np.sqrt(dt)), self.system.noise_scale()

    @property
    def n_in(self) -> int:
        return len(self.inputs)

    @property
    def n_obs(self) -> int:
        return len(self.inputs)

    @property
    def response(self) -> np.ndarray:
        return np.eye(self.n_in)

    def initial_state(self, rng: np.random.Generator, n_lanes: int) -> np.ndarray:
        """x0, y0 ~ U(-2, 2) (METHOD.md section 5)."""
        return rng.uniform(-2.0, 2.0, (n_lanes, 2))

    def exogenous(self, rng: np.random.Generator, n_times: int, n_lanes: int) -> np.ndarray:
        return np.zeros((n_times, n_lanes, self.n_obs))

    def step(self, x: np.ndarray, i: int, s: np.ndarray | None, xi: np.ndarray) -> np.ndarray:
        """One Euler-Maruyama step: ``x + f(x, u) dt + g(x) sqrt(dt) xi`` (g: :meth:`VanDerPol.diffusion`)."""
        dt, sqrt_dt, scale = self._step_constants
        u = None
        if s is not None:
            u = s if self.n_in == 2 else np.concatenate([s, np.zeros_like(s)], axis=1)
        g = x * scale if self.multiplicative else scale
        return x + self.system.drift(x, u) * dt + g * (sqrt_dt * xi)

    def observe(self, x: np.ndarray) -> np.ndarray:
        return x[:, : self.n_obs]

    def linearization(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """``(A, B)`` about the origin: ``A = [[0, -1], [1/eps, 1/eps]]``; B the input columns."""
        a = np.array([[0.0, -1.0], [1.0 / self.eps, 1.0 / self.eps]])
        return a, np.eye(2)[:, : self.n_in]
