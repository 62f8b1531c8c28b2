"""Monte Carlo part of an oscillator accuracy figure (issue 13 item 6): the same data (seed 13's
paths), fitted with ``--fit-seeds`` different seeds of the indirect inference's simulations.

Run by hand: ``python benchmarks/bench_oscillator_mc.py [--system stuart-landau] [--n 1500]
[--sampling direct] [--key amp] [--fit-seeds 8] [--sim-factor 2] [--substeps M]``
(``--substeps``: every series' integrator substeps forced to M instead of the estimator's rule). Prints, per fit seed,
the median error over the paths (and the mean signed relative error of ``--key``), then the
mean and range over fit seeds; the first row is the accuracy test's own fit stream. Only fits
made by the indirect inference have a Monte Carlo part: the damped oscillator's (linear) fits
come from the exact likelihood, the same for every fit seed.
"""

from __future__ import annotations

import argparse
import functools

import numpy as np

import eegctl.evaluate.oscillator_accuracy as acc
from eegctl.identify import oscillator


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--system", default="stuart-landau")
    ap.add_argument("--n", type=int, default=1500)
    ap.add_argument("--sampling", default="direct", choices=("direct", "block"))
    ap.add_argument("--key", default="amp")
    ap.add_argument("--paths", type=int, default=20)
    ap.add_argument("--seed", type=int, default=13)
    ap.add_argument("--fit-seeds", type=int, default=8)
    ap.add_argument("--sim-factor", type=float, default=2.0)
    ap.add_argument("--substeps", type=int, default=0)
    args = ap.parse_args()
    if args.substeps:
        oscillator._substeps = lambda *_: args.substeps  # type: ignore[assignment]
    acc.fit_oscillators = functools.partial(oscillator.fit_oscillators, sim_factor=args.sim_factor)  # type: ignore[assignment]
    print(f"| fit seed | median error of {args.key} | mean signed error |")
    print("|---|---|---|")
    meds = []
    for fs in [None, *range(1, args.fit_seeds)]:
        run = acc.run_accuracy(args.system, args.n, args.sampling, n_paths=args.paths, seed=args.seed, fit_seed=fs)
        med = float(np.nanmedian(run.errors[args.key]))
        meds.append(med)
        signed = float(np.nanmean(run.values[args.key] - run.truth[args.key]) / run.truth[args.key])
        print(f"| {'test stream' if fs is None else fs} | {med:.4f} | {signed:+.4f} |", flush=True)
    print(f"over {len(meds)} fit seeds (sim_factor {args.sim_factor}, substeps {args.substeps or 'rule'}): mean {np.mean(meds):.4f}, "
          f"range {min(meds):.4f}-{max(meds):.4f}, target {acc.TARGETS[args.key]}")


if __name__ == "__main__":
    main()
