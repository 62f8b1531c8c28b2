"""The control report: rendered from the typed result and its arrays alone (never recomputes).

Layout: clinician summary and warnings; the paper's three-phase figure (state X, control u,
error e over Phases A, B, C); the KDE figure (desired, controlled, original, uncontrolled);
metrics beside the paper's reported figures with the noise mode named; the model and the S-NGRC;
CSV exports of every plotted series. Time in seconds from the start of the analysis window,
amplitude in normalized units (the channel min-max scaled to [-0.5, 0.5] over the window).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from eegctl.results.control import ControlResult

from .control_device import device_figures, device_section, device_sentences
from .control_oscillator import oscillator_plant_sentence, oscillator_section, u_label
from .html import Report
from .style import PALETTE, figure, kde_plot

if TYPE_CHECKING:
    from eegctl.control import NGRCTraining

__all__ = ["render_control"]

Arrays = Mapping[str, np.ndarray]

ON_FLOOR = 1.05
"""Causal control within this factor of its floor "sits on the floor" (the report says so)."""

_MODE_WORDS = {
    "causal": "causal: the controller does not know the noise of the coming step, as a real device would not",
    "oracle": "oracle: the controller is given the exact coming noise, an idealization possible only in simulation",
}


def _summary(rep: Report, res: ControlResult) -> None:
    c, ch, mode = res.control, res.channel, res.noise_mode
    dur = c.steps_evaluated * res.phases.dt
    ratio = c.amplitude_ratio
    if ratio is None:
        change = f"left no amplitude to compare on {ch}"
    elif ratio < 1:
        change = f"reduced the seizure amplitude on {ch} by {100 * (1 - ratio):.0f} %"
    else:
        change = f"did not reduce the seizure amplitude on {ch} (it was {100 * (ratio - 1):.0f} % larger)"
    if c.u_max is None:
        bound = "with no bound set (--u-max inf)"
    elif not c.saturated:
        bound = f"within the bound {c.u_max:g}"
    else:
        bound = f"at the bound {c.u_max:g} on {c.saturated} of {c.n_steps} steps"
    lead = "In the idealized oracle mode (the controller is given the coming noise, possible only in simulation), " \
        if mode == "oracle" else "In simulation, "
    on_floor = mode == "causal" and c.rmse_over_floor is not None and c.rmse_over_floor <= ON_FLOOR
    paras = [
        f"{lead}control {change}; the control signal peaked at {c.max_abs_u:.2g}, {bound}. "
        f"Amplitude is the standard deviation over {dur:.2f} s of control, compared with the same model left "
        "uncontrolled from the same seizure state with the same noise.",
        f"Noise mode {_MODE_WORDS[mode]}. The tracking error to the resting-state target was {c.rmse:.3g} "
        f"(uncontrolled {c.uncontrolled_rmse:.3g}"
        + ("; control made it larger" if c.rmse > c.uncontrolled_rmse else "") + "); the causal floor, the error the ideal causal controller "
        f"(exact model, same gain k = {c.gain:g}) reaches from the same start with the same noise, is "
        f"{c.causal_floor_reference:.3g}"
        + (f", so the controller reached {c.rmse_over_floor:.3f} times it." if mode == "causal" and c.rmse_over_floor else "."),
    ]
    paras += device_sentences(res)
    if res.channel_choice:
        paras.append(res.channel_choice[0].upper() + res.channel_choice[1:])
    if on_floor and ratio is not None and ratio > 1:
        paras.append(
            f"Note: causal control sits on its floor, yet the controlled amplitude grew by {100 * (ratio - 1):.0f} % "
            "against the uncontrolled model: tracking the target as closely as the unpredictable noise allows did "
            "not make the seizure amplitude smaller here.")
    paras.append(oscillator_plant_sentence(res) if res.oscillator is not None else
        f"The plant is the stochastic model identified from this channel ({'; '.join(res.model.equations)}; "
        f"verdict: {res.model.verdict}), not the patient: these numbers say what the method does on that model.")
    if c.diverged:
        paras.append(f"The controlled simulation diverged at step {c.diverged_at}; figures stop there.")
    rep.summary(paras, res.warnings)


@dataclass(frozen=True)
class _Axis:
    """The time axis of the figures: seizure-state sample j -> window time ``(data_offset + j) dt``."""

    offset: int
    dt: float
    T: int  # Phase A steps
    V: int  # Phase B steps
    t0: int  # Phase C start (seizure-state sample)
    end: int  # Phase C end (seizure-state sample)
    n_c: int  # controlled states kept (before divergence)
    n_u: int  # uncontrolled states kept
    sub: int = 1  # control steps per analysis step (--control-rate)

    @classmethod
    def of(cls, res: ControlResult, arrays: Arrays) -> _Axis:
        ph = res.phases
        return cls(offset=ph.data_offset, dt=ph.dt, T=ph.train_steps, V=ph.validate_steps, t0=ph.control_start,
                   end=ph.control_start + int(ph.control_steps), n_c=arrays["ctrl_x"].size, n_u=arrays["unc_x"].size,
                   sub=1 if res.device is None else round(res.device.control_rate_hz / res.device.analysis_rate_hz))

    def tj(self, j: Any) -> Any:
        """Window time (s) of seizure-state sample(s) ``j``."""
        return (self.offset + np.asarray(j)) * self.dt

    def tc(self, i: Any) -> Any:
        """Window time (s) of Phase C control step(s) ``i`` (``sub`` per analysis step)."""
        return self.tj(self.t0 + np.asarray(i) / self.sub)


def _phase_figure(res: ControlResult, arrays: Arrays, ax_: _Axis) -> Any:
    c = res.control
    T, V, t0, tj, n_c, n_u = ax_.T, ax_.V, ax_.t0, ax_.tj, ax_.n_c, ax_.n_u
    data = arrays["data"]
    fig, axes = figure(3, 1, figsize=(9.0, 8.0), sharex=True)
    j_all = np.arange(min(data.size, ax_.end + 1))
    for ax in axes:
        for (a, b), _lab, col in (((0, T), "A: training", "0.92"), ((T, T + V), "B: validation", "0.96"),
                                 ((t0, ax_.end), "C: control", "#fdebd0")):
            ax.axvspan(tj(a), tj(b), color=col, zorder=0)
    for (a, b), lab in (((0, T), "Phase A (train)"), ((T, T + V), "Phase B (one-step)"), ((t0, ax_.end), "Phase C (control)")):
        axes[0].text(tj((a + b) / 2), 1.02, lab, transform=axes[0].get_xaxis_transform(), ha="center", fontsize=8)
    onset_j = res.phases.onset_index - res.phases.data_offset
    for ax in axes:
        ax.axvline(tj(onset_j), color=PALETTE[3], lw=0.9, ls="-.")
    axes[0].text(tj(onset_j), 0.98, " seizure onset", transform=axes[0].get_xaxis_transform(), va="top", fontsize=8, color=PALETTE[3])
    ax = axes[0]
    ax.plot(tj(j_all), data[j_all], color="0.6", lw=0.7, label="original data (seizure-state)")
    ax.plot(tj(np.arange(T + 1)), arrays["train_x"][: T + 1], color=PALETTE[0], lw=0.8, label="perturbed trajectory (model)")
    ax.plot(tj(np.arange(T, T + V + 1)), arrays["train_x"][T:], color=PALETTE[0], lw=0.8, alpha=0.5)
    ax.plot(tj(np.arange(T + 1, T + V + 1)), arrays["pred_b"], color=PALETTE[1], lw=0.8, ls="--", label="one-step predicted (S-NGRC)")
    ax.plot(ax_.tc(np.arange(arrays["x_des"].size)), arrays["x_des"], color="k", lw=1.0, ls=":", label="desired (resting-state target)")
    ax.plot(ax_.tc(np.arange(n_u)), arrays["unc_x"], color=PALETTE[3], lw=0.8, alpha=0.8, label="uncontrolled (same noise)")
    ax.plot(ax_.tc(np.arange(n_c)), arrays["ctrl_x"], color=PALETTE[2], lw=1.2, label=f"controlled ({res.noise_mode})")
    ax.set(ylabel="state X (normalized)")
    ax.legend(fontsize=8, loc="lower left", ncol=3)
    ax = axes[1]
    ax.step(tj(np.arange(T + V)), arrays["train_u"], where="post", color=PALETTE[0], lw=0.6, label="training perturbation")
    ax.step(ax_.tc(np.arange(arrays["ctrl_u"].size)), arrays["ctrl_u"], where="post", color=PALETTE[2], lw=1.0, label="control u")
    if c.u_max is not None:
        for s in (-1, 1):
            ax.hlines(s * c.u_max, tj(t0), tj(ax_.end), color="k", lw=0.7, ls="--")
    ax.set(ylabel=u_label(res))
    ax.legend(fontsize=8, loc="lower left")
    ax = axes[2]
    ax.plot(tj(np.arange(T + 1, T + V + 1)), arrays["pred_b"] - arrays["train_x"][T + 1:], color=PALETTE[1], lw=0.8,
            label="one-step prediction error")
    ax.plot(ax_.tc(np.arange(n_u)), arrays["unc_x"] - arrays["x_des"][:n_u], color=PALETTE[3], lw=0.7, alpha=0.8,
            label="uncontrolled error")
    ax.plot(ax_.tc(np.arange(n_c)), arrays["ctrl_e"], color=PALETTE[2], lw=1.1, label="tracking error e")
    f = c.causal_floor_reference
    ax.hlines([-f, f], tj(t0), tj(ax_.end), color="k", lw=0.7, ls="--", label=f"+- causal floor {f:.3g}")
    ax.set(ylabel="error (normalized)", xlabel="time in analysis window (s)")
    ax.legend(fontsize=8, loc="lower left", ncol=2)
    return fig


def _phase_c_figure(res: ControlResult, arrays: Arrays, ax_: _Axis) -> Any:
    """Phase C alone (the result): state, control and error over the controlled steps."""
    c, n_c, n_u = res.control, ax_.n_c, ax_.n_u
    fig, axes = figure(3, 1, figsize=(9.0, 6.4), sharex=True)
    ax = axes[0]
    ax.plot(ax_.tc(np.arange(arrays["x_des"].size)), arrays["x_des"], color="k", lw=1.0, ls=":", label="desired (resting-state target)")
    ax.plot(ax_.tc(np.arange(n_u)), arrays["unc_x"], color=PALETTE[3], lw=0.9, alpha=0.8, label="uncontrolled (same noise)")
    ax.plot(ax_.tc(np.arange(n_c)), arrays["ctrl_x"], color=PALETTE[2], lw=1.3, label=f"controlled ({res.noise_mode})")
    ax.set(ylabel="state X (normalized)", title="Phase C (control), zoomed")
    ax.legend(fontsize=8, loc="lower left", ncol=3)
    ax = axes[1]
    ax.step(ax_.tc(np.arange(arrays["ctrl_u"].size)), arrays["ctrl_u"], where="post", color=PALETTE[2], lw=1.0,
            label="control u")
    if c.u_max is not None:
        for s in (-1, 1):
            ax.axhline(s * c.u_max, color="k", lw=0.7, ls="--")
    ax.set(ylabel=u_label(res))
    ax.legend(fontsize=8, loc="lower left")
    ax = axes[2]
    ax.plot(ax_.tc(np.arange(n_u)), arrays["unc_x"] - arrays["x_des"][:n_u], color=PALETTE[3], lw=0.8, alpha=0.8,
            label="uncontrolled error")
    ax.plot(ax_.tc(np.arange(n_c)), arrays["ctrl_e"], color=PALETTE[2], lw=1.2, label="tracking error e")
    f = c.causal_floor_reference
    ax.axhline(f, color="k", lw=0.7, ls="--", label=f"+- causal floor {f:.3g} (an RMSE)")
    ax.axhline(-f, color="k", lw=0.7, ls="--")
    ax.set(ylabel="error (normalized)", xlabel="time in analysis window (s)")
    ax.legend(fontsize=8, loc="lower left", ncol=3)
    return fig


def _g(v: float | None) -> str:
    return "-" if v is None else f"{v:.3g}"


def _alpha_note(ng: NGRCTraining) -> str:
    if not ng.alpha_at_grid_bottom:
        return ""
    continued = (f" (continued by {ng.alphas_continued} values below the configured grid while the validation "
                 "error fell)" if ng.alphas_continued else "")
    return f"bottom of the grid{continued}: the model is exact for a polynomial SDE with the true noise feature"


def _metrics_rows(res: ControlResult) -> list[dict[str, Any]]:
    c, ng, p, mode = res.control, res.ngrc, res.paper, res.noise_mode
    col = f"this run ({mode})"

    def row(name: str, ours: Any, paper: float | None = None, note: str = "") -> dict[str, Any]:
        # the paper reports no oscillator-class control of EEG: its 1-D figures are no comparison there
        return {"metric": name, col: ours, "paper (reported)": None if res.oscillator else paper, "note": note}

    return [
        row("ridge alpha (validation)", ng.ridge_alpha, p.ridge_alpha,
            _alpha_note(ng)),
        row("one-step RMSE, Phase B (true noise feature)", ng.one_step_rmse, p.one_step_rmse),
        row("one-step RMSE, Phase B (noise feature 0)", ng.one_step_rmse_causal, None, "what a causal predictor gets"),
        row("control RMSE vs target", c.rmse, p.control_rmse, f"noise mode {mode}"),
        row("causal floor", c.causal_floor_reference, None,
            "RMSE of the ideal causal controller (exact model, same gain) from the realized start and noise"
            + ("" if mode == "causal" else "; reference only in oracle mode")),
        row("control RMSE / causal floor", c.rmse_over_floor),
        row("uncontrolled RMSE vs target", c.uncontrolled_rmse, None, "same start, same Wiener increments"),
        row("amplitude ratio (std controlled / uncontrolled)", c.amplitude_ratio),
        row("Wasserstein-1 controlled vs target", c.wasserstein, None, f"uncontrolled {_g(c.uncontrolled_wasserstein)}"),
        row("KDE overlap controlled vs target", c.kde_overlap, None,
            f"bandwidth {_g(c.kde_bandwidth)}; uncontrolled {_g(c.uncontrolled_kde_overlap)}"),
        row("RMS u", c.rms_u),
        row("max |u|", c.max_abs_u, None, f"bound {c.u_max}" if c.u_max is not None else "no bound"),
        row("saturated steps", c.saturated, None, f"of {c.n_steps}"),
        row("control updates (event-triggered)", c.n_updates, None, f"trigger {c.trigger:g}"),
        row("diverged", c.diverged, None, f"at step {c.diverged_at}" if c.diverged else ""),
    ]


def _phases_section(rep: Report, res: ControlResult, arrays: Arrays, ax_: _Axis) -> None:
    ph, c, mode, tj = res.phases, res.control, res.noise_mode, ax_.tj
    cc = res.config.get("control", {})
    off = ph.data_offset
    sec = rep.section("Three phases")
    sec.text(
        f"The window holds {ph.window_samples} samples (dt = {ph.dt:g} s, onset at sample {ph.onset_index}). "
        f"Its first {off} samples are the resting-state target; the rest is the seizure-state data on which "
        f"the phases are laid out. Phase A: {ph.train_steps} steps of the identified SDE under a random perturbation "
        f"({cc.get('perturbation_law')}, amplitude {cc.get('perturbation_amplitude'):g}), "
        f"from the data's first sample, train the S-NGRC. Phase B: the next {ph.validate_steps} unseen steps test one-step "
        f"prediction. Phase C: from seizure-state sample {ph.control_start} for {c.n_steps} steps the controller "
        "drives the model, started from the seizure data, toward the resting-state target "
        "x_des[k] = rest[(control_start + k) mod resting length]." + (f" Phases scaled by {ph.scale:.3f} to fit the recording." if ph.scale < 1 else "")
    )
    sec.table([
        {"phase": "resting-state target", "window samples": f"0-{off - 1}", "start (s)": 0.0, "steps": off},
        {"phase": "A: training", "window samples": f"{off}-{off + ph.train_steps}", "start (s)": float(tj(0)), "steps": ph.train_steps},
        {"phase": "B: one-step validation", "window samples": f"{off + ph.train_steps}-{off + ph.train_steps + ph.validate_steps}",
         "start (s)": float(tj(ph.train_steps)), "steps": ph.validate_steps},
        {"phase": "C: control", "window samples": f"{off + ph.control_start}-{off + ax_.end}",
         "start (s)": float(tj(ph.control_start)), "steps": c.n_steps},
    ], caption="Phase layout on the analysis window")
    sec.figure(_phase_figure(res, arrays, ax_),
               alt=(f"Three stacked panels over the analysis window of {res.channel}: the state (original data, perturbed "
                    "training trajectory, one-step predictions, desired target, controlled and uncontrolled trajectories), "
                    "the perturbation and control signal, and the prediction and tracking errors with the causal floor."),
               caption=f"Noise mode {mode}. Amplitude in normalized units (channel scaled to [-0.5, 0.5]); {u_label(res)}.")
    sec.figure(_phase_c_figure(res, arrays, ax_),
               alt=(f"Phase C of {res.channel} alone: desired, uncontrolled and controlled state, the control signal, and "
                    "the tracking error beside the uncontrolled error and the causal floor."),
               caption=f"Phase C ({c.n_steps} steps, {c.n_steps * ph.dt / ax_.sub:.2f} s), the result of control, on its own time axis.")


def _distributions_section(rep: Report, res: ControlResult, arrays: Arrays, ax_: _Axis) -> None:
    c, mode = res.control, res.noise_mode
    t0, n_c, n_u = ax_.t0, ax_.n_c, ax_.n_u
    data = arrays["data"]
    orig = data[t0 + 1 : min(data.size, t0 + c.n_steps // ax_.sub + 1)]
    fig, ax = figure(figsize=(9.0, 3.6))
    bws = kde_plot(ax, {"desired (resting target)": arrays["x_des"][1:], f"controlled ({mode})": arrays["ctrl_x"][1:n_c],
                        "original (seizure data)": orig, "uncontrolled model": arrays["unc_x"][1:n_u]},
                   xlabel="state X (normalized)", title=f"Distributions over Phase C ({c.steps_evaluated} steps)",
                   colors={"desired (resting target)": "0.15", f"controlled ({mode})": PALETTE[2],
                           "original (seizure data)": "0.6", "uncontrolled model": PALETTE[3]})
    ksec = rep.section("Distributions")
    ksec.figure(fig, alt="Kernel density estimates of the desired, controlled, original and uncontrolled states over Phase C.",
                caption="Bandwidths (Scott's rule): " + ", ".join(f"{k} h = {v:.3g}" for k, v in bws.items() if v)
                + f". Overlap metric: pooled bandwidth {_g(c.kde_bandwidth)}.")
    msec = rep.section("Metrics")
    msec.text(f"Noise mode: {mode}. The paper's figures are its own reported values for its EEG channel, shown for comparison; "
              "they are not results of this run.")
    rows = _metrics_rows(res)
    msec.table(rows, caption=f"Metrics of this run ({mode} mode) beside the paper's reported figures")
    msec.csv_export("metrics", pd.DataFrame(rows), "the metrics table")


def _model_section(rep: Report, res: ControlResult, arrays: Arrays, ax_: _Axis) -> None:
    m, ng, ph, tj, t0 = res.model, res.ngrc, res.phases, ax_.tj, ax_.t0
    data = arrays["data"]
    mod = rep.section("Model and S-NGRC" if res.oscillator is None else "The channel's 1-D model (comparison) and S-NGRC")
    mod.equation("\n".join(m.equations))
    mod.bullets([f"Source: {m.source}.", f"Estimator: {m.estimator}; verdict: {m.verdict}.", *m.diagnostics_messages,
                 f"g^2 clipped at 0 on {100 * m.clipped_fraction:.2f} % of the simulated states."])
    mod.table([{"weight": "W_u (control)", "learned": ng.W_u, "exact for this plant": ng.W_u_exact},
               {"weight": "W_n (noise feature)", "learned": ng.W_n, "exact for this plant": ng.W_n_exact}],
              caption=f"S-NGRC weights ({ng.n_features} features: {', '.join(ng.features)})")
    n_ab = ph.train_steps + ph.validate_steps + 1
    mod.csv_export("training-series", pd.DataFrame({
        "time_s": tj(np.arange(n_ab)), "data": data[:n_ab],
        "perturbed_x": arrays["train_x"], "u": np.append(arrays["train_u"], np.nan), "noise": np.append(arrays["train_noise"], np.nan),
        "one_step_pred": np.concatenate([np.full(ph.train_steps + 1, np.nan), arrays["pred_b"]]),
    }), "Phases A and B: data, perturbed trajectory, perturbation, noise increments, one-step predictions")
    k = arrays["x_des"].size

    def pad(a: np.ndarray, n: int) -> np.ndarray:
        return np.concatenate([a, np.full(n - a.size, np.nan)])

    mod.csv_export("control-series", pd.DataFrame({
        "time_s": ax_.tc(np.arange(k)), "desired": arrays["x_des"], "controlled": pad(arrays["ctrl_x"], k),
        "uncontrolled": pad(arrays["unc_x"], k), "original": pad(np.repeat(data[t0 : t0 + k], ax_.sub)[:k], k),
        "u": pad(arrays["ctrl_u"], k), "e": pad(arrays["ctrl_e"], k),
    }), "Phase C: desired, controlled, uncontrolled and original states, control and error (empty after divergence)")


def render_control(result: ControlResult, arrays: Arrays, out: str | os.PathLike[str], *, show_identifiers: bool = False,
                   result_path: str | os.PathLike[str] | None = None) -> Path:
    """Write the control report of ``result`` and its ``arrays`` to ``out``; returns its path.

    ``result_path`` is the ``result.json`` the report links to (default: beside ``out``).
    Draws from the result alone (the render contract of :mod:`eegctl.report.render`).
    """
    out = Path(out)
    name = Path(result.input.path).name if result.input else "an unknown recording"
    rep = Report(f"Simulated seizure control: {result.channel} of {name} ({result.noise_mode} mode)", "control", result,
                 show_identifiers=show_identifiers,
                 result_path=Path(result_path) if result_path is not None else out.parent / "result.json")
    _summary(rep, result)
    rep.expect_figures(3 + device_figures(result, arrays))  # the two phase figures, the KDE, the device figures
    ax_ = _Axis.of(result, arrays)
    _phases_section(rep, result, arrays, ax_)
    _distributions_section(rep, result, arrays, ax_)
    device_section(rep, result, arrays)
    _model_section(rep, result, arrays, ax_)
    if result.oscillator is not None:
        oscillator_section(rep, result, arrays, ax_.tj, ax_.t0)
    return rep.write(out)
