"""Benchmark: ``eegctl control`` on the bundled sample (data/chb00_01.edf, FP1-F7).

Times (median of REPEATS runs, in-process after a warm-up, imports excluded):

- pipeline: read + preprocess + identify + Phases A-C + result.json/arrays.npz, report excluded
  (target <= 2 s on 2 cores), in causal and oracle mode;
- its parts: identification alone (``run_identify`` of the channel, report excluded), the
  reference measured in the same run, so control's own share is the difference;
- report: ``render_result`` of the saved result (load it, then ``render_control``; target <= 5 s).

Run by hand: ``/work/venv/bin/python benchmarks/bench_control.py``.
"""

import os
import tempfile
import time
from pathlib import Path

import numpy as np

from eegctl.pipeline.control import run_control
from eegctl.pipeline.identify import load_eeg_config, run_identify
from eegctl.report.render import render_result

ROOT = Path(__file__).resolve().parents[1]
SAMPLE, CH, REPEATS = ROOT / "data" / "chb00_01.edf", "FP1-F7", 5
TARGETS = {"pipeline (causal)": 2.0, "pipeline (oracle)": 2.0, "report": 5.0}


def median_time(fn) -> float:
    fn()  # warm-up (lazy imports, caches)
    ts = []
    for _ in range(REPEATS):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return float(np.median(ts))


def main() -> None:
    out = Path(tempfile.mkdtemp(prefix="bench-control-"))
    causal, oracle = load_eeg_config(), load_eeg_config(data={"control": {"noise_mode": "oracle"}})
    rows = {
        "identify only (reference)": median_time(lambda: run_identify(SAMPLE, channels=[CH], out=out, report=False)),
        "pipeline (causal)": median_time(lambda: run_control(SAMPLE, CH, config=causal, out=out, report=False)),
        "pipeline (oracle)": median_time(lambda: run_control(SAMPLE, CH, config=oracle, out=out, report=False)),
    }
    folder = run_control(SAMPLE, CH, config=causal, out=out, report=False).out_dir
    rows["report"] = median_time(lambda: render_result(folder))
    ref = rows["identify only (reference)"]
    print(f"eegctl control benchmark: {SAMPLE.name} {CH}, median of {REPEATS} runs, {os.cpu_count()} CPUs, "
          f"load average {os.getloadavg()[0]:.2f}")
    print(f"{'stage':<28}{'median (s)':>12}{'target (s)':>12}{'x identify':>12}  status")
    for name, t in rows.items():
        target = TARGETS.get(name)
        status = "" if target is None else ("ok" if t <= target else "OVER")
        print(f"{name:<28}{t:>12.3f}{(f'{target:.1f}' if target else '-'):>12}{t / ref:>12.2f}  {status}")


if __name__ == "__main__":
    main()
