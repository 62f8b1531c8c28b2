"""The bundled synthetic sample: generator, EDF/summary writers, ``eegctl sample-data``."""

from __future__ import annotations

import datetime as dt
import re
import warnings
from pathlib import Path

import edfio
import mne
import numpy as np
import pytest
from scipy.signal import welch
from typer.testing import CliRunner

from eegctl.errors import InputError
from eegctl.io.edf_write import SummaryEntry, format_chbmit_summary, write_chbmit_summary, write_edf
from eegctl.io.sample import SAMPLE_EDF_NAME, SAMPLE_SUMMARY_NAME, write_sample_recording
from eegctl.simulate.eeg_model import CHBMIT_CHANNELS, DEFAULT_SEED, generate_sample

SFREQ = 256


def _read_mne(path: Path) -> mne.io.BaseRaw:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # "Channel names are not unique"
        return mne.io.read_raw_edf(path, preload=True, verbose="error")


@pytest.fixture(scope="module")
def default_sample(tmp_path_factory):
    """The default sample (seed, 240 s) written once and read back with MNE, in uV."""
    out = tmp_path_factory.mktemp("sample")
    paths = write_sample_recording(out)
    raw = _read_mne(paths["edf"])
    return paths, raw, raw.get_data().T * 1e6  # (n_times, n_channels) in uV


def _parse_summary(text: str) -> tuple[float, float]:
    start = re.search(r"^Seizure Start Time: (\d+) seconds$", text, re.M)
    end = re.search(r"^Seizure End Time: (\d+) seconds$", text, re.M)
    assert start and end
    return float(start.group(1)), float(end.group(1))


# --- generator ---------------------------------------------------------------------------


def test_generator_is_deterministic_and_seed_dependent():
    a, names, meta = generate_sample(seed=7, duration_s=30)
    b, _, _ = generate_sample(seed=7, duration_s=30)
    c, _, _ = generate_sample(seed=8, duration_s=30)
    assert a.shape == (30 * SFREQ, 23) and names == list(CHBMIT_CHANNELS)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)
    assert (meta["onset_s"], meta["offset_s"]) == (12.0, 22.0)  # round(5/12 * 30), 3/4 * 30


def test_montage_duplicate_and_reversed_derivations():
    data, names, _ = generate_sample(seed=1, duration_s=20)
    assert names[14] == names[22] == "T8-P8" and names.count("T8-P8") == 2
    np.testing.assert_array_equal(data[:, 14], data[:, 22])
    # channel 19 P7-T7 is the reversed derivation of channel 3 T7-P7, as in CHB-MIT
    np.testing.assert_allclose(data[:, 18], -data[:, 2], atol=1e-9)


def test_default_layout_fits_the_paper_window():
    data, _, meta = generate_sample()
    assert meta["seed"] == DEFAULT_SEED and data.shape == (240 * SFREQ, 23)
    onset, offset = meta["onset_s"], meta["offset_s"]
    # 1500 samples at 16 Hz = 93.75 s, onset at sample 600 = 37.5 s into the window
    assert onset - 37.5 >= 0 and onset + 56.25 + 10 <= offset <= meta["duration_s"]


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"duration_s": 10}, "at least 20 s"),
        ({"sfreq": 32}, ">= 64 Hz"),
        ({"duration_s": 60, "onset_s": 50, "offset_s": 70}, "offset_s <= duration_s"),
        ({"duration_s": 60, "onset_s": 30, "offset_s": 31}, "onset_s \\+ 2"),
    ],
)
def test_generator_rejects_bad_settings(kwargs, match):
    with pytest.raises(ValueError, match=match):
        generate_sample(**kwargs)


# --- EDF round trip (default sample, 240 s) -----------------------------------------------


def test_edf_reads_back_with_mne(default_sample):
    paths, raw, data = default_sample
    assert paths["edf"].name == SAMPLE_EDF_NAME and paths["summary"].name == SAMPLE_SUMMARY_NAME
    assert len(raw.ch_names) == 23 and raw.info["sfreq"] == SFREQ
    assert raw.n_times == 240 * SFREQ
    assert raw.ch_names[14] == "T8-P8-0" and raw.ch_names[22] == "T8-P8-1"
    np.testing.assert_array_equal(data[:, 14], data[:, 22])
    # same numbers as the generator, up to the 16-bit quantisation of +-800 uV
    expected, _, _ = generate_sample()
    step = 1600.0 / 65535
    assert np.max(np.abs(data - expected)) <= step
    # amplitudes: tens of uV background, hundreds of uV at the seizure's peak
    pre_rms = np.sqrt(np.mean(data[: 100 * SFREQ] ** 2, axis=0))
    assert np.all((pre_rms > 10) & (pre_rms < 60)), pre_rms
    assert 150 < np.max(np.abs(data)) < 800


