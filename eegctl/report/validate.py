"""Report of ``eegctl validate`` / ``eegctl run``: rendered from the saved result alone.

The result is a :class:`~eegctl.results.validate.ValidateResult` (from the run, or loaded
from ``result.json``, version 1 or 2) and its ``arrays.npz``.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from eegctl.evaluate.vdp import ModeStats
from eegctl.options import NOISE_MODES
from eegctl.report.html import Report
from eegctl.report.style import PALETTE, figure
from eegctl.results.validate import SettingParams, SettingResult, ValidateResult

__all__ = ["render_validate"]

_LABEL = {"sngrc": "S-NGRC", "ngrc": "NG-RC"}


def _finite_rows(a: np.ndarray) -> np.ndarray:
    """Rows up to (excluding) the first non-finite one (no NaN reaches a plot)."""
    a = np.asarray(a, dtype=float)
    bad = ~np.all(np.isfinite(a.reshape(a.shape[0], -1)), axis=1)
    return a[: int(np.argmax(bad))] if bad.any() else a


def _mean(st: ModeStats | None, key: str = "total") -> float | None:
    return None if st is None else getattr(st.rmse, key).mean


def _phase(sec, arr, case, dt):
    fig, ax = figure(1, 2, figsize=(9.0, 3.6))
    orig, pert, des = (_finite_rows(arr[f"{case}__{k}"]) for k in ("original", "perturbed", "x_des"))
    ax[0].plot(orig[:, 0], orig[:, 1], color=PALETTE[0], lw=0.8, label="original (u = 0)")
    ax[0].plot(pert[:, 0], pert[:, 1], color=PALETTE[1], lw=0.6, alpha=0.8, label="perturbed (training)")
    ax[0].set(xlabel="x (a.u.)", ylabel="y (a.u.)", title="Training run: original vs perturbed")
    ax[0].legend(loc="upper right", fontsize=8)
    ax[1].plot(des[:, 0], des[:, 1], color=PALETTE[2], lw=1.0)
    ax[1].set(xlabel="x (a.u.)", ylabel="y (a.u.)", title="Desired trajectory (1.2x, 0.8x, 0.5x cycle)")
    sec.figure(fig, alt=f"Phase portraits (x against y) of the original, perturbed and desired "
               f"trajectories of case {case}.",
               caption=f"Phase portraits; representative seed {int(arr[f'{case}__seed'])}, dt = {dt} s.")


def _perturbation(sec, arr, case, dt):
    u = arr[f"{case}__perturbation"]
    t = np.arange(u.shape[0]) * dt
    fig, ax = figure(2, 1, sharex=True, figsize=(9.0, 4.0))
    for j, name in enumerate(("u1 (drives x)", "u2 (drives y)")):
        ax[j].plot(t, u[:, j], color=PALETTE[j], lw=0.5)
        ax[j].set(ylabel=f"{name} (a.u./s)")
    ax[0].set_title("Training perturbation signals")
    ax[1].set_xlabel("time since the end of the discarded transient (s)")
    sec.figure(fig, alt=f"Time series of the two training perturbation signals of case {case}.")


def _onestep(sec, arr, case):
    fig, ax = figure(1, 2, figsize=(9.0, 3.4), sharey=True)
    for j, comp in enumerate("xy"):
        for k, m in enumerate(("sngrc", "ngrc")):
            e = np.abs(arr[f"{case}__onestep_err_{m}"][:, j])
            ax[j].semilogy(np.arange(e.size), np.maximum(e, 1e-17), lw=0.6, color=PALETTE[k], label=_LABEL[m])
        ax[j].set(xlabel="test sample", ylabel=f"|error in {comp}| (a.u.)",
                  title=f"One-step prediction error, {comp}")
    ax[0].legend(fontsize=8)
    sec.figure(fig, alt=f"Absolute one-step prediction errors of S-NGRC and NG-RC on the 500 test "
               f"samples of case {case}, log scale.",
               caption="Floored at 1e-17 for the log scale; S-NGRC with the exact noise feature is exact to rounding.")


def _control(sec, arr, case, dt, params: SettingParams, mode):
    key = f"{case}__ctrl_sngrc_{mode}"
    if f"{key}_x" not in arr:
        return
    x, u, e = arr[f"{key}_x"], arr[f"{key}_u"], arr[f"{key}_e"]
    des = arr[f"{case}__x_des"]
    t0 = params.control_start
    n = _finite_rows(x).shape[0]
    t = (t0 + np.arange(x.shape[0])) * dt
    fig, ax = figure(4, 1, sharex=True, figsize=(9.0, 8.0))
    for j, comp in enumerate("xy"):
        ax[j].plot(t[:n], des[:n, j], color="black", lw=0.8, label="desired")
        ax[j].plot(t[:n], x[:n, j], color=PALETTE[0], lw=0.6, label=f"controlled (S-NGRC, {mode})")
        ax[j].set(ylabel=f"{comp} (a.u.)")
    ax[0].legend(fontsize=8, loc="upper right")
    for j in range(2):
        ax[2].plot(t[: max(n - 1, 0)], u[: max(n - 1, 0), j], lw=0.6, color=PALETTE[j], label=f"u{j + 1}")
        ax[3].plot(t[:n], e[:n, j], lw=0.6, color=PALETTE[j], label=f"e_{'xy'[j]}")
    ax[2].set(ylabel="control u (a.u./s)")
    ax[3].set(ylabel="error e = x - x_des (a.u.)", xlabel="time (s)")
    ax[2].legend(fontsize=8)
    ax[3].legend(fontsize=8)
    for a in ax:
        for s in params.switches:
            a.axvline(s * dt, color="grey", ls="--", lw=0.8)
    ax[0].set_title(f"Control of case {case}: S-NGRC, noise mode {mode}, k = {params.gain}")
    sec.figure(fig, alt=f"Time series of x, y, control u and error e under S-NGRC {mode} control "
               f"for case {case}; dashed lines mark the switch times.",
               caption="Dashed vertical lines: desired-trajectory switches (unknown to the controller).")


def _divergence(sec, arr, case, dt):
    if f"{case}__ngrc_div_x" not in arr:
        sec.text("NG-RC did not diverge in any seed of this setting.")
        return
    x = _finite_rows(arr[f"{case}__ngrc_div_x"])
    sn = _finite_rows(arr[f"{case}__ngrc_div_sngrc_x"])
    des = arr[f"{case}__ngrc_div_x_des"]
    step = int(arr[f"{case}__ngrc_div_step"])
    seed = int(arr[f"{case}__ngrc_div_seed"])
    n_show = min(des.shape[0], max(4 * step, 60))
    t = np.arange(n_show)
    fig, ax = figure(2, 1, sharex=True, figsize=(9.0, 5.0))
    for j, comp in enumerate("xy"):
        ax[j].plot(t, des[:n_show, j], color="black", lw=0.9, label="desired")
        ax[j].plot(t[: min(n_show, sn.shape[0])], sn[:n_show, j], color=PALETTE[0], lw=0.8, label="S-NGRC (causal)")
        m = min(n_show, x.shape[0])
        ax[j].plot(t[:m], x[:m, j], color=PALETTE[1], lw=1.2, label="NG-RC (causal)")
        ax[j].axvline(step, color=PALETTE[1], ls=":", lw=1.0)
        ax[j].set(ylabel=f"{comp} (a.u.)")
        lim = 1.5 * np.nanmax(np.abs(des[:n_show, j])) + 1
        ax[j].set_ylim(-lim, lim)
    ax[0].legend(fontsize=8)
    ax[0].set_title(f"NG-RC diverges at control step {step} (seed {seed}); S-NGRC keeps tracking")
    ax[1].set_xlabel(f"control step (dt = {dt} s)")
    sec.figure(fig, alt=f"NG-RC and S-NGRC controlled trajectories of seed {seed}; NG-RC leaves the "
               f"plot range and diverges at control step {step}.",
               caption="Dotted line: the step at which NG-RC left the divergence bound.")


def _robustness(rep, entries: list[SettingResult]) -> None:
    import pandas as pd

    rows = []
    for e in entries:
        st = e.models["sngrc"].get("causal")
        if st is None:
            return
        floor = _floor(st, e)
        total = _mean(st)
        rows.append({"sigma": e.params.s1, "eps": e.params.eps, "total": total, "x": _mean(st, "x"),
                     "y": _mean(st, "y"), "floor": floor,
                     "total / floor": total / floor if total is not None and floor else None})
    df = pd.DataFrame(rows)
    sec = rep.section("Robustness over noise level and time-scale ratio")
    sigmas, epss = sorted(df.sigma.unique()), sorted(df.eps.unique(), reverse=True)
    fig, axes = figure(2, 2, figsize=(10.0, 6.8))
    panels = (("total / floor", "causal RMSE / causal floor (total)", "{:.4f}"), ("total", "total RMSE (a.u.)", "{:.3f}"),
              ("x", "x RMSE (a.u.)", "{:.3f}"), ("y", "y RMSE (a.u.)", "{:.3f}"))
    for a, (comp, title, fmt) in zip(np.ravel(axes), panels, strict=True):
        grid = df.pivot(index="eps", columns="sigma", values=comp).loc[epss, sigmas].to_numpy(dtype=float)
        im = a.imshow(grid, cmap="viridis", aspect="auto")
        a.grid(False)
        a.set_xticks(range(len(sigmas)), [f"{s:g}" for s in sigmas])
        a.set_yticks(range(len(epss)), [f"{v:g}" for v in epss])
        for (r, c), v in np.ndenumerate(grid):
            a.text(c, r, fmt.format(v), ha="center", va="center", fontsize=8,
                   color="white" if v < np.nanmean(grid) else "black")
        a.set(xlabel="sigma = s1 = s2 (1/sqrt(s))", ylabel="eps", title=title)
        fig.colorbar(im, ax=a, shrink=0.8)
    sec.figure(fig, alt="Heatmaps over sigma and eps of the S-NGRC causal control RMSE divided by the causal floor "
               "(what the controller achieves), and of the raw total, x and y RMSE (mostly the noise level).",
               caption="S-NGRC, causal noise mode, mean over seeds. Top left: RMSE / causal floor (1 = the ideal "
               "causal controller with the same gain); the raw RMSE grows with the noise level sigma.")
    fig, ax = figure(1, 2, figsize=(9.0, 3.4))
    for a, ev in zip(ax, (0.5, 0.1), strict=True):
        sub = df[np.isclose(df.eps, ev)].sort_values("sigma")
        for k, comp in enumerate(("total", "x", "y")):
            a.plot(sub.sigma, sub[comp], marker="o", color=PALETTE[k], label=f"{comp} RMSE")
        a.plot(sub.sigma, sub.floor, ls="--", color="black", label="causal floor (total)")
        a.set(xlabel="sigma (1/sqrt(s))", ylabel="RMSE (a.u.)", title=f"RMSE against sigma, eps = {ev:g}")
        a.legend(fontsize=8)
    sec.figure(fig, alt="RMSE of S-NGRC causal control against sigma for eps 0.5 and 0.1, with the causal floor.")
    sec.csv_export("robustness", df, "S-NGRC causal RMSE per (sigma, eps) cell")


def _floor(st: ModeStats | None, e: SettingResult) -> float | None:
    """The causal floor a mode is compared with: its own (from its runs), else the setting's."""
    return st.causal_floor if st is not None and st.causal_floor is not None else e.causal_floor


