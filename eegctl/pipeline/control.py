"""The control pipeline: one EEG channel -> identified SDE -> S-NGRC -> simulated seizure suppression.

Cheng, Gao, Duan 2025 (arXiv 2505.09327), METHOD.md sections 3, 4 and 6. Output folder
``OUT/<recording stem>/control-<channel>/`` (the channel label made path-safe; oracle-mode
runs go to ``control-<channel>-oracle/`` so they never overwrite a causal result) with
``result.json``, ``arrays.npz`` (every plotted series) and ``report.html``, each written
atomically. Every number in the result comes from this run; the paper's figures are stored
apart (``result["paper"]``) for comparison only.

Choices the paper leaves open (all configurable in ``[control]`` of ``pipelines/eeg.toml``):

- **Model.** Without ``model`` the channel is identified here with the identify defaults and
  the same seed scheme as ``eegctl identify`` (:func:`~eegctl.pipeline.identify.channel_seed`),
  so the model and its diagnostics equal ``eegctl identify``'s for that channel; no identify result is overwritten. A model
  whose diagnostics say "collapses" or "blows up" stops the run with a :class:`ModelError`
  explaining why and what to change, unless ``force``.
- **Time axis and phase alignment.** The window (paper: 1500 samples, onset at 600) is split
  into the *resting block* ``window[:target_samples]`` (paper: 500) and the *seizure-state
  data* ``D = window[target_samples:]``. The three phases are laid out on D's sample index j:
  Phase A ``j in [0, train_steps)``, Phase B ``[train_steps, train_steps + validate_steps)``,
  Phase C ``[control_start, control_start + control_steps]``. Paper defaults 200 / 200 /
  from 400 for 100 steps (the paper's "t = 400" = 200 training + 200 validation steps), so
  Phase C covers window samples 900-1000, 18.75 s into the seizure.
- **Phase A/B (plant and excitation).** The identified SDE ``dX = (f(X) + u) dt + g(X) dW``
  (:class:`PolynomialSDE`, g^2 clipped at 0) is simulated from the data's first sample D[0]
  for ``train_steps + validate_steps`` Euler-Maruyama steps under a random perturbation drawn
  per step and held over it: ``uniform`` U(-A, A) (default, A = 1 normalized unit / s, i.e.
  u dt = +-0.0625 per step, about a third of the per-step noise on the bundled sample) or
  ``gaussian`` N(0, A^2). S-NGRC (noise feature ``g(X_i) dW_i``, plus a constant feature
  because the identified drift has a constant term) is trained on Phase A with the ridge
  alpha chosen on a validation tail (:class:`eegctl.model.NGRC`); Phase B scores one-step
  prediction on the next unseen steps, with the true noise feature and causally (feature 0).
- **Phase C (control).** Start ``X_t0 = D[control_start]`` (and ``X_t0-1``), the seizure-state
  data. Target: the resting block, ``x_des[k] = rest[(control_start + k) mod target_samples]``
  (the same position in the resting block; wraps around for long runs). The plant is the
  identified SDE; the uncontrolled baseline is the same plant from the same start with the
  same Wiener increments (common random numbers). ``control_steps = 0`` runs to the end of
  the seizure (or of the window).
- **Bound.** ``u_max`` = 5 normalized units / s by default (clinical safety: saturation is
  counted and reported). Oracle mode cancels the coming noise and needs |u| up to about
  ``3 g sqrt(dt) / dt`` (about 10 on the bundled sample), so it saturates at the default bound.
- **Short recordings.** When the window cannot hold the phases (or the resting block would
  reach past the onset), every length is scaled by one factor with a warning; below
  :data:`MIN_STEPS` per phase the run stops with an :class:`InputError`.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path

import numpy as np

from eegctl import __version__
from eegctl.control import InverseController, run_closed_loop, train_ngrc
from eegctl.errors import InputError, ModelError, suggest
from eegctl.evaluate import clipped_fraction, control_metrics
from eegctl.identify import format_polynomial
from eegctl.io import read_info, resolve_channels, write_json_atomic, write_npz_atomic
from eegctl.io.paths import output_dir
from eegctl.preprocess import prepare_recording
from eegctl.report.render import read_result_json
from eegctl.seeds import spawn
from eegctl.simulate import PolynomialSDE, euler_maruyama

from .config import config_to_dict
from .eeg_config import EEGConfig
from .identify import RunOutput, _input_block, channel_seed, identify_channel, load_eeg_config
from .provenance import file_sha256, provenance

__all__ = ["run_control", "PAPER_FIGURES", "MIN_STEPS", "plan_phases", "check_model"]

logger = logging.getLogger("eegctl")

SCHEMA_VERSION = 1
BOUND = 1e3
"""|x| beyond this (normalized units) counts as divergence of a simulated path."""

MIN_STEPS = {"train_steps": 40, "validate_steps": 20, "control_steps": 20, "target_samples": 40}
"""Shortest phases after scaling; below these a recording is too short (InputError)."""

PAPER_FIGURES = {
    "ridge_alpha": 0.1931, "one_step_rmse": 0.1331, "control_rmse": 0.0752,
    "note": "reported by Cheng, Gao, Duan 2025 (arXiv 2505.09327) for their EEG channel; for comparison "
            "only, never used as results of this run",
}


def plan_phases(cc, n_window: int, onset: int, seizure_stop: int | None) -> tuple[dict, list[str]]:
    """Phase lengths for a window of ``n_window`` samples with the onset at sample ``onset``.

    Returns ``(phases, warnings)``; ``phases`` holds the (possibly scaled) ``target_samples``,
    ``train_steps``, ``validate_steps``, ``control_start``, ``control_steps`` and ``scale``.
    Raises :class:`InputError` below :data:`MIN_STEPS`.
    """
    steps = cc.control_steps if cc.control_steps > 0 else MIN_STEPS["control_steps"]
    need = cc.target_samples + cc.control_start + steps + 1
    scale = min(1.0, onset / cc.target_samples, n_window / need)
    warnings: list[str] = []
    lengths = {k: getattr(cc, k) for k in ("target_samples", "train_steps", "validate_steps", "control_start", "control_steps")}
    if scale < 1.0:
        lengths = {k: int(np.floor(v * scale)) for k, v in lengths.items()}
        if cc.control_steps == 0:
            lengths["control_steps"] = 0
        warnings.append(
            f"The window holds {n_window} samples with the onset at sample {onset}; the configured phases "
            f"(resting block {cc.target_samples}, Phase C from {cc.control_start} + {steps} steps of the seizure-state "
            f"data) do not fit, so every phase was scaled by {scale:.3f}: resting block {lengths['target_samples']}, "
            f"Phase A {lengths['train_steps']}, Phase B {lengths['validate_steps']}, Phase C from "
            f"{lengths['control_start']} for {lengths['control_steps'] or 'the rest of the'} steps."
        )
    d_len = n_window - lengths["target_samples"]
    if lengths["control_steps"] == 0:
        stop = seizure_stop if seizure_stop is not None else n_window - 1
        lengths["control_steps"] = min(stop, n_window - 1) - lengths["target_samples"] - lengths["control_start"]
    lengths["control_steps"] = min(lengths["control_steps"], d_len - 1 - lengths["control_start"])
    for key, low in MIN_STEPS.items():
        if lengths[key] < low:
            raise InputError(
                f"the recording is too short for the control phases: {key} would be {lengths[key]} "
                f"(window of {n_window} samples, onset at sample {onset}); at least {low} are needed "
                f"(minimums: {', '.join(f'{k} {v}' for k, v in MIN_STEPS.items())}). Use a longer recording, "
                "a later --onset, or shorter phases (--control-steps, pipeline [control] settings)."
            )
    start_w = lengths["target_samples"] + lengths["control_start"]
    if start_w < onset:
        warnings.append(f"Phase C starts at window sample {start_w}, before the seizure onset (sample {onset}): "
                        "it starts from pre-ictal data.")
    if seizure_stop is not None and start_w + lengths["control_steps"] > seizure_stop:
        warnings.append(f"Phase C runs past the end of the seizure (window sample {seizure_stop}).")
    lengths["scale"] = scale
    return lengths, warnings


def check_model(channel: str, entry: dict, *, force: bool) -> list[str]:
    """Refuse a degenerate identified model (verdict "collapses" / "blows up") unless ``force``.

    Returns the warnings to carry into the result.
    """
    dg = entry.get("diagnostics", {})
    verdict = dg.get("verdict", "unknown")
    if verdict not in ("collapses", "blows up"):
        return []
    n = dg.get("n_paths")
    if verdict == "collapses":
        what = (f"{round(dg.get('collapse_fraction', 0) * n) if n else 'most'} of {n} simulated paths settle to a point"
                + (f" within {dg['collapse_time_s']:.3g} s" if dg.get("collapse_time_s") is not None else "")
                + (f" (mean log-growth {dg['log_growth_per_sample']:.3g} per sample)" if dg.get("log_growth_per_sample") is not None else ""))
    else:
        what = (f"{round(dg.get('blowup_fraction', 0) * n) if n else 'most'} of {n} simulated paths diverge"
                + (f" (median after {dg['blowup_time_s']:.3g} s)" if dg.get("blowup_time_s") is not None else ""))
    eq = "; ".join(entry.get("equations", []))
    fixes = "re-identify with --estimator corrected" if entry.get("estimator") != "corrected" else "try --estimator paper for comparison"
    text = (
        f"The identified model of {channel} ({eq}, estimator {entry.get('estimator')}) {verdict} in simulation: {what}. "
        "A controller trained and tested on such a plant says nothing about the seizure it should stand for. "
        f"To change this: {fixes}, use a longer window (--duration), another channel, or pass --force to run "
        "anyway (the result and report then carry this warning)."
    )
    if not force:
        raise ModelError(text)
    return [f"Run forced on a degenerate model: {text}"]


def _load_model(path, channel: str, dt: float, sha: str) -> tuple[dict, list[str]]:
    res = read_result_json(path)
    if res.get("kind") != "identify":
        raise InputError(f"--model must be an identify result.json, got kind {res.get('kind')!r} in {os.fspath(path)!r}.")
    chans = res.get("channels", {})
    name = channel if channel in chans else next((c for c in chans if c.lower() == channel.lower()), None)
    if name is None:
        why = res.get("skipped", {}).get(channel)
        extra = f" (skipped there: {why})" if why else suggest(channel, list(chans))
        raise InputError(f"the model file {os.fspath(path)!r} has no identified channel {channel!r}{extra}; "
                         f"it has {', '.join(chans) or 'none'}. Identify that channel first: eegctl identify RECORDING -c {channel}.")
    entry = dict(chans[name])
    entry["equations"] = [format_polynomial("f(x)", entry["drift"]["coef"]), format_polynomial("g^2(x)", entry["diffusion"]["coef"])]
    if not np.isclose(float(entry["dt"]), dt, rtol=1e-9):
        raise InputError(f"the model's dt ({entry['dt']:g} s) differs from this run's ({dt:g} s): identify and control "
                         "must use the same --downsample.")
    warn = []
    if res.get("input", {}).get("sha256") not in (None, sha):
        warn.append(f"The model in {os.fspath(path)} was identified on another file ({res['input'].get('path')}).")
    return entry, warn


def run_control(
    recording: str | os.PathLike,
    channel: str,
    *,
    config: EEGConfig | None = None,
    model: str | os.PathLike | None = None,
    summary: str | os.PathLike | None = None,
    out: str | os.PathLike = "reports",
    report: bool = True,
    force: bool = False,
    show_identifiers: bool = False,
    progress: Callable[[int, int], None] | None = None,
    command_line: list[str] | str | None = None,
) -> RunOutput:
    """Simulate closed-loop seizure suppression on one channel (three phases; module docstring).

    Parameters
    ----------
    recording : path
        EDF/EDF+ file with a known seizure (annotations, a CHB-MIT summary, or
        ``config.preprocess.onset``).
    channel : str
        Channel label (case-insensitive).
    config : EEGConfig, optional
        Default ``pipelines/eeg.toml``; ``config.control`` holds the control settings.
    model : path, optional
        An identify ``result.json`` holding ``channel``; default: identify it here.
    summary : path, optional
        CHB-MIT summary file (else found beside the recording).
    out : path
        Output root; results go to ``out/<stem>/control-<channel>/``.
    report : bool
        Also render ``report.html``.
    force : bool
        Run even on a model that collapses or blows up (with a warning).
    show_identifiers : bool
        Show EDF header identifiers in the report.
    progress : callable(done, total), optional
        Called after each of the 4 stages (identify, train, control, write).
    command_line : list of str or str, optional
        Recorded in the provenance.

    Raises
    ------
    InputError
        Unknown channel, no known seizure, recording too short, unusable model file.
    ModelError
        Degenerate model (without ``force``), ill-conditioned W_u, divergence.
    """
    cfg = config or load_eeg_config()
    cc, pp = cfg.control, cfg.preprocess
    info = read_info(recording)
    name = resolve_channels(info, [channel])[0]
    prep = prepare_recording(
        info, [name], onset=pp.onset, summary=summary, start=pp.start, duration=pp.duration,
        downsample=pp.downsample, normalization=pp.normalize, n_samples=pp.window_samples,
        onset_sample=pp.onset_sample,
    )
    x, dt, onset = prep.data[:, 0], prep.dt, prep.onset_index
    if onset is None:
        raise InputError(
            f"no seizure is known for {info.path.name}: control starts from the seizure-state data and needs "
            "the onset. Give it with --onset SECONDS, or a CHB-MIT summary file with --summary chbNN-summary.txt "
            "(EDF+ annotations and WFDB .seizures files beside the recording are read automatically)."
        )
    if not 0 < onset < x.size:
        raise InputError(f"the seizure onset ({prep.window.onset_s:g} s) lies outside the analysis window "
                         f"[{prep.window.start_s:g}, {prep.window.stop_s:g}) s; check --onset, --start and --duration.")
    if prep.flat[name] or prep.nonfinite[name]:
        raise InputError(f"channel {name} is {'flat' if prep.flat[name] else 'not finite'} in the analysis window: "
                         "nothing to control. Pick another channel.")
    sha = file_sha256(info.path)
    rngs = spawn(cfg.seed, 4)
    warnings: list[str] = []
    if model is not None:
        entry, w = _load_model(model, name, dt, sha)
        warnings += w
        source = os.fspath(Path(model).resolve())
    else:
        fit = identify_channel(x, dt, cfg, block_size=prep.downsample,
                               rng=np.random.default_rng(channel_seed(cfg.seed, name)))
        entry, source = fit.to_dict(), "identified in this run (identify settings of the configuration)"
    if progress:
        progress(1, 4)
    warnings += check_model(name, entry, force=force)
    stop_s = prep.seizures[0].stop_s if prep.seizures else None
    seizure_stop = None if stop_s is None else int(round((stop_s - prep.window.start_s) / dt))
    ph, w = plan_phases(cc, x.size, onset, seizure_stop)
    warnings += w
    for msg in w:
        logger.warning("%s", msg)
    system = PolynomialSDE(entry["drift"]["coef"], entry["diffusion"]["coef"])
    L = ph["target_samples"]
    rest, data = x[:L], x[L:]
    trained = train_ngrc(system, data[0], dt, train_steps=ph["train_steps"], validate_steps=ph["validate_steps"],
                         law=cc.perturbation_law, amplitude=cc.perturbation_amplitude, rng_u=rngs[1], rng_w=rngs[2],
                         bound=BOUND)
    ngrc = asdict(trained.summary)
    arrays = {"train_x": trained.x, "train_u": trained.u, "train_noise": trained.noise, "pred_b": trained.pred,
              "pred_b_causal": trained.pred_causal}
    controller = InverseController.from_models(trained.model, gain=cc.gain, noise_mode=cc.noise_mode,
                                               trigger=cc.trigger, u_max=cc.u_max)
    if progress:
        progress(2, 4)
    t0, n = ph["control_start"], ph["control_steps"]
    x_des = rest[(t0 + np.arange(n + 1)) % L]
    dw = rngs[3].standard_normal((n, 1, 1)) * np.sqrt(dt)
    res = run_closed_loop(controller, system, data[t0 : t0 + 1, None], data[t0 - 1 : t0, None], x_des[:, None], dt, dw, bound=BOUND)
    unc = euler_maruyama(system, data[t0 : t0 + 1], dt, n, dw=dw, bound=BOUND)
    evaluation = control_metrics(res, unc, x_des, gain=cc.gain, trigger=cc.trigger, u_max=cc.u_max, bound=BOUND)
    metrics = asdict(evaluation.metrics)
    arrays.update(evaluation.series)
    if progress:
        progress(3, 4)
    clipped = clipped_fraction(system, arrays["train_x"], arrays["ctrl_x"], arrays["unc_x"])
    if cc.noise_mode == "oracle":
        warnings.append("Oracle mode: the controller was given the exact noise the plant was about to apply. This is an "
                        "idealization possible only in simulation; no device can run it. Use --noise-mode causal for "
                        "what a real controller could achieve.")
    if metrics["diverged"]:
        warnings.append(f"The controlled plant diverged at step {metrics['diverged_at']} of Phase C; metrics and plots "
                        "cover the steps before it.")
    if metrics["saturated"]:
        warnings.append(f"The control hit its bound |u| <= {cc.u_max:g} on {metrics['saturated']} of "
                        f"{metrics['n_steps']} steps; tracking is worse than the unbounded law would give.")
    if clipped > 0:
        warnings.append(f"The model's g^2(x) was negative at {100 * clipped:.1f} % of the simulated states and clipped to 0 there.")
    arrays.update({"data": data, "rest": rest, "window": x, "time": prep.times})
    result = {
        "schema_version": SCHEMA_VERSION, "kind": "control", "eegctl_version": __version__,
        "input": _input_block(info, sha), "config": config_to_dict(cfg),
        "provenance": provenance(command_line, {"seed": cfg.seed, "scheme": "identify diagnostics: channel_seed(seed, "
                                                "channel) as eegctl identify; SeedSequence(seed).spawn(4)[1:]: perturbation u, "
                                                "Phase A/B Wiener increments, Phase C Wiener increments"}),
        "channel": name, "noise_mode": cc.noise_mode,
        "model": {"source": source, "drift_coef": entry["drift"]["coef"], "diffusion_coef": entry["diffusion"]["coef"],
                  "basis": entry.get("basis"), "equations": entry.get("equations"), "estimator": entry.get("estimator"),
                  "verdict": entry.get("diagnostics", {}).get("verdict"),
                  "diagnostics_messages": entry.get("diagnostics", {}).get("messages", []), "clipped_fraction": clipped},
        "ngrc": ngrc, "control": metrics,
        "phases": {**ph, "dt": dt, "window_samples": int(x.size), "onset_index": onset, "seizure_stop_index": seizure_stop,
                   "data_offset": L, "window_start_s": prep.window.start_s, "window": prep.window.to_dict(),
                   "seizures": [s.to_dict() for s in prep.seizures]},
        "paper": PAPER_FIGURES, "warnings": warnings,
    }
    suffix = "" if cc.noise_mode == "causal" else f"-{cc.noise_mode}"
    folder = output_dir(out, Path(info.path).stem, f"control-{name}{suffix}")
    write_npz_atomic(folder / "arrays.npz", arrays)
    result_path = write_json_atomic(folder / "result.json", result)
    report_path = None
    if report:
        from eegctl.report.control import render_control

        report_path = render_control(folder, show_identifiers=show_identifiers)
    if progress:
        progress(4, 4)
    return RunOutput(result=result, result_path=result_path, report_path=report_path, out_dir=folder)
