"""Acceptance: causal control never beats the causal floor, and S-NGRC lands on it (issues 4, 12).

The floor is the RMSE of the ideal causal recursion e*_(i+1) = k e*_i + eta_i run from each
seed's realized initial error and noise (:func:`eegctl.evaluate.causal_floor`). With an exact
model (S-NGRC with the noise feature) the causal controller's error obeys the same recursion,
so causal / floor is 1 to rounding in every seed; no causal controller shown may fall below it.
These run the default ``eegctl validate`` settings (every case and sweep cell, the pipeline
files' 5 seeds, as CI runs them) at the default gain and at k = 0 and 0.5.
"""

from __future__ import annotations

import pytest

from eegctl.pipeline.validate_config import CASES
from tests.integration.test_validate import _check_causal, _entries

ROUNDING = 1e-9


@pytest.mark.parametrize("gain", [None, 0.0, 0.5], ids=["default-gain", "k0", "k0.5"])
@pytest.mark.parametrize("case", CASES)
def test_causal_control_never_below_its_floor(case, gain):
    entries = _entries(case, ['control.noise_modes=["causal"]'], gain=gain)
    _check_causal(entries)
    for e in entries:
        sn = e.models["sngrc"]["causal"]
        for j, r in enumerate(sn.rmse_per_seed):  # exact model: on the floor in every seed
            assert r is not None and sn.causal_floor_per_seed is not None
            assert r >= sn.causal_floor_per_seed[j] * (1 - ROUNDING), (e.params, j)
            assert r == pytest.approx(sn.causal_floor_per_seed[j], rel=1e-6), (e.params, j)
        # NG-RC's model is not exact: it acts with a slightly different effective gain, so one
        # seed may land a little below the floor of gain k; its mean, the number shown, may not.
        ng = e.models["ngrc"]["causal"]
        if ng.rmse.total.mean is not None:
            assert ng.causal_floor is not None
            assert ng.rmse.total.mean >= ng.causal_floor * (1 - ROUNDING), e.params
