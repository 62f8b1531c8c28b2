"""Accuracy of the oscillator class on hidden truths (issue 13, item 6), at the stated targets.

Seed 13 fixed before looking; 20 independent paths per case; the median error over paths must
meet the target (eegctl.evaluate.oscillator_accuracy.TARGETS). The cases measured NOT to meet
their target are marked xfail(strict=True) with the measured value (benchmarks/
bench_oscillator_accuracy.py prints the whole table): if the estimator improves they turn
into failures that ask for the mark to go.
"""

from __future__ import annotations

import functools
import os

import numpy as np
import pytest

from eegctl.evaluate.oscillator_accuracy import TARGETS, AccuracyRun, run_accuracy

SEED = 13
N_PATHS = 20
SYSTEMS = {"vdp-lienard": ("freq", "amp", "psd_hz", "f_l2"), "vdp-paper": ("freq", "amp", "psd_hz"),
           "stuart-landau": ("freq", "amp", "psd_hz"), "damped": ("freq", "damping", "psd_hz", "f_l2")}

UNMET = {  # (system, n, sampling, invariant): measured median error
    ("stuart-landau", 57600, "block", "amp"): "0.100 (rounded; just above 0.10)",
}


LONG = pytest.mark.skipif(
    os.environ.get("EEGCTL_LONG_TESTS") != "1",
    reason="57,600-sample accuracy runs take about 30 min on 2 cores; set EEGCTL_LONG_TESTS=1 (the same "
           "numbers are printed by benchmarks/bench_oscillator_accuracy.py)",
)


@functools.cache
def _run(system: str, n: int, sampling: str) -> AccuracyRun:
    return run_accuracy(system, n, sampling, n_paths=N_PATHS, seed=SEED)


def _cases(n: int):
    for system, keys in SYSTEMS.items():
        for sampling in ("direct", "block"):
            for key in keys:
                marks = [pytest.mark.slow]
                if n > 1500:
                    marks.append(LONG)
                if (system, n, sampling, key) in UNMET:
                    marks.append(pytest.mark.xfail(strict=True, reason=f"measured median error "
                                                   f"{UNMET[(system, n, sampling, key)]} > {TARGETS[key]}"))
                yield pytest.param(system, n, sampling, key, marks=marks, id=f"{system}-{n}-{sampling}-{key}")


@pytest.mark.parametrize(("system", "n", "sampling", "key"), [*_cases(1500), *_cases(57600)])
def test_accuracy_target(system, n, sampling, key):
    run = _run(system, n, sampling)
    assert np.nanmedian(run.errors[key]) <= TARGETS[key]
