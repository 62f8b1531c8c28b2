"""Benchmark of eegctl's start-up: ``eegctl --help`` and ``eegctl info FILE`` (run by hand).

    /work/venv/bin/python benchmarks/bench_startup.py [--runs 9] [--file data/chb00_01.edf]

Each command runs as a fresh subprocess ``--runs`` times (interleaved, after one warm-up run
of each, so the file cache is warm); the table gives the median, min and max wall time, and the
median CPU time (user + system of the child: less sensitive to a loaded machine than the wall
time). ``python -c pass`` runs in the same loop as the reference for the interpreter's own
start-up (on a loaded machine every row slows down together). Targets (issue 15): ``--help`` median <= 0.3 s, ``info``
median <= 0.6 s. Exit code 1 when a target is missed.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TARGETS = {"eegctl --help": 0.3, "eegctl info FILE": 0.6}


def _eegctl() -> list[str]:
    """The console script next to this interpreter (else ``python -m eegctl.cli.main``)."""
    script = Path(sys.executable).with_name("eegctl")
    return [str(script)] if script.exists() else [sys.executable, "-m", "eegctl.cli.main"]


def _cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _time(cmd: list[str]) -> tuple[float, float]:
    """Wall and CPU seconds of one run of ``cmd``."""
    c0, t0 = _cpu(), time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=ROOT,
                   env={**os.environ, "MPLBACKEND": "Agg"})
    return time.perf_counter() - t0, _cpu() - c0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=9, help="runs per command (>= 7 for the targets)")
    ap.add_argument("--file", type=Path, default=ROOT / "data" / "chb00_01.edf")
    args = ap.parse_args(argv)
    commands = {
        "python -c pass": [sys.executable, "-c", "pass"],
        "eegctl --help": [*_eegctl(), "--help"],
        "eegctl info FILE": [*_eegctl(), "info", str(args.file)],
    }
    times: dict[str, list[tuple[float, float]]] = {name: [] for name in commands}
    for cmd in commands.values():  # warm-up: file cache, .pyc files
        _time(cmd)
    for _ in range(args.runs):
        for name, cmd in commands.items():
            times[name].append(_time(cmd))
    print(f"eegctl start-up, {args.runs} runs each ({sys.executable})")
    print(f"{'command':<20} {'median s':>9} {'min s':>7} {'max s':>7} {'cpu s':>7} {'target s':>9}  verdict")
    missed = 0
    for name, runs in times.items():
        wall = [w for w, _ in runs]
        med = statistics.median(wall)
        target = TARGETS.get(name)
        verdict = "" if target is None else ("ok" if med <= target else "MISSED")
        missed += verdict == "MISSED"
        tgt = f"{target:9.2f}" if target is not None else f"{'-':>9}"
        cpu = statistics.median(c for _, c in runs)
        print(f"{name:<20} {med:9.3f} {min(wall):7.3f} {max(wall):7.3f} {cpu:7.3f} {tgt}  {verdict}")
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main())
