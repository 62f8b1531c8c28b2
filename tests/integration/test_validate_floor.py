"""Acceptance: S-NGRC causal control lands on the causal floor (issue 4 item 9), fast subset.

The full grid runs in tests/integration/test_validate.py::test_full_suite_acceptance (slow).
"""

from __future__ import annotations

import pytest

from eegctl.pipeline.validate_config import CASES
from tests.integration.test_validate import ROBUST_CORNERS, _check_causal, _entries


@pytest.mark.parametrize("case", CASES)
def test_causal_sits_on_the_floor(case):
    ov = ['control.noise_modes=["causal"]'] + (ROBUST_CORNERS if case == "robustness" else [])
    _check_causal(_entries(case, ov))
