"""Benchmark (issue 13, items 2 and 4): the cost of the coefficient intervals and of the
sampling checks on the bundled sample (23 channels, the paper's 1500-sample window at 16 Hz).

Times (median of REPEATS runs, same process):
  1. the identify stage as today: identify_many over all channels (intervals=0) -- the reference
  2. the same with --intervals 20 and 50 (block-bootstrap resamples, fitted in the same
     batched calls), as ratios to 1
  3. prepare_recording (load + sampling check + block average) and the sampling check alone
     (check_sampling on the native-rate window), and prepare_recording with --antialias

Run by hand: ``/work/venv/bin/python benchmarks/bench_intervals_sampling.py [--repeats N]``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

# run as a script: benchmarks/ is on sys.path
from bench_identify_recording import median_time

from eegctl.identify import identify_many
from eegctl.io import read_info, read_recording
from eegctl.preprocess import check_sampling, prepare_recording
from eegctl.seeds import channel_seed

SAMPLE = Path(__file__).resolve().parents[1] / "data" / "chb00_01.edf"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    r = ap.parse_args().repeats
    prep = prepare_recording(SAMPLE)
    series = {n: prep.data[:, i] for i, n in enumerate(prep.ch_names) if n != "T8-P8-1"}

    def ident(n):
        return lambda: identify_many(series, prep.dt, block_size=16, n_paths=20, intervals=n,
                                     random_state={k: channel_seed(0, k) for k in series})

    rows = []
    t0, _ = median_time(ident(0), r)
    rows.append(("identify stage, intervals off (reference)", t0, 1.0))
    for n in (20, 50):
        t, _ = median_time(ident(n), r)
        rows.append((f"identify stage, --intervals {n}", t, t / t0))
    tp, _ = median_time(lambda: prepare_recording(SAMPLE), r)
    info = read_info(SAMPLE)
    w = prep.window
    raw = read_recording(info, list(prep.ch_names), tmin=w.start_s, tmax=w.stop_s, units="V").data
    onset = int(round((w.onset_s - w.start_s) * info.sfreq))
    ts, _ = median_time(lambda: check_sampling(raw, info.sfreq, 16, prep.ch_names, onset=onset), r)
    ta, _ = median_time(lambda: prepare_recording(SAMPLE, antialias=True), r)
    rows += [("prepare_recording (with the sampling check)", tp, tp / t0),
             ("  of which check_sampling", ts, ts / t0),
             ("prepare_recording --antialias", ta, ta / t0)]
    print(f"{len(series)} channels x {prep.data.shape[0]} samples, median of {r} runs")
    print(f"{'stage':50s} {'seconds':>9s} {'/ reference':>12s}")
    for name, t, ratio in rows:
        print(f"{name:50s} {t:9.3f} {ratio:12.2f}")


if __name__ == "__main__":
    main()
