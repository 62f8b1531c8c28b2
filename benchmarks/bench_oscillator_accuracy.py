"""Accuracy table of the oscillator model class on hidden truths (issue 13, item 6).

Run by hand: ``python benchmarks/bench_oscillator_accuracy.py [--n 1500 57600] [--paths 20]``.
For every system x length x sampling (16 Hz direct / 16-sample block means of 256 Hz), fits
``--paths`` independent paths (seed fixed in advance: 13) and prints, per invariant, the
median and the 10 / 90 % quantiles of the estimates over paths, the truth, the median error
and whether it meets the target (median error <= target).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from eegctl.evaluate.oscillator_accuracy import TARGETS, run_accuracy
from eegctl.simulate.oscillator_truths import TRUTHS


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--n", type=int, nargs="+", default=[1500, 57600])
    ap.add_argument("--paths", type=int, default=20)
    ap.add_argument("--seed", type=int, default=13)
    ap.add_argument("--systems", nargs="+", default=list(TRUTHS))
    args = ap.parse_args()
    head = "| system | n | sampling | invariant | truth | median | 10 % | 90 % | median error | target | met |"
    print(head)
    print("|" + "---|" * 11)
    for system in args.systems:
        for n in args.n:
            for sampling in ("direct", "block"):
                t0 = time.perf_counter()
                run = run_accuracy(system, n, sampling, n_paths=args.paths, seed=args.seed)
                for key, val in run.values.items():
                    err = float(np.nanmedian(run.errors[key]))
                    q10, med, q90 = np.nanquantile(val, [0.1, 0.5, 0.9])
                    truth = run.truth.get(key, 0.0)
                    unit = "Hz" if key == "psd_hz" else ("" if key == "f_l2" else "rel")
                    print(f"| {system} | {n} | {sampling} | {key} | {truth:.4g} | {med:.4g} | {q10:.4g} | "
                          f"{q90:.4g} | {err:.3g} {unit} | {TARGETS[key]} | {'yes' if err <= TARGETS[key] else 'NO'} |",
                          flush=True)
                print(f"<!-- {system} {n} {sampling}: {time.perf_counter() - t0:.1f} s -->", flush=True)


if __name__ == "__main__":
    main()
