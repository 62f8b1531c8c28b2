"""The result of ``eegctl validate`` / ``eegctl run`` (kind ``"validate"``): cases -> settings.

Layout of ``result.json`` (schema_version 2)::

    {kind, schema_version, eegctl_version, config: {cases, execution}, input: null, provenance,
     cases: {<case>: {base_seed, paper: PaperValues | null,
                      settings: [SettingResult: params, causal_floor, causal_floor_per_component,
                                 causal_floor_window, causal_floor_definition,
                                 uncontrolled_rmse, uncontrolled_diverged,
                                 seeds_used, seeds_excluded, paper_rmse,
                                 models: {sngrc|ngrc: {oracle|causal: ModeStats}}]}}}

``arrays.npz`` holds, per case, the series of its first setting's representative seed under
keys ``<case>__<name>`` (:func:`setting_arrays`). Values the paper reports are kept apart
(``paper``, ``paper_rmse``) and labelled as such: they are never results of the run.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from eegctl.control.vdp import VdPRuns
from eegctl.control.vdp_config import PerturbationSection, SystemSection, VdPConfig
from eegctl.evaluate.vdp import SettingScores

from .base import Result, register

__all__ = [
    "PaperValues", "SettingParams", "SeedsExcluded", "SettingResult", "CaseResult", "ValidateResult",
    "setting_result", "setting_arrays", "upgrade_v1",
]


@dataclass(frozen=True)
class PaperValues:
    """What the paper (Cheng, Gao, Duan 2025) reports for a case: labelled as such, never results.

    ``rmse``: reported control RMSE (None: the paper shows only figures); ``note``: what else
    it reports; ``ridge_alpha``, ``one_step_rmse``, ``ngrc_diverged_at`` where it gives them.
    """

    rmse: float | None
    note: str
    ridge_alpha: float | None = None
    one_step_rmse: float | None = None
    ngrc_diverged_at: int | None = None


@dataclass(frozen=True)
class SettingParams:
    """The setting a :class:`SettingResult` ran: plant (s1, s2, eps, noise), dt [s], gain k,
    saturation ``u_max`` (None: none), event trigger, training perturbation, control timeline
    (steps) and the seeds used."""

    s1: float
    s2: float
    eps: float
    dt: float
    noise: str
    gain: float
    u_max: float | None
    trigger: float
    perturbation: PerturbationSection
    control_start: int
    switches: list[int]
    control_end: int
    n_seeds: int


@dataclass(frozen=True)
class SeedsExcluded:
    """Seeds (indices) whose uncontrolled plant diverged while training or before control."""

    training_diverged: list[int]
    precontrol_diverged: list[int]

    @property
    def count(self) -> int:
        return len(self.training_diverged) + len(self.precontrol_diverged)


@dataclass(frozen=True)
class SettingResult(SettingScores):
    """One system setting of a case: its scores (:class:`SettingScores`) with the setting,
    the seeds used and excluded, and ``paper_rmse``, the RMSE the paper reports for it
    (None if it gives none; not a result of this run)."""

    params: SettingParams
    seeds_used: list[int]
    seeds_excluded: SeedsExcluded
    paper_rmse: float | None = None


@dataclass(frozen=True)
class CaseResult:
    """One validation case: its settings (one, or the sweep grid), its base seed (seed j of
    ``n_seeds`` is ``SeedSequence(base_seed).spawn(n_seeds)[j]``) and the paper's values."""

    settings: list[SettingResult]
    base_seed: int | None = None
    paper: PaperValues | None = None


@dataclass(frozen=True)
class ValidateResult(Result):
    """The Van der Pol validation run: resolved configuration, provenance, cases."""

    KIND: ClassVar[str] = "validate"
    cases: dict[str, CaseResult]

    def settings(self) -> list[tuple[str, SettingResult]]:
        """Every (case, setting) in order."""
        return [(name, s) for name, case in self.cases.items() for s in case.settings]


