"""Van der Pol validation of S-NGRC control (METHOD.md section 5): one parameterized pipeline.

Every case (``low-noise``, ``ngrc-vs-sngrc``, ``robustness``, ``multiplicative``) is the same
:class:`VdPConfig` with different values, read from ``pipelines/<case>.toml`` (which extend
``pipelines/vdp.toml``); ``robustness`` is a sweep over ``sweep.sigma`` x ``sweep.eps``.

Per setting and seed (all seeds vectorized in one call):

1. Training: x0 ~ U(x0_low, x0_high); ``n_samples`` Euler-Maruyama steps driven by the
   perturbation u (law and amplitude from ``[perturbation]``); the first ``n_discard`` are
   dropped, then ``n_train`` samples train (a contiguous tail validates the ridge alpha) and
   ``n_test`` test the one-step prediction. The "original" trajectory is the same run with
   u = 0 (same Wiener increments).
2. Control: a fresh run from a new x0, uncontrolled up to ``control.start``, controlled up to
   ``control.end``. The desired trajectory is the noise-free limit cycle through the state at
   the control start, scaled by ``control.scales`` on the segments cut at ``control.switches``
   (the switch times are unknown to the controller). Both models and the modes in
   ``control.noise_modes`` run on the same Wiener increments (common random numbers).
3. Metrics: RMSE over X_{t0+1}..X_end, the causal floor (formula for additive noise, realized
   noise for multiplicative), divergences with their control step.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np

from eegctl.control import InverseController, run_closed_loop
from eegctl.evaluate import causal_floor, causal_floor_additive, rmse
from eegctl.model import NGRC
from eegctl.simulate import VanDerPol, euler_maruyama

from .validate_config import (
    CASES,
    PAPER,
    ExecutionConfig,
    PerturbationSection,
    SystemSection,
    VdPConfig,
    seed_sequences,
)

# the configuration classes live in eegctl.pipeline.validate_config
__all__ = ["run_setting", "load_case", "run_case", "run_validate", "run_pipeline", "pipelines_dir"]

log = logging.getLogger("eegctl")

def _perturbation(rng: np.random.Generator, cfg: PerturbationSection, n: int) -> np.ndarray:
    n_draw = -(-n // cfg.hold)
    if cfg.law == "uniform":
        v = rng.uniform(-cfg.amplitude, cfg.amplitude, (n_draw, 2))
    else:
        v = rng.normal(0.0, cfg.amplitude, (n_draw, 2))
    return np.repeat(v, cfg.hold, axis=0)[:n]


def _desired(system: VanDerPol, x_start: np.ndarray, cfg: VdPConfig) -> np.ndarray:
    """Scaled noise-free limit cycle through x_start: (n_ctrl + 1, n_paths, 2)."""
    c = cfg.control
    n_ctrl = c.end - c.start
    det = replace(system, s1=0.0, s2=0.0)
    n_paths = x_start.shape[0]
    cyc = euler_maruyama(det, x_start, cfg.dt, n_ctrl, dw=np.zeros((n_ctrl, n_paths, 2)), bound=1e12).x
    t = np.arange(c.start, c.end + 1)
    scale = np.asarray(c.scales)[np.searchsorted(np.asarray(c.switches), t, side="right")]
    return cyc * scale[:, None, None]


def _finite_mean(v) -> float | None:
    v = np.asarray(v, dtype=float)
    v = v[np.isfinite(v)]
    return float(np.mean(v)) if v.size else None


def _stats(
    res, t_rmse, one_step: np.ndarray, alphas: np.ndarray, floor_total, used: np.ndarray
) -> dict:
    """STATS over seeds (diverged seeds excluded from RMSE statistics and counted)."""
    ok = ~res.diverged
    tot = t_rmse["total"]
    per = t_rmse["per_component"]

    def ms(v):
        v = np.asarray(v, dtype=float)[ok]
        return {"mean": float(np.mean(v)) if v.size else None, "std": float(np.std(v)) if v.size else None}

    u_ok = res.u[:, ok] if ok.any() else np.zeros((0, 0, 2))
    out = {
        "rmse": {"total": ms(tot), "x": ms(per[:, 0]), "y": ms(per[:, 1])},
        "rmse_per_seed": [float(v) if o else None for v, o in zip(tot, ok, strict=True)],
        "diverged": int((~ok).sum()),
        "diverged_at": [int(s) for s in res.diverged_at if s >= 0],
        "diverged_seeds": [int(used[j]) for j in np.flatnonzero(~ok)],
        "max_abs_u": float(np.nanmax(np.abs(u_ok))) if u_ok.size else None,
        "n_updates": float(np.mean(res.n_updates[ok])) if ok.any() else None,
        "n_saturated": int(res.n_saturated[ok].sum()),
        "one_step_rmse": {"mean": float(np.mean(one_step)), "std": float(np.std(one_step))},
        "ridge_alpha": {"median": float(np.median(alphas)), "per_seed": [float(a) for a in alphas]},
        "noise_mode": res.noise_mode,
    }
    if floor_total is not None:
        out["causal_floor"] = float(np.mean(floor_total[ok])) if ok.any() else None
    return out


def run_setting(
    cfg: VdPConfig,
    system_cfg: SystemSection,
    *,
    gain: float | None = None,
    noise_modes: Sequence[str] | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> tuple[dict, dict]:
    """Train, test and control one system setting over all seeds.

    Returns
    -------
    entry : dict
        The result.json entry ``{params, causal_floor, paper, models, ...}`` (paper filled
        by the caller).
    arrays : dict of str -> ndarray
        Representative arrays (seed 0, plus the first NG-RC-diverged seed if any).
    """
    c, d, dt = cfg.control, cfg.data, cfg.dt
    k = c.gain if gain is None else float(gain)
    modes = tuple(c.noise_modes if noise_modes is None else noise_modes)
    system = VanDerPol(
        system_cfg.s1, system_cfg.s2, system_cfg.eps, system_cfg.noise == "multiplicative"
    )
    P = cfg.n_seeds
    rngs = [np.random.default_rng(s) for s in seed_sequences(cfg)]
    # all draws per seed from its own generator, in a fixed order
    x0 = np.stack([r.uniform(d.x0_low, d.x0_high, 2) for r in rngs])
    u_tr = np.stack([_perturbation(r, cfg.perturbation, d.n_samples) for r in rngs], axis=1)
    dw_tr = np.stack([r.standard_normal((d.n_samples, 2)) for r in rngs], axis=1) * np.sqrt(dt)
    x0c = np.stack([r.uniform(d.x0_low, d.x0_high, 2) for r in rngs])
    dw_c = np.stack([r.standard_normal((c.end, 2)) for r in rngs], axis=1) * np.sqrt(dt)

    pert = euler_maruyama(system, x0, dt, d.n_samples, u=u_tr, dw=dw_tr, bound=c.bound)
    orig = euler_maruyama(system, x0, dt, d.n_samples, dw=dw_tr, bound=c.bound)
    base = euler_maruyama(system, x0c, dt, c.end, dw=dw_c, bound=c.bound)
    # Seeds whose *uncontrolled* plant blows up (Euler-Maruyama instability of the stiff
    # plant, eps small, at this dt) before training ends or before the control start cannot
    # be used; they are excluded and listed, never silently redrawn.
    train_bad = pert.diverged
    pre_bad = base.diverged & (base.diverged_at <= c.start) & ~train_bad
    valid = ~(train_bad | pre_bad)
    if not valid.any():
        from eegctl.errors import ModelError

        raise ModelError(
            f"the uncontrolled plant diverged in every seed (s1={system_cfg.s1}, "
            f"s2={system_cfg.s2}, eps={system_cfg.eps}, dt={dt}); lower dt or "
            f"perturbation.amplitude ({cfg.perturbation.amplitude})."
        )
    used = np.flatnonzero(valid)
    if not valid.all():
        log.warning(
            "setting s1=%s s2=%s eps=%s: seeds %s excluded (uncontrolled plant diverged)",
            system_cfg.s1, system_cfg.s2, system_cfg.eps, np.flatnonzero(~valid).tolist(),
        )
    P = used.size
    a0, a1 = d.n_discard, d.n_discard + d.n_train
    alphas = np.logspace(np.log10(cfg.model.alpha_min), np.log10(cfg.model.alpha_max), cfg.model.n_alphas)
    models: dict[str, list[NGRC]] = {"sngrc": [], "ngrc": []}
    onestep_err: dict[str, list[np.ndarray]] = {"sngrc": [], "ngrc": []}
    for j in range(P):
        X, U, N = pert.x[:, used[j]], u_tr[:, used[j]], pert.noise[:, used[j]]
        for name, nf in (("sngrc", True), ("ngrc", False)):
            m = NGRC(noise_feature=nf, constant=cfg.model.constant, alphas=alphas,
                     val_fraction=cfg.model.val_fraction)
            m.fit(X[a0:a1], U[a0:a1], N[a0:a1])
            sl = slice(a1 - 2, a1 + d.n_test)
            onestep_err[name].append(m.one_step_errors(X[sl], U[sl], N[sl]))
            models[name].append(m)

    # control run: uncontrolled until start (same increments as the baseline)
    x_start, x_prev = base.x[c.start, used], base.x[c.start - 1, used]
    x_des = _desired(system, x_start, cfg)
    dw_ctrl = dw_c[c.start : c.end, used]
    runs = []
    for name in ("sngrc", "ngrc"):
        for mode in modes:
            if name == "ngrc" and mode == "oracle":
                continue
            runs.append((name, mode))
    results = {}
    for r, (name, mode) in enumerate(runs):
        ctrl = InverseController.from_models(
            models[name], gain=k, noise_mode=mode, trigger=c.trigger, u_max=c.u_max
        )
        results[(name, mode)] = run_closed_loop(
            ctrl, system, x_start, x_prev, x_des, dt, dw_ctrl, bound=c.bound
        )
        if progress is not None:
            progress(r + 1, len(runs))

    # causal floor of rmse.total
    if system.multiplicative:
        ref = results.get(("sngrc", "causal")) or next(iter(results.values()))
        fl = causal_floor(ref.noise, k)
        floor_total_seeds = fl["total"]
        floor = float(np.mean(floor_total_seeds))
        floor_comp = np.mean(fl["per_component"], axis=0)
    else:
        floor_comp = causal_floor_additive(system.noise_scale(), dt, k)
        floor = float(np.sqrt(np.mean(floor_comp**2)))
        floor_total_seeds = np.full(P, floor)
    # finite-window floor: the ideal causal controller (exact model) from the realized initial
    # error e0, E mean_j e_j^2 = mean_j [k^2j e0^2 + s^2 dt (1 - k^2j) / (1 - k^2)], j = 1..N
    n_ctrl = c.end - c.start
    k2j = float(k) ** (2 * np.arange(1, n_ctrl + 1))
    e0sq = (x_start - x_des[0]) ** 2  # (P, 2)
    fc2 = (floor_comp**2)[None, :] if not system.multiplicative else np.mean(
        causal_floor(ref.noise, k)["per_component"] ** 2, axis=0
    )[None, :]
    window_ms = np.mean(k2j) * e0sq + fc2 * np.mean(1.0 - k2j)
    floor_window = float(np.mean(np.sqrt(np.mean(window_ms, axis=1))))

    out_models: dict[str, dict] = {"sngrc": {}, "ngrc": {}}
    for (name, mode), res in results.items():
        one = np.array([np.sqrt(np.mean(e**2)) for e in onestep_err[name]])
        al = np.array([m.alpha_ for m in models[name]])
        if mode == "causal":
            fts = causal_floor(res.noise, k)["total"] if system.multiplicative else floor_total_seeds
        else:
            fts = None
        out_models[name][mode] = _stats(res, rmse(res.e), one, al, fts, used)
    u_base = base.x[c.start : c.end + 1, used] - x_des
    entry = {
        "params": {
            "s1": system_cfg.s1,
            "s2": system_cfg.s2,
            "eps": system_cfg.eps,
            "dt": dt,
            "noise": system_cfg.noise,
            "gain": k,
            "u_max": c.u_max if np.isfinite(c.u_max) else None,
            "trigger": c.trigger,
            "perturbation": {"law": cfg.perturbation.law, "amplitude": cfg.perturbation.amplitude,
                             "hold": cfg.perturbation.hold},
            "control_start": c.start,
            "switches": list(c.switches),
            "control_end": c.end,
            "n_seeds": P,
        },
        "causal_floor": floor,
        "causal_floor_per_component": {"x": float(floor_comp[0]), "y": float(floor_comp[1])},
        "causal_floor_window": floor_window,
        "seeds_used": [int(j) for j in used],
        "seeds_excluded": {
            "training_diverged": [int(j) for j in np.flatnonzero(train_bad)],
            "precontrol_diverged": [int(j) for j in np.flatnonzero(pre_bad)],
        },
        "uncontrolled_rmse": _finite_mean(rmse(u_base)["total"]),
        "uncontrolled_diverged": int(np.sum(~np.isfinite(rmse(u_base)["total"]))),
        "models": out_models,
    }

    # representative arrays: first used seed; divergence figure: first NG-RC diverged seed
    j, js = 0, int(used[0])
    arrays = {
        "seed": np.array(js),
        "original": orig.x[a0:, js],
        "perturbed": pert.x[a0:, js],
        "perturbation": u_tr[a0:, js],
        "onestep_err_sngrc": onestep_err["sngrc"][j],
        "onestep_err_ngrc": onestep_err["ngrc"][j],
        "baseline_x": base.x[c.start :, js],
        "x_des": x_des[:, j],
    }
    for (name, mode), res in results.items():
        for key in ("x", "u", "e"):
            arrays[f"ctrl_{name}_{mode}_{key}"] = getattr(res, key)[:, j]
    ng = results.get(("ngrc", "causal"))
    if ng is not None and ng.diverged.any():
        jd = int(np.argmax(ng.diverged))
        arrays["ngrc_div_seed"] = np.array(int(used[jd]))
        arrays["ngrc_div_step"] = np.array(int(ng.diverged_at[jd]))
        for key in ("x", "u", "e"):
            arrays[f"ngrc_div_{key}"] = getattr(ng, key)[:, jd]
        arrays["ngrc_div_x_des"] = ng.x_des[:, jd]
        sn = results.get(("sngrc", "causal"))
        if sn is not None:
            arrays["ngrc_div_sngrc_x"] = sn.x[:, jd]
    return entry, arrays


# ----------------------------------------------------------------------------- pipelines
def pipelines_dir() -> Path:
    """Folder holding the pipeline TOML files (see :func:`eegctl.pipeline.files.pipeline_dir`)."""
    from .files import pipeline_dir

    return pipeline_dir()


def _split_execution(data: dict) -> tuple[dict, dict]:
    data = dict(data)
    return data, dict(data.pop("execution", {}) or {})


def load_case(case: str, overrides: Sequence[str] = ()) -> VdPConfig:
    """Configuration of a named case: ``pipelines/<case>.toml`` plus ``overrides``."""
    from eegctl.errors import check_option

    from .config import apply_overrides, build, load_toml

    check_option("case", case, CASES)
    data, _ = _split_execution(load_toml(pipelines_dir() / f"{case}.toml"))
    return build(VdPConfig, apply_overrides(data, overrides))


def run_case(
    cfg: VdPConfig,
    *,
    progress: Callable[[int, int], None] | None = None,
    offset: int = 0,
    total: int | None = None,
) -> tuple[list[dict], dict[str, np.ndarray]]:
    """Run every setting of one case; returns (entries, arrays of the first setting)."""
    settings = cfg.settings()
    total = len(settings) if total is None else total
    entries, arrays = [], {}
    for s_i, sysc in enumerate(settings):
        entry, arr = run_setting(cfg, sysc)
        entry["paper"] = PAPER.get(cfg.name, {}).get("rmse") if not cfg.sweep.sigma else None
        entries.append(entry)
        if s_i == 0:
            arrays = arr
        log.info("%s setting %d/%d done", cfg.name, s_i + 1, len(settings))
        if progress is not None:
            progress(offset + s_i + 1, total)
    return entries, arrays


def _run_tasks(tasks, workers: int, progress) -> list:
    """Run the settings, in order (serially, or in ``workers`` processes: same results)."""
    total = len(tasks)
    if workers <= 1 or total <= 1:
        out = []
        for k, (name, _i, cfg, sysc) in enumerate(tasks):
            out.append(run_setting(cfg, sysc))
            log.info("%s setting %d/%d done", name, k + 1, total)
            if progress is not None:
                progress(k + 1, total)
        return out
    from concurrent.futures import ProcessPoolExecutor, as_completed

    with ProcessPoolExecutor(max_workers=workers) as pool:
        futs = {pool.submit(run_setting, cfg, sysc): k for k, (_n, _i, cfg, sysc) in enumerate(tasks)}
        out = [None] * total
        for done, fut in enumerate(as_completed(futs), start=1):
            out[futs[fut]] = fut.result()
            if progress is not None:
                progress(done, total)
    return out


def _write_result(
    out_dir: Path,
    configs: dict[str, VdPConfig],
    execution: ExecutionConfig,
    progress,
    command_line,
) -> Path:
    import eegctl
    from eegctl.io.atomic import write_json_atomic, write_npz_atomic
    from eegctl.io.paths import output_dir

    from .config import config_to_dict
    from .provenance import provenance

    tasks = [(name, i, cfg, sysc) for name, cfg in configs.items() for i, sysc in enumerate(cfg.settings())]
    outputs = _run_tasks(tasks, int(execution.workers), progress)
    cases, arrays = {name: [] for name in configs}, {}
    for (name, i, cfg, _), (entry, arr) in zip(tasks, outputs, strict=True):
        entry["paper"] = PAPER.get(cfg.name, {}).get("rmse") if not cfg.sweep.sigma else None
        cases[name].append(entry)
        if i == 0:
            arrays.update({f"{name}__{k}": v for k, v in arr.items()})
    seeds = {
        n: {
            "base_seed": c.seed,
            "n_seeds": c.n_seeds,
            "scheme": "numpy.random.SeedSequence(base_seed).spawn(n_seeds)[j]",
        }
        for n, c in configs.items()
    }
    result = {
        "schema_version": 1,
        "kind": "validate",
        "eegctl_version": eegctl.__version__,
        "config": {
            "cases": {n: config_to_dict(c) for n, c in configs.items()},
            "execution": config_to_dict(execution),
        },
        "cases": cases,
        "paper": {n: PAPER.get(n) for n in configs},
        "provenance": provenance(
            list(command_line) if isinstance(command_line, list | tuple) else command_line, seeds
        ),
    }
    vdir = output_dir(out_dir, "validate")
    write_npz_atomic(vdir / "arrays.npz", arrays)
    path = write_json_atomic(vdir / "result.json", result)
    try:
        from eegctl.report.validate import render_validate

        render_validate(vdir)
    except ImportError as exc:  # report framework not installed: keep the result
        log.warning("report not rendered: %s", exc)
    return path


def run_validate(
    cases: Sequence[str] | None = None,
    *,
    seeds: int = 5,
    noise_mode: str = "both",
    gain: float | None = None,
    dt: float | None = None,
    out_dir: str | Path = "reports",
    progress: Callable[[int, int], None] | None = None,
    command_line: Sequence[str] | str | None = None,
    overrides: Sequence[str] = (),
    workers: int = 1,
) -> Path:
    """Run the Van der Pol validation cases and write ``OUT/validate/result.json``.

    Parameters
    ----------
    cases : sequence of str, optional
        Subset of :data:`CASES` (default all four).
    seeds : int
        Seeds per setting (n_seeds).
    noise_mode : {"oracle", "causal", "both"}
        Noise-feature modes of the S-NGRC controller (NG-RC always runs causal).
    gain : float, optional
        k of K = k I (default from the pipeline files, 0.5).
    dt : float, optional
        Time step in seconds (default from the pipeline files, 0.02).
    out_dir : path
        Output folder; files go to ``out_dir/validate/``.
    progress : callable(done, total), optional
        Called after each system setting.
    command_line : optional
        Recorded in the provenance.
    overrides : sequence of str
        Extra ``KEY=VALUE`` overrides applied to every case.
    workers : int
        Processes running settings in parallel (execution setting; results are identical).

    Returns
    -------
    Path
        The written result.json (report.html and arrays.npz beside it).
    """
    from eegctl.errors import ConfigError, check_option

    check_option("noise_mode", noise_mode, ("oracle", "causal", "both"))
    if seeds < 1:
        raise ConfigError(f"--seeds must be >= 1, got {seeds!r}.")
    names = list(CASES if not cases else cases)
    for n in names:
        check_option("case", n, CASES)
    ov = [f"n_seeds={int(seeds)}"]
    if noise_mode != "both":
        ov.append(f'control.noise_modes=["{noise_mode}"]')
    if gain is not None:
        ov.append(f"control.gain={float(gain)!r}")
    if dt is not None:
        ov.append(f"dt={float(dt)!r}")
    ov.extend(overrides)
    configs = {n: load_case(n, ov) for n in dict.fromkeys(names)}
    return _write_result(Path(out_dir), configs, ExecutionConfig(out_dir=str(out_dir), workers=int(workers)), progress,
                         command_line)


def run_pipeline(
    path: str | Path,
    overrides: Sequence[str] = (),
    *,
    out_dir: str | Path | None = None,
    progress: Callable[[int, int], None] | None = None,
    command_line: Sequence[str] | str | None = None,
) -> Path:
    """Run one pipeline TOML file (``eegctl run``): defaults < file < ``overrides``.

    ``[execution]`` keys (``out_dir``, ``workers``) are execution settings; ``out_dir`` given
    here wins over the file. Returns the written result.json.
    """
    from .config import apply_overrides, build, load_toml

    data = apply_overrides(load_toml(path), overrides)
    science, execution = _split_execution(data)
    cfg = build(VdPConfig, science)
    exe = build(ExecutionConfig, execution, where="execution")
    if out_dir is not None:
        exe = replace(exe, out_dir=str(out_dir))
    return _write_result(Path(exe.out_dir), {cfg.name: cfg}, exe, progress, command_line)
