"""Scores of the Van der Pol validation runs of one setting (METHOD.md section 5).

RMSE over X_{t0+1}..X_end per model and noise mode (statistics over seeds, diverged seeds
excluded and counted), the causal floor (the ideal causal recursion run on each seed's realized
initial error and noise), its expected finite-window value, and the uncontrolled baseline.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from eegctl.control.closed_loop import ClosedLoopRun
from eegctl.control.vdp import VdPRuns

from .metrics import (
    FLOOR_DEFINITION,
    OLD_FLOOR_DEFINITION,
    causal_floor,
    causal_floor_additive,
    rmse,
)

__all__ = [
    "MeanStd", "ComponentRMSE", "RidgeAlpha", "ModeStats", "XY", "SettingScores",
    "causal_floor_window", "mode_stats", "score_setting",
]


@dataclass(frozen=True)
class MeanStd:
    """Mean and standard deviation over seeds (None when no seed counts)."""

    mean: float | None
    std: float | None


@dataclass(frozen=True)
class ComponentRMSE:
    """Tracking RMSE statistics over seeds: total (both components) and per component."""

    total: MeanStd
    x: MeanStd
    y: MeanStd


@dataclass(frozen=True)
class RidgeAlpha:
    """Ridge alpha chosen on the validation tail: median over seeds and each seed's.

    ``continued_per_seed``: for each seed, how many values were added below the case grid
    because its smallest alpha was the best (0: not continued; see :class:`eegctl.model.NGRC`);
    None in results written before the grid was continued.
    """

    median: float
    per_seed: list[float]
    continued_per_seed: list[int] | None = None


@dataclass(frozen=True)
class XY:
    """One value per state component."""

    x: float
    y: float


@dataclass(frozen=True)
class ModeStats:
    """One model controlled in one noise mode, over the seeds of a setting.

    Attributes
    ----------
    rmse : ComponentRMSE
        Tracking RMSE (state units) over the non-diverged seeds.
    rmse_per_seed : list of float or None
        Total RMSE of each used seed (None: diverged).
    diverged : int
        Seeds that diverged; ``diverged_at`` their control steps, ``diverged_seeds`` their
        seed indices.
    max_abs_u : float or None
        Largest |u| applied over the non-diverged seeds.
    n_updates : float or None
        Mean control recomputations per seed (event trigger); ``n_saturated`` the steps
        clipped at u_max, summed over seeds.
    one_step_rmse : MeanStd
        One-step prediction RMSE on the test samples.
    ridge_alpha : RidgeAlpha
    noise_mode : str
        "oracle" or "causal".
    causal_floor : float or None
        Causal floor of the total RMSE (causal mode only), mean over the non-diverged seeds;
        ``causal_floor_per_seed`` each seed's (None: diverged; the field is None in oracle mode
        and in results that predate it).
    """

    rmse: ComponentRMSE
    rmse_per_seed: list[float | None]
    diverged: int
    diverged_at: list[int]
    diverged_seeds: list[int]
    max_abs_u: float | None
    n_updates: float | None
    n_saturated: int
    one_step_rmse: MeanStd
    ridge_alpha: RidgeAlpha
    noise_mode: str
    causal_floor: float | None = None
    causal_floor_per_seed: list[float | None] | None = None


@dataclass(frozen=True)
class SettingScores:
    """Floors, baseline and per model/mode statistics of one setting.

    Attributes
    ----------
    causal_floor : float
        Causal floor of the total RMSE (:func:`eegctl.evaluate.metrics.causal_floor`: the RMSE
        of the ideal causal recursion from each seed's realized initial error and noise), mean
        over seeds; ``causal_floor_per_component`` per state. Results of eegctl <= 0.1 held the
        stationary expected floor here instead (see ``causal_floor_definition``).
    causal_floor_window : float or None
        The expected floor: the ideal causal controller's expected RMSE over this finite window
        from the realized initial error (:func:`causal_floor_window`; None in results of
        eegctl <= 0.1 that lack it).
    causal_floor_definition : str
        How ``causal_floor`` was computed (:data:`eegctl.evaluate.metrics.FLOOR_DEFINITION`;
        :data:`~eegctl.evaluate.metrics.OLD_FLOOR_DEFINITION` in results that predate the field).
    uncontrolled_rmse : float or None
        Mean RMSE of the uncontrolled baseline against the desired trajectory (finite seeds);
        ``uncontrolled_diverged`` the baseline seeds that diverged.
    models : dict of model -> dict of noise mode -> ModeStats
    """

    causal_floor: float
    causal_floor_per_component: XY
    causal_floor_window: float | None
    uncontrolled_rmse: float | None
    uncontrolled_diverged: int
    models: dict[str, dict[str, ModeStats]]
    causal_floor_definition: str = field(default=OLD_FLOOR_DEFINITION, kw_only=True)


def _finite_mean(v: np.ndarray) -> float | None:
    v = np.asarray(v, dtype=float)
    v = v[np.isfinite(v)]
    return float(np.mean(v)) if v.size else None


def _mean_std(v: np.ndarray) -> MeanStd:
    v = np.asarray(v, dtype=float)
    return MeanStd(float(np.mean(v)) if v.size else None, float(np.std(v)) if v.size else None)


def causal_floor_window(gain: float, e0: np.ndarray, floor_sq: np.ndarray, n_steps: int) -> float:
    """Expected RMSE of the ideal causal controller (exact model) over a finite window.

    From the realized initial error e0, ``E mean_j e_j^2 = mean_j [k^2j e0^2 + c^2 (1 - k^2j)]``
    for j = 1..N, with c^2 = s^2 dt / (1 - k^2) the squared stationary floor per component.

    Parameters
    ----------
    gain : float
        k of K = k I.
    e0 : ndarray, shape (n_paths, n_dim)
        Tracking error at the control start.
    floor_sq : ndarray, shape (n_dim,)
        Squared stationary causal floor per component.
    n_steps : int
        Controlled steps N.

    Returns
    -------
    float
        Mean over paths of sqrt(mean over components of the expected mean square error).
    """
    k2j = float(gain) ** (2 * np.arange(1, n_steps + 1))
    window_ms = np.mean(k2j) * np.asarray(e0) ** 2 + np.asarray(floor_sq)[None, :] * np.mean(1.0 - k2j)
    return float(np.mean(np.sqrt(np.mean(window_ms, axis=1))))


def mode_stats(
    res: ClosedLoopRun, one_step: np.ndarray, alphas: np.ndarray, floor_total: np.ndarray | None, used: np.ndarray,
    continued: np.ndarray | None = None,
) -> ModeStats:
    """Statistics over seeds of one closed-loop run (diverged seeds excluded and counted).

    ``one_step``: one-step RMSE per seed; ``alphas``: ridge alpha per seed (``continued``: the
    values its grid was continued by, :class:`RidgeAlpha`); ``floor_total``:
    causal floor of the total RMSE per seed (causal mode) or None; ``used``: seed indices.
    """
    ok = ~res.diverged
    t_rmse = rmse(res.e)
    tot, per = t_rmse["total"], t_rmse["per_component"]
    u_ok = res.u[:, ok] if ok.any() else np.zeros((0, 0, 2))
    return ModeStats(
        rmse=ComponentRMSE(_mean_std(tot[ok]), _mean_std(per[ok, 0]), _mean_std(per[ok, 1])),
        rmse_per_seed=[float(v) if o else None for v, o in zip(tot, ok, strict=True)],
        diverged=int((~ok).sum()),
        diverged_at=[int(s) for s in res.diverged_at if s >= 0],
        diverged_seeds=[int(used[j]) for j in np.flatnonzero(~ok)],
        max_abs_u=float(np.nanmax(np.abs(u_ok))) if u_ok.size else None,
        n_updates=float(np.mean(res.n_updates[ok])) if ok.any() else None,
        n_saturated=int(res.n_saturated[ok].sum()),
        one_step_rmse=MeanStd(float(np.mean(one_step)), float(np.std(one_step))),
        ridge_alpha=RidgeAlpha(float(np.median(alphas)), [float(a) for a in alphas],
                               None if continued is None else [int(c) for c in continued]),
        noise_mode=res.noise_mode,
        causal_floor=None if floor_total is None else (float(np.mean(floor_total[ok])) if ok.any() else None),
        causal_floor_per_seed=None if floor_total is None else [
            float(v) if o else None for v, o in zip(floor_total, ok, strict=True)],
    )


def score_setting(runs: VdPRuns) -> SettingScores:
    """Floors, baseline RMSE and per model/mode statistics of one setting's runs.

    Each causal run's floor is :func:`~eegctl.evaluate.metrics.causal_floor` of its own seeds
    (realized initial error and noise); the setting's floor is that of the S-NGRC causal run
    (else the first run), mean over its non-diverged seeds.
    """
    k, system = runs.gain, runs.system
    floors = {key: causal_floor(res.e[0], res.noise, k) for key, res in runs.runs.items()}
    ref_key = ("sngrc", "causal") if ("sngrc", "causal") in runs.runs else next(iter(runs.runs))
    ok = ~runs.runs[ref_key].diverged
    ok = ok if ok.any() else np.ones_like(ok)
    floor = float(np.mean(floors[ref_key]["total"][ok]))
    floor_comp = np.mean(floors[ref_key]["per_component"][ok], axis=0)
    if system.multiplicative:  # stationary mean square from the realized noise (no closed form)
        floor_sq = np.mean(np.mean(runs.runs[ref_key].noise[:, ok] ** 2, axis=0), axis=0) / (1.0 - k**2)
    else:
        floor_sq = causal_floor_additive(system.noise_scale(), runs.dt, k) ** 2
    window = causal_floor_window(k, runs.x_start - runs.x_des[0], floor_sq, runs.end - runs.start)

    models: dict[str, dict[str, ModeStats]] = {name: {} for name in runs.one_step_errors}
    for (name, mode), res in runs.runs.items():
        one = np.array([np.sqrt(np.mean(e**2)) for e in runs.one_step_errors[name]])
        fts = floors[(name, mode)]["total"] if mode == "causal" else None
        models[name][mode] = mode_stats(res, one, runs.ridge_alphas[name], fts, runs.used, runs.ridge_continued[name])
    u_base = rmse(runs.baseline.x[runs.start : runs.end + 1, runs.used] - runs.x_des)["total"]
    return SettingScores(
        causal_floor=floor,
        causal_floor_per_component=XY(float(floor_comp[0]), float(floor_comp[1])),
        causal_floor_window=window,
        causal_floor_definition=FLOOR_DEFINITION,
        uncontrolled_rmse=_finite_mean(u_base),
        uncontrolled_diverged=int(np.sum(~np.isfinite(u_base))),
        models=models,
    )