def _table_rows(result: ValidateResult) -> list[dict[str, Any]]:
    rows = []
    for case, e in result.settings():
        p, m = e.params, e.models
        cau, ng = m["sngrc"].get("causal"), m["ngrc"].get("causal")
        ratio, floor = _mean(cau), _floor(cau, e)
        rows.append({
            "case": case,
            "s1": p.s1, "s2": p.s2, "eps": p.eps, "noise": p.noise, "k": p.gain,
            "paper RMSE (reported)": e.paper_rmse,
            "ours S-NGRC oracle": _mean(m["sngrc"].get("oracle")),
            "ours S-NGRC causal": _mean(cau),
            "causal floor": floor,
            "causal / floor": ratio / floor if ratio and floor else None,
            "ours NG-RC causal": _mean(ng),
            "NG-RC diverged": f"{ng.diverged}/{p.n_seeds}" if ng else "n/a",
            "seeds excluded": e.seeds_excluded.count,
        })
    return rows


def _outcome_sentence(result: ValidateResult) -> str:
    """One plain sentence of what S-NGRC achieved in this run, over every case and setting."""
    oracle: list[float] = []
    ratios: list[float] = []
    diverged, n, gains = 0, 0, set()
    for _case, e in result.settings():
        n += 1
        gains.add(e.params.gain)
        sn = e.models["sngrc"]
        best = _mean(sn.get("oracle"))
        if best is not None:
            oracle.append(best)
        if "causal" in sn:
            diverged += sn["causal"].diverged
            mean, floor = _mean(sn["causal"]), _floor(sn["causal"], e)
            if mean is not None and floor:
                ratios.append(mean / floor)
    parts = [f"Over {n} setting(s):"]
    if oracle:
        parts.append(f"oracle control reached an RMSE of at most {max(oracle):.2g} (gain k = "
                     f"{', '.join(str(g) for g in sorted(gains, key=str))});")
    if ratios:
        parts.append(f"causal control landed at {min(ratios):.3f}-{max(ratios):.3f} times the causal floor;")
    parts.append(f"S-NGRC lost control in {diverged} seed(s).")
    return " ".join(parts)


