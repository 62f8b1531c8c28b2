"""The CLI's choice types are built from the option lists of eegctl.options (one definition)."""

from eegctl.cli.common import Estimator, NoiseMode, Normalize
from eegctl.cli.validate import Case, ValidateNoiseMode
from eegctl.options import ESTIMATORS, NOISE_MODES, NORMALIZATIONS, VALIDATION_CASES


def test_choices_are_the_option_lists():
    assert [m.value for m in Estimator] == list(ESTIMATORS)
    assert [m.value for m in Normalize] == list(NORMALIZATIONS)
    assert [m.value for m in NoiseMode] == list(NOISE_MODES)
    assert [m.value for m in Case] == list(VALIDATION_CASES)
    assert [m.value for m in ValidateNoiseMode] == [*NOISE_MODES, "both"]


def test_a_choice_outside_the_list_is_a_usage_error(run_cli):
    code, _, err = run_cli("identify", "x.edf", "--estimator", "naive")
    assert code == 2 and "naive" in err
