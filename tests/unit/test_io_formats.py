"""Every format MNE reads: conversions of the shared CHB-MIT excerpt give the EDF's result;
mixed rates and discontinuities are refused in every format; duplicates are found by data."""

from __future__ import annotations

import numpy as np
import pytest

from eegctl.errors import InputError
from eegctl.io import read_info, read_recording
from eegctl.results.identify import IdentifyResult
from tests import format_helpers as fh

# float32 formats (BrainVision, EEGLAB) store the samples with 24 significant bits; the
# identified coefficients move by ~3e-7 of the channel's largest coefficient (measured); the
# stated tolerance is 1e-5 of it. The double-precision FIF must agree to 1e-12 (rounding).
FLOAT32_RTOL = 1e-5
DOUBLE_RTOL = 1e-12


@pytest.fixture(scope="module")
def edf_result(tmp_path_factory):
    from eegctl.pipeline.identify import run_identify
    from tests.helpers import shared_file

    edf = shared_file("chbmit", "chb01_03_NonSeizure.edf")
    out = tmp_path_factory.mktemp("edf")
    return edf, run_identify(edf, out=out, report=False, save_arrays=False).result


def _identify(path, tmp_path):
    from eegctl.pipeline.identify import run_identify

    return run_identify(path, out=tmp_path / "out", report=False, save_arrays=False).result


def _compare(base: IdentifyResult, other: IdentifyResult, rtol: float) -> float:
    """Same channels, verdicts and selected terms; returns the worst relative coefficient change."""
    assert list(other.channels) == list(base.channels)
    assert len(base.channels) == 22
    assert list(other.skipped) == list(base.skipped) == ["T8-P8-1"]
    worst = 0.0
    for name, ref in base.channels.items():
        got = other.channels[name]
        assert got.diagnostics.verdict == ref.diagnostics.verdict, name
        for part in ("drift", "diffusion"):
            a, b = np.asarray(getattr(ref, part).coef), np.asarray(getattr(got, part).coef)
            np.testing.assert_array_equal(a != 0, b != 0, err_msg=f"{name} {part}: selected terms differ")
            scale = max(float(np.max(np.abs(a))), 1e-300)
            worst = max(worst, float(np.max(np.abs(a - b))) / scale)
    assert worst <= rtol
    return worst


def test_double_fif_gives_the_edf_result(edf_result, tmp_path):
    edf, base = edf_result
    fif = fh.convert(edf, tmp_path, "fif")
    info = read_info(fif)
    assert info.file_format == "FIF" and len(info.channels) == 23
    # MNE's copy names the two T8-P8 channels T8-P8-0 / T8-P8-1: recognized by identical data
    assert {c.name: c.duplicate_of for c in info.channels}["T8-P8-1"] == "T8-P8-0"
    _compare(base, _identify(fif, tmp_path), DOUBLE_RTOL)


@pytest.mark.parametrize("fmt", ["brainvision", "eeglab"])
def test_float32_formats_give_the_edf_verdicts_and_terms(edf_result, tmp_path, fmt):
    edf, base = edf_result
    path = fh.convert(edf, tmp_path, fmt)
    assert read_info(path).file_format == {"brainvision": "BrainVision", "eeglab": "EEGLAB"}[fmt]
    _compare(base, _identify(path, tmp_path), FLOAT32_RTOL)


def test_windowed_read_matches_full_read_in_every_format(chb01_excerpt, tmp_path):
    full = read_recording(chb01_excerpt, ["FP1-F7", "CZ-PZ"]).data
    for fmt in ("fif", "brainvision", "eeglab"):
        path = fh.convert(chb01_excerpt, tmp_path, fmt)
        part = read_recording(path, ["FP1-F7", "CZ-PZ"], tmin=2.0, tmax=5.0)
        np.testing.assert_allclose(part.data, full[512:1280], rtol=1e-6, atol=1e-3, err_msg=fmt)


def test_base_raw_is_accepted(chb01_excerpt):
    raw = fh.read_mne(chb01_excerpt)
    info = read_info(raw)
    assert info.file_format == "MNE Raw" and info.default_channels[:2] == ["FP1-F7", "F7-T7"]
    rec = read_recording(raw, ["FP1-F7"], tmin=1.0, tmax=2.0)
    np.testing.assert_allclose(rec.data[:, 0], raw.get_data(picks=["FP1-F7"], start=256, stop=512, units="uV")[0])
    # preprocess accepts it too (the path only needs read_info)
    from eegctl.preprocess.prepare import prepare_recording

    prep = prepare_recording(raw, ["FP1-F7"], downsample=16)
    assert prep.data.shape[1] == 1


