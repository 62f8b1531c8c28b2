"""Benchmark (issue 13 item 9): identify all 23 channels of the sample's 1500-sample window
with ``--model-class auto`` against today's ``1d`` identify stage, in the same run.

Times (median of ``--repeats`` runs, same process, interleaved): the identify stage
(:func:`eegctl.pipeline.identify.identify_recording`: load, preprocess, fits, diagnostics; no
report, nothing written) with ``identify.model_class`` = ``1d`` (the reference),
``oscillator`` and ``auto``; and the ratio to ``1d``. Target: auto <= 2x 1d. The model checks
of issue 13 item 1 are not part of this branch, so their cost is not included.

Run by hand: ``python benchmarks/bench_model_class.py [--repeats 3] [--recording data/chb00_01.edf]``.
"""

from __future__ import annotations

import argparse
import statistics
import time

from eegctl.pipeline.identify import identify_recording, load_eeg_config

CLASSES = ("1d", "oscillator", "auto")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--recording", default="data/chb00_01.edf")
    args = ap.parse_args()
    cfgs = {c: load_eeg_config(overrides=[f"identify.model_class={c}"]) for c in CLASSES}
    identify_recording(args.recording, config=cfgs["1d"])  # warm-up: imports, file cache
    times: dict[str, list[float]] = {c: [] for c in CLASSES}
    for _ in range(args.repeats):
        for c in CLASSES:
            t0 = time.perf_counter()
            result, _ = identify_recording(args.recording, config=cfgs[c])
            times[c].append(time.perf_counter() - t0)
    n = len(result.channels)
    ref = statistics.median(times["1d"])
    print("| model class | channels | median s | runs (s) | ratio to 1d |")
    print("|---|---|---|---|---|")
    for c in CLASSES:
        med = statistics.median(times[c])
        runs = ", ".join(f"{t:.2f}" for t in times[c])
        print(f"| {c} | {n} | {med:.2f} | {runs} | {med / ref:.2f} |")
    print(f"target: auto <= 2.0 x 1d -> {'met' if statistics.median(times['auto']) <= 2 * ref else 'NOT met'}")


if __name__ == "__main__":
    main()
