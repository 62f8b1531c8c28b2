"""Malformed CHB-MIT summaries (``--summary``) and WFDB ``.seizures`` files beside a recording.

Seeds are the real ``chb05-summary.txt`` and ``chb01_03.edf.seizures`` from ../shared/data
(read in place; mutated copies live in the sandbox), applied to a valid synthetic one-hour
recording named like the file they describe.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.fuzz import corpus
from tests.fuzz.runner import Sandbox, run_cli
from tests.helpers import SHARED

LONG = corpus.seed_edf("long")  # 2 channels, 8 Hz, 3600 s
SUMMARY = SHARED / "chbmit" / "chb05-summary.txt"
SEIZURES = SHARED / "chbmit" / "chb01_03.edf.seizures"
_FALLBACK_SUMMARY = ("Data Sampling Rate: 256 Hz\n\nChannels in EDF Files:\nChannel 1: FP1-F7\n\n"
                     "File Name: chb05_06.edf\nFile Start Time: 13:43:04\nFile End Time: 14:43:04\n"
                     "Number of Seizures in File: 1\nSeizure Start Time: 417 seconds\n"
                     "Seizure End Time: 532 seconds\n")
SUMMARY_TEXT = SUMMARY.read_text() if SUMMARY.exists() else _FALLBACK_SUMMARY
SUMMARY_CASES = corpus.summary_mutations(SUMMARY_TEXT, np.random.default_rng(5), 30)
SEIZURE_CASES = corpus.seizures_mutations(SEIZURES.read_bytes(), np.random.default_rng(6), 25) if SEIZURES.exists() else []


def _info_with_summary(summary: bytes, case: str, recording: str = "chb05_06.edf"):
    with Sandbox() as sb:
        rec = sb.add(recording, LONG)
        s = sb.add("summary/chb05-summary.txt", summary)
        outcome = run_cli(sb, ["info", rec, "--json", "--summary", s], case=case, uses_out=False)
    assert outcome.ok, outcome.describe()
    if outcome.kind == "successes":  # a printed JSON object must be strict JSON
        import json

        json.loads(outcome.stdout, parse_constant=lambda c: pytest.fail(f"non-standard JSON {c} printed"))
    return outcome


@pytest.mark.parametrize("case", SUMMARY_CASES, ids=[c[0].encode("ascii", "backslashreplace").decode()[:60] for c in SUMMARY_CASES])
def test_malformed_summary(case):
    _info_with_summary(case[1], f"summary {case[0]}")


def test_summary_seed_is_accepted():
    out = _info_with_summary(SUMMARY_TEXT.encode(), "summary seed")
    assert out.kind == "successes" and '"start_s": 417.0' in out.stdout


def test_summary_not_a_file():
    with Sandbox() as sb:
        rec = sb.add("chb05_06.edf", LONG)
        (sb.inputs / "dir-summary.txt").mkdir()
        for s in (sb.inputs / "dir-summary.txt", sb.inputs / "missing.txt", "/dev/null"):
            outcome = run_cli(sb, ["info", rec, "--summary", s], case=f"summary path {s}", uses_out=False)
            assert outcome.ok and outcome.kind == "errors", outcome.describe()


@pytest.mark.skipif(not SEIZURES.exists(), reason=f"real annotation file {SEIZURES} is absent")
@pytest.mark.parametrize("case", SEIZURE_CASES, ids=[c[0] for c in SEIZURE_CASES])
def test_malformed_seizures_file(case):
    with Sandbox() as sb:
        rec = sb.add("chb01_03.edf", LONG)
        sb.add("chb01_03.edf.seizures", case[1])
        outcome = run_cli(sb, ["info", rec, "--json"], case=f"seizures {case[0]}", uses_out=False)
    assert outcome.ok, outcome.describe()


@pytest.mark.skipif(not SEIZURES.exists(), reason=f"real annotation file {SEIZURES} is absent")
def test_seizures_seed_is_accepted():
    with Sandbox() as sb:
        rec = sb.add("chb01_03.edf", LONG)
        sb.add("chb01_03.edf.seizures", SEIZURES.read_bytes())
        outcome = run_cli(sb, ["info", rec, "--json"], case="seizures seed", uses_out=False)
    assert outcome.ok and outcome.kind == "successes", outcome.describe()
    assert '"start_s": 2996.0' in outcome.stdout


@settings(max_examples=40, derandomize=True, deadline=None, database=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(lines=st.lists(st.sampled_from([
    "File Name: chb05_06.edf", "File Start Time: 13:43:04", "File End Time: 14:43:04",
    "Seizure Start Time: 417 seconds", "Seizure End Time: 532 seconds", "Seizure 1 Start Time: 10 s",
    "Seizure 1 End Time: 9 s", "Channels changed:", "Channel 1: FP1-F7", "Seizure Start Time: -5 seconds",
    "Seizure Start Time: 5000 seconds", "Seizure End Time: 1e999 seconds", "Number of Seizures in File: 9",
    "Seizure Time: ?", "File Name: ", "File Start Time: 24:61:00", "***", "",
]) | st.text(max_size=40), max_size=14))
def test_hypothesis_summary_lines(lines):
    _info_with_summary("\n".join(lines).encode("utf-8", "surrogatepass"), f"hyp summary {lines!r}"[:200])


@pytest.mark.skipif(not SEIZURES.exists(), reason=f"real annotation file {SEIZURES} is absent")
def test_bounded_reader_agrees_with_wfdb_on_real_files():
    """eegctl's own MIT-format reader (bounded) gives what wfdb.rdann gives on the real files."""
    import wfdb

    from eegctl.io.annotations import read_wfdb_seizures

    for stem in ("chb01_03", "chb01_04"):
        rec = SHARED / "chbmit" / f"{stem}.edf"
        ann = wfdb.rdann(str(rec), "seizures")
        ours = read_wfdb_seizures(rec)
        want = [(s / ann.fs) for s in ann.sample]
        assert [(z.start_s, z.stop_s) for z in ours] == [tuple(want)]


def test_wfdb_note_loop_is_an_error(tmp_path):
    """The input that hangs wfdb.rdann forever (a '## ' note at sample 0 that is no time
    resolution) is read or refused at once by eegctl."""
    from eegctl.io.annotations import read_wfdb_seizures

    note = b"## time resolutio\xfcn: 256"
    raw = bytes([0x00, 0x58]) + (len(note) | 63 << 10).to_bytes(2, "little") + note + b"\x00" * (len(note) & 1) + b"\x00\x00"
    (tmp_path / "chb01_03.edf.seizures").write_bytes(raw)
    assert read_wfdb_seizures(tmp_path / "chb01_03.edf", sfreq=256.0) == []