def test_duplicates_by_identical_data_not_label(make_edf):
    rng = np.random.default_rng(0)
    x = rng.standard_normal((256 * 20, 3)) * 50
    x[:, 2] = x[:, 0]  # a copy under another label
    info = read_info(make_edf("dup.edf", x, ["FP1-F7", "F7-T7", "COPY"]))
    assert [c.duplicate_of for c in info.channels] == [None, None, "FP1-F7"]
    x[-1, 2] += 10.0  # differs in one sample near the end: not a duplicate
    info = read_info(make_edf("nodup.edf", x, ["FP1-F7", "F7-T7", "COPY"]))
    assert [c.duplicate_of for c in info.channels] == [None, None, None]
    flat = np.zeros((256 * 4, 2))
    assert [c.duplicate_of for c in read_info(make_edf("flat.edf", flat, ["A", "B"])).channels] == [None, None]


def test_mixed_rates_are_refused(tmp_path):
    path = fh.mixed_rate_edf(tmp_path / "mixed.edf")
    with pytest.raises(InputError, match=r"different rates \(256 Hz: FP1-F7; 128 Hz: F7-T7\)"):
        read_info(path)
    with pytest.raises(InputError, match="different rates"):
        read_recording(path, ["FP1-F7"], tmin=5.0, tmax=10.0)


def test_edf_plus_d_with_a_gap_is_refused(tmp_path):
    path = fh.with_gap(fh.edf_plus(tmp_path / "d.edf", annotations=((110.0, 5.0, "seizure"),)),
                       from_record=10, gap_s=40.0)
    with pytest.raises(InputError, match=r"discontinuous \(EDF\+D\): data record 11 starts at 50 s, not 10 s"):
        read_info(path)


def test_edf_plus_c_that_is_not_continuous_is_refused(tmp_path):
    path = fh.with_gap(fh.edf_plus(tmp_path / "c.edf"), from_record=30, gap_s=3.0, reserved="EDF+C")
    with pytest.raises(InputError, match="marked continuous but its records are not"):
        read_info(path)


def test_edf_plus_d_without_gaps_is_read(tmp_path):
    path = fh.with_gap(fh.edf_plus(tmp_path / "d0.edf", annotations=((12.0, 3.0, "seizure"),)),
                       from_record=20, gap_s=0.0)
    info = read_info(path)
    assert info.file_format == "EDF+" and info.annotations[0][:2] == (12.0, 3.0)


def test_gap_annotations_are_refused_in_other_formats(chb01_excerpt, tmp_path):
    import mne

    raw = fh.read_mne(chb01_excerpt)
    both = mne.concatenate_raws([raw.copy().crop(0, 10), raw.copy().crop(20, 30)])
    with pytest.raises(InputError, match="discontinuous.*boundary"):
        read_info(both)
    skip = raw.copy()
    skip.set_annotations(mne.Annotations([12.0], [3.0], ["BAD_ACQ_SKIP"], orig_time=skip.info["meas_date"]))
    fif = tmp_path / "skip_raw.fif"
    skip.save(fif, fmt="double", verbose="error")
    with pytest.raises(InputError, match="BAD_ACQ_SKIP"):
        read_info(fif)
    seg = raw.copy()
    seg.set_annotations(mne.Annotations([15.0], [0.0], ["New Segment/"], orig_time=seg.info["meas_date"]))
    with pytest.raises(InputError, match="New Segment"):
        read_info(seg)


def test_bdf_is_read(tmp_path):
    rng = np.random.default_rng(1)
    digital = (rng.standard_normal((64 * 30, 3)) * 1e4).astype(int)
    path = fh.bdf(tmp_path / "rec.bdf", digital, 64, ["FP1-F7", "C3", "C4"])
    info = read_info(path)
    assert info.file_format == "BDF" and info.sfreq == 64.0 and info.n_times == 64 * 30
    import mne

    ref = mne.io.read_raw_bdf(path, preload=True, verbose="error").get_data(units="uV")
    got = read_recording(path, tmin=3.0, tmax=7.0).data
    np.testing.assert_allclose(got, ref[:, 192:448].T)
    cut = tmp_path / "cut.bdf"
    cut.write_bytes(path.read_bytes()[:-5])
    with pytest.raises(InputError, match="truncated"):
        read_info(cut)


