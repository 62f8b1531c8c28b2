"""Benchmark (issue 13 item 9): identify all channels of the sample's 1500-sample window with
``--model-class auto`` against the ``1d`` identify stage, in the same run.

Times (median of ``--repeats`` runs, same process, interleaved; wall time and the process's CPU
time, which the other jobs of a shared machine disturb much less): the identify stage
(:func:`eegctl.pipeline.identify.identify_recording`: load, preprocess, fits, diagnostics and
the model checks of issue 13 item 1 of every fitted class; no report, nothing written) with
``identify.model_class`` = ``1d`` (the reference), ``oscillator`` and ``auto``; and the ratio
to ``1d``. Target: auto <= 2x 1d. The opt-in coefficient intervals (``--intervals N``, issue
13 item 2) are timed apart: ``1d`` and ``auto`` again with ``identify.intervals = N``
(``--intervals 0`` skips them), and their cost is the difference to the same class without.

Per-stage breakdown: in ``--repeats`` more runs per class (after the timed ones, so that the
timers' overhead is not in the table above), the CPU time spent in each stage, exclusive of the
stages nested in it (:data:`STAGES`; "other" is the rest of the run: result assembly,
diagnostics' bookkeeping), median over ``--repeats`` runs.

Run by hand: ``python benchmarks/bench_model_class.py [--repeats 3] [--intervals 20]
[--recording data/chb00_01.edf]``.
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import importlib
import statistics
import time
from collections.abc import Callable, Iterator

from eegctl.pipeline.identify import identify_recording, load_eeg_config

CLASSES = ("1d", "oscillator", "auto")

STAGES: tuple[tuple[str, str, str], ...] = (
    # (label, module, attribute: "function" or "Class.method"); a stage is timed wherever it
    # is looked up from that module
    ("load + preprocess", "eegctl.pipeline.identify", "prepare_recording"),
    ("1d fits + diagnostics", "eegctl.pipeline.identify", "identify_many"),
    ("osc: term selection", "eegctl.identify.oscillator", "select_terms"),
    ("osc: indirect inference (II)", "eegctl.identify.oscillator", "_iterate"),
    ("osc: fit set-up and finish", "eegctl.pipeline.identify_classes", "fit_oscillators"),
    ("held-out: 1d refits on halves", "eegctl.identify.model_select", "_fit_1d"),
    ("held-out: osc predictors", "eegctl.identify.model_select", "one_step_gaussians"),
    ("held-out: scoring", "eegctl.pipeline.identify_classes", "heldout_scores"),
    ("checks: osc predictors", "eegctl.identify.oscillator_model", "OscillatorCheckable.with_paths"),
    ("checks: 1d paths", "eegctl.evaluate.model_checks", "OneDModel.simulate_many"),
    ("checks: osc paths", "eegctl.identify.oscillator_model", "OscillatorCheckable.simulate_many"),
    ("checks: statistics", "eegctl.pipeline.identify_classes", "run_checks_pairs"),
)


class StageTimer:
    """Exclusive CPU time per stage (``time.process_time``): a stage's time excludes the stages
    called inside it."""

    def __init__(self) -> None:
        self.total: dict[str, float] = {}
        self._stack: list[list[float]] = []  # per open stage: [start, time of nested stages]

    def wrap(self, label: str, fn: Callable) -> Callable:
        @functools.wraps(fn)
        def timed(*args, **kwargs):
            self._stack.append([time.process_time(), 0.0])
            try:
                return fn(*args, **kwargs)
            finally:
                t0, nested = self._stack.pop()
                spent = time.process_time() - t0
                self.total[label] = self.total.get(label, 0.0) + spent - nested
                if self._stack:
                    self._stack[-1][1] += spent
        return timed


@contextlib.contextmanager
def stage_timers(timer: StageTimer) -> Iterator[None]:
    """Install the wrappers of :data:`STAGES` (missing attributes are skipped), then restore."""
    saved = []
    for label, mod, attr in STAGES:
        owner = importlib.import_module(mod)
        *path, name = attr.split(".")
        for part in path:
            owner = getattr(owner, part, None)
        raw = owner.__dict__.get(name) if owner is not None else None
        if raw is None:
            continue
        fn = raw.__func__ if isinstance(raw, staticmethod) else raw
        new = timer.wrap(label, fn)
        setattr(owner, name, staticmethod(new) if isinstance(raw, staticmethod) else new)
        saved.append((owner, name, raw))
    try:
        yield
    finally:
        for owner, name, raw in reversed(saved):
            setattr(owner, name, raw)


def breakdown(recording: str, cfg, repeats: int) -> tuple[dict[str, float], float]:
    """Median exclusive CPU time per stage over ``repeats`` runs, and the median run's."""
    per: dict[str, list[float]] = {label: [] for label, _, _ in STAGES}
    per["other"] = []
    runs = []
    for _ in range(repeats):
        timer = StageTimer()
        with stage_timers(timer):
            t0 = time.process_time()
            identify_recording(recording, config=cfg)
            wall = time.process_time() - t0
        runs.append(wall)
        for label in per:
            if label != "other":
                per[label].append(timer.total.get(label, 0.0))
        per["other"].append(wall - sum(timer.total.values()))
    return {k: statistics.median(v) for k, v in per.items()}, statistics.median(runs)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--intervals", type=int, default=20)
    ap.add_argument("--recording", default="data/chb00_01.edf")
    ap.add_argument("--no-breakdown", action="store_true", help="skip the per-stage runs")
    args = ap.parse_args()
    runs = {c: [f"identify.model_class={c}"] for c in CLASSES}
    if args.intervals:
        for c in ("1d", "auto"):
            runs[f"{c} + intervals {args.intervals}"] = [f"identify.model_class={c}",
                                                        f"identify.intervals={args.intervals}"]
    cfgs = {k: load_eeg_config(overrides=o) for k, o in runs.items()}
    t0 = time.perf_counter()
    for c in CLASSES:  # warm-up: imports, file cache (and any just-in-time compilation)
        identify_recording(args.recording, config=cfgs[c])
    print(f"warm-up (one run of each class, first calls included): {time.perf_counter() - t0:.2f} s")
    times: dict[str, list[float]] = {k: [] for k in runs}
    cpu: dict[str, list[float]] = {k: [] for k in runs}
    for _ in range(args.repeats):
        for k in runs:
            t0, c0 = time.perf_counter(), time.process_time()
            result, _ = identify_recording(args.recording, config=cfgs[k])
            times[k].append(time.perf_counter() - t0)
            cpu[k].append(time.process_time() - c0)
    n = len(result.channels)
    med = {k: statistics.median(v) for k, v in times.items()}
    mcpu = {k: statistics.median(v) for k, v in cpu.items()}
    ref, cref = med["1d"], mcpu["1d"]
    print("| run | channels | wall s (median) | wall runs (s) | ratio to 1d | CPU s (median) | ratio to 1d |")
    print("|---|---|---|---|---|---|---|")
    for k in runs:
        print(f"| {k} | {n} | {med[k]:.2f} | {', '.join(f'{t:.2f}' for t in times[k])} | {med[k] / ref:.2f} "
              f"| {mcpu[k]:.2f} | {mcpu[k] / cref:.2f} |")
    for what, m, r in (("wall", med, ref), ("CPU", mcpu, cref)):
        print(f"{what}: auto / 1d = {m['auto'] / r:.2f}; target: auto <= 2.0 x 1d -> "
              f"{'met' if m['auto'] <= 2 * r else 'NOT met'}")
    if args.intervals:
        for c in ("1d", "auto"):
            extra, cextra = (m[f"{c} + intervals {args.intervals}"] - m[c] for m in (med, mcpu))
            print(f"cost of --intervals {args.intervals} on {c}: {extra:+.2f} s wall ({extra / ref:+.2f} x 1d), "
                  f"{cextra:+.2f} s CPU ({cextra / cref:+.2f} x 1d)")
    if args.no_breakdown:
        return
    stages = {c: breakdown(args.recording, cfgs[c], args.repeats) for c in CLASSES}
    print("\nper stage (exclusive CPU s, median of runs with timers):")
    print("| stage | " + " | ".join(CLASSES) + " |")
    print("|---|" + "---|" * len(CLASSES))
    for label in [s[0] for s in STAGES] + ["other"]:
        print(f"| {label} | " + " | ".join(f"{stages[c][0][label]:.3f}" for c in CLASSES) + " |")
    print("| total (timed runs) | " + " | ".join(f"{stages[c][1]:.3f}" for c in CLASSES) + " |")


if __name__ == "__main__":
    main()
