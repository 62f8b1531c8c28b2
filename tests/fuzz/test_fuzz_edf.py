"""Corrupt and hostile EDF files through ``eegctl info`` (which parses the whole header).

Each input must end in a clear one-line error (exit 2) or a success; see tests/fuzz/runner.py
for what is checked after every run. Generated corpora are parametrized (one test per input,
the id names the mutation); hypothesis explores further with a fixed derandomized seed.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.fuzz import corpus
from tests.fuzz.runner import Sandbox, run_cli
from tests.helpers import SHARED

SMALL = corpus.seed_edf("small")
HEADER_CASES = corpus.header_mutations(SMALL)
LABEL_CASES = corpus.label_mutations(SMALL)
DATA_CASES = corpus.data_mutations(SMALL)
TRUNC_CASES = corpus.truncations(SMALL, np.random.default_rng(8), 30)
FLIP_CASES = corpus.byte_flips(SMALL, np.random.default_rng(9), 40)
REAL = SHARED / "chbmit" / "chb01_03_NonSeizure.edf"

FUZZ = settings(max_examples=60, derandomize=True, deadline=None, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])


def _info(data: bytes, case: str, name: str = "rec.edf", extra=()):
    with Sandbox() as sb:
        rec = sb.add(name, data)
        outcome = run_cli(sb, ["info", rec, "--json", *extra], case=case, uses_out=False)
    assert outcome.ok, outcome.describe()
    return outcome


def _ids(cases):
    return [name.encode("ascii", "backslashreplace").decode() for name, _ in cases]


@pytest.mark.parametrize("case", HEADER_CASES, ids=_ids(HEADER_CASES))
def test_header_mutation(case):
    _info(case[1], case[0])


@pytest.mark.parametrize("case", LABEL_CASES, ids=_ids(LABEL_CASES))
def test_label_mutation(case):
    outcome = _info(case[1], case[0])
    if outcome.kind == "successes":  # a hostile but valid label is shown as data, never run
        assert outcome.stdout.lstrip().startswith("{")



@pytest.mark.parametrize("case", LABEL_CASES, ids=_ids(LABEL_CASES))
def test_label_mutation_table(case):
    """The same labels through the human-readable table: shown literally, never interpreted."""
    with Sandbox() as sb:
        rec = sb.add("rec.edf", case[1])
        outcome = run_cli(sb, ["info", rec], case=f"table {case[0]}", uses_out=False)
    assert outcome.ok, outcome.describe()
    assert "\x1b" not in outcome.stdout  # no terminal escape sequence reaches the terminal
    label = case[0].removeprefix("label=")
    if outcome.kind == "successes" and label.startswith("'[") and "\\" not in label:
        assert label.strip("'") in outcome.stdout  # markup-like labels are shown as typed


@pytest.mark.parametrize("case", DATA_CASES, ids=_ids(DATA_CASES))
def test_data_mutation_info(case):
    _info(case[1], case[0])


@pytest.mark.parametrize("case", TRUNC_CASES, ids=_ids(TRUNC_CASES))
def test_truncated_small(case):
    outcome = _info(case[1], case[0])
    assert outcome.kind == "errors"  # a cut file is never accepted
    assert outcome.stderr.count("\n") == 1


@pytest.mark.parametrize("case", FLIP_CASES, ids=_ids(FLIP_CASES))
def test_header_byte_flips(case):
    _info(case[1], case[0])


def test_single_sample_file():
    outcome = _info(corpus.single_sample_edf(), "single sample")
    assert outcome.kind == "successes"
    assert '"n_times": 1' in outcome.stdout


def test_huge_declared_size_tiny_file():
    buf = corpus.set_fixed(SMALL[:2000], "n_records", "99999999")
    outcome = _info(buf, "huge declared size")
    assert outcome.kind == "errors" and "truncated" in outcome.stderr


def test_hostile_file_names():
    for name in ("<script>.edf", "..edf", "...edf", " .edf", "-rf.edf", "a;b|c.edf", "\u00e9\u00e8.edf",
                 "x" * 200 + ".edf", "$(id).edf", "--help.edf"):
        with Sandbox() as sb:
            rec = sb.add(name, SMALL)
            outcome = run_cli(sb, ["info", f"{rec}", "--json"], case=f"file name {name[:20]!r}", uses_out=False)
        assert outcome.ok, outcome.describe()
        assert outcome.kind == "successes", outcome.describe()


# -- hypothesis ------------------------------------------------------------------------------

@FUZZ
@given(cut=st.integers(min_value=0, max_value=len(SMALL) - 1))
def test_hypothesis_truncation_small(cut):
    outcome = _info(SMALL[:cut], f"hyp truncate@{cut}")
    assert outcome.kind == "errors"


@pytest.mark.skipif(not REAL.exists(), reason=f"real recording {REAL} is absent")
@settings(FUZZ, max_examples=40)
@given(cut=st.integers(min_value=0, max_value=488960 - 1))
def test_hypothesis_truncation_real(cut):
    outcome = _info(REAL.read_bytes()[:cut], f"hyp real truncate@{cut}")
    assert outcome.kind == "errors"


@FUZZ
@given(field=st.sampled_from(sorted(corpus.FIXED)), value=st.binary(min_size=0, max_size=12))
def test_hypothesis_fixed_field_bytes(field, value):
    _info(corpus.set_fixed(SMALL, field, value), f"hyp fixed {field}={value!r}")


@FUZZ
@given(field=st.sampled_from(sorted(corpus.SIGNAL)), index=st.integers(0, 2),
       value=st.text(alphabet=st.characters(min_codepoint=0, max_codepoint=0xFF), max_size=10))
def test_hypothesis_signal_field_text(field, index, value):
    _info(corpus.set_signal(SMALL, field, index, value), f"hyp signal {field}[{index}]={value!r}")


@settings(FUZZ, max_examples=50)
@given(labels=st.lists(st.text(alphabet=st.characters(min_codepoint=1, max_codepoint=0x7F), max_size=16),
                       min_size=3, max_size=3))
def test_hypothesis_ascii_labels(labels):
    _info(corpus.set_labels(SMALL, labels), f"hyp labels {labels!r}")


@settings(FUZZ, max_examples=30)
@given(samples=st.lists(st.integers(min_value=-3, max_value=300), min_size=3, max_size=3),
       n_records=st.integers(min_value=-2, max_value=20))
def test_hypothesis_inconsistent_sizes(samples, n_records):
    buf = corpus.set_fixed(SMALL, "n_records", str(n_records))
    for i, s in enumerate(samples):
        buf = corpus.set_signal(buf, "samples", i, str(s))
    _info(buf, f"hyp sizes {samples} x {n_records}")
