"""Acceptance: S-NGRC causal control lands on the causal floor (issue 4 item 9), fast subset.

The full grid runs in tests/integration/test_validate.py::test_full_suite_acceptance (slow).
"""

from __future__ import annotations

import pytest

from eegctl.pipeline.validate import load_case, run_setting
from eegctl.pipeline.validate_config import CASES

ROBUST_CORNERS = ["sweep.sigma=[2.0]", "sweep.eps=[1.0, 0.1]"]  # the noisiest cells


def _check_causal(case, overrides):
    cfg = load_case(case, overrides)
    for s in cfg.settings():
        e, _ = run_setting(cfg, s)
        st = e.models["sngrc"]["causal"]
        assert st.diverged == 0
        ratio = st.rmse.total.mean / e.causal_floor
        assert abs(ratio - 1.0) <= 0.05, (e.params, ratio)


@pytest.mark.parametrize("case", CASES)
def test_causal_sits_on_the_floor(case):
    ov = ['control.noise_modes=["causal"]'] + (ROBUST_CORNERS if case == "robustness" else [])
    _check_causal(case, ov)