def test_edf_header_is_plain_anonymous_edf(default_sample):
    paths, raw, _ = default_sample
    header = paths["edf"].read_bytes()[:256].decode("ascii")
    assert header[:8].strip() == "0" and header[192:236].strip() == ""  # EDF, not EDF+
    assert "Synthetic" in header[8:88]
    edf = edfio.read_edf(paths["edf"])
    assert edf.labels.count("T8-P8") == 2 and edf.data_record_duration == 1.0
    assert {s.physical_dimension for s in edf.signals} == {"uV"}
    assert edf.signals[0].physical_range == (-800, 800)
    assert raw.info["meas_date"].replace(tzinfo=None) == dt.datetime(2000, 1, 1, 10, 0, 0)


def test_seizure_is_visible(default_sample):
    paths, _, data = default_sample
    onset, offset = _parse_summary(paths["summary"].read_text())
    pre = data[int((onset - 60) * SFREQ) : int(onset * SFREQ)]
    ictal = data[int((onset + 5) * SFREQ) : int(offset * SFREQ)]
    after = data[int((offset + 2) * SFREQ) : int((offset + 30) * SFREQ)]
    rms = lambda x: np.sqrt(np.mean(x**2, axis=0))  # noqa: E731
    ratio = rms(ictal) / rms(pre)
    involved = ratio > 2
    assert ratio.max() > 3 and involved.sum() >= 4
    assert np.all(rms(after)[involved] < 1.5 * rms(pre)[involved])  # the seizure ends
    f, p_pre = welch(pre, SFREQ, nperseg=1024, axis=0)
    _, p_ict = welch(ictal, SFREQ, nperseg=1024, axis=0)
    band = (f >= 1) & (f <= 30)
    fb = f[band]
    mean_f = lambda p: np.sum(fb[:, None] * p[band], axis=0) / np.sum(p[band], axis=0)  # noqa: E731
    peak_pre, peak_ict = fb[p_pre[band].argmax(0)], fb[p_ict[band].argmax(0)]
    # involved channels: the dominant rhythm is a slow (2-5 Hz) one, power shifts downwards
    assert np.all((peak_ict[involved] >= 2) & (peak_ict[involved] <= 5)), peak_ict
    assert np.all(mean_f(p_ict)[involved] < mean_f(p_pre)[involved] - 1.5)
    # where the background is dominated by alpha, the dominant frequency drops from ~10 Hz
    alpha = involved & (peak_pre >= 8) & (peak_pre <= 12)
    assert alpha.any() and np.all(peak_ict[alpha] < peak_pre[alpha] / 2)


def test_sample_files_are_byte_identical_for_a_seed(tmp_path):
    a = write_sample_recording(tmp_path / "a", seed=3, duration_s=20)
    b = write_sample_recording(tmp_path / "b", seed=3, duration_s=20)
    c = write_sample_recording(tmp_path / "c", seed=4, duration_s=20)
    assert a["edf"].read_bytes() == b["edf"].read_bytes()
    assert a["summary"].read_bytes() == b["summary"].read_bytes()
    assert a["edf"].read_bytes() != c["edf"].read_bytes()
    assert sorted(p.name for p in (tmp_path / "a").iterdir()) == sorted(
        [SAMPLE_EDF_NAME, SAMPLE_SUMMARY_NAME]
    )  # no temporary files left


# --- summary ------------------------------------------------------------------------------


def test_summary_gives_onset_and_offset(default_sample):
    paths, _, _ = default_sample
    text = paths["summary"].read_text()
    assert _parse_summary(text) == (100.0, 180.0)
    assert re.search(r"^Data Sampling Rate: 256 Hz$", text, re.M)
    channels = re.findall(r"^Channel (\d+): (\S+)$", text, re.M)
    assert [int(n) for n, _ in channels] == list(range(1, 24))
    assert tuple(name for _, name in channels) == CHBMIT_CHANNELS
    assert "File Name: chb00_01.edf\nFile Start Time: 10:00:00\nFile End Time: 10:04:00\n" in text
    assert "Number of Seizures in File: 1\n" in text and text.endswith("seconds\n")


