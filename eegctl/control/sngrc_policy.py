"""The S-NGRC control laws as device policies (:class:`eegctl.control.device.Policy`), vectorized over lanes.

A law designed from a recording runs on a plant through :func:`eegctl.control.device.run_device`:
at control step ``j`` it sees only ``y_j``, the normalized block mean the device measured. Both
policies here are causal (noise feature 0: a device cannot know the coming noise) and serve
``n_lanes`` lanes with one shared model and a gain ``k`` and a target per lane (a sweep is one
call).

- :class:`InversePolicy`: the paper's one-step inverse law of a 1-D S-NGRC
  (:mod:`eegctl.control.inverse`, its compiled matrices), ``e_{j+1} = k e_j`` predicted.
- :class:`TwoStepPolicy`: the oscillator class's two-step inverse law on x
  (:class:`eegctl.control.oscillator.TwoStepInverse`), with the velocity estimated by the model
  from the measured block means (a deadbeat observer), and u the root of the law's cubic on its
  monotone branch through u = 0, or that branch's end for a target out of the model's two-step
  reach (:mod:`eegctl.control.two_step`).

**Objectives** (:data:`eegctl.options.OBJECTIVES`): ``track`` follows a target path (one row per
control step, row ``j`` the target of ``y_j``; the paper's resting-state sample path), ``suppress``
holds a constant target (the resting-state mean; for the oscillator law x at the mean, v free,
which the law drives to 0 with x held).

**Units** (INTERFACE_14 "Units"). Measurements and targets are in normalized units (the pipeline's
min-max normalization to [-0.5, 0.5], done causally by the device's normalizer). ``u`` is in
controller units:

- 1-D law: normalized units / s (u enters the drift: ``dX = (f + u) dt + g dW``). A plant whose
  observation moves at ``response`` obs_units / s per input unit has, in these units,
  ``b_true = response / normalizer.scale``.
- Oscillator law: normalized units / s^2 (u enters ``dv`` with the model's input gain, 1 for an
  identified model). The nominal ``b_true`` is ``response / normalizer.scale / dt_c``: a plant
  input held over one control step moves the observation by ``response s dt_c``, the displacement
  a velocity kick of ``b dt_c u`` over one step gives, i.e. the acceleration ``response s / dt_c``.

The device divides u by ``b_assumed`` to get the plant input; ``b_true / b_assumed`` is the
actuator ratio.

Each policy keeps the measurement history the NG-RC features need (the previous measurement;
two for the oscillator law). Step ``j = 0`` resets it from ``history`` (the measurements before
the control start, oldest first), so a policy object can be reused across runs.
"""

from __future__ import annotations

import numpy as np

from eegctl.errors import ConfigError, check_option
from eegctl.model import NGRC
from eegctl.model.features import StateFeatureMap
from eegctl.options import OBJECTIVES
from eegctl.simulate import OscillatorSDE

from .inverse import InverseController
from .oscillator import SampledPlant, TwoStepInverse

__all__ = ["InversePolicy", "TwoStepPolicy", "lane_gains", "relative_degree_one_gain"]


def lane_gains(gain, n_lanes: int) -> np.ndarray:
    """``gain`` (a number or one per lane) as an (n_lanes,) array; every |k| must be < 1."""
    try:
        k = np.broadcast_to(np.asarray(gain, dtype=float), (n_lanes,)).copy()
    except ValueError:
        k = None
    if k is None or not np.all(np.isfinite(k)) or np.any(np.abs(k) >= 1.0):
        raise ConfigError(f"gain must be a number or {n_lanes} numbers with |k| < 1 (e_(j+1) = k e_j decays), "
                          f"got {gain!r}; use e.g. 0.5, or k = exp(-a dt_c) for a closed-loop rate a per second.")
    return k


def relative_degree_one_gain(ratio: float, k: float) -> float:
    """Linearized per-step gain of :class:`TwoStepPolicy` on a plant of relative degree 1 (the input in dx).

    For a slow model (F ~ 0: the law of a double integrator) on a pure-integrator plant
    ``x_{j+1} = x_j + ratio dt_c^2 u_j`` (``ratio`` = b_true / b_assumed at the nominal oscillator gain),
    with ``w_j = dt_c^2 u_j`` the loop is::

        x_{j+1} = (1 + ratio (k - 1)) x_j + ratio (k - 2) (1 + ratio) w_{j-1},
        w_j     = (k - 1) x_j + (k - 2) (1 + ratio) w_{j-1}:

    the law answers the velocity kick it expects its last input to have given, and that row alone has
    modulus ``(2 - k)(1 + ratio) > 1``. The spectral radius (returned) exceeds 1 for every ratio >= 0
    and |k| < 1: an alternating mode that no b_assumed repairs (tests/unit/test_two_step_mismatch.py
    checks it against the policy on such a plant).
    """
    M = np.array([[1 + ratio * (k - 1), ratio * (k - 2) * (1 + ratio)], [k - 1, (k - 2) * (1 + ratio)]])
    return float(np.max(np.abs(np.linalg.eigvals(M))))


