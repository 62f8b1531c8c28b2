"""Benchmark of ``eegctl batch``: throughput with 1 vs 2 workers, peak memory per worker (run by hand).

    /work/venv/bin/python benchmarks/bench_batch.py [--recordings 20] [--minutes 10] [--repeats 1]

Generates (once, cached in --data) N synthetic CHB-MIT-like recordings (23 channels, 256 Hz),
runs the identify stage over all of them on an embedded LocalCluster of 1 and then 2 workers
(``--force`` each time, fresh output folders), and prints a table: wall time, throughput
(recordings / min) with and without the cluster start-up, the ratio 2 vs 1 workers, and the peak
resident memory of each worker process (``getrusage`` max RSS reported by each task). Then it
extrapolates a full CHB-MIT run from the measured per-recording cost.
"""

from __future__ import annotations

import argparse
import datetime as dt
import os
import statistics
import tempfile
import time
from pathlib import Path

from eegctl.io.edf_write import SummaryEntry, write_chbmit_summary, write_edf
from eegctl.pipeline.batch import run_batch
from eegctl.pipeline.identify import load_eeg_config
from eegctl.simulate.eeg_model import generate_sample

CHBMIT_RECORDINGS = 686
CHBMIT_GB = 42.0


def make_data(folder: Path, n: int, minutes: float) -> list[Path]:
    folder.mkdir(parents=True, exist_ok=True)
    entries, paths = [], []
    for i in range(n):
        name = f"chb97_{i + 1:02d}.edf"
        path = folder / name
        duration = 60.0 * minutes
        onset, offset = round(0.4 * duration), round(0.5 * duration)
        if not path.exists():
            data, names, meta = generate_sample(seed=1000 + i, duration_s=duration, onset_s=onset, offset_s=offset)
            write_edf(path, data, meta["sfreq"], names)
        entries.append(SummaryEntry(name, dt.time(8, 0, 0), duration, ((onset, offset),)))
        paths.append(path)
    if not (folder / "chb97-summary.txt").exists():
        from eegctl.simulate.eeg_model import CHBMIT_CHANNELS

        write_chbmit_summary(folder / "chb97-summary.txt", entries, sfreq=256.0, ch_names=list(CHBMIT_CHANNELS))
    return paths


def one_run(folder: Path, workers: int, cfg) -> dict:
    times: list[float] = []
    with tempfile.TemporaryDirectory(prefix="eegctl-bench-") as out:
        t0 = time.perf_counter()
        res = run_batch([folder], config=cfg, out=out, n_workers=workers, force=True, report=False,
                        on_outcome=lambda o: times.append(time.perf_counter()))
        wall = time.perf_counter() - t0
    assert res.counts.failed == 0, [o.error for o in res.outcomes if o.error]
    n = res.counts.total
    peaks: dict[str, float] = {}
    for o in res.outcomes:
        peaks[o.worker] = max(peaks.get(o.worker, 0.0), o.peak_rss_mb or 0.0)
    # steady state: from the first finished recording to the last (excludes cluster start and worker imports)
    steady = (n - 1) / (times[-1] - times[0]) * 60 if n > 1 and times[-1] > times[0] else float("nan")
    return {"wall_s": wall, "per_min": n / wall * 60, "steady_per_min": steady,
            "task_s": statistics.median(o.seconds for o in res.outcomes),
            "cpu_s": statistics.median(o.cpu_seconds for o in res.outcomes), "load": os.getloadavg()[0], "peak_rss_mb": peaks, "n": n,
            "rows": sum(o.n_rows for o in res.outcomes)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--recordings", type=int, default=20)
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--data", type=Path, default=Path(tempfile.gettempdir()) / "eegctl-bench-batch")
    args = ap.parse_args()
    t = time.perf_counter()
    paths = make_data(args.data, args.recordings, args.minutes)
    size_gb = sum(p.stat().st_size for p in paths) / 1e9
    print(f"{len(paths)} recordings of {args.minutes:g} min x 23 channels ({size_gb:.2f} GB) ready in {time.perf_counter() - t:.0f} s")
    cfg = load_eeg_config()
    runs: dict[int, list[dict]] = {1: [], 2: []}
    for _ in range(args.repeats):
        for w in (1, 2):
            r = one_run(args.data, w, cfg)
            runs[w].append(r)
            print(f"  {w} worker(s): {r['wall_s']:.1f} s, {r['per_min']:.2f} rec/min, steady {r['steady_per_min']:.2f} rec/min, "
                  f"median task {r['task_s']:.2f} s wall / {r['cpu_s']:.2f} s CPU, 1-min load average after: {r['load']:.1f}")
    keys = ("wall_s", "per_min", "steady_per_min", "task_s", "cpu_s")
    med = {w: {k: statistics.median(r[k] for r in rs) for k in keys} for w, rs in runs.items()}
    print()
    print(f"machine: {os.cpu_count()} cores, shared with other jobs (1-min load average at the end {os.getloadavg()[0]:.1f})")
    print("| workers | wall (s) | rec/min (incl. start-up) | rec/min (steady) | median task wall (s) | median task CPU (s) | peak RSS per worker (MiB) |")
    print("|---|---|---|---|---|---|---|")
    for w in (1, 2):
        peaks = [max(r["peak_rss_mb"].get(k, 0) for r in runs[w]) for k in sorted(runs[w][0]["peak_rss_mb"])]
        print(f"| {w} | {med[w]['wall_s']:.1f} | {med[w]['per_min']:.2f} | {med[w]['steady_per_min']:.2f} | "
              f"{med[w]['task_s']:.2f} | {med[w]['cpu_s']:.2f} | {', '.join(f'{p:.0f}' for p in peaks)} |")
    ratio = med[2]["per_min"] / med[1]["per_min"]
    ratio_steady = med[2]["steady_per_min"] / med[1]["steady_per_min"]
    print(f"\nthroughput ratio 2 vs 1 workers: {ratio:.2f} (incl. start-up), {ratio_steady:.2f} (steady); target >= 1.7")
    print("CPU-bound capacity (if the cores were not shared): 2 workers = 2 x 60 / median task CPU time = "
          f"{2 * 60 / med[2]['cpu_s']:.1f} rec/min vs 1 worker {60 / med[1]['cpu_s']:.1f} rec/min")
    per_rec = med[1]["cpu_s"]  # CPU s of one worker per recording (identify, all channels)
    print(f"\nExtrapolation to CHB-MIT ({CHBMIT_RECORDINGS} recordings, ~1 h each, {CHBMIT_GB:g} GB), from {per_rec:.1f} CPU s of one "
          "worker per recording here. Assumes: the identify cost does not grow with the file length (only the "
          "93.75 s window is read and fitted; hashing grows: ~1 h file = 6x the bytes of these 10 min files), "
          "linear scaling in workers (measured ratio above) and inputs on storage that keeps up.")
    hash_s = 6 * size_gb / len(paths) / 0.5  # 0.5 GB/s sequential read assumed for sha256 + I/O
    for n in (1, 2, 8, 32, 64):
        total = CHBMIT_RECORDINGS * (per_rec + hash_s) / n
        print(f"  {n:3d} workers: ~{total / 60:.0f} min")


if __name__ == "__main__":
    main()
