"""Benchmark (issue 13 item 9): the cost of the model checks in the identify stage.

Times (median of REPEATS runs, same process, same file):
  1. the identify stage of all channels of the 1500-sample window without the checks
     (``identify_many`` on the prepared data, what the pipeline calls) -- the reference
  2. the checks of all channels (``run_checks_many``, batched as the pipeline runs them)
  3. ``identify_recording`` end to end (load, fits, diagnostics, checks)
and the checks' cost per channel and their ratio to the reference.

Run by hand: ``/work/venv-X/bin/python benchmarks/bench_checks.py [--repeats N] [EDF]``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from bench_identify_recording import median_time  # the script's folder is on sys.path
from threadpoolctl import threadpool_limits

from eegctl.evaluate.model_checks import OneDModel, run_checks_many
from eegctl.identify import identify_many
from eegctl.pipeline.identify import identify_recording, load_eeg_config
from eegctl.preprocess import prepare_recording
from eegctl.seeds import channel_seed

SAMPLE = Path(__file__).resolve().parents[1] / "data" / "chb00_01.edf"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("edf", nargs="?", default=str(SAMPLE))
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    cfg = load_eeg_config()
    pp, ic = cfg.preprocess, cfg.identify
    prep = prepare_recording(args.edf, None, onset=pp.onset, start=pp.start, duration=pp.duration,
                             downsample=pp.downsample, n_samples=pp.window_samples, onset_sample=pp.onset_sample)
    series = {n: prep.data[:, i] for i, n in enumerate(prep.ch_names) if np.ptp(prep.data[:, i]) > 0}

    def identify():
        return identify_many(series, prep.dt, estimator=ic.estimator, degree=ic.degree, block_size=prep.downsample,
                             random_state={n: channel_seed(cfg.seed, n) for n in series}, n_paths=ic.diagnostic_paths,
                             threshold=ic.threshold, n_alphas=ic.n_alphas, cv=ic.cv, test_size=ic.test_size)

    t_ident, found = median_time(identify, args.repeats)
    names = [n for n, f in found.items() if not isinstance(f, Exception)]
    models = [OneDModel(tuple(found[n].model.drift_coef_), tuple(found[n].model.diffusion_coef_),
                        block_size=prep.downsample) for n in names]

    def checks():
        with threadpool_limits(limits=1, user_api="blas"):
            return run_checks_many(models, [series[n] for n in names], prep.dt,
                                   [channel_seed(cfg.seed, n).spawn(1)[0] for n in names], block_size=prep.downsample)

    t_checks, _ = median_time(checks, args.repeats)
    t_total, _ = median_time(lambda: identify_recording(args.edf), args.repeats)
    n = len(names)
    print(f"{Path(args.edf).name}: {n} channels x {prep.data.shape[0]} samples, dt = {prep.dt:g} s, "
          f"median of {args.repeats}")
    print(f"  identify_many (reference)      {t_ident * 1e3:8.1f} ms")
    print(f"  checks, all channels           {t_checks * 1e3:8.1f} ms  ({t_checks / n * 1e3:.1f} ms per channel, "
          f"{t_checks / t_ident:.2f}x the reference)")
    print(f"  identify_recording end to end  {t_total * 1e3:8.1f} ms")
    print(f"  identify + checks / identify   {(t_ident + t_checks) / t_ident:.2f}x")


if __name__ == "__main__":
    main()