class _Targets:
    """Per-lane targets: a path (rows = control steps; past its end the last row holds) or a constant."""

    def __init__(self, objective: str, target, n_lanes: int) -> None:
        check_option("objective", objective, OBJECTIVES)
        t = np.asarray(target, dtype=float)
        if objective == "suppress":
            if t.ndim > 1:
                raise ConfigError(f"a 'suppress' target is one number or one per lane, got shape {t.shape}.")
            path = np.broadcast_to(t, (n_lanes,))[None, :]
        else:
            if t.ndim == 1:
                t = t[:, None]
            if t.ndim != 2 or t.shape[0] < 1 or t.shape[1] not in (1, n_lanes):
                raise ConfigError(f"a 'track' target is a path of shape (n_steps,) or (n_steps, {n_lanes}), "
                                  f"got shape {np.shape(target)}.")
            path = np.broadcast_to(t, (t.shape[0], n_lanes))
        if not np.all(np.isfinite(path)):
            raise ConfigError("the control target must be finite.")
        self.objective, self.path = objective, np.ascontiguousarray(path)

    def __call__(self, j: int) -> np.ndarray:
        """Target of y_j, (n_lanes,)."""
        return self.path[min(j, self.path.shape[0] - 1)]


def _history(history, y0: np.ndarray, m: int) -> list[np.ndarray]:
    """The last ``m`` measurements before step 0 (oldest first), padded with the oldest known one."""
    rows = [] if history is None else list(np.atleast_2d(np.asarray(history, dtype=float)))
    rows = [np.broadcast_to(r, y0.shape).astype(float) for r in rows[-m:]]
    while len(rows) < m:
        rows.insert(0, rows[0] if rows else y0.copy())
    return rows


class InversePolicy:
    """The causal one-step inverse law of a trained 1-D S-NGRC, per lane (module docstring).

    ``u_j = W_u^{-1} [r_{j+1} + k (y_j - r_j) - W_X O_X(y_j, y_{j-1}) - c]`` with the noise feature
    at 0, from the compiled matrices of :class:`~eegctl.control.inverse.InverseController`.

    Parameters
    ----------
    model : NGRC
        A fitted 1-D S-NGRC (e.g. :func:`eegctl.control.training.train_ngrc` at the control step).
    gain : float or ndarray (n_lanes,)
        k per lane (|k| < 1); ``k = exp(-a dt_c)`` for a closed-loop rate a per second.
    objective : {"track", "suppress"}
    target : ndarray
        ``track``: the path (n_steps,) or (n_steps, n_lanes), normalized units, row j the target of
        y_j; ``suppress``: the resting-state mean (a number or (n_lanes,)).
    n_lanes : int
    history : ndarray, optional
        Measurements before the control start, oldest first ((m,) or (m, n_lanes)); the last is
        y_{-1} of the features at step 0 (default: y_0 itself).
    """

    n_memory = 1

    def __init__(self, model: NGRC, *, gain, objective: str = "track", target, n_lanes: int, history=None) -> None:
        if getattr(model, "n_dim_", None) != 1:
            raise ConfigError("InversePolicy needs a fitted one-dimensional S-NGRC.")
        M, b, feat = InverseController.from_models(model, gain=0.0, noise_mode="causal").compiled()
        nsf = feat.n_features
        self.features, self.dt_model = feat, float(model.W_u_[0, 0])
        self.M_X = np.ascontiguousarray(M[0, 0, :nsf])  # -W_X / W_u
        self.w_inv = float(M[0, 0, nsf + 1])  # 1 / W_u
        self.offset = float(b[0, 0])  # c / W_u
        self.n_lanes, self.k = int(n_lanes), lane_gains(gain, n_lanes)
        self.targets = _Targets(objective, target, self.n_lanes)
        self.history = history
        self._prev = np.zeros((self.n_lanes, 1))
        self._buf = np.empty((self.n_lanes, nsf))

    @property
    def objective(self) -> str:
        return self.targets.objective

    @property
    def input_weight(self) -> float:
        """The model's learned one-step weight of u (normalized units per controller unit; ~ dt_c)."""
        return self.dt_model

    def free_prediction(self, y: np.ndarray, y_prev: np.ndarray) -> np.ndarray:
        """The model's one-step prediction of y (n_lanes,) at u = 0 and noise 0 (used by calibration)."""
        o = self.features(y[:, None], y_prev[:, None], out=self._buf)
        return -(o @ self.M_X - self.offset) / self.w_inv

    def act(self, j: int, y: np.ndarray, x: np.ndarray) -> np.ndarray:
        y = np.asarray(y, dtype=float).reshape(self.n_lanes, 1)
        if j == 0:
            self._prev = _history(self.history, y[:, 0], 1)[0][:, None]
        tgt = self.targets(j + 1) + self.k * (y[:, 0] - self.targets(j))
        o = self.features(y, self._prev, out=self._buf)
        u = o @ self.M_X + self.w_inv * tgt - self.offset
        self._prev = y.copy()
        return u[:, None]


