from pathlib import Path

import pytest

from eegctl.errors import InputError
from eegctl.io.annotations import (
    edf_annotation_seizures,
    find_seizures,
    find_summary,
    parse_chbmit_summary,
    read_wfdb_seizures,
)
from tests.helpers import shared_file


def test_real_chb05_summary(chb05_summary):
    s = parse_chbmit_summary(chb05_summary)
    assert s.sfreq == 256
    assert len(s.files) == 39
    assert sum(len(f.seizures) for f in s.files.values()) == 5
    assert s.files["chb05_06.edf"].seizures == ((417.0, 532.0),)
    assert len(s.files["chb05_06.edf"].channels) == 23
    assert s.files["chb05_06.edf"].channels.count("T8-P8") == 2
    # '24:21:32' is past midnight: 24 h 21 min 32 s after the recording day's midnight
    assert s.files["chb05_07.edf"].end_clock_s == 24 * 3600 + 21 * 60 + 32
    found = s.seizures_for("/anywhere/chb05_06.edf")
    assert found[0].start_s == 417 and found[0].stop_s == 532
    assert "chb05-summary.txt" in found[0].source
    assert s.seizures_for("chb99_01.edf") is None


SYNTH = """Data Sampling Rate: 256 Hz
*************************

Channels in EDF Files:
**********************
Channel 1: FP1-F7
Channel 2: F7-T7

File Name: chb77_01.edf
File Start Time: 23:59:00
File End Time: 24:59:00
Number of Seizures in File: 2
Seizure 1 Start Time: 100 seconds
Seizure 1 End Time: 150 seconds
Seizure 2 Start Time: 2000 seconds
Seizure 2 End Time: 2040 seconds

Channels changed:
**********************
Channel 1: FP1-F7
Channel 2: ECG
Channel 3: -

File Name: chb77_02.edf
File Start Time: 01:00:00
File End Time: 02:00:00
Number of Seizures in File: 0
"""


def test_numbered_seizures_and_channels_changed(tmp_path):
    p = tmp_path / "chb77-summary.txt"
    p.write_text(SYNTH)
    s = parse_chbmit_summary(p)
    assert s.files["chb77_01.edf"].seizures == ((100.0, 150.0), (2000.0, 2040.0))
    assert s.files["chb77_01.edf"].channels == ("FP1-F7", "F7-T7")
    assert s.files["chb77_02.edf"].channels == ("FP1-F7", "ECG", "-")
    assert s.files["chb77_01.edf"].end_clock_s == 24 * 3600 + 59 * 60


@pytest.mark.parametrize(
    "body, needle",
    [
        ("File Name: a.edf\nSeizure Start Time: 10 seconds\n", "no 'Seizure End Time'"),
        ("File Name: a.edf\nSeizure End Time: 10 seconds\n", "without a start"),
        ("File Name: a.edf\nSeizure Start Time: 10 seconds\nSeizure End Time: 5 seconds\n", "before its start"),
        ("File Name: a.edf\nSeizure Start Time: ten seconds\n", "cannot read seizure time"),
        ("File Name: a.edf\nFile Start Time: 12:99:00\n", "out of range"),
    ],
)
def test_malformed_summaries(tmp_path, body, needle):
    p = tmp_path / "bad-summary.txt"
    p.write_text(body)
    with pytest.raises(InputError, match=needle):
        parse_chbmit_summary(p)


def test_wfdb_real_files():
    rec3 = shared_file("chbmit", "chb01_03.edf.seizures").with_suffix("")
    rec4 = shared_file("chbmit", "chb01_04.edf.seizures").with_suffix("")
    s3, s4 = read_wfdb_seizures(rec3), read_wfdb_seizures(rec4)
    assert [(s.start_s, s.stop_s) for s in s3] == [(2996.0, 3036.0)]
    assert [(s.start_s, s.stop_s) for s in s4] == [(1467.0, 1494.0)]
    assert s3[0].source.startswith("WFDB")


def test_wfdb_onset_beyond_end_of_short_recording(tmp_path):
    # the chb01_03 seizure lies beyond a 41 s excerpt: asking for it there is an error
    rec3 = shared_file("chbmit", "chb01_03.edf.seizures").with_suffix("")
    with pytest.raises(InputError, match="beyond the end"):
        find_seizures(rec3, duration_s=41.0)


def test_precedence_onset_over_summary(tmp_path):
    p = tmp_path / "chb77-summary.txt"
    p.write_text(SYNTH)
    rec = tmp_path / "chb77_01.edf"
    assert find_seizures(rec, duration_s=3600, onset=42.0)[0].source == "--onset"
    auto = find_seizures(rec, duration_s=3600)
    assert auto[0].start_s == 100 and "summary" in auto[0].source
    assert find_summary(rec) == p
    with pytest.raises(InputError, match="does not mention"):
        find_seizures(tmp_path / "chb77_09.edf", duration_s=3600, summary=p)
    with pytest.raises(InputError, match="beyond the end"):
        find_seizures(rec, duration_s=50, onset=60)


def test_edf_plus_annotations():
    ann = [(0.0, 4.2, "T0"), (10.0, 30.0, "Seizure onset"), (50.0, 0.0, "pre-ictal marker")]
    got = edf_annotation_seizures(ann)
    assert [(s.start_s, s.stop_s) for s in got] == [(10.0, 40.0)]


def test_missing_summary(tmp_path):
    with pytest.raises(InputError, match="not found"):
        parse_chbmit_summary(Path(tmp_path) / "nope.txt")