def _n_figures(result: ValidateResult, arr: Mapping[str, np.ndarray]) -> int:
    """The figures :func:`render_validate` draws (for the progress total)."""
    n = 0
    for case, c in result.cases.items():
        if not c.settings:
            continue
        if f"{case}__original" in arr:
            n += 3 + len(NOISE_MODES) + (f"{case}__ngrc_div_x" in arr)
        if len(c.settings) > 1 and all(e.models["sngrc"].get("causal") is not None for e in c.settings):
            n += 2
    return n


def render_validate(
    result: ValidateResult,
    arrays: Mapping[str, np.ndarray],
    out: str | os.PathLike[str],
    *,
    show_identifiers: bool = False,
    result_path: str | os.PathLike[str] | None = None,
) -> Path:
    """Write the report of a validation result (just computed, or loaded with
    :func:`eegctl.results.load`, version 1 included) to ``out``; the renderer interface of
    :func:`eegctl.report.render.render` (``show_identifiers`` is unused: no EDF identifiers)."""
    arr = dict(arrays)
    import pandas as pd

    rep = Report("Van der Pol validation of S-NGRC control", "validate", result,
                 show_identifiers=show_identifiers, result_path=result_path)
    rows = _table_rows(result)
    warnings = []
    for r in rows:
        if r["seeds excluded"]:
            warnings.append(f"{r['case']} (s1={r['s1']}, eps={r['eps']}): {r['seeds excluded']} seed(s) "
                            "excluded because the uncontrolled simulated plant blew up numerically.")
    n_div = [r for r in rows if r["NG-RC diverged"] not in ("n/a",) and not r["NG-RC diverged"].startswith("0/")]
    paras = [
        "This report tests the control method on a simulated oscillator (stochastic Van der Pol) where "
        "the true system is known. A model (S-NGRC) learns from a perturbed trajectory how the control "
        "input moves the system; a controller then uses it to make the system follow a target trajectory.",
        "Two ways of using the model are shown. 'Oracle' knows the random kick of the coming step, which "
        "is only possible in a simulation; 'causal' does not, as in any real use. The 'causal floor' is "
        "the error of the ideal causal controller: an exact model with the same gain k, run from the same "
        "start through the same random kicks (e*_(i+1) = k e*_i + eta_i). On average a causal controller "
        "with gain k cannot do better; with an exact model it lands on the floor to rounding (ratio 1). "
        "The table compares our result with it and with the value the paper reports.",
    ]
    paras.append(_outcome_sentence(result))
    if n_div:
        paras.append("The conventional model without the noise feature (NG-RC) lost control (diverged) in "
                     + "; ".join(f"{r['case']} (s1={r['s1']}, eps={r['eps']}) {r['NG-RC diverged']} seeds" for r in n_div) + ".")
    rep.summary(paras, warnings)
    rep.expect_figures(_n_figures(result, arr))
    sec = rep.section("Paper vs ours")
    sec.text("RMSE over the states reached under control (X_t0+1 .. X_end), sqrt of the mean over time "
             "and components, mean over seeds (diverged seeds excluded and counted). 'paper' is the value "
             "the paper reports, not a result of this run.")
    sec.table(rows, caption="Paper vs ours (oracle) vs ours (causal) vs causal floor")
    sec.csv_export("summary", pd.DataFrame(rows), "one row per case and setting")
    for case, c in result.cases.items():
        entries = c.settings
        if not entries:
            continue
        p = entries[0].params
        dt = p.dt
        csec = rep.section(f"Case {case}")
        pert = {"law": p.perturbation.law, "amplitude": p.perturbation.amplitude, "hold": p.perturbation.hold}
        csec.text(f"Setting shown: s1 = {p.s1}, s2 = {p.s2}, eps = {p.eps}, noise {p.noise}, "
                  f"training perturbation {pert}, base seed {c.base_seed}. "
                  f"Causal floor {entries[0].causal_floor:.4g}"
                  + (f"; expected floor (mean over noise draws from the realized start) {entries[0].causal_floor_window:.4g}"
                     if entries[0].causal_floor_window is not None else "")
                  + f". Floor definition: {entries[0].causal_floor_definition}.")
        if f"{case}__original" in arr:
            _phase(csec, arr, case, dt)
            _perturbation(csec, arr, case, dt)
            _onestep(csec, arr, case)
            for mode in NOISE_MODES:
                _control(csec, arr, case, dt, p, mode)
            _divergence(csec, arr, case, dt)
        if len(entries) > 1:
            _robustness(rep, entries)
    return rep.write(Path(out))