class TwoStepPolicy:
    """The causal two-step inverse law of the oscillator class, per lane (module docstring).

    The law needs ``X_j = (x_j, v_j)`` and ``X_{j-1}``. x is the measurement y; v is not measured.
    Given the continuous-time ``system`` the S-NGRC was trained on (the identified
    :class:`~eegctl.simulate.OscillatorSDE`), the policy estimates v with it (a deadbeat observer,
    noise 0), on the sampled plant :class:`~eegctl.control.oscillator.SampledPlant` at dt_c:

    1. ``x_j`` reveals ``v_{j-1}``: ``vt_{j-1}`` solves ``y_j = Phi_x(y_{j-1}, vt_{j-1})`` (Newton from
       the backward difference ``(y_j - y_{j-1}) / dt_c``);
    2. the flow carries it one step on, plus the kick of the input the plant got (clipped at
       ``u_max``): ``v_j = Phi_v(y_{j-1}, vt_{j-1}) + b dt_c u_{j-1}``.

    On that plant ``v_j`` is then the true velocity but for the step's unforeseeable velocity noise
    eta_{j-1}, and ``(X_j, X_{j-1})`` is a state pair the plant can produce (the S-NGRC is exact only
    on those: its delayed features are collinear in training). Without ``system`` v is the backward
    difference plus the kick, ``(y_j - y_{j-1}) / dt_c + w_u u_{j-1}``: it misses the drift's change of
    v over a step, ``F dt_c``, of the order of ``omega dt_c`` times v, and at 16 Hz and a 2-3 Hz rhythm
    (omega dt_c ~ 1) the law is then unstable on its own model. u solves
    ``xhat_{j+2}(u) - r_{j+2} = k (xhat_{j+1}(u) - r_{j+1})`` on the cubic's monotone branch (or is that
    branch's end: :meth:`~eegctl.control.oscillator.TwoStepInverse.solve_lanes`).

    Parameters
    ----------
    model : NGRC
        A fitted S-NGRC on (x, v) (:func:`eegctl.control.oscillator_phases.train_oscillator_ngrc`
        on :class:`~eegctl.control.oscillator.SampledPlant` at the control step).
    dt : float
        Control step dt_c, s.
    gain, objective, target, n_lanes, history
        As :class:`InversePolicy` (``history``: the last two measurements are used).
    u_max : float or ndarray (n_lanes,)
        The device's bound on |u| (to remember the input the plant got); inf for none.
    system : OscillatorSDE, optional
        The model the S-NGRC was trained on, for the velocity observer (strongly advised).
    """

    n_memory = 2

    def __init__(self, model: NGRC, *, dt: float, gain, objective: str = "track", target, n_lanes: int,
                 history=None, u_max=np.inf, system: OscillatorSDE | None = None) -> None:
        if not (dt > 0 and np.isfinite(dt)):
            raise ConfigError(f"dt must be a positive number of seconds, got {dt!r}.")
        self.law = TwoStepInverse.from_model(model, gain=0.0, noise_mode="causal")
        self.dt, self.n_lanes, self.k = float(dt), int(n_lanes), lane_gains(gain, n_lanes)
        self.targets = _Targets(objective, target, self.n_lanes)
        self.history = history
        self.u_max = np.broadcast_to(np.asarray(u_max, dtype=float), (self.n_lanes,))
        self.features = StateFeatureMap(2)
        self.sampled = None if system is None else SampledPlant(system, self.dt)
        zero = np.zeros(self.n_lanes)
        self._y1, self._v1, self._u1 = zero, zero, zero

    @property
    def objective(self) -> str:
        return self.targets.objective

    @property
    def input_weight(self) -> float:
        """The model's learned one-step weight of u on v (~ b dt_c)."""
        return float(self.law.w_u[1])

    def _start(self, y: np.ndarray) -> None:
        y2, y1 = _history(self.history, y, 2)
        self._y1, self._v1, self._u1 = y1, (y1 - y2) / self.dt, np.zeros(self.n_lanes)

    def _observe(self, y: np.ndarray, *, max_iter: int = 4, tol: float = 1e-10) -> tuple[np.ndarray, np.ndarray]:
        """``(vt_{j-1}, v_j)`` (n_lanes,) of the class docstring: Newton from the backward difference with a
        finite-difference slope (x after one step is close to linear in v: a few iterations reach ``tol``).

        One flow call per iteration gives Phi at ``(v, v + h)``: the slopes of Phi_x and Phi_v. A lane stops
        once its step is within ``tol (1 + |v|)``; its ``Phi_v`` at the final v is then that call's value
        moved along its slope by the last step (exact to O(step^2), rounding level), so no flow call is
        spent on it. Lanes still moving after ``max_iter`` steps, or whose v is not finite (it then falls
        back to the backward difference), get ``Phi_v`` from one more flow call; a lane without a finite
        backward difference (diverged) is not iterated and gets NaN.
        """
        assert self.sampled is not None
        flow, y1, dt = self.sampled.flow, self._y1, self.dt
        v, vn = (y - y1) / dt, np.full(self.n_lanes, np.nan)
        moving = np.flatnonzero(np.isfinite(v))  # a diverged lane (NaN measurement) keeps NaN
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            for _ in range(max_iter):
                m, vm, ym = moving.size, v[moving], y1[moving]
                h = 1e-6 * (1.0 + np.abs(vm))
                xs, vs = flow(np.concatenate((ym, ym)), np.concatenate((vm, vm + h)))
                slope = (xs[m:] - xs[:m]) / h
                ok = np.isfinite(slope) & (slope != 0.0) & np.isfinite(xs[:m])
                step = np.where(ok, (xs[:m] - y[moving]) / np.where(ok, slope, 1.0), 0.0)
                v[moving] = vm - step
                vn[moving] = vs[:m] - (vs[m:] - vs[:m]) / h * step
                moving = moving[~(np.abs(step) <= tol * (1.0 + np.abs(v[moving])))]
                if not moving.size:
                    break
            lost = ~np.isfinite(v) & np.isfinite(y - y1)
            v = np.where(lost, (y - y1) / dt, v)
            redo = np.union1d(moving, np.flatnonzero(lost))
            if redo.size:
                vn[redo] = flow(y1[redo], v[redo])[1]
        return v, vn + float(self.sampled.system.input_gain) * dt * self._u1

    def states(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(X_j, X_{j-1})`` (n_lanes, 2) the law uses after measuring ``y_j`` (class docstring)."""
        if self.sampled is None:
            v = (y - self._y1) / self.dt + self.law.w_u[1] * self._u1
            return np.column_stack((y, v)), np.column_stack((self._y1, self._v1))
        vp, v = self._observe(y)
        return np.column_stack((y, v)), np.column_stack((self._y1, vp))

    def free_prediction(self, X: np.ndarray, Xp: np.ndarray) -> np.ndarray:
        """The model's one-step prediction of v (n_lanes,) at u = 0 and noise 0 (used by calibration)."""
        return self.features(X, Xp) @ self.law.W_X[1] + self.law.c[1]

    def remember(self, X: np.ndarray, u: np.ndarray) -> None:
        """Keep ``X_j`` and the input (clipped at u_max) for the next step."""
        self._y1, self._v1 = X[:, 0].copy(), X[:, 1].copy()
        self._u1 = np.nan_to_num(np.clip(u, -self.u_max, self.u_max))

    def act(self, j: int, y: np.ndarray, x: np.ndarray) -> np.ndarray:
        y = np.asarray(y, dtype=float).reshape(self.n_lanes)
        if j == 0:
            self._start(y)
        X, Xp = self.states(y)
        u = self.law.solve_lanes(X, Xp, self.targets(j + 1), self.targets(j + 2), self.k)
        self.remember(X, u)
        return u[:, None]
