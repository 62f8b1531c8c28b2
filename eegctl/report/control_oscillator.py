"""The oscillator-class part of the control report (issue 13, item 8): plant, two-step law, velocity.

Called by :func:`eegctl.report.control.render_control` for results with ``model_class ==
"oscillator"``; draws from the result and its arrays alone.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
import pandas as pd

from eegctl.results.control import ControlResult

from .html import Report
from .style import PALETTE, figure

__all__ = ["oscillator_plant_sentence", "oscillator_section", "u_label"]


def u_label(res: ControlResult) -> str:
    """Axis label of u: normalized units / s (1-D class) or / s^2 (oscillator class, u enters dv)."""
    return "u (normalized / s^2, enters dv)" if res.oscillator is not None else "u (normalized / s)"


def oscillator_plant_sentence(res: ControlResult) -> str:
    """The summary's sentence on the plant of an oscillator-class run."""
    o = res.oscillator
    assert o is not None
    return (f"The plant is the second-order (oscillator) model identified from this channel, dx = v dt, "
            f"dv = (F(x, v) + b u) dt + G(x, v) dW ({'; '.join(o.plant.equations)}), not the patient; v is a coordinate "
            "of the embedding, not a physiological quantity. One stimulator input acts on v, so x is steered two steps "
            "ahead by the two-step inverse law; the tracking metrics cover x from the first state an input reaches.")


def _velocity_figure(res: ControlResult, arrays: Mapping[str, np.ndarray], tj: Callable[[Any], Any], t0: int) -> Any:
    fig, axes = figure(1, 2, figsize=(9.0, 3.4))
    vc, vu = arrays["ctrl_v"], arrays["unc_v"]
    ax = axes[0]
    ax.plot(tj(t0 + np.arange(vu.size)), vu, color=PALETTE[3], lw=0.8, alpha=0.8, label="uncontrolled")
    ax.plot(tj(t0 + np.arange(vc.size)), vc, color=PALETTE[2], lw=1.1, label=f"controlled ({res.noise_mode})")
    ax.set(xlabel="time in analysis window (s)", ylabel="v (normalized / s)", title="Velocity (not tracked by the law)")
    ax.legend(fontsize=8, loc="lower left")
    ax = axes[1]
    ax.plot(arrays["unc_x"], vu, color=PALETTE[3], lw=0.7, alpha=0.8, label="uncontrolled")
    ax.plot(arrays["ctrl_x"], vc, color=PALETTE[2], lw=0.9, label="controlled")
    ax.set(xlabel="x (normalized)", ylabel="v (normalized / s)", title="Phase portrait over Phase C")
    ax.legend(fontsize=8, loc="lower left")
    return fig


def oscillator_section(rep: Report, res: ControlResult, arrays: Mapping[str, np.ndarray], tj: Callable[[Any], Any],
                       t0: int) -> None:
    """The section "Oscillator plant and two-step law" of an oscillator-class control report."""
    o, ng, c = res.oscillator, res.ngrc, res.control
    assert o is not None
    p, tr = o.plant, o.training
    sec = rep.section("Oscillator plant and two-step law")
    sec.equation("\n".join(("dx = v dt,  dv = (F(x, v) + b u) dt + G(x, v) dW", *p.equations, f"b = {p.input_gain:g}")))
    sec.text(
        "The stimulator input enters the velocity equation only, so x has relative degree 2: the input of step i cannot "
        "move x_(i+1), and the paper's one-step inverse law (a square W_u) does not apply. The law used here: "
        f"{o.law}. The S-NGRC is trained on (x, v) of the model; each step is the model's deterministic flow over dt "
        f"({p.substeps} substeps) followed by the step's input and velocity noise added to v (Lie-Trotter splitting, "
        "weak order 1). With an exact model, oracle control meets every x target from the second controlled state on; "
        "causal control obeys e_(i+2) = k e_(i+1) + c_i exactly, with c_i the realized effect of the step's velocity "
        "noise on x two steps ahead: that recursion is the causal floor of this law (README, module "
        "eegctl.control.oscillator).")
    sec.bullets([
        f"Plant source: {p.source}; identification converged: {p.converged} (mismatch {p.mismatch}).",
        f"G^2 clipped at 0 on {100 * p.clipped_fraction:.2f} % of the simulated states.",
        f"Phase C start: x = {o.start_x:.4g}, v = {o.start_v:.4g} (one model step after the data state; v of the data "
        f"is a central difference). First error x_(t0+1) - xd_(t0+1) = {o.first_error:.4g}, fixed by the start state.",
        f"Causal floor {c.causal_floor_reference:.4g} (expected stationary value {o.expected_floor:.4g}); "
        f"control RMSE / floor = {c.rmse_over_floor:.4g}." if c.rmse_over_floor is not None else
        f"Causal floor {c.causal_floor_reference:.4g} (expected stationary value {o.expected_floor:.4g}).",
        f"Velocity over Phase C: RMS {o.v_rms_controlled:.3g} controlled, {o.v_rms_uncontrolled:.3g} uncontrolled; "
        f"max |v| {o.v_max_controlled:.3g} and {o.v_max_uncontrolled:.3g}.",
        f"Units of u here: {o.u_units}.",
        *o.messages,
    ])
    sec.table([
        {"weight": "input on v (W_u, v row)", "learned": ng.W_u, "exact for this plant": ng.W_u_exact},
        {"weight": "input on x (W_u, x row)", "learned": tr.W_u_x, "exact for this plant": 0.0},
        {"weight": "noise feature on v (W_n, v row)", "learned": ng.W_n, "exact for this plant": ng.W_n_exact},
        {"weight": "noise feature on x (W_n, x row)", "learned": tr.W_n_x, "exact for this plant": 0.0},
        {"weight": "Phase B one-step RMSE of v (true noise / noise 0)", "learned": tr.one_step_rmse_v,
         "exact for this plant": tr.one_step_rmse_v_causal},
    ], caption="S-NGRC on (x, v): learned input and noise weights against the plant's (last row: v RMSEs)")
    sec.table([{"F term": n, "exponents (x, v)": str(e), "coefficient": v}
               for n, e, v in zip(p.force_terms, p.force_exponents, p.force_coef, strict=True) if v != 0.0]
              + [{"F term": f"G^2: {n}", "exponents (x, v)": str(e), "coefficient": v}
                 for n, e, v in zip(p.diff2_terms, p.diff2_exponents, p.diff2_coef, strict=True) if v != 0.0],
              caption="Plant coefficients (non-zero terms; v-terms are embedding coordinates)")
    sec.figure(_velocity_figure(res, arrays, tj, t0),
               alt="Velocity of the controlled and uncontrolled model over Phase C, and their phase portraits (x, v).",
               caption="The law tracks x only; v is whatever the x target needs.")
    k = arrays["ctrl_v"].size
    sec.csv_export("oscillator-series", pd.DataFrame({
        "time_s": tj(t0 + np.arange(k)), "x": arrays["ctrl_x"][:k], "v": arrays["ctrl_v"],
        "uncontrolled_v": np.concatenate([arrays["unc_v"], np.full(max(k - arrays["unc_v"].size, 0), np.nan)])[:k],
    }), "Phase C: controlled x and v, uncontrolled v")
