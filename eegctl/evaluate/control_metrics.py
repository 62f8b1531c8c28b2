"""Metrics of one simulated control run of a one-dimensional plant (METHOD.md section 6).

The controlled run (:func:`eegctl.control.run_closed_loop`) and the uncontrolled baseline (the
same plant from the same start with the same Wiener increments) are compared with the desired
trajectory over the steps before either diverged.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from eegctl.control import ClosedLoopRun as ClosedLoop
from eegctl.errors import ModelError
from eegctl.simulate import PolynomialSDE, SDEPaths

from .metrics import (
    FLOOR_DEFINITION,
    OLD_FLOOR_DEFINITION,
    amplitude_ratio,
    causal_floor,
    kde_overlap,
    rmse,
    wasserstein_1,
)

__all__ = ["ControlMetrics", "ControlEvaluation", "clipped_fraction", "control_metrics"]


@dataclass(frozen=True)
class ControlMetrics:
    """Tracking, distribution and effort metrics of one control run (state units).

    Attributes
    ----------
    noise_mode : str
        "causal" or "oracle" (:mod:`eegctl.control.inverse`).
    rmse, uncontrolled_rmse : float
        RMSE to the desired trajectory over X_{t0+1}.. of the controlled and uncontrolled runs.
    causal_floor : float or None
        The RMSE of the ideal causal controller (:func:`eegctl.evaluate.metrics.causal_floor`:
        ``e*_(i+1) = k e*_i + eta_i`` from the realized initial error and noise); None in oracle
        mode, where it does not bound the error (``causal_floor_reference`` holds it).
        ``floor_definition`` states it.
    rmse_over_floor : float or None
        ``rmse / causal_floor_reference`` (None when the floor is 0).
    amplitude_ratio : float or None
        Standard deviation of the controlled over the uncontrolled state.
    std_controlled, std_uncontrolled, std_target : float
        Standard deviations of the states over Phase C.
    wasserstein, uncontrolled_wasserstein : float or None
        Wasserstein-1 distance of the controlled / uncontrolled states to the target.
    kde_overlap, uncontrolled_kde_overlap : float or None
        Overlap of Gaussian KDEs with the target's, in [0, 1]; ``kde_bandwidth`` the pooled
        bandwidth of the controlled one (None where a sample is too short).
    max_abs_u, rms_u : float
        Control effort (normalized units / s); ``u_max`` the bound (None: no bound).
    saturated, n_updates, n_steps, steps_evaluated : int
        Steps at the bound, control recomputations, Phase C steps, steps before divergence.
    diverged : bool
        The controlled run diverged, at step ``diverged_at`` (None if not);
        ``uncontrolled_diverged_at`` likewise for the baseline.
    gain, trigger : float
        The error gain k and the event-trigger threshold.
    """

    noise_mode: str
    rmse: float
    uncontrolled_rmse: float
    causal_floor: float | None
    causal_floor_reference: float
    rmse_over_floor: float | None
    amplitude_ratio: float | None
    std_controlled: float
    std_uncontrolled: float
    std_target: float
    wasserstein: float | None
    kde_overlap: float | None
    kde_bandwidth: float | None
    uncontrolled_wasserstein: float | None
    uncontrolled_kde_overlap: float | None
    max_abs_u: float
    rms_u: float
    u_max: float | None
    saturated: int
    n_updates: int
    n_steps: int
    steps_evaluated: int
    diverged: bool
    diverged_at: int | None
    uncontrolled_diverged_at: int | None
    gain: float
    trigger: float
    floor_definition: str = OLD_FLOOR_DEFINITION


@dataclass(frozen=True)
class ControlEvaluation:
    """The metrics of a control run and its Phase C series, cut before divergence.

    ``series`` holds ``ctrl_x`` (n,), ``ctrl_u``, ``ctrl_e`` (n - 1,) and (n,), ``ctrl_noise``
    (n - 1,), ``unc_x`` (n_u,) and ``x_des`` (n_steps + 1,).
    """

    metrics: ControlMetrics
    series: dict[str, np.ndarray]


def _finite(v: float) -> float | None:
    return float(v) if math.isfinite(v) else None


def _finite_len(x: np.ndarray, diverged_at: int) -> int:
    return x.shape[0] if diverged_at < 0 else int(diverged_at)


def control_metrics(
    controlled: ClosedLoop,
    uncontrolled: SDEPaths,
    x_des: np.ndarray,
    *,
    gain: float,
    trigger: float,
    u_max: float,
    bound: float,
) -> ControlEvaluation:
    """Metrics of a controlled run of one path of a 1-D plant beside its uncontrolled baseline.

    Parameters
    ----------
    controlled : eegctl.control.ClosedLoopRun
        The closed-loop run (one path, one dimension).
    uncontrolled : SDEPaths
        The same plant from the same start with the same Wiener increments, no control.
    x_des : ndarray, shape (n_steps + 1,)
        Desired states.
    gain, trigger, u_max : float
        The controller's settings (recorded; ``gain`` sets the causal floor; ``u_max`` inf is
        recorded as None).
    bound : float
        The divergence bound of the simulation (for the error message).

    Raises
    ------
    ModelError
        The controlled plant diverged at its first step.
    """
    res, mode = controlled, controlled.noise_mode
    x, u, e = res.x[:, 0, 0], res.u[:, 0, 0], res.e[:, 0, 0]
    xu = uncontrolled.x[:, 0, 0]
    d_at, du_at = int(res.diverged_at[0]), int(uncontrolled.diverged_at[0])
    n = _finite_len(x, d_at)
    nu = _finite_len(xu, du_at)
    m = min(n, nu)
    if n < 2:
        raise ModelError(f"the controlled plant diverged at the first step of Phase C (|x| > {bound:g}); no metric "
                         "can be computed. Lower --gain, set --u-max, or use another model.")
    floor = float(causal_floor(res.e[0, 0], res.noise[: n - 1, 0, :], gain)["total"])
    ctl_rmse = float(rmse(e[:n, None])["total"])
    ov, bw = kde_overlap(x[1:n], x_des[1:n])
    ov_u, _ = kde_overlap(xu[1:nu], x_des[1:nu])
    uu = u[: n - 1]
    metrics = ControlMetrics(
        noise_mode=mode,
        rmse=ctl_rmse,
        uncontrolled_rmse=float(rmse((xu[:nu] - x_des[:nu])[:, None])["total"]),
        causal_floor=floor if mode == "causal" else None,
        causal_floor_reference=floor,
        rmse_over_floor=ctl_rmse / floor if floor > 0 else None,
        amplitude_ratio=_finite(float(amplitude_ratio(x[1:m, None], xu[1:m, None])[0])),
        std_controlled=float(np.std(x[1:n])), std_uncontrolled=float(np.std(xu[1:nu])),
        std_target=float(np.std(x_des[1:])),
        wasserstein=_finite(wasserstein_1(x[1:n], x_des[1:n])),
        kde_overlap=_finite(ov), kde_bandwidth=_finite(bw),
        uncontrolled_wasserstein=_finite(wasserstein_1(xu[1:nu], x_des[1:nu])), uncontrolled_kde_overlap=_finite(ov_u),
        max_abs_u=float(np.max(np.abs(uu))), rms_u=float(np.sqrt(np.mean(uu**2))),
        u_max=float(u_max) if math.isfinite(u_max) else None,
        saturated=int(res.n_saturated[0]), n_updates=int(res.n_updates[0]),
        n_steps=int(res.u.shape[0]), steps_evaluated=n - 1,
        diverged=d_at >= 0, diverged_at=d_at if d_at >= 0 else None,
        uncontrolled_diverged_at=du_at if du_at >= 0 else None,
        gain=float(gain), trigger=float(trigger), floor_definition=FLOOR_DEFINITION,
    )
    series = {"ctrl_x": x[:n], "ctrl_u": uu, "ctrl_e": e[:n], "ctrl_noise": res.noise[: n - 1, 0, 0],
              "unc_x": xu[:nu], "x_des": x_des}
    return ControlEvaluation(metrics=metrics, series=series)


def clipped_fraction(system: PolynomialSDE, *series: np.ndarray) -> float:
    """Fraction of the finite states of ``series`` at which the model's g^2 was clipped at 0."""
    allx = np.concatenate([np.ravel(s) for s in series])
    allx = allx[np.isfinite(allx)]
    return float(np.mean(system.clipped(allx))) if allx.size else 0.0