def test_summary_layout_matches_the_real_chbmit_file(chb05_summary):
    real = chb05_summary.read_text()  # skips when ../shared/data is absent
    mine = format_chbmit_summary(
        [SummaryEntry("chb05_06.edf", dt.time(22, 21, 25), 3600, ((417, 532),))],
        sfreq=256,
        ch_names=CHBMIT_CHANNELS,
    )
    header = mine.split("\n\nFile Name:")[0]
    assert real.startswith(header + "\n\nFile Name:")
    block = mine[len(header) :]
    assert block.rstrip("\n") in real  # the chb05_06 block, byte for byte


def test_summary_several_seizures_and_midnight(tmp_path):
    path = write_chbmit_summary(
        tmp_path / "chb99-summary.txt",
        [
            {"file_name": "x_01.edf", "start_time": dt.time(23, 30, 0), "duration_s": 3600},
            SummaryEntry("x_02.edf", dt.time(1, 0, 0), 60, ((10, 20), (30, 45))),
        ],
        sfreq=256,
        ch_names=["A-B"],
    )
    text = path.read_text()
    assert "File End Time: 24:30:00\nNumber of Seizures in File: 0\n\nFile Name: x_02.edf" in text
    assert "Seizure 1 Start Time: 10 seconds\nSeizure 1 End Time: 20 seconds\n" in text
    assert "Seizure 2 Start Time: 30 seconds\nSeizure 2 End Time: 45 seconds\n" in text
    with pytest.raises(InputError, match="whole number of seconds"):
        format_chbmit_summary(
            [SummaryEntry("y.edf", dt.time(0), 60, ((10.5, 20),))], sfreq=256, ch_names=["A-B"]
        )


# --- writer errors ------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("data", "names", "kwargs", "match"),
    [
        (np.zeros((512, 3)), ["A", "B"], {}, "shape"),
        (np.zeros((500, 2)), ["A", "B"], {}, "multiple of 256"),
        (np.full((256, 1), np.nan), ["A"], {}, "NaN"),
        (np.full((256, 1), 900.0), ["A"], {"physical_range_uv": 800.0}, "beyond"),
        (np.zeros((256, 1)), ["A"], {"patient_id": "Zoë"}, "ASCII"),
    ],
)
def test_write_edf_rejects_bad_input_and_writes_nothing(tmp_path, data, names, kwargs, match):
    with pytest.raises(InputError, match=match):
        write_edf(tmp_path / "x.edf", data, 256, names, **kwargs)
    assert list(tmp_path.iterdir()) == []


def test_write_edf_data_driven_range(tmp_path):
    data = np.zeros((256, 2))
    data[10, 1] = -1234.0
    path = write_edf(tmp_path / "big.edf", data, 256.0, ["T8-P8", "T8-P8"])
    edf = edfio.read_edf(path)
    assert edf.signals[1].physical_range == (-1300, 1300)
    assert edf.labels == ("T8-P8", "T8-P8")
    np.testing.assert_allclose(edf.signals[1].data[10], -1234.0, atol=0.05)


def test_write_sample_recording_rejects_bad_settings(tmp_path):
    with pytest.raises(InputError, match="whole number of seconds"):
        write_sample_recording(tmp_path, duration_s=30.5)
    with pytest.raises(InputError, match="at least 20 s"):
        write_sample_recording(tmp_path, duration_s=10)
    with pytest.raises(InputError, match="seed"):
        write_sample_recording(tmp_path, seed=-1)
    assert list(tmp_path.iterdir()) == []


# --- CLI ----------------------------------------------------------------------------------


def test_cli_sample_data(tmp_path):
    from eegctl.cli.main import app, main

    result = CliRunner().invoke(app, ["sample-data", "--out", str(tmp_path), "--duration", "20"])
    assert result.exit_code == 0, result.output
    assert str(tmp_path / SAMPLE_EDF_NAME) in result.output
    assert (tmp_path / SAMPLE_SUMMARY_NAME).exists()
    help_text = CliRunner().invoke(app, ["sample-data", "--help"]).output
    assert "Example: eegctl sample-data --out data/" in help_text
    assert main(["sample-data", "--out", str(tmp_path / "bad"), "--duration", "5"]) == 2
    assert not (tmp_path / "bad").exists()
