import shutil
from datetime import time

import numpy as np
import pytest

from eegctl.errors import InputError
from eegctl.io import resolve_channels
from eegctl.io.edf import read_edf_header, read_info, read_recording

CHBMIT_LABELS = ("FP1-F7 F7-T7 T7-P7 P7-O1 FP1-F3 F3-C3 C3-P3 P3-O1 FP2-F4 F4-C4 C4-P4 P4-O2 "
                 "FP2-F8 F8-T8 T8-P8 P8-O2 FZ-CZ CZ-PZ P7-T7 T7-FT9 FT9-FT10 FT10-T8 T8-P8").split()


def test_chbmit_excerpt_facts(chb01_excerpt):
    info = read_info(chb01_excerpt)
    assert info.file_format == "EDF"
    assert info.sfreq == 256 and info.n_times == 41 * 256 and info.duration_s == 41.0
    assert [c.label for c in info.channels] == CHBMIT_LABELS
    assert info.ch_names[14] == "T8-P8-0" and info.ch_names[22] == "T8-P8-1"
    assert info.channels[22].duplicate_of == "T8-P8-0"
    assert info.start_time.time() == time(13, 43, 4)
    rec = read_recording(info)
    assert rec.data.shape == (41 * 256, 23)
    np.testing.assert_array_equal(rec.data[:, 14], rec.data[:, 22])  # identical duplicates
    assert np.abs(rec.data).max() <= 800.5  # microvolts: physical range is +-800 uV
    assert np.abs(rec.data).max() > 50


def test_partial_read_equals_slice_of_full_read(chb01_excerpt):
    full = read_recording(chb01_excerpt, ["FP1-F7", "CZ-PZ"])
    part = read_recording(chb01_excerpt, ["fp1-f7", "cz-pz"], tmin=2.0, tmax=5.0)
    assert part.first_s == 2.0
    np.testing.assert_allclose(part.data, full.data[512:1280])


def test_channel_selection(chb01_excerpt):
    info = read_info(chb01_excerpt)
    assert resolve_channels(info, ["t8-p8"]) == ["T8-P8-0"]
    assert resolve_channels(info, ["T8-P8-1"]) == ["T8-P8-1"]
    with pytest.raises(InputError, match=r"unknown channel 'FP1-F9'.*Did you mean 'FP1-F7'"):
        resolve_channels(info, ["FP1-F9"])


def test_eegmmidb_edf_plus(eegmmidb_s001):
    info = read_info(eegmmidb_s001)
    assert info.file_format == "EDF+"
    assert len(info.channels) == 64 and info.sfreq == 160 and info.duration_s == 125
    assert len(info.annotations) == 30
    assert {a[2] for a in info.annotations} == {"T0", "T1", "T2"}
    assert resolve_channels(info, ["fc5", "IZ"]) == ["Fc5.", "Iz.."]  # trailing dots ignored


def test_truncated_edf_is_rejected(chb01_excerpt, tmp_path):
    bad = tmp_path / "truncated.edf"
    data = chb01_excerpt.read_bytes()
    bad.write_bytes(data[: len(data) // 2])
    with pytest.raises(InputError, match="truncated"):
        read_edf_header(bad)


def test_not_edf_and_missing(tmp_path, chb05_summary):
    with pytest.raises(InputError, match="not an EDF file"):
        read_info(chb05_summary)
    with pytest.raises(InputError, match="not found"):
        read_info(tmp_path / "nope.edf")


def test_zero_width_digital_range(chb01_excerpt, tmp_path):
    bad = tmp_path / "zero.edf"
    shutil.copy(chb01_excerpt, bad)
    raw = bytearray(bad.read_bytes())
    ns = 23
    dmin, dmax = 256 + 120 * ns, 256 + 128 * ns
    raw[dmax : dmax + 8] = raw[dmin : dmin + 8]
    bad.write_bytes(bytes(raw))
    with pytest.raises(InputError, match="zero width"):
        read_edf_header(bad)