def setting_result(
    cfg: VdPConfig, system_cfg: SystemSection, runs: VdPRuns, scores: SettingScores, paper_rmse: float | None
) -> SettingResult:
    """The saved result of one setting from its runs and scores."""
    c = cfg.control
    params = SettingParams(
        s1=system_cfg.s1, s2=system_cfg.s2, eps=system_cfg.eps, dt=cfg.dt, noise=system_cfg.noise, gain=runs.gain,
        u_max=c.u_max if np.isfinite(c.u_max) else None, trigger=c.trigger, perturbation=cfg.perturbation,
        control_start=c.start, switches=list(c.switches), control_end=c.end, n_seeds=int(runs.used.size),
    )
    excluded = SeedsExcluded(
        training_diverged=[int(j) for j in np.flatnonzero(runs.training_diverged)],
        precontrol_diverged=[int(j) for j in np.flatnonzero(runs.precontrol_diverged)],
    )
    return SettingResult(
        **{f: getattr(scores, f) for f in SettingScores.__dataclass_fields__},
        params=params, seeds_used=[int(j) for j in runs.used], seeds_excluded=excluded, paper_rmse=paper_rmse,
    )


def setting_arrays(runs: VdPRuns) -> dict[str, np.ndarray]:
    """Representative series of a setting: the first used seed; the divergence figure: the
    first seed where NG-RC (causal) diverged, with S-NGRC (causal) on the same seed."""
    j, js, a0 = 0, int(runs.used[0]), runs.n_discard
    arrays = {
        "seed": np.array(js),
        "original": runs.original.x[a0:, js],
        "perturbed": runs.perturbed.x[a0:, js],
        "perturbation": runs.perturbation[a0:, js],
        "onestep_err_sngrc": runs.one_step_errors["sngrc"][j],
        "onestep_err_ngrc": runs.one_step_errors["ngrc"][j],
        "baseline_x": runs.baseline.x[runs.start :, js],
        "x_des": runs.x_des[:, j],
    }
    for (name, mode), res in runs.runs.items():
        for key in ("x", "u", "e"):
            arrays[f"ctrl_{name}_{mode}_{key}"] = getattr(res, key)[:, j]
    ng = runs.runs.get(("ngrc", "causal"))
    if ng is not None and ng.diverged.any():
        jd = int(np.argmax(ng.diverged))
        arrays["ngrc_div_seed"] = np.array(int(runs.used[jd]))
        arrays["ngrc_div_step"] = np.array(int(ng.diverged_at[jd]))
        for key in ("x", "u", "e"):
            arrays[f"ngrc_div_{key}"] = getattr(ng, key)[:, jd]
        arrays["ngrc_div_x_des"] = ng.x_des[:, jd]
        sn = runs.runs.get(("sngrc", "causal"))
        if sn is not None:
            arrays["ngrc_div_sngrc_x"] = sn.x[:, jd]
    return arrays


def upgrade_v1(data: dict[str, Any]) -> dict[str, Any]:
    """A version-1 validate result (eegctl <= 0.1) in the version-2 layout.

    Version 1 had ``cases: {case: [entry]}`` with the reported RMSE in ``entry.paper`` and the
    paper's values of every case in a top-level ``paper``; no ``input``.
    """
    paper = data.get("paper") or {}
    cases = {}
    for name, entries in data["cases"].items():
        settings = []
        for e in entries:
            e = dict(e)
            e["paper_rmse"] = e.pop("paper", None)
            e.setdefault("causal_floor_window", None)
            settings.append(e)
        seed = data.get("config", {}).get("cases", {}).get(name, {}).get("seed")
        cases[name] = {"settings": settings, "base_seed": seed, "paper": paper.get(name)}
    out = {k: v for k, v in data.items() if k not in ("cases", "paper")}
    return {**out, "schema_version": 2, "cases": cases, "input": None}


register(ValidateResult, upgrade_v1)