def test_identifiers_hidden_in_fif(chb01_excerpt, tmp_path):
    from eegctl.io import describe_recording

    raw = fh.read_mne(chb01_excerpt)
    raw.info["subject_info"] = {"his_id": "PATIENT-42", "first_name": "Ada", "sex": 2}
    raw.info["experimenter"] = "Dr Who"
    fif = tmp_path / "id_raw.fif"
    raw.save(fif, fmt="double", verbose="error")
    hidden = describe_recording(fif)
    assert "identifiers" not in hidden and "PATIENT-42" not in repr(hidden) and "Ada" not in repr(hidden)
    shown = describe_recording(fif, show_identifiers=True)["identifiers"]
    assert shown["subject_info"]["his_id"] == "PATIENT-42" and shown["experimenter"] == "Dr Who"


def test_irregular_and_wrong_files_are_clear_errors(tmp_path):
    import os

    fifo = tmp_path / "pipe.vhdr"
    os.mkfifo(fifo)
    with pytest.raises(InputError, match="not a regular file"):
        read_info(fifo)
    bad = tmp_path / "x.vhdr"
    bad.write_text("hello\n")
    with pytest.raises(InputError, match="not a BrainVision header"):
        read_info(bad)
    gdf = tmp_path / "x.gdf"
    gdf.write_bytes(b"not a gdf" * 40)
    with pytest.raises(InputError, match="not a GDF file"):
        read_info(gdf)
    fif = tmp_path / "x_raw.fif"
    fif.write_bytes(b"\x00" * 100)
    with pytest.raises(InputError, match="MNE could not read this FIF"):
        read_info(fif)


def test_truncated_brainvision_data_is_refused(chb01_excerpt, tmp_path):
    vhdr = fh.convert(chb01_excerpt, tmp_path, "brainvision")
    eeg = vhdr.with_suffix(".eeg")
    eeg.write_bytes(eeg.read_bytes()[:-3])
    with pytest.raises(InputError, match="whole number of samples"):
        read_info(vhdr)


def _gdf_channels(n_records: int = 20):
    rng = np.random.default_rng(2)
    return [(rng.standard_normal(64 * n_records) * 1000).astype(int) for _ in range(3)]


def test_gdf_is_read(tmp_path):
    import mne

    path = fh.gdf(tmp_path / "rec.gdf", _gdf_channels(), [64, 64, 64], ["FP1-F7", "C3", "C4"], 20)
    info = read_info(path)
    assert info.file_format == "GDF" and info.sfreq == 64.0 and info.n_times == 1280
    ref = mne.io.read_raw_gdf(path, preload=True, verbose="error").get_data(units="uV")
    np.testing.assert_allclose(read_recording(path, tmin=2.0, tmax=4.0).data, ref[:, 128:256].T)
    np.testing.assert_allclose(ref[0, :50], _gdf_channels()[0][:50] / 10, rtol=1e-12)


def test_gdf_mixed_rates_and_truncation_are_refused(tmp_path):
    x = _gdf_channels()
    mixed = fh.gdf(tmp_path / "mixed.gdf", [x[0], x[1][: 32 * 20]], [64, 32], ["FP1-F7", "C3"], 20)
    with pytest.raises(InputError, match=r"different rates \(64 Hz: FP1-F7; 32 Hz: C3\)"):
        read_info(mixed)
    path = fh.gdf(tmp_path / "rec.gdf", x, [64, 64, 64], ["FP1-F7", "C3", "C4"], 20)
    cut = tmp_path / "cut.gdf"
    cut.write_bytes(path.read_bytes()[: 256 * 4 + 1000])
    with pytest.raises(InputError, match="truncated|could not read"):
        read_info(cut)


def test_brainvision_header_comment_is_an_identifier(chb01_excerpt, tmp_path):
    from eegctl.io import describe_recording

    vhdr = fh.convert(chb01_excerpt, tmp_path, "brainvision")
    vhdr.write_text(vhdr.read_text().replace("[Comment]\n", "[Comment]\nPatient: Jane Roe, born 1970-01-01\n"))
    assert "Jane Roe" not in repr(describe_recording(vhdr))
    assert "Jane Roe" in describe_recording(vhdr, show_identifiers=True)["identifiers"]["header_comment"]
