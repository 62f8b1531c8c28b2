"""Benchmark of ``eegctl validate transfer --seeds 3`` (issue 14 target: at most 120 s on this machine).

    /work/venv/bin/python benchmarks/bench_transfer.py [--seeds 3] [--repeats 3] [--against DIR]

Runs the installed console script (start-up, all three generators, result, report) ``--repeats``
times into fresh folders and prints each wall time and CPU time (user + system of the child: on a
shared machine the wall time also measures the other users' load), the medians and the ratio to
the target, with the load average before and after. For reference in the same run it times
``eegctl validate low-noise --seeds 1`` once.

``--against DIR`` also times another source tree of the project (e.g. ``git archive <commit> | tar
-x -C DIR``; it runs on this environment's libraries, ``DIR`` first on PYTHONPATH), its runs
interleaved with the current ones, and prints its median and the speed-up measured in the same
session.
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TARGET_S = 120.0


def _cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _time(args: list[str], source: Path | None = None) -> tuple[float, float]:
    """(wall, cpu) seconds of one run of the console script (of the source tree ``source`` if given)."""
    out = Path(tempfile.mkdtemp(prefix="bench-transfer-"))
    exe = Path(sys.executable).with_name("eegctl")
    env = dict(os.environ, MPLBACKEND="Agg")
    if source is not None:
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(source), env.get("PYTHONPATH")]))
    t, c = time.perf_counter(), _cpu()
    subprocess.run([str(exe), *args, "--out", str(out)], check=True, capture_output=True, env=env)
    wall, cpu = time.perf_counter() - t, _cpu() - c
    shutil.rmtree(out, ignore_errors=True)
    return wall, cpu


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--against", type=Path, default=None, help="another source tree to time the same way")
    a = ap.parse_args()
    print(f"load average before: {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} {os.getloadavg()[2]:.2f}")
    ref = _time(["validate", "low-noise", "--seeds", "1"])
    args = ["validate", "transfer", "--seeds", str(a.seeds)]
    runs: dict[str, list[tuple[float, float]]] = {"current": [], "against": []}
    for k in range(a.repeats):
        for name, src in (("current", None), ("against", a.against)):
            if name == "against" and src is None:
                continue
            w, c = _time(args, src)
            runs[name].append((w, c))
            print(f"run {k + 1} ({name}): wall {w:.1f} s, cpu {c:.1f} s, load {os.getloadavg()[0]:.2f}", flush=True)
    mw, mc = (statistics.median(x) for x in zip(*runs["current"], strict=True))
    print(f"eegctl validate transfer --seeds {a.seeds}: median wall {mw:.1f} s, cpu {mc:.1f} s of {a.repeats} runs; "
          f"target <= {TARGET_S:g} s: wall {'met' if mw <= TARGET_S else 'MISSED'} (ratio {mw / TARGET_S:.2f}), "
          f"cpu {'met' if mc <= TARGET_S else 'MISSED'} (ratio {mc / TARGET_S:.2f}); reference eegctl validate "
          f"low-noise --seeds 1: wall {ref[0]:.1f} s, cpu {ref[1]:.1f} s")
    if runs["against"]:
        bw, bc = (statistics.median(x) for x in zip(*runs["against"], strict=True))
        print(f"against {a.against}: median wall {bw:.1f} s, cpu {bc:.1f} s; speed-up wall {bw / mw:.2f}x, "
              f"cpu {bc / mc:.2f}x")
    print(f"load average after: {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} {os.getloadavg()[2]:.2f}")


if __name__ == "__main__":
    main()
