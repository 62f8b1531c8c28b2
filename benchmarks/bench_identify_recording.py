"""Benchmark (issue 3 item 10): a generated 1-hour, 23-channel, 256 Hz EDF.

Times (median of REPEATS runs, same process, same file):
  1. mne.io.read_raw_edf(preload=True)                     -- the reference
  2. eegctl load + preprocess of all 23 channels (prepare_recording, start=0, duration=3600)
  3. eegctl identification of all channels on the prepared data: identify_series one channel
     at a time, and identify_many (batched Lasso and diagnostics; what the pipeline calls)
  4. eegctl.pipeline.identify.run_identify(report=False) end to end (load, fits, diagnostics,
     result.json and arrays.npz)
and the peak RSS of load+preprocess (a fresh subprocess, /proc VmHWM) against the
float64 size of the data.

Run by hand: ``/work/venv/bin/python benchmarks/bench_identify_recording.py [--repeats N]``.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

# VmHWM (peak resident set of this process, reset at exec), in kB; ru_maxrss of a forked
# child can report the parent's size.
_HWM = "def hwm():\n    return int(next(l for l in open('/proc/self/status') if l.startswith('VmHWM')).split()[1])\n"
PEAK = _HWM + r"""
import sys, mne
from eegctl.preprocess import prepare_recording
base = hwm()
p = prepare_recording(sys.argv[1], start=0, duration=3600)
print(base, hwm())
"""
PEAK_MNE = _HWM + r"""
import sys, mne
import eegctl.preprocess
base = hwm()
mne.io.read_raw_edf(sys.argv[1], preload=True, verbose="error")
print(base, hwm())
"""


def median_time(fn, repeats):
    ts, out = [], None
    for _ in range(repeats):
        t = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t)
    return float(np.median(ts)), out


def peak_mb(script, path):
    out = subprocess.run([sys.executable, "-c", script, str(path)], capture_output=True, text=True, check=True)
    base, peak = (int(v) for v in out.stdout.split()[-2:])
    return base / 1024, peak / 1024  # kB -> MB


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--edf", help="reuse an existing 1-hour EDF instead of generating one")
    args = ap.parse_args()
    import mne

    from eegctl.identify import identify_many, identify_series
    from eegctl.pipeline.identify import load_eeg_config, run_identify
    from eegctl.preprocess import prepare_recording

    tmp = Path(tempfile.mkdtemp(prefix="bench_identify_"))
    if args.edf:
        path = Path(args.edf)
    else:
        from eegctl.io.edf_write import write_edf
        from eegctl.simulate.eeg_model import generate_sample

        t = time.perf_counter()
        data, names, _ = generate_sample(duration_s=3600)
        path = write_edf(tmp / "hour.edf", data, 256.0, names)
        print(f"generated {path} in {time.perf_counter() - t:.1f} s")
    r = args.repeats
    cfg = load_eeg_config(data={"preprocess": {"start": 0, "duration": 3600}})
    ic = cfg.identify

    t_mne, raw = median_time(lambda: mne.io.read_raw_edf(path, preload=True, verbose="error"), r)
    n_float = raw.get_data().nbytes / 2**20
    t_prep, prep = median_time(lambda: prepare_recording(path, start=0, duration=3600), r)
    dt, block = prep.dt, prep.downsample
    kw = dict(
        estimator=ic.estimator, degree=ic.degree, block_size=block, threshold=ic.threshold,
        n_alphas=ic.n_alphas, cv=ic.cv, test_size=ic.test_size, n_paths=ic.diagnostic_paths,
    )
    series = {n: prep.data[:, i] for i, n in enumerate(prep.ch_names)}
    seeds = np.random.SeedSequence(cfg.seed).spawn(len(series))

    def per_channel():
        out = {}
        for (n, x), s in zip(series.items(), seeds, strict=True):
            try:
                out[n] = identify_series(x, dt, random_state=np.random.default_rng(s), **kw)
            except Exception as exc:  # noqa: BLE001 - benchmark: count failures
                out[n] = exc
        return out

    def batched():
        rngs = {n: np.random.default_rng(s) for n, s in zip(series, seeds, strict=True)}
        return identify_many(series, dt, random_state=rngs, **kw)

    t_ser, res1 = median_time(per_channel, r)
    t_many, res2 = median_time(batched, r)
    same = all(
        (isinstance(res1[n], Exception) and isinstance(res2[n], Exception))
        or res1[n].to_dict() == res2[n].to_dict()
        for n in series
    )
    t_run, _ = median_time(lambda: run_identify(path, config=cfg, report=False, out=tmp / "out"), r)
    base, peak = peak_mb(PEAK, path)
    mbase, mpeak = peak_mb(PEAK_MNE, path)

    n_ok = sum(not isinstance(v, Exception) for v in res2.values())
    print(f"\n1-hour recording: {len(series)} channels, {prep.data.shape[0]} samples/channel "
          f"after downsampling by {block} (dt = {dt} s); {n_ok} identified; median of {r} runs")
    print(f"{'step':62s} {'s':>8s} {'x MNE read':>11s}")
    rows = [
        ("mne.io.read_raw_edf(preload=True)", t_mne),
        ("eegctl load + preprocess (prepare_recording, 23 ch, 3600 s)", t_prep),
        ("eegctl identify, identify_series one channel at a time", t_ser),
        ("eegctl identify, identify_many (what the pipeline calls)", t_many),
        ("run_identify end to end, report=False (incl. load, npz, json)", t_run),
    ]
    for name, t in rows:
        print(f"{name:62s} {t:8.3f} {t / t_mne:11.2f}")
    print(f"identify_many == identify_series per channel: {same}")
    print(f"\npeak RSS (fresh process): load+preprocess {peak - base:.0f} MB above the "
          f"{base:.0f} MB interpreter baseline; MNE read {mpeak - mbase:.0f} MB above {mbase:.0f} MB; "
          f"float64 size of the data {n_float:.0f} MB -> eegctl ratio {(peak - base) / n_float:.2f}")


if __name__ == "__main__":
    main()
