"""``eegctl control --model-class oscillator``: the control pipeline on the oscillator class.

The same three phases as the one-dimensional pipeline (:mod:`eegctl.pipeline.control`) on the
channel's oscillator model ``dx = v dt, dv = (F(x, v) + b u) dt + G(x, v) dW`` (issue 13, item
8), with the two-step inverse law of :mod:`eegctl.control.oscillator` (its module docstring
derives the law, the oracle's exactness and the causal floor). The model is identified here
(:func:`identify_oscillator`, the one seam to the oscillator identification) or read from an
identify result (``--model``, its channel's ``oscillator`` fit); with ``auto`` the class that
identify's ``auto`` keeps is controlled (:func:`choose_plant`). The channel's 1-D fit is
computed beside it (it is cheap) and kept in ``result.model`` for comparison.

Choices (beyond those of the one-dimensional pipeline, whose ``[control]`` settings apply):

- **Units.** u enters dv, so u, ``u_max`` and the perturbation amplitude are in normalized
  units / s^2 here (normalized units / s for the 1-D class).
- **Input gain.** The identified model has b = 1: the stimulator's gain is not identifiable
  from a recording without stimulation, so u is the acceleration it imposes.
- **Start states.** The data carry x only; v at the Phase A and Phase C starts is the central
  difference of the data.
- **Metrics.** ``control`` holds the x metrics from the first state an input reaches
  (x_{t0+2}) over ``control_steps`` states, with the causal floor of the two-step law;
  ``oscillator`` adds the plant, the velocity under control and the science messages.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from eegctl._version import __version__
from eegctl.control import plan_phases
from eegctl.control.oscillator import SampledPlant
from eegctl.control.oscillator_phases import (
    OscillatorPhaseC,
    data_velocity,
    metrics_view,
    run_oscillator_phase_c,
    train_oscillator_ngrc,
)
from eegctl.errors import InputError, ModelError
from eegctl.evaluate import control_metrics
from eegctl.evaluate.metrics import OSCILLATOR_FLOOR_DEFINITION
from eegctl.preprocess import Prepared
from eegctl.results import SCHEMA_VERSION, InputInfo
from eegctl.results.control import (
    ControlResult,
    ModelUsed,
    OscillatorControl,
    OscillatorPlantUsed,
    Phases,
)
from eegctl.results.identify import SeriesFit
from eegctl.results.oscillator import OscillatorCorrection, OscillatorFit
from eegctl.seeds import channel_seed, spawn

from .config import config_to_dict
from .eeg_config import EEGConfig
from .identify import identify_channel
from .provenance import provenance

__all__ = ["PlantChoice", "choose_plant", "identify_oscillator", "oscillator_control"]

BOUND = 1e3
"""|x| or |v| beyond this (normalized units, units / s) counts as divergence."""

SEED_SCHEME = ("identification: channel_seed(seed, channel) as eegctl identify; SeedSequence(seed).spawn(4)[1:]: "
               "perturbation u, Phase A/B noise draws, Phase C noise draws")


@dataclass(frozen=True)
class PlantChoice:
    """The class a control run uses and, for the oscillator, its fit (:func:`choose_plant`).

    ``kept`` is "1d" or "oscillator"; ``fit`` the oscillator fit (None for "1d"); ``source`` where
    it came from; ``notes`` what the run's warnings must say about the choice.
    """

    kept: str
    fit: OscillatorFit | None
    source: str
    notes: tuple[str, ...] = ()


def identify_oscillator(x: np.ndarray, dt: float, cfg: EEGConfig, *, block_size: int, name: str) -> PlantChoice:
    """The channel's class and oscillator fit as ``eegctl identify --model-class`` makes them (the one seam to
    the oscillator identification, :func:`eegctl.pipeline.identify_classes.class_fields`)."""
    from .identify_classes import class_fields

    fields = class_fields({name: x}, dt, block_size, cfg).get(name, {})
    fit, sel = fields.get("oscillator"), fields.get("selection")
    source = "identified in this run (oscillator class, identify settings of the configuration)"
    if fit is None:
        raise ModelError(f"the oscillator class could not be fitted to {name} (see eegctl identify --model-class "
                         "oscillator); use --model-class 1d.")
    kept = str(fields.get("model_class", "oscillator"))
    notes = (f"--model-class auto kept the {kept} class for {name}: {sel.reason}",) if sel is not None else ()
    return PlantChoice(kept=kept, fit=fit, source=source, notes=notes)


def choose_plant(prep: Prepared, cfg: EEGConfig, sha: str, model: str | os.PathLike | None) -> PlantChoice:
    """The plant class of a run with ``identify.model_class`` "oscillator" or "auto": from the ``--model`` identify
    result (its channel's ``model_class`` and ``oscillator`` fit), else identified here.

    Raises
    ------
    InputError
        The ``--model`` file has no oscillator fit for the channel.
    """
    name, dt = prep.ch_names[0], prep.dt
    if model is None:
        return identify_oscillator(prep.data[:, 0], dt, cfg, block_size=prep.downsample, name=name)
    from .control import _load_model

    fit, warnings = _load_model(model, name, dt, sha)
    osc = getattr(fit, "oscillator", None)
    kept = "oscillator" if cfg.identify.model_class == "oscillator" else str(getattr(fit, "model_class", "1d"))
    if kept == "oscillator" and osc is None:
        raise InputError(f"the model file {os.fspath(model)!r} has no oscillator fit for {name}: identify it with "
                         f"eegctl identify RECORDING -c {name} --model-class oscillator (or auto), or leave out --model.")
    # (the 1-D path reads the file again and carries its warnings itself)
    return PlantChoice(kept=kept, fit=osc, source=os.fspath(Path(model).resolve()),
                       notes=tuple(warnings) if kept == "oscillator" else ())


def _plant_used(choice: PlantChoice, substeps: int, clipped: float) -> OscillatorPlantUsed:
    fit = choice.fit
    assert fit is not None
    sde = fit.sde()
    fn, gn = sde.term_names()
    return OscillatorPlantUsed(
        source=choice.source, force_terms=tuple(fn), force_exponents=tuple(sde.force_terms),
        force_coef=tuple(map(float, sde.force_coef)), diff2_terms=tuple(gn), diff2_exponents=tuple(sde.diff2_terms),
        diff2_coef=tuple(map(float, sde.diff2_coef)), input_gain=float(sde.input_gain), equations=tuple(sde.equations()),
        substeps=substeps, converged=None if _direct(fit.correction) else fit.correction.converged,
        mismatch=fit.correction.mismatch,
        clipped_fraction=clipped,
    )


def _direct(c: OscillatorCorrection) -> bool:
    """A direct fit (the rhythm's band): no iterations, so no convergence to report."""
    return c.mismatch is None and c.iterations == 0


def _series(pc: OscillatorPhaseC, n: int) -> dict[str, np.ndarray]:
    """Phase C series from the control start x_{t0} (the one-dimensional report's layout), cut at divergence."""
    r = pc.controlled
    m = int(np.sum(np.isfinite(r.x[: n + 2])))
    mu = int(np.sum(np.isfinite(pc.uncontrolled_x[: n + 2])))
    xd = pc.x_des[: n + 2]
    return {"ctrl_x": r.x[:m], "ctrl_v": r.v[:m], "ctrl_u": r.u[: min(m, n + 1) - 1] if m > 1 else r.u[:0],
            "ctrl_e": r.x[:m] - xd[:m], "ctrl_noise": r.eta[: max(m - 1, 0)], "ctrl_floor_c": r.floor_c,
            "unc_x": pc.uncontrolled_x[:mu], "unc_v": pc.uncontrolled_v[:mu], "x_des": xd}


def _messages(osc: dict[str, float], plant: OscillatorPlantUsed, ev_u_max: float, rms_u: float,
              one_step: float, floor: float) -> list[str]:
    out = []
    if plant.converged is False:
        out.append("The oscillator identification did not converge (relative mismatch "
                   f"{'not finite' if plant.mismatch is None else format(plant.mismatch, '.2g')}): the plant may not represent "
                   "the channel well.")
    ratio = osc["v_rms_controlled"] / osc["v_rms_uncontrolled"] if osc["v_rms_uncontrolled"] > 0 else np.inf
    if ratio > 2:
        out.append(f"The law holds x near the target by driving the unobserved velocity v: its RMS under control was "
                   f"{ratio:.1f} times the uncontrolled one. A small x error here does not mean a calm state.")
    if one_step > 0.1 * floor:
        out.append(f"The S-NGRC's one-step x error with the true noise feature ({one_step:.3g}) is not small against the "
                   f"causal floor ({floor:.3g}): the model is not exact for this plant (its flow is not a cubic "
                   "polynomial of two states), so oracle control is not exact and causal control sits above the floor.")
    out.append(f"u acts on the velocity (units of x / s^2), so its scale differs from the 1-D class's (x / s): "
               f"max |u| {ev_u_max:.3g}, RMS {rms_u:.3g}.")
    return out


def oscillator_control(prep: Prepared, cfg: EEGConfig, sha: str, plant_choice: PlantChoice, progress, command_line,
                       choice: str | None = None):
    """The control result of one channel on the oscillator class (module docstring), not saved.

    ``plant_choice`` is :func:`choose_plant`'s (with ``kept == "oscillator"``).
    """
    from .control import ControlRun, _run_warnings, _seizure_stop

    cc, name = cfg.control, prep.ch_names[0]
    x, dt, onset = prep.data[:, 0], prep.dt, prep.onset_index
    assert onset is not None  # checked by _prepare
    rngs = spawn(cfg.seed, 4)
    one_d = SeriesFit.from_identification(identify_channel(
        x, dt, cfg, block_size=prep.downsample, rng=np.random.default_rng(channel_seed(cfg.seed, name))))
    assert plant_choice.fit is not None
    sde = plant_choice.fit.sde()
    if progress:
        progress(1, 4)
    warnings: list[str] = (list(prep.sampling.warnings) if prep.sampling is not None else []) + list(plant_choice.notes)
    seizure_stop = _seizure_stop(prep)
    plan, w = plan_phases(cc, x.size, onset, seizure_stop)
    warnings += w
    L, n = plan.target_samples, plan.control_steps
    substeps = sde.default_substeps(dt)
    plant = SampledPlant(sde, dt, substeps)
    trained = train_oscillator_ngrc(plant, x[L], data_velocity(x, L, dt), train_steps=plan.train_steps,
                                    validate_steps=plan.validate_steps, law=cc.perturbation_law,
                                    amplitude=cc.perturbation_amplitude, rng_u=rngs[1], rng_w=rngs[2], bound=BOUND)
    if progress:
        progress(2, 4)
    pc = run_oscillator_phase_c(trained.model, plant, x, plan, gain=cc.gain, noise_mode=cc.noise_mode,
                                trigger=cc.trigger, u_max=cc.u_max, rng=rngs[3], bound=BOUND)
    view, unc, xd = metrics_view(pc, cc.gain, dt)
    ev = control_metrics(view, unc, xd, gain=cc.gain, trigger=cc.trigger, u_max=cc.u_max, bound=BOUND)
    metrics = replace(ev.metrics, floor_definition=OSCILLATOR_FLOOR_DEFINITION)
    if progress:
        progress(3, 4)
    series = _series(pc, n)
    arrays = {"train_x": trained.x, "train_v": trained.v, "train_u": trained.u, "train_noise": trained.noise,
              "pred_b": trained.pred[:, 0], "pred_b_causal": trained.pred_causal[:, 0], "pred_b_v": trained.pred[:, 1],
              **series, "data": x[L:], "rest": x[:L], "window": x, "time": prep.times}
    states = [np.column_stack((arrays[a], arrays[b])) for a, b in
              (("train_x", "train_v"), ("ctrl_x", "ctrl_v"), ("unc_x", "unc_v"))]
    allst = np.concatenate(states)
    clipped = float(np.mean(sde.diff2(allst[:, 0], allst[:, 1]) < 0)) if allst.size else 0.0
    plant_used = _plant_used(plant_choice, substeps, clipped)
    eta = series["ctrl_noise"]
    k_ = float(cc.gain)
    vc, vu = series["ctrl_v"][1:], series["unc_v"][1:]
    osc_fig = {"v_rms_controlled": float(np.sqrt(np.mean(vc**2))) if vc.size else float("nan"),
               "v_rms_uncontrolled": float(np.sqrt(np.mean(vu**2))) if vu.size else float("nan"),
               "v_max_controlled": float(np.max(np.abs(vc))) if vc.size else float("nan"),
               "v_max_uncontrolled": float(np.max(np.abs(vu))) if vu.size else float("nan")}
    first_error = float(series["ctrl_e"][1]) if series["ctrl_e"].size > 1 else float("nan")
    oscillator = OscillatorControl(
        plant=plant_used, training=trained.extra, start_x=float(pc.controlled.x[0]), start_v=float(pc.controlled.v[0]),
        first_error=first_error,
        expected_floor=float(dt * np.sqrt(np.mean(eta**2)) / np.sqrt(1 - k_**2)) if eta.size else float("nan"),
        v_rms_controlled=osc_fig["v_rms_controlled"], v_rms_uncontrolled=osc_fig["v_rms_uncontrolled"],
        v_max_controlled=osc_fig["v_max_controlled"], v_max_uncontrolled=osc_fig["v_max_uncontrolled"],
        messages=tuple(_messages(osc_fig, plant_used, metrics.max_abs_u, metrics.rms_u, trained.summary.one_step_rmse,
                                 metrics.causal_floor_reference)),
    )
    result = ControlResult(
        schema_version=SCHEMA_VERSION, eegctl_version=__version__, config=config_to_dict(cfg),
        input=InputInfo.from_recording(prep.info, sha),
        provenance=provenance(command_line, {"seed": cfg.seed, "scheme": SEED_SCHEME}),
        channel=name,
        model=ModelUsed(source="the channel's 1-D fit, for comparison only: the plant of this run is the oscillator "
                               "model (oscillator.plant)",
                        drift_coef=one_d.drift.coef, diffusion_coef=one_d.diffusion.coef, basis=one_d.basis,
                        equations=one_d.equations, estimator=one_d.estimator, verdict=one_d.diagnostics.verdict,
                        diagnostics_messages=tuple(one_d.diagnostics.messages), clipped_fraction=0.0),
        ngrc=trained.summary, control=metrics,
        phases=Phases(**vars(plan), dt=dt, window_samples=int(x.size), onset_index=onset, seizure_stop_index=seizure_stop,
                      data_offset=L, window_start_s=prep.window.start_s, window=prep.window, seizures=prep.seizures),
        warnings=(*warnings, *_run_warnings(metrics, clipped)),
        channel_choice=choice, model_class="oscillator", oscillator=oscillator,
    )
    return ControlRun(result=result, arrays=arrays)
