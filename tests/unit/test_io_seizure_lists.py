"""Siena seizure lists (the real PN00 list, for generated EDFs named like its entries) and
TUH .csv_bi / .tse_bi files (fixtures written from the published format)."""

from __future__ import annotations

import datetime as dt
import logging

import numpy as np
import pytest

from eegctl.errors import InputError
from eegctl.io import describe_recording
from eegctl.io.seizure_lists import parse_siena_list, read_tuh_seizures
from tests.helpers import shared_file

# PN00 entries: (file, registration start, registration end) as the published list gives them
PN00 = {
    "PN00-1.edf": ((19, 39, 33), (20, 22, 58), (1143.0, 1213.0)),
    "PN00-2.edf": ((2, 18, 17), (2, 56, 19), (1220.0, 1274.0)),
    "PN00-3.edf": ((18, 15, 44), (18, 57, 13), (765.0, 2489.0)),  # end clipped to the registration end
    "PN00-4.edf": ((20, 51, 43), (21, 26, 25), (1006.0, 1080.0)),
    "PN00-5.edf": ((22, 22, 4), (22, 57, 27), (904.0, 971.0)),
}


def _seconds(a, b):
    return (b[0] - a[0]) * 3600 + (b[1] - a[1]) * 60 + (b[2] - a[2])


def _edf(make_edf, name, start, seconds, sfreq=4.0):
    n = int(seconds * sfreq)
    x = 40 * np.random.default_rng(0).standard_normal((n, 1))
    return make_edf(name, x, ["Fp1"], sfreq=sfreq, start_datetime=dt.datetime(2016, 1, 1, *start))


def test_real_pn00_list_parses():
    entries = parse_siena_list(shared_file("siena", "Seizures-list-PN00.txt"))
    assert [e.file_name for e in entries] == list(PN00)
    assert entries[0].start - entries[0].registration_start == 1143.0


@pytest.mark.parametrize("name", list(PN00))
def test_siena_seizures_for_generated_edfs(make_edf, tmp_path, name, caplog):
    reg0, reg1, (start, stop) = PN00[name]
    (tmp_path / "Seizures-list-PN00.txt").write_bytes(shared_file("siena", "Seizures-list-PN00.txt").read_bytes())
    rec = _edf(make_edf, name, reg0, _seconds(reg0, reg1))
    with caplog.at_level(logging.WARNING, logger="eegctl"):
        seizures = describe_recording(rec)["seizures"]
    assert seizures == [{"start_s": start, "stop_s": stop, "source": "Siena Seizures-list-PN00.txt"}]
    clipped = [r for r in caplog.records if "after its registration ends" in r.getMessage()]
    assert bool(clipped) == (name == "PN00-3.edf")


def test_siena_list_one_folder_up_past_midnight_and_header_offset(make_edf, tmp_path, caplog):
    (tmp_path / "Seizures-list-PN07.txt").write_text(
        "Seizure n 1\nFile name: PN07-1.edf\nRegistration start time: 23.50.00\n"
        "Registration end time: 00.30.00\nStart time: 00.05.00\nEnd time: 00.06.10\n")
    sub = tmp_path / "PN07"
    sub.mkdir()
    rec = _edf(make_edf, "PN07/PN07-1.edf", (23, 50, 0), 2400)
    assert describe_recording(rec)["seizures"][0]["start_s"] == 900.0
    later = _edf(make_edf, "PN07/PN07-1b.edf", (23, 50, 10), 2400)
    later.rename(sub / "PN07-1.edf")  # the header starts 10 s after the registration
    with caplog.at_level(logging.WARNING, logger="eegctl"):
        s = describe_recording(sub / "PN07-1.edf")["seizures"][0]
    assert (s["start_s"], s["stop_s"]) == (890.0, 960.0)
    assert any("from the registration start" in r.getMessage() for r in caplog.records)


@pytest.mark.parametrize("text, match", [
    ("File name: PN01-1.edf\nSeizure start time: 10.00.00\n", "no 'Registration start time'"),
    ("Registration start time: 10.00.00\nSeizure start time: 10.10.00\n", "no 'File name'"),
    ("File name: PN01-1.edf\nRegistration start time: 10.00.00\nSeizure start time: 10.61.00\n", "out of range"),
    ("File name: PN01-1.edf\nRegistration start time: 10.00.00\nSeizure start time: 10-10\n", "not hh.mm.ss"),
    ("File name: PN01-1.edf\nRegistration start time: 10.00.00\nSeizure start time: 10.20.00\n"
     "Seizure end time: 10.10.00\n", "ends before it starts"),
    ("File name: PN01-1.edf\nRegistration start time: 10.00.00\nSeizure start time: 10.20.00\nFile name:\n", "without a name"),
])
def test_malformed_siena_list(make_edf, tmp_path, text, match):
    (tmp_path / "Seizures-list-PN01.txt").write_text(text)
    rec = _edf(make_edf, "PN01-1.edf", (10, 0, 0), 1800)
    with pytest.raises(InputError, match=match):
        describe_recording(rec)


