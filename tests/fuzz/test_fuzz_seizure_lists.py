"""Malformed Siena seizure lists, TUH ``.csv_bi`` / ``.tse_bi`` files and BIDS ``events.tsv``
beside a valid recording, through ``eegctl info``: a clear one-line error or a success."""

from __future__ import annotations

import datetime as dt
import tempfile
from pathlib import Path

import numpy as np
import pytest

from tests.fuzz import corpus_formats as cf
from tests.fuzz.runner import Sandbox, run_cli
from tests.helpers import SHARED
from tests.unit.test_io_seizure_lists import CSV_BI, TSE_BI

SIENA = SHARED / "siena" / "Seizures-list-PN00.txt"
SIENA_TEXT = SIENA.read_text() if SIENA.exists() else (
    "Seizure n 1\nFile name: PN00-1.edf\nRegistration start time: 19.39.33\nRegistration end time:  20.22.58\n"
    "Seizure start time: 19.58.36\nSeizure end time: 19.59.46\n")
EVENTS = ("onset\tduration\teventType\tconfidence\tchannels\n0.0\t5.0\tbckg\tn/a\tn/a\n"
          "5.0\t2.0\tsz_foc_ia\t0.8\tFP1-F7,F7-T7\n")


def _edf(name: str, start: tuple[int, int, int], seconds: int) -> bytes:
    from eegctl.io.edf_write import write_edf

    x = 40 * np.random.default_rng(0).standard_normal((4 * seconds, 1))
    with tempfile.TemporaryDirectory() as tmp:
        return write_edf(Path(tmp) / name, x, 4.0, ["Fp1"], start_datetime=dt.datetime(2016, 1, 1, *start)).read_bytes()


PN00_1 = _edf("PN00-1.edf", (19, 39, 33), 2605)
TUH = _edf("aaaaaajy_s001_t000.edf", (10, 0, 0), 300)
BIDS_REC = _edf("sub-01_task-rest_eeg.edf", (10, 0, 0), 60)
CASES = (
    [("siena " + n, "PN00-1.edf", PN00_1, "Seizures-list-PN00.txt", b)
     for n, b in cf.text_mutations(SIENA_TEXT, cf.SIENA_REPLACEMENTS, np.random.default_rng(11), 20)]
    + [("csv_bi " + n, "aaaaaajy_s001_t000.edf", TUH, "aaaaaajy_s001_t000.csv_bi", b)
       for n, b in cf.text_mutations(CSV_BI, cf.TUH_CSV_REPLACEMENTS, np.random.default_rng(12), 12)]
    + [("tse_bi " + n, "aaaaaajy_s001_t000.edf", TUH, "aaaaaajy_s001_t000.tse_bi", b)
       for n, b in cf.text_mutations(TSE_BI, cf.TUH_TSE_REPLACEMENTS, np.random.default_rng(13), 8)]
    + [("events " + n, "sub-01_task-rest_eeg.edf", BIDS_REC, "sub-01_task-rest_events.tsv", b)
       for n, b in cf.text_mutations(EVENTS, cf.EVENTS_REPLACEMENTS, np.random.default_rng(14), 8)]
)


@pytest.mark.parametrize("case", CASES, ids=[c[0].encode("ascii", "backslashreplace").decode()[:70] for c in CASES])
def test_malformed_annotation_file(case):
    name, rec_name, rec_bytes, ann_name, ann_bytes = case
    with Sandbox() as sb:
        rec = sb.add(rec_name, rec_bytes)
        sb.add(ann_name, ann_bytes)
        outcome = run_cli(sb, ["info", rec, "--json"], case=name, uses_out=False)
    assert outcome.ok, outcome.describe()


@pytest.mark.parametrize("rec_name, rec_bytes, ann_name, text, start", [
    ("PN00-1.edf", PN00_1, "Seizures-list-PN00.txt", SIENA_TEXT, '"start_s": 1143.0'),
    ("aaaaaajy_s001_t000.edf", TUH, "aaaaaajy_s001_t000.csv_bi", CSV_BI, '"start_s": 120.5'),
    ("sub-01_task-rest_eeg.edf", BIDS_REC, "sub-01_task-rest_events.tsv", EVENTS, '"start_s": 5.0'),
])
def test_seeds_are_read(rec_name, rec_bytes, ann_name, text, start):
    with Sandbox() as sb:
        rec = sb.add(rec_name, rec_bytes)
        sb.add(ann_name, text.encode())
        outcome = run_cli(sb, ["info", rec, "--json"], case=f"seed {ann_name}", uses_out=False)
    assert outcome.kind == "successes" and start in outcome.stdout, outcome.describe()
