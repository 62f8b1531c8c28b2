"""The Van der Pol validation runs of one system setting (METHOD.md section 5).

Per seed (all seeds vectorized in one call), in a fixed order of draws from each seed's own
generator:

1. Training: x0 ~ U(x0_low, x0_high); ``n_samples`` Euler-Maruyama steps driven by the
   perturbation u (:func:`eegctl.control.training.perturbation`); the first ``n_discard``
   are dropped, then ``n_train`` samples train S-NGRC and NG-RC (a contiguous tail validates
   the ridge alpha) and ``n_test`` test the one-step prediction. The "original" trajectory
   is the same run with u = 0 (same Wiener increments).
2. Control: a fresh run from a new x0, uncontrolled up to ``control.start``, controlled up to
   ``control.end``. The desired trajectory is the noise-free limit cycle through the state at
   the control start, scaled by ``control.scales`` on the segments cut at ``control.switches``
   (the switch times are unknown to the controller). Both models and the modes in
   ``control.noise_modes`` run on the same Wiener increments (common random numbers).

Seeds whose *uncontrolled* plant blows up (Euler-Maruyama instability of the stiff plant, eps
small, at this dt) before training ends or before the control start cannot be used: they are
excluded and listed, never silently redrawn. The scores are :func:`eegctl.evaluate.vdp.score_setting`.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from eegctl.errors import ModelError
from eegctl.model import NGRC
from eegctl.simulate import SDEPaths, VanDerPol, euler_maruyama

from .closed_loop import ClosedLoopRun, run_closed_loop
from .inverse import InverseController
from .training import perturbation
from .vdp_config import SystemSection, VdPConfig

__all__ = ["MODELS", "VdPRuns", "desired_trajectory", "run_vdp_setting"]

log = logging.getLogger("eegctl")

MODELS = {"sngrc": True, "ngrc": False}
"""The two models compared: name -> whether it has the noise feature (S-NGRC) or not (NG-RC)."""


@dataclass(frozen=True)
class VdPRuns:
    """Simulations, trained models and closed-loop runs of one setting over its seeds.

    ``n_seeds`` counts every seed of the case, ``P`` the seeds used (``used``).

    Attributes
    ----------
    system : VanDerPol
        The plant.
    dt, gain : float
        Time step [s] and error gain k of K = k I.
    start, end : int
        Control start and end (step indices from the control run's start).
    used : ndarray of int, shape (P,)
        Indices of the seeds used.
    training_diverged, precontrol_diverged : ndarray of bool, shape (n_seeds,)
        Seeds excluded because the uncontrolled plant diverged while training, or before the
        control start.
    original, perturbed : SDEPaths
        Training run without and with the perturbation (``n_samples`` steps, every seed).
    perturbation : ndarray, shape (n_samples, n_seeds, 2)
        The training perturbation u.
    baseline : SDEPaths
        The uncontrolled control run (``end`` steps, every seed).
    n_discard : int
        Training samples dropped before the fitting rows.
    x_start : ndarray, shape (P, 2)
        State at the control start.
    x_des : ndarray, shape (end - start + 1, P, 2)
        Desired states from the control start on.
    one_step_errors : dict of str -> list of ndarray, shape (n_test, 2)
        Per model and used seed, the one-step prediction errors on the test samples.
    ridge_alphas : dict of str -> ndarray, shape (P,)
        Per model, the ridge alpha chosen for each used seed.
    ridge_continued : dict of str -> ndarray of int, shape (P,)
        Per model and used seed, the values the case's ridge grid was continued by below
        ``model.alpha_min`` (its bottom was the best; :class:`eegctl.model.NGRC`).
    runs : dict of (model, mode) -> ClosedLoopRun
        The closed-loop runs (NG-RC has no noise feature: causal only).
    """

    system: VanDerPol
    dt: float
    gain: float
    start: int
    end: int
    used: np.ndarray
    training_diverged: np.ndarray
    precontrol_diverged: np.ndarray
    original: SDEPaths
    perturbed: SDEPaths
    perturbation: np.ndarray
    baseline: SDEPaths
    n_discard: int
    x_start: np.ndarray
    x_des: np.ndarray
    one_step_errors: dict[str, list[np.ndarray]]
    ridge_alphas: dict[str, np.ndarray]
    ridge_continued: dict[str, np.ndarray]
    runs: dict[tuple[str, str], ClosedLoopRun]


def desired_trajectory(system: VanDerPol, x_start: np.ndarray, cfg: VdPConfig) -> np.ndarray:
    """Scaled noise-free limit cycle through ``x_start`` (P, 2): shape (n_ctrl + 1, P, 2)."""
    c = cfg.control
    n_ctrl = c.end - c.start
    det = replace(system, s1=0.0, s2=0.0)
    n_paths = x_start.shape[0]
    cyc = euler_maruyama(det, x_start, cfg.dt, n_ctrl, dw=np.zeros((n_ctrl, n_paths, 2)), bound=1e12).x
    t = np.arange(c.start, c.end + 1)
    scale = np.asarray(c.scales)[np.searchsorted(np.asarray(c.switches), t, side="right")]
    return cyc * scale[:, None, None]


def run_vdp_setting(
    cfg: VdPConfig,
    system_cfg: SystemSection,
    rngs: Sequence[np.random.Generator],
    *,
    gain: float | None = None,
    noise_modes: Sequence[str] | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> VdPRuns:
    """Train, test and control one system setting over all seeds.

    Parameters
    ----------
    cfg : VdPConfig
        The case (timeline, training, model grid, control).
    system_cfg : SystemSection
        The setting (one of ``cfg.settings()``).
    rngs : sequence of numpy.random.Generator
        One stream per seed (``eegctl.seeds.spawn(cfg.seed, cfg.n_seeds)``).
    gain : float, optional
        k of K = k I (default ``cfg.control.gain``).
    noise_modes : sequence of str, optional
        S-NGRC noise modes (default ``cfg.control.noise_modes``).
    progress : callable(done, total), optional
        Called after each closed-loop run.

    Raises
    ------
    ModelError
        The uncontrolled plant diverged in every seed.
    """
    c, d, dt = cfg.control, cfg.data, cfg.dt
    k = c.gain if gain is None else float(gain)
    modes = tuple(c.noise_modes if noise_modes is None else noise_modes)
    system = VanDerPol(system_cfg.s1, system_cfg.s2, system_cfg.eps, system_cfg.noise == "multiplicative")
    pc = cfg.perturbation
    # all draws per seed from its own generator, in a fixed order
    x0 = np.stack([r.uniform(d.x0_low, d.x0_high, 2) for r in rngs])
    u_tr = np.stack([perturbation(pc.law, pc.amplitude, d.n_samples, r, n_dim=2, hold=pc.hold) for r in rngs], axis=1)
    dw_tr = np.stack([r.standard_normal((d.n_samples, 2)) for r in rngs], axis=1) * np.sqrt(dt)
    x0c = np.stack([r.uniform(d.x0_low, d.x0_high, 2) for r in rngs])
    dw_c = np.stack([r.standard_normal((c.end, 2)) for r in rngs], axis=1) * np.sqrt(dt)

    pert = euler_maruyama(system, x0, dt, d.n_samples, u=u_tr, dw=dw_tr, bound=c.bound)
    orig = euler_maruyama(system, x0, dt, d.n_samples, dw=dw_tr, bound=c.bound)
    base = euler_maruyama(system, x0c, dt, c.end, dw=dw_c, bound=c.bound)
    train_bad = pert.diverged
    pre_bad = base.diverged & (base.diverged_at <= c.start) & ~train_bad
    valid = ~(train_bad | pre_bad)
    if not valid.any():
        raise ModelError(
            f"the uncontrolled plant diverged in every seed (s1={system_cfg.s1}, "
            f"s2={system_cfg.s2}, eps={system_cfg.eps}, dt={dt}); lower dt or "
            f"perturbation.amplitude ({pc.amplitude})."
        )
    used = np.flatnonzero(valid)
    if not valid.all():
        log.warning(
            "setting s1=%s s2=%s eps=%s: seeds %s excluded (uncontrolled plant diverged)",
            system_cfg.s1, system_cfg.s2, system_cfg.eps, np.flatnonzero(~valid).tolist(),
        )
    a0, a1 = d.n_discard, d.n_discard + d.n_train
    alphas = np.logspace(np.log10(cfg.model.alpha_min), np.log10(cfg.model.alpha_max), cfg.model.n_alphas)
    models: dict[str, list[NGRC]] = {name: [] for name in MODELS}
    onestep_err: dict[str, list[np.ndarray]] = {name: [] for name in MODELS}
    for j in used:
        X, U, N = pert.x[:, j], u_tr[:, j], pert.noise[:, j]
        for name, nf in MODELS.items():
            m = NGRC(noise_feature=nf, constant=cfg.model.constant, alphas=alphas, val_fraction=cfg.model.val_fraction)
            m.fit(X[a0:a1], U[a0:a1], N[a0:a1])
            sl = slice(a1 - 2, a1 + d.n_test)
            onestep_err[name].append(m.one_step_errors(X[sl], U[sl], N[sl]))
            models[name].append(m)

    # control run: uncontrolled until start (same increments as the baseline)
    x_start, x_prev = base.x[c.start, used], base.x[c.start - 1, used]
    x_des = desired_trajectory(system, x_start, cfg)
    dw_ctrl = dw_c[c.start : c.end, used]
    pairs = [(name, mode) for name in MODELS for mode in modes if not (name == "ngrc" and mode == "oracle")]
    runs = {}
    for r, (name, mode) in enumerate(pairs):
        ctrl = InverseController.from_models(models[name], gain=k, noise_mode=mode, trigger=c.trigger, u_max=c.u_max)
        runs[(name, mode)] = run_closed_loop(ctrl, system, x_start, x_prev, x_des, dt, dw_ctrl, bound=c.bound)
        if progress is not None:
            progress(r + 1, len(pairs))
    return VdPRuns(
        system=system, dt=dt, gain=k, start=c.start, end=c.end, used=used, training_diverged=train_bad,
        precontrol_diverged=pre_bad, original=orig, perturbed=pert, perturbation=u_tr, baseline=base,
        n_discard=a0, x_start=x_start, x_des=x_des, one_step_errors=onestep_err,
        ridge_alphas={name: np.array([m.alpha_ for m in ms]) for name, ms in models.items()},
        ridge_continued={name: np.array([m.n_alphas_continued_ for m in ms]) for name, ms in models.items()}, runs=runs,
    )