def test_siena_list_not_naming_the_file_falls_through(make_edf, tmp_path):
    (tmp_path / "Seizures-list-PN01.txt").write_text("File name: PN01-9.edf\nRegistration start time: 10.00.00\n"
                                                    "Seizure start time: 10.00.10\n")
    assert describe_recording(_edf(make_edf, "PN01-1.edf", (10, 0, 0), 60))["seizures"] == []


CSV_BI = """# version = csv_v1.0.0
# bname = aaaaaajy_s001_t000
# duration = 300.00 secs
# montage_file = $NEDC_NFC/lib/nedc_eas_default_montage.txt
#
channel,start_time,stop_time,label,confidence
TERM,0.0000,120.5000,bckg,1.0000
TERM,120.5000,190.2500,seiz,0.9500
TERM,190.2500,300.0000,bckg,1.0000
"""
TSE_BI = """version = tse_v1.0.0

0.0000 120.5000 bckg 1.0000
120.5000 190.2500 seiz 1.0000
190.2500 300.0000 bckg 1.0000
"""


@pytest.mark.parametrize("suffix, text, conf", [(".csv_bi", CSV_BI, 0.95), (".tse_bi", TSE_BI, 1.0)])
def test_tuh_files(make_edf, tmp_path, suffix, text, conf):
    rec = _edf(make_edf, "aaaaaajy_s001_t000.edf", (10, 0, 0), 300)
    rec.with_suffix(suffix).write_text(text)
    seizures = describe_recording(rec)["seizures"]
    assert seizures == [{"start_s": 120.5, "stop_s": 190.25, "source": f"TUH aaaaaajy_s001_t000{suffix}",
                         "confidence": conf, "label": "seiz"}]


def test_tuh_background_only_and_per_channel_rows(make_edf, tmp_path):
    rec = _edf(make_edf, "aaaaaajy_s002_t000.edf", (10, 0, 0), 300)
    rec.with_suffix(".csv_bi").write_text("channel,start_time,stop_time,label,confidence\nTERM,0,300,bckg,1\n")
    assert read_tuh_seizures(rec) == []
    rec.with_suffix(".csv_bi").write_text("channel,start_time,stop_time,label,confidence\n"
                                          "FP1-F7,10,20,fnsz,1\nF7-T3,10,20,fnsz,1\nFP1-F7,50,60,bckg,1\n")
    (s,) = read_tuh_seizures(rec)
    assert (s.start_s, s.stop_s, s.channels, s.label) == (10.0, 20.0, ("FP1-F7", "F7-T3"), "fnsz")


@pytest.mark.parametrize("text, match", [
    ("channel,start_time,stop_time,label,confidence\nTERM,x,20,seiz,1\n", "not a number"),
    ("channel,start_time,stop_time,label,confidence\nTERM,30,20,seiz,1\n", "not a valid span"),
    ("channel,start_time,stop_time,label,confidence\nTERM,-1,20,seiz,1\n", "not a valid span"),
    ("channel,start_time,stop_time,label,confidence\nTERM,10,20\n", "expected channel,start_time"),
    ("channel,start_time,stop_time,label,confidence\nTERM,10,inf,seiz,1\n", "not finite"),
    ("channel,start_time,stop_time,label,confidence\nTERM,400,500,seiz,1\n", "beyond the end"),
])
def test_malformed_tuh(make_edf, tmp_path, text, match):
    rec = _edf(make_edf, "aaaaaajy_s003_t000.edf", (10, 0, 0), 300)
    rec.with_suffix(".csv_bi").write_text(text)
    with pytest.raises(InputError, match=match):
        describe_recording(rec)


def test_bounded_and_regular_files_only(make_edf, tmp_path):
    import os

    rec = _edf(make_edf, "aaaaaajy_s004_t000.edf", (10, 0, 0), 60)
    os.mkfifo(rec.with_suffix(".csv_bi"))
    with pytest.raises(InputError, match="not a regular file"):
        describe_recording(rec)
    rec.with_suffix(".csv_bi").unlink()
    rec.with_suffix(".tse_bi").write_bytes(b"0 1 seiz 1\n" * 500_000)
    with pytest.raises(InputError, match="more than a TUH annotation file holds"):
        describe_recording(rec)
