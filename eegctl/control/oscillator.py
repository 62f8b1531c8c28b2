"""Control of a second-order (oscillator) plant with one stimulator input: the two-step inverse law.

The plant is the oscillator class of a channel (:class:`eegctl.simulate.oscillator.OscillatorSDE`),
``dx = v dt,  dv = (F(x, v) + b u) dt + G(x, v) dW``, observed through x. The stimulator input
u enters the velocity equation only, so x has relative degree 2: the input held over step i
cannot move ``x_{i+1}``. The paper's law (:mod:`eegctl.control.inverse`), which sets
``e_{i+1} = K e_i`` by inverting a square W_u, does not apply: with one input and the state
``X = (x, v)`` the learned ``W_u`` is a column (2 x 1), and inverting its x-row would divide by 0.

**Sampled plant** (:class:`SampledPlant`). Each step of length dt is the deterministic flow of
``dx = v dt, dv = F dt`` over dt (the OscillatorSDE's own stable substeps, no noise), followed by
the step's input and noise increment added to v::

    (x_{i+1}, v'_{i+1}) = Phi_dt(x_i, v_i),   v_{i+1} = v'_{i+1} + b dt u_i + eta_i,
    eta_i = G(x_i, v_i) sqrt(dt) xi_i   (xi_i standard normal, G^2 clipped at 0).

This Lie-Trotter splitting has weak order 1, as Euler-Maruyama has; with one substep Phi_dt is the
Euler step and the whole step is Euler-Maruyama. It keeps the sampled plant's relative degree 2
exactly: ``x_{i+1}`` depends neither on ``u_i`` nor on ``xi_i``. (Integrating a held input inside
the flow instead gives x_{i+1} a weak dependence on u_i, of order b dt^2 / 2, and the sampled plant
a zero near -1: exactly -1 for the exact flow, -(m - 1)/(m + 1) for m semi-implicit Euler
substeps, -(m + 1)/(m - 1) for explicit ones. A law that inverts x one step ahead cancels that
zero, so its input rings at the Nyquist frequency, undamped or growing.)

**Model.** S-NGRC on the two-dimensional state X = (x, v) (:mod:`eegctl.model.ngrc`):
``X_{i+1} = W_X O_X(X_i, X_{i-1}) + w_u u_i + w_n eta_i + c``, with u and the noise feature
entering as the second of two columns (their x columns are zero: nothing but v receives them).
With one Euler substep the plant's step is a cubic polynomial of X_i plus ``b dt u_i + eta_i``,
inside the feature span: the model is then exact.

**Two-step inverse law** (:class:`TwoStepInverse`). At step i choose u_i so that the model's
two-step prediction satisfies::

    xhat_{i+2}(u_i) - xd_{i+2} = k (xhat_{i+1}(u_i) - xd_{i+1}),
    Xhat_{i+1}(u) = W_X O_X(X_i, X_{i-1}) + w_u u + w_n On_i + c,
    xhat_{i+2}(u) = [W_X O_X(Xhat_{i+1}(u), X_i) + c]_x        (u_{i+1} and eta_{i+1} at 0),

``On_i`` = eta_i (oracle) or 0 (causal), |k| < 1. The equation is exactly a cubic polynomial in u_i
(the features are cubic in ``Xhat_{i+1}``, which is affine in u_i); u_i is its root on the cubic's
monotone branch through u = 0, or that branch's end when the target is out of the model's two-step
reach (:mod:`eegctl.control.two_step`: the cubic's coefficients in closed form, the root by
Newton's method inside a bracket, to rounding). ``u_{i+1}`` and ``eta_{i+1}`` are set to 0 in
the prediction because they do not reach ``x_{i+2}`` (x-row of w_u and w_n zero in the plant,
learned close to zero). The target (xd_{i+1}, xd_{i+2}) is a target for x only: v is left free,
and is whatever the x target needs (a noisy target makes v and u large: see the report).

*Oracle.* With an exact model the prediction is the plant's own step, so
``x_{i+2} = xd_{i+2} + k (x_{i+1} - xd_{i+1})``: with k = 0, x hits every target from the second
controlled state on (the first, x_{t0+1}, is fixed by the start state). Every x target is
reachable (the plant is controllable in x in two steps) as long as |u| stays within its bound.

*Causal floor of the law.* With an exact model and ``On_i = 0``, ``Xhat_{i+1} = X_{i+1} - (0,
eta_i)`` and ``xhat_{i+1} = x_{i+1}``, so the error obeys exactly::

    e_{i+2} = k e_{i+1} + c_i,   c_i = Phi_x(x_{i+1}, v_{i+1}) - Phi_x(x_{i+1}, v_{i+1} - eta_i),

the realized effect of the step's velocity noise on the x two steps ahead (``c_i = dt eta_i
(1 + dt dF/dv)`` for one semi-implicit Euler substep, the OscillatorSDE's scheme, when F is linear
in v; about ``dt eta_i (1 + dt dF/dv / 2)`` for the exact flow). No causal law of
this form does better. :func:`floor_increments` computes c_i from the realized states and noise;
the floor is :func:`eegctl.evaluate.metrics.causal_floor` of that recursion from the realized
first error e_{t0+1}. The stationary value is ``~ dt sqrt(mean eta^2) / sqrt(1 - k^2)``: a factor
dt below the velocity noise, because x integrates v. That small x error is bought with v and u:
the law cancels each step's velocity noise with u, so |u| is of order ``G / (b sqrt(dt))``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Any, Protocol, cast

import numpy as np

from eegctl.errors import ConfigError, ModelError
from eegctl.model import NGRC
from eegctl.options import NOISE_MODES

from .inverse import check_gain
from .two_step import TwoStepCubic, branch_root

__all__ = ["OSCILLATOR_LAW", "OscillatorPlant", "PlantRun", "SampledPlant", "TwoStepInverse", "TwoStepRun",
           "floor_increments", "run_two_step", "simulate_plant"]

OSCILLATOR_LAW = ("two-step inverse on x: u_i solves xhat_(i+2)(u_i) - xd_(i+2) = k (xhat_(i+1)(u_i) - xd_(i+1)) "
                  "with the S-NGRC on (x, v) composed twice (u_(i+1) and eta_(i+1) at 0)")
"""The oscillator control law in one line (recorded in every result)."""


class OscillatorPlant(Protocol):
    """What the control needs of :class:`eegctl.simulate.oscillator.OscillatorSDE`."""

    @property
    def input_gain(self) -> float: ...

    @property
    def diff2_coef(self) -> np.ndarray: ...

    def diff2(self, x: np.ndarray, v: np.ndarray) -> np.ndarray: ...

    def simulate(self, x0, v0, n_steps, dt, rng, *, n_paths=1, substeps=None, u=None, noise=None
                 ) -> tuple[np.ndarray, np.ndarray]: ...


@dataclass(frozen=True)
class SampledPlant:
    """The sampled plant of the module docstring: ``system`` stepped at ``dt`` (flow, then kick).

    Attributes
    ----------
    system : OscillatorPlant
        The oscillator model (its F, G^2 and input gain b).
    dt : float
        Step, s.
    substeps : int or None
        Substeps of the deterministic flow (None: the model's stable default).
    """

    system: OscillatorPlant
    dt: float
    substeps: int | None = None
    _drift_only: OscillatorPlant = field(init=False, repr=False, compare=False)
    _drift: Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]] | None = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        # the flow runs the model with G = 0, so that its substeps draw no noise inside a step
        drift_only = replace(cast(Any, self.system), diff2_coef=np.zeros_like(self.system.diff2_coef))
        object.__setattr__(self, "_drift_only", drift_only)
        # one F for all states: its flow set up once (OscillatorSDE.drift_flow), else a drift-only simulate per call
        system = cast(Any, self.system)
        shared = hasattr(system, "drift_flow") and np.ndim(system.force_coef) == 1
        object.__setattr__(self, "_drift", system.drift_flow(self.dt, self.substeps) if shared else None)

    def flow(self, x, v) -> tuple[np.ndarray, np.ndarray]:
        """The deterministic flow Phi_dt of ``dx = v dt, dv = F dt`` over one step, for arrays of states (n,)."""
        x, v = np.atleast_1d(np.asarray(x, dtype=float)), np.atleast_1d(np.asarray(v, dtype=float))
        n = x.size
        if self._drift is not None:
            return self._drift(x.reshape(n), v.reshape(n))
        xs, vs = self._drift_only.simulate(x, v, 1, self.dt, None, n_paths=n, substeps=self.substeps,
                                           noise=np.zeros((1, n)))
        return np.asarray(xs)[1].reshape(n), np.asarray(vs)[1].reshape(n)

    def noise(self, x, v, xi) -> np.ndarray:
        """``eta = G(x, v) sqrt(dt) xi`` (G^2 clipped at 0): the velocity noise of one step."""
        g2 = np.asarray(self.system.diff2(np.asarray(x, dtype=float), np.asarray(v, dtype=float)), dtype=float)
        return np.sqrt(np.clip(g2, 0.0, None)) * np.sqrt(self.dt) * np.asarray(xi, dtype=float)

    def step(self, x, v, u, xi) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One step (module docstring): returns ``(x_next, v_next, eta)``."""
        eta = self.noise(x, v, xi)
        x1, v1 = self.flow(x, v)
        return x1, v1 + float(self.system.input_gain) * self.dt * np.asarray(u, dtype=float) + eta, eta


@dataclass(frozen=True)
class PlantRun:
    """One path of the sampled plant: ``x, v`` (n_steps + 1,), ``eta`` (n_steps,), NaN after divergence.

    ``diverged_at`` is the first state index beyond the bound or non-finite (-1: never).
    """

    x: np.ndarray
    v: np.ndarray
    eta: np.ndarray
    diverged_at: int


def _out_of_bounds(x: float, v: float, bound: float) -> bool:
    return not (np.isfinite(x) and np.isfinite(v) and abs(x) <= bound and abs(v) <= bound)


def simulate_plant(plant: SampledPlant, x0: float, v0: float, u: np.ndarray, xi: np.ndarray, *, bound: float) -> PlantRun:
    """The sampled plant from (x0, v0) under the input ``u`` (n,) with the standard normal draws ``xi`` (n,)."""
    n = len(xi)
    x, v, eta = np.full(n + 1, np.nan), np.full(n + 1, np.nan), np.zeros(n)
    x[0], v[0] = x0, v0
    for i in range(n):
        xn, vn, e = plant.step(x[i : i + 1], v[i : i + 1], u[i], xi[i])
        eta[i] = e[0]
        if _out_of_bounds(xn[0], vn[0], bound):
            return PlantRun(x, v, eta, i + 1)
        x[i + 1], v[i + 1] = xn[0], vn[0]
    return PlantRun(x, v, eta, -1)


@dataclass(frozen=True)
class TwoStepInverse:
    """The two-step inverse law on x from an S-NGRC fitted on (x, v) (module docstring).

    Attributes
    ----------
    W_X : ndarray, shape (2, n_state_features)
    w_u, w_n : ndarray, shape (2,)
        Weights of the input and of the velocity-noise feature (the second column of the model's
        W_u and W_n).
    c : ndarray, shape (2,)
        Constant.
    gain : float
        k (|k| < 1).
    noise_mode : {"causal", "oracle"}
    trigger : float
        Recompute u only when ``|x_i - xd_i| >= trigger`` (0: every step), else hold it.
    u_max : float
        Bound on |u| (np.inf: none).
    """

    W_X: np.ndarray
    w_u: np.ndarray
    w_n: np.ndarray
    c: np.ndarray
    gain: float
    noise_mode: str
    trigger: float = 0.0
    u_max: float = np.inf

    @classmethod
    def from_model(cls, model: NGRC, *, gain: float = 0.0, noise_mode: str = "causal", trigger: float = 0.0,
                   u_max: float = np.inf, min_gain: float = 1e-12) -> TwoStepInverse:
        """The law of a fitted two-dimensional S-NGRC (input and noise in its second columns).

        Raises :class:`ConfigError` for a bad setting, :class:`ModelError` when the learned input
        weight on v is below ``min_gain`` (the training perturbation was too weak to see u).
        """
        from sklearn.utils.validation import check_is_fitted

        check_is_fitted(model, "coef_")
        if noise_mode not in NOISE_MODES:
            from eegctl.errors import check_option

            check_option("noise_mode", noise_mode, NOISE_MODES)
        if model.n_dim_ != 2 or model.W_n_ is None:
            raise ConfigError("the two-step law needs an S-NGRC fitted on (x, v) with the noise feature.")
        if not (np.isfinite(trigger) and trigger >= 0):
            raise ConfigError(f"trigger must be a finite number >= 0, got {trigger!r}.")
        if not (u_max > 0):
            raise ConfigError(f"u_max must be > 0 (inf for no bound), got {u_max!r}.")
        k = float(check_gain(gain, 1)[0, 0])
        w_u = np.array(model.W_u_[:, 1], dtype=float)
        if not (np.isfinite(w_u[1]) and abs(w_u[1]) >= min_gain):
            raise ModelError(
                "training perturbation too weak: raise --perturbation-amplitude (pipeline key perturbation.amplitude). "
                f"The learned weight of the input on the velocity is {w_u[1]:.3g} (limit {min_gain:.3g}), so the "
                "two-step law would divide by almost 0.")
        return cls(W_X=np.array(model.W_X_, dtype=float), w_u=w_u, w_n=np.array(model.W_n_[:, 1], dtype=float),
                   c=np.array(model.intercept_, dtype=float), gain=k, noise_mode=noise_mode, trigger=float(trigger),
                   u_max=float(u_max))

    @cached_property
    def cubic(self) -> TwoStepCubic:
        """The law's equation as a cubic in u (:class:`eegctl.control.two_step.TwoStepCubic`)."""
        return TwoStepCubic(W_X=self.W_X, w_u=self.w_u, w_n=self.w_n, c=self.c)

    def solve_lanes(self, X: np.ndarray, Xp: np.ndarray, xd1, xd2, k=None, eta=0.0) -> np.ndarray:
        """u per lane (n,) for states ``X = X_i``, ``Xp = X_{i-1}`` (n, 2), targets ``xd1 = xd_{i+1}``,
        ``xd2 = xd_{i+2}``, gains ``k`` (default: the law's) and noise feature ``eta`` (each a number or (n,)).

        The root of the law's cubic on its monotone branch through u = 0, or that branch's end when
        the target is beyond it (:func:`eegctl.control.two_step.branch_root`); unbounded (the caller
        clips). A lane whose state is not finite gets 0; one whose cubic overflows, NaN. Raises
        :class:`ModelError` where ``d xhat_(i+2) / du`` at u = 0 is 0 or not finite.
        """
        X, Xp = np.atleast_2d(np.asarray(X, dtype=float)), np.atleast_2d(np.asarray(Xp, dtype=float))
        n = X.shape[0]
        live = np.isfinite(X).all(axis=1) & np.isfinite(Xp).all(axis=1)
        u = np.zeros(n)
        if not live.any():
            return u

        def lanes(a) -> np.ndarray:
            return np.broadcast_to(np.asarray(a, dtype=float), (n,))[live]

        with np.errstate(over="ignore", invalid="ignore"):
            a = self.cubic.coefficients(X[live], Xp[live], lanes(xd1), lanes(xd2),
                                        lanes(self.gain if k is None else k), lanes(eta))
        bad = ~(np.isfinite(a[1]) & (a[1] != 0.0))
        if bad.any():
            i = int(np.flatnonzero(live)[np.argmax(bad)])
            raise ModelError(f"the two-step law has no usable input gain at x = {X[i, 0]:.4g}, v = {X[i, 1]:.4g} "
                             f"(d xhat_(i+2) / du = {a[1, np.argmax(bad)]:.3g}); the S-NGRC cannot steer x there.")
        ok = np.isfinite(a).all(axis=0)
        out = np.full(ok.size, np.nan)
        out[ok] = branch_root(a[:, ok])[0]
        u[live] = out
        return u

    def solve(self, X: np.ndarray, Xp: np.ndarray, xd1: float, xd2: float, eta: float = 0.0) -> float:
        """u_i for the state ``X = X_i``, ``Xp = X_{i-1}`` (each (x, v)), targets xd_{i+1}, xd_{i+2}.

        ``eta`` is the noise feature given to the controller (the coming eta_i in oracle mode, 0
        causal). One lane of :meth:`solve_lanes`; unbounded (the caller clips).
        """
        return float(self.solve_lanes(np.reshape(X, (1, 2)), np.reshape(Xp, (1, 2)), xd1, xd2, eta=eta)[0])


@dataclass(frozen=True)
class TwoStepRun:
    """One controlled path of the sampled plant under :class:`TwoStepInverse`.

    Attributes
    ----------
    x, v : ndarray, shape (n_steps + 1,)
        States (NaN after divergence).
    u : ndarray, shape (n_steps,)
        Applied input (after saturation).
    eta : ndarray, shape (n_steps,)
        Velocity noise increments the plant applied.
    floor_c : ndarray, shape (n_steps - 1,)
        Realized noise contributions c_i of :func:`floor_increments` (c_i reaches x_{i+2}).
    updated, saturated : ndarray of bool, shape (n_steps,)
        Steps on which u was recomputed (event trigger) and steps on which it was clipped at the bound.
    diverged_at : int
        First state index beyond the bound (-1: never).
    noise_mode : str
        "causal" or "oracle".
    """

    x: np.ndarray
    v: np.ndarray
    u: np.ndarray
    eta: np.ndarray
    floor_c: np.ndarray
    updated: np.ndarray
    saturated: np.ndarray
    diverged_at: int
    noise_mode: str


def floor_increments(plant: SampledPlant, x: np.ndarray, v: np.ndarray, eta: np.ndarray) -> np.ndarray:
    """``c_i = Phi_x(x_{i+1}, v_{i+1}) - Phi_x(x_{i+1}, v_{i+1} - eta_i)`` for i = 0 .. n - 2 (finite states only).

    ``x, v`` (n + 1,) states, ``eta`` (n,) the applied velocity noise; the effect of eta_i on
    x_{i+2}, which the ideal causal two-step law cannot foresee (module docstring).
    """
    m = min(len(eta) - 1, int(np.sum(np.isfinite(x))) - 2)
    if m <= 0:
        return np.zeros(0)
    x1, v1 = x[1 : m + 1], v[1 : m + 1]
    with_noise, _ = plant.flow(x1, v1)
    without, _ = plant.flow(x1, v1 - eta[:m])
    return with_noise - without


def run_two_step(law: TwoStepInverse, plant: SampledPlant, X0: np.ndarray, Xm1: np.ndarray, x_des: np.ndarray,
                 xi: np.ndarray, *, bound: float) -> TwoStepRun:
    """Control the sampled plant from ``X0 = (x, v)`` at the control start (``Xm1`` the state before it).

    ``x_des`` (n_steps + 2,) the x targets from the start on (the last input aims two steps
    ahead); ``xi`` (n_steps,) the standard normal draws of the plant noise.
    """
    n = len(xi)
    if len(x_des) != n + 2:
        raise ConfigError(f"x_des must hold {n + 2} targets for {n} steps, got {len(x_des)}.")
    x, v = np.full(n + 1, np.nan), np.full(n + 1, np.nan)
    u, eta = np.full(n, np.nan), np.zeros(n)
    x[0], v[0] = X0
    upd, sat = np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
    Xp, held, div = np.asarray(Xm1, dtype=float), 0.0, -1
    oracle, b, dt = law.noise_mode == "oracle", float(plant.system.input_gain), plant.dt
    for i in range(n):
        X = np.array([x[i], v[i]])
        eta[i] = plant.noise(X[0], X[1], xi[i])
        if law.trigger == 0.0 or abs(X[0] - x_des[i]) >= law.trigger:
            held = law.solve(X, Xp, x_des[i + 1], x_des[i + 2], eta[i] if oracle else 0.0)
            upd[i] = True
        if abs(held) > law.u_max:
            held, sat[i] = float(np.clip(held, -law.u_max, law.u_max)), True
        u[i] = held
        xf, vf = plant.flow(X[:1], X[1:])
        xn, vn = xf[0], vf[0] + b * dt * held + eta[i]
        if _out_of_bounds(xn, vn, bound):
            div = i + 1
            break
        x[i + 1], v[i + 1], Xp = xn, vn, X
    c = floor_increments(plant, x, v, eta)
    return TwoStepRun(x=x, v=v, u=u, eta=eta, floor_c=c, updated=upd, saturated=sat, diverged_at=div,
                      noise_mode=law.noise_mode)
