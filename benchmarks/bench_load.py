"""Benchmark (issue 2 item 12): load + preprocess all 23 channels of a generated 1-hour,
256 Hz recording, next to ``mne.io.read_raw_edf(preload=True)`` alone on the same file.

Targets: at most 1.3x MNE's read time; peak memory at most 2x the float64 size of the data.
Wall times are medians of REPEATS runs in this process; peak memory is the peak resident set
(/proc VmHWM) of a fresh subprocess above its baseline after imports.

Run by hand: ``python benchmarks/bench_load.py [--repeats 5] [--edf FILE]``.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

CHANNELS = ("FP1-F7 F7-T7 T7-P7 P7-O1 FP1-F3 F3-C3 C3-P3 P3-O1 FP2-F4 F4-C4 C4-P4 P4-O2 FP2-F8 "
            "F8-T8 T8-P8 P8-O2 FZ-CZ CZ-PZ P7-T7 T7-FT9 FT9-FT10 FT10-T8 T8-P8").split()

PEAK = r"""
import sys
def hwm():
    return int(next(l for l in open('/proc/self/status') if l.startswith('VmHWM')).split()[1])
import mne, numpy
import eegctl.preprocess
base = hwm()
if sys.argv[2] == "mne":
    mne.io.read_raw_edf(sys.argv[1], preload=True, verbose="error")
else:
    eegctl.preprocess.prepare_recording(sys.argv[1], start=0, duration=3600)
print(base, hwm())
"""


def make_recording(path: Path, seed: int = 0) -> Path:
    from eegctl.io.edf_write import write_edf

    rng = np.random.default_rng(seed)
    n = 3600 * 256
    data = np.cumsum(rng.normal(size=(n, 23)), axis=0)
    data -= np.linspace(data[0], data[-1], n)  # no drift to the range limits
    data *= 60 / data.std(axis=0)
    return write_edf(path, np.clip(data, -790, 790), 256.0, CHANNELS)


def timed(fn, repeats: int) -> float:
    ts = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts)


def peak_mb(edf: Path, which: str) -> float:
    out = subprocess.run([sys.executable, "-c", PEAK, str(edf), which], capture_output=True, text=True, check=True)
    base, peak = map(int, out.stdout.split())
    return (peak - base) / 1024


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--edf", type=Path)
    args = ap.parse_args()
    import mne

    from eegctl.preprocess import prepare_recording

    with tempfile.TemporaryDirectory() as tmp:
        edf = args.edf or make_recording(Path(tmp) / "hour.edf")
        mne_s = timed(lambda: mne.io.read_raw_edf(edf, preload=True, verbose="error"), args.repeats)
        ours_s = timed(lambda: prepare_recording(edf, start=0, duration=3600), args.repeats)
        data_mb = 3600 * 256 * 23 * 8 / 2**20
        mne_mb, ours_mb = peak_mb(edf, "mne"), peak_mb(edf, "eegctl")
    print(f"1-hour recording, 23 channels x 921,600 samples (float64 size {data_mb:.0f} MB), median of {args.repeats}")
    print(f"{'step':44s} {'time (s)':>9s} {'x MNE':>7s} {'peak MB':>8s} {'x data':>7s}")
    print(f"{'mne.io.read_raw_edf(preload=True)':44s} {mne_s:9.3f} {1:7.2f} {mne_mb:8.0f} {mne_mb / data_mb:7.2f}")
    print(f"{'eegctl load + preprocess (23 ch, 1 h)':44s} {ours_s:9.3f} {ours_s / mne_s:7.2f} {ours_mb:8.0f} {ours_mb / data_mb:7.2f}")


if __name__ == "__main__":
    main()
