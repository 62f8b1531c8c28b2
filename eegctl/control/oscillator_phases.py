"""Phases A, B and C of the control run on the oscillator class (METHOD.md section 6, issue 13 item 8).

The same three phases as the one-dimensional run (:mod:`eegctl.control.training`,
:mod:`eegctl.control.phases`) on the sampled oscillator plant of :mod:`eegctl.control.oscillator`:

- **Phase A**: the plant driven by the random perturbation u (in dv, x units / s^2) from the
  seizure-state data's first sample; S-NGRC on X = (x, v) with the velocity-noise feature and a
  constant, ridge alpha chosen on the validation tail.
- **Phase B**: one-step prediction of the next ``validate_steps`` steps, with the true noise
  feature and causally (feature 0); RMSEs of x (comparable with the one-dimensional class) and v.
- **Phase C**: the two-step inverse law from the data at ``control_start`` toward the resting
  block, beside the uncontrolled plant with the same noise draws.

The data carry x only. The velocity of a start state is the central difference
``(x_{j+1} - x_{j-1}) / (2 dt)`` of the data (a start value for a simulation, nothing more).
Phase C starts from the data's state at ``control_start - 1`` and one uncontrolled step of the
plant: the S-NGRC's features hold two successive states, and in the sampled plant x_{i+1} is a
function of X_i alone, so the training features are exactly collinear there and the model is
exact only on state pairs the plant can produce (a data pair (X_{t0-1}, X_{t0}) with
finite-difference velocities is not one).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from eegctl.errors import ModelError
from eegctl.model import NGRC
from eegctl.simulate import SDEPaths

from .closed_loop import ClosedLoopRun
from .oscillator import SampledPlant, TwoStepInverse, TwoStepRun, run_two_step, simulate_plant
from .phases import PhasePlan
from .training import NGRCTraining, perturbation

__all__ = ["OscillatorPhaseC", "OscillatorTraining", "TrainedOscillator", "data_velocity", "metrics_view",
           "run_oscillator_phase_c", "train_oscillator_ngrc"]


def data_velocity(x: np.ndarray, j: int, dt: float) -> float:
    """Central-difference velocity of the data ``x`` at sample j (one-sided at the ends)."""
    lo, hi = max(j - 1, 0), min(j + 1, len(x) - 1)
    return float((x[hi] - x[lo]) / ((hi - lo) * dt))


def _pad(a: np.ndarray) -> np.ndarray:
    """(n,) -> (n, 2) with a zero first (x) column: the input and the noise enter v only."""
    return np.column_stack((np.zeros(len(a)), a))


@dataclass(frozen=True)
class OscillatorTraining:
    """What the S-NGRC on (x, v) adds to :class:`NGRCTraining` (whose ``W_u``/``W_n`` are its v-row).

    Attributes
    ----------
    W_u_x, W_n_x : float
        Learned x-row weights of the input and the noise feature (0 in the plant: relative degree 2).
    one_step_rmse_v, one_step_rmse_v_causal : float
        Phase B one-step RMSE of v (x units / s), with the true noise feature and with it at 0.
    input_gain : float
        The plant's b; ``NGRCTraining.W_u_exact`` is b dt.
    """

    W_u_x: float
    W_n_x: float
    one_step_rmse_v: float
    one_step_rmse_v_causal: float
    input_gain: float


@dataclass(frozen=True)
class TrainedOscillator:
    """A trained S-NGRC on (x, v) with its summaries and the Phase A/B series (x, v (n + 1,); u, noise (n,);
    pred, pred_causal (validate_steps, 2))."""

    model: NGRC
    summary: NGRCTraining
    extra: OscillatorTraining
    x: np.ndarray
    v: np.ndarray
    u: np.ndarray
    noise: np.ndarray
    pred: np.ndarray
    pred_causal: np.ndarray


def train_oscillator_ngrc(
    plant: SampledPlant, x0: float, v0: float, *, train_steps: int, validate_steps: int, law: str,
    amplitude: float, rng_u: np.random.Generator, rng_w: np.random.Generator, bound: float,
) -> TrainedOscillator:
    """Phases A and B on the sampled oscillator plant (module docstring; arguments as :func:`train_ngrc`).

    Raises
    ------
    ModelError
        The perturbed trajectory diverged.
    """
    T, V = train_steps, validate_steps
    u = perturbation(law, amplitude, T + V, rng_u)[:, 0]
    run = simulate_plant(plant, x0, v0, u, rng_w.standard_normal(T + V), bound=bound)
    if run.diverged_at >= 0:
        raise ModelError(
            f"the oscillator model diverged at step {run.diverged_at} of the perturbed training trajectory "
            f"(|x| or |v| > {bound:g}), so no S-NGRC can be trained on it. Lower --perturbation-amplitude, or use "
            "the one-dimensional class (--model-class 1d).")
    X, U, N = np.column_stack((run.x, run.v)), _pad(u), _pad(run.eta)
    model = NGRC(noise_feature=True, constant=True).fit(X[: T + 1], U[: T + 1], N[: T + 1])
    seg = slice(T - 1, T + V + 1)
    pred = model.predict(X[seg], U[seg], N[seg])
    pred_c = model.predict(X[seg], U[seg], np.zeros_like(N[seg]))
    truth = X[T + 1 :]

    def rms(p: np.ndarray, j: int) -> float:
        return float(np.sqrt(np.mean((p[:, j] - truth[:, j]) ** 2)))

    W_n = model.W_n_
    assert W_n is not None  # noise_feature=True
    b, dt = float(plant.system.input_gain), plant.dt
    summary = NGRCTraining(
        ridge_alpha=model.alpha_, one_step_rmse=rms(pred, 0), one_step_rmse_causal=rms(pred_c, 0),
        validation_rmse=model.val_rmse_, train_rmse=model.train_rmse_,
        alpha_min=float(model.alphas_.min()), alpha_max=float(model.alphas_.max()), n_alphas=int(model.alphas_.size),
        alpha_at_grid_bottom=bool(model.alpha_ == model.alphas_.min()),
        W_u=float(model.W_u_[1, 1]), W_u_exact=b * dt, W_n=float(W_n[1, 1]), W_n_exact=1.0,
        n_features=int(model.n_features_), features=tuple(model.feature_names(["x", "v"])),
        train_steps=T, validate_steps=V, alphas_continued=int(model.n_alphas_continued_),
    )
    extra = OscillatorTraining(W_u_x=float(model.W_u_[0, 1]), W_n_x=float(W_n[0, 1]), one_step_rmse_v=rms(pred, 1),
                               one_step_rmse_v_causal=rms(pred_c, 1), input_gain=b)
    return TrainedOscillator(model=model, summary=summary, extra=extra, x=run.x, v=run.v, u=u, noise=run.eta,
                             pred=pred, pred_causal=pred_c)


@dataclass(frozen=True)
class OscillatorPhaseC:
    """Phase C on the oscillator: the controlled run, the uncontrolled baseline (same draws) and the x targets.

    ``x_des`` has ``control_steps + 3`` entries (the run has ``control_steps + 1`` plant steps, so
    that ``control_steps`` inputs reach x; the law aims two steps ahead).
    """

    controlled: TwoStepRun
    uncontrolled_x: np.ndarray
    uncontrolled_v: np.ndarray
    uncontrolled_diverged_at: int
    x_des: np.ndarray


def run_oscillator_phase_c(
    model: NGRC, plant: SampledPlant, window: np.ndarray, plan: PhasePlan, *, gain: float,
    noise_mode: str, trigger: float, u_max: float, rng: np.random.Generator, bound: float,
) -> OscillatorPhaseC:
    """Control the sampled oscillator plant from the seizure state toward the resting block (module docstring)."""
    L, t0, n, dt = plan.target_samples, plan.control_start, plan.control_steps, plant.dt
    rest, data = window[:L], window[L:]
    law = TwoStepInverse.from_model(model, gain=gain, noise_mode=noise_mode, trigger=trigger, u_max=u_max)
    x_des = rest[(t0 + np.arange(n + 3)) % L]
    xi = rng.standard_normal(n + 2)
    Xm1 = np.array([data[t0 - 1], data_velocity(data, t0 - 1, dt)])
    x0, v0, _ = plant.step(Xm1[:1], Xm1[1:], 0.0, xi[:1])
    X0, xi = np.array([x0[0], v0[0]]), xi[1:]
    ctrl = run_two_step(law, plant, X0, Xm1, x_des, xi, bound=bound)
    unc = simulate_plant(plant, X0[0], X0[1], np.zeros(n + 1), xi, bound=bound)
    return OscillatorPhaseC(controlled=ctrl, uncontrolled_x=unc.x, uncontrolled_v=unc.v,
                            uncontrolled_diverged_at=unc.diverged_at, x_des=x_des)


def metrics_view(pc: OscillatorPhaseC, gain: float, dt: float) -> tuple[ClosedLoopRun, SDEPaths, np.ndarray]:
    """Phase C seen from its first controllable state, for :func:`eegctl.evaluate.control_metrics`.

    Row 0 is x_{t0+1} (fixed by the start state), input j is u_j (it reaches x_{t0+j+2}) and the
    noise of step j is the floor increment c_j, so the one-dimensional metrics and their causal
    floor recursion ``e*_(j+1) = k e*_j + noise_j`` are those of the two-step law. Returns the
    controlled view, the uncontrolled run from x_{t0+1} (x only) and the targets from xd_{t0+1}.
    """
    r = pc.controlled
    n = len(r.u) - 1  # inputs that reach x inside the run
    x = r.x[1:]
    xd = pc.x_des[1 : n + 2]
    noise = np.zeros(n)
    noise[: len(r.floor_c)] = r.floor_c[:n]
    view = ClosedLoopRun(
        x=x[:, None, None], u=r.u[:n, None, None], e=(x - xd)[:, None, None], x_des=xd[:, None, None],
        noise=noise[:, None, None], n_updates=np.array([int(r.updated[:n].sum())]),
        n_saturated=np.array([int(r.saturated[:n].sum())]),
        diverged_at=np.array([_shift(r.diverged_at)]), noise_mode=r.noise_mode, gain=np.array([[gain]]), dt=dt,
    )
    xu = pc.uncontrolled_x[1 : n + 2]
    unc = SDEPaths(x=xu[:, None, None], noise=np.zeros((n, 1, 1)), dw=np.zeros((n, 1, 1)), dt=dt,
                   diverged_at=np.array([_shift(pc.uncontrolled_diverged_at)]))
    return view, unc, xd


def _shift(diverged_at: int) -> int:
    """A divergence index of the run as an index of the view from x_{t0+1}."""
    return diverged_at - 1 if diverged_at > 0 else -1
