"""Benchmark (issue 18): rendering the identify report, today's renderer against the reference.

Identifies three recordings once (``eegctl identify --no-report``, the science is not timed):
  - the shared 64-channel EEGMMIDB S001R03 (``../shared/data/eegmmidb/S001R03.edf``),
  - the bundled 22-channel sample (``data/chb00_01.edf``, every EEG channel),
  - a 2-channel run of the sample (FP1-F7 and P8-O2),
then renders each result's report (``eegctl.report.render.render_result``, what ``eegctl
report`` calls) REPEATS times in a fresh process per renderer, with the reference renderer
(commit 69400d6, extracted with ``git archive`` into a temporary folder and put first on
PYTHONPATH) and this worktree's renderer, in the same run. Prints, per recording, the median
render time of each, their ratio, and the size of the written HTML.

Run by hand: ``/work/venv/bin/python benchmarks/bench_report.py [--repeats N] [--ref COMMIT]``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
S001 = ROOT.parent / "shared" / "data" / "eegmmidb" / "S001R03.edf"
SAMPLE = ROOT / "data" / "chb00_01.edf"

TIMER = r"""
import json, os, sys, time
import eegctl
from eegctl.report.render import render_result
result, out, repeats = sys.argv[1], sys.argv[2], int(sys.argv[3])
times = []
for _ in range(repeats):
    t = time.perf_counter()
    render_result(result, out)
    times.append(time.perf_counter() - t)
print(json.dumps({"times": times, "size": os.path.getsize(out), "package": eegctl.__file__}))
"""


def identify(edf: Path, out: Path, channels: list[str], pythonpath: Path = ROOT) -> Path:
    """Run ``eegctl identify --no-report`` with the package under ``pythonpath`` and return the
    result.json it wrote (each renderer renders the result of its own eegctl: the reference
    cannot read fields added since, such as the model checks)."""
    cmd = [sys.executable, "-m", "eegctl.cli.main", "identify", str(edf), "--no-report", "--out", str(out)]
    for ch in channels:
        cmd += ["--channel", ch]
    out.mkdir(parents=True, exist_ok=True)
    subprocess.run(cmd, check=True, capture_output=True, cwd=out,
                   env={**os.environ, "MPLBACKEND": "Agg", "PYTHONPATH": str(pythonpath)})
    (found,) = out.rglob("result.json")
    return found


def extract(commit: str, dest: Path) -> Path:
    """The ``eegctl`` package of ``commit`` extracted into ``dest`` (its PYTHONPATH entry)."""
    dest.mkdir(parents=True, exist_ok=True)
    archive = dest / "ref.tar"
    subprocess.run(["git", "-C", str(ROOT), "archive", "--format=tar", "-o", str(archive), commit, "eegctl", "pipelines"],
                   check=True)
    with tarfile.open(archive) as tar:
        tar.extractall(dest, filter="data")
    return dest


def render_times(pythonpath: Path, result: Path, out: Path, repeats: int) -> dict:
    env = {**os.environ, "MPLBACKEND": "Agg", "PYTHONPATH": str(pythonpath)}
    # run from the output folder: the current directory comes first on sys.path, before PYTHONPATH
    done = subprocess.run([sys.executable, "-c", TIMER, str(result), str(out), str(repeats)],
                          check=True, capture_output=True, text=True, env=env, cwd=out.parent)
    return json.loads(done.stdout.splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--ref", default="69400d6", help="commit of the reference renderer")
    args = ap.parse_args()
    if not S001.exists():
        sys.exit(f"{S001} is missing: the 64-channel case needs the shared recordings.")
    tmp = Path(tempfile.mkdtemp(prefix="bench_report_"))
    ref = extract(args.ref, tmp / "ref")
    cases = [("chb00_01, FP1-F7 and P8-O2", SAMPLE, ["FP1-F7", "P8-O2"]),
             ("chb00_01 (bundled sample)", SAMPLE, []),
             ("S001R03 (EEGMMIDB)", S001, [])]
    rows = []
    for i, (name, edf, channels) in enumerate(cases):
        result = identify(edf, tmp / f"run{i}", channels)
        n = len(json.loads(result.read_text())["channels"])
        before = render_times(ref, identify(edf, tmp / f"ref{i}", channels, ref), tmp / f"before{i}.html", args.repeats)
        after = render_times(ROOT, result, tmp / f"after{i}.html", args.repeats)
        assert Path(before["package"]).is_relative_to(ref) and Path(after["package"]).is_relative_to(ROOT)
        rows.append((name, n, before, after))
    print(f"\nidentify report, median of {args.repeats} renders (render_result), reference = {args.ref}")
    print(f"{'recording':34s} {'channels':>8s} {'before s':>9s} {'after s':>8s} {'ratio':>6s} "
          f"{'before MB':>10s} {'after MB':>9s}")
    for name, n, b, a in rows:
        tb, ta = float(np.median(b["times"])), float(np.median(a["times"]))
        print(f"{name:34s} {n:8d} {tb:9.2f} {ta:8.2f} {tb / ta:6.1f} {b['size'] / 1e6:10.2f} "
              f"{a['size'] / 1e6:9.2f}")


if __name__ == "__main__":
    main()
