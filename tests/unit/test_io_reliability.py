"""Reading-side reliability (issue 17): windowed reads against full reads in every format,
exact channel matches, bounded reads that never open a FIFO, EDF+ seizures past the end,
and messages in the user's terms."""

from __future__ import annotations

import contextlib
import os
import signal
from pathlib import Path

import numpy as np
import pytest

from eegctl.errors import InputError
from eegctl.io import (
    describe_recording,
    find_summary,
    parse_chbmit_summary,
    read_info,
    read_recording,
    resolve_channels,
)
from tests import format_helpers as fh


@contextlib.contextmanager
def _deadline(seconds: float = 5.0):
    """Fail instead of hanging (a FIFO opened for reading blocks until a writer comes)."""
    def _alarm(signum, frame):  # noqa: ARG001
        raise TimeoutError(f"still blocked after {seconds} s")

    old = signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


# -- 1. one time base: a window is the same samples as the full read -------------------------

def _truth(n: int, ns: int) -> np.ndarray:
    t = np.arange(n)
    return np.stack([200 * np.sin(2 * np.pi * (3 + k) * t / 256 + k) for k in range(ns)], axis=1)


def _files(tmp_path: Path) -> dict[str, tuple[Path, np.ndarray]]:
    from eegctl.io.edf_write import write_edf

    x = _truth(256 * 30, 3)
    edf = write_edf(tmp_path / "r.edf", x, 256, ["FP1-F7", "F7-T7", "C3"])
    digital = np.round(x * 10).astype(int)  # fh.bdf: physical = digital / 10 uV
    bdf = fh.bdf(tmp_path / "r.bdf", digital, 256, ["FP1-F7", "F7-T7", "C3"])
    g = np.round(x[: 256 * 20] * 10).astype(int)
    gdf = fh.gdf(tmp_path / "r.gdf", [g[:, k] for k in range(3)], [256] * 3, ["FP1-F7", "F7-T7", "C3"], 20)
    fif = fh.convert(edf, tmp_path, "fif")
    return {"EDF": (edf, x), "BDF": (bdf, digital / 10), "GDF": (gdf, g / 10), "FIF": (fif, x)}


@pytest.mark.parametrize("fmt", ["EDF", "BDF", "GDF", "FIF"])
def test_windowed_read_matches_the_full_read(fmt, tmp_path):
    """Windows at offsets that cut records anywhere give exactly the samples of the full read,
    on every channel (a lazy read that resampled per block would shift them)."""
    import mne

    path, truth = _files(tmp_path)[fmt]
    full = mne.io.read_raw(path, preload=True, verbose="error").get_data(units="uV").T
    info = read_info(path)
    # the file holds what was written: within EDF's 16-bit step (0.02 uV here), or fh.bdf's
    # calibration, whose ranges put digital 0 at 0.4 uV
    np.testing.assert_allclose(full, truth, atol=0.5)
    for tmin, tmax in ((0.0, 1.0), (0.37, 2.91), (4.999, 5.5), (7.3, info.duration_s)):
        rec = read_recording(info, tmin=tmin, tmax=tmax)
        a = int(round(tmin * info.sfreq))
        np.testing.assert_array_equal(rec.data, full[a: a + rec.data.shape[0]])
        assert rec.first_s == a / info.sfreq and rec.data.shape[0] == int(round(tmax * info.sfreq)) - a


def test_mixed_rates_with_a_dummy_at_another_rate_are_refused(tmp_path):
    """MNE puts every signal on the fastest rate, a dummy's too: the EEG would be interpolated."""
    import edfio

    x = _truth(256 * 10, 2)
    edfio.Edf([fh._signal(x[:, 0], 256, "FP1-F7"), fh._signal(x[:, 1], 256, "F7-T7"),
               fh._signal(np.zeros(5120), 512, "-")]).write(tmp_path / "d.edf")
    with pytest.raises(InputError, match=r"different rates \(512 Hz: '-'; 256 Hz: FP1-F7, F7-T7\)"):
        read_info(tmp_path / "d.edf")


# -- 3. channel selection ----------------------------------------------------------------------

@pytest.fixture
def twins(make_edf):
    x = 50 * np.random.default_rng(0).standard_normal((256 * 8, 5))
    return read_info(make_edf("twins.edf", x, ["FP1-F7", "fp1-f7", "C3", "C3.", "F7-T7"]))


def test_an_exact_name_always_wins(twins):
    assert resolve_channels(twins, ["FP1-F7"]) == ["FP1-F7"]
    assert resolve_channels(twins, ["fp1-f7"]) == ["fp1-f7"]
    assert resolve_channels(twins, ["C3"]) == ["C3"] and resolve_channels(twins, ["C3."]) == ["C3."]
    assert resolve_channels(twins, ["f7-t7"]) == ["F7-T7"]  # a unique loose match still works
    assert [c.duplicate_of for c in twins.channels] == [None] * 5  # different data: no duplicates


@pytest.mark.parametrize("name, candidates", [("Fp1-F7", "'FP1-F7', 'fp1-f7'"), ("c3", "'C3', 'C3.'"),
                                              ("c3.", "'C3', 'C3.'")])
def test_an_ambiguous_loose_match_lists_the_candidates(twins, name, candidates):
    with pytest.raises(InputError, match=f"channel '{name}' is ambiguous in twins.edf: it matches {candidates}"):
        resolve_channels(twins, [name])


def test_a_default_identify_accounts_for_every_channel(tmp_path):
    import edfio

    from eegctl.pipeline.identify import run_identify

    rng = np.random.default_rng(1)
    sig = [fh._signal(50 * rng.standard_normal(256 * 100), 256, lab) for lab in ("FP1-F7", "fp1-f7", "ECG")]
    sig += [fh._signal(np.zeros(256 * 100), 256, "-") for _ in range(2)]
    edfio.Edf(sig).write(tmp_path / "all.edf")
    res = run_identify(tmp_path / "all.edf", out=tmp_path / "out", report=False).result
    assert sorted(res.channels) == ["FP1-F7", "fp1-f7"]
    assert set(res.skipped) == {"ECG", "-"}
    assert "non-EEG" in res.skipped["ECG"] and "2 signals" in res.skipped["-"]


# -- 4. regular files only, bounded sizes ------------------------------------------------------

@pytest.fixture
def chb(make_edf, tmp_path):
    return make_edf("chb01_01.edf", 50 * np.random.default_rng(2).standard_normal((256 * 60, 2)), ["FP1-F7", "C3"])


def test_summary_discovery_skips_a_fifo_and_a_huge_file(chb, tmp_path, caplog):
    os.mkfifo(tmp_path / "a-summary.txt")
    with open(tmp_path / "b-summary.txt", "wb") as fh_:
        fh_.truncate(64 * 2**20)
    (tmp_path / "c-summary.txt").write_text("File Name: chb01_01.edf\nFile Start Time: 10:00:00\n")
    with _deadline():
        assert find_summary(chb) == tmp_path / "c-summary.txt"
    assert "a-summary.txt' is not a regular file" in caplog.text and "67108864 bytes is more than" in caplog.text


def test_a_fifo_is_never_opened_and_sizes_are_bounded(chb, tmp_path):
    from eegctl.io.bounded import MAX_SUMMARY_BYTES, read_bounded

    os.mkfifo(tmp_path / "chb01-summary.txt")
    os.mkfifo(tmp_path / "chb01_01.edf.seizures")
    with _deadline():
        with pytest.raises(InputError, match="not a regular file"):
            parse_chbmit_summary(tmp_path / "chb01-summary.txt")
        with pytest.raises(InputError, match="not a regular file"):
            describe_recording(chb)  # the .seizures FIFO beside the recording
        with pytest.raises(InputError, match="not a regular file"):
            read_bounded(Path("/dev/zero"), "summary", MAX_SUMMARY_BYTES)
    big = tmp_path / "big-summary.txt"
    with open(big, "wb") as fh_:
        fh_.truncate(MAX_SUMMARY_BYTES + 1)
    with pytest.raises(InputError, match=f"{MAX_SUMMARY_BYTES + 1} bytes is more than a CHB-MIT summary"):
        parse_chbmit_summary(big)


def test_batch_refuses_a_fifo_or_device_named_directly(tmp_path):
    from eegctl.pipeline.batch_inputs import expand_inputs

    os.mkfifo(tmp_path / "pipe.edf")
    for path in (tmp_path / "pipe.edf", Path("/dev/zero")):
        with _deadline(), pytest.raises(InputError, match="is not a regular file"):
            expand_inputs([path])
    with pytest.raises(InputError, match="matches no EDF recording"):  # a FIFO in a folder is not listed
        expand_inputs([tmp_path])


# -- 7. summary values ----------------------------------------------------------------------

@pytest.mark.parametrize("hour", ["9" * 400, "1000", "x"])
def test_an_out_of_range_summary_hour_is_a_clear_error(tmp_path, hour):
    p = tmp_path / "chb01-summary.txt"
    p.write_text(f"File Name: chb01_01.edf\nFile Start Time: {hour}:00:00\n")
    with pytest.raises(InputError, match=r"line 2: clock time '.{1,27}' is not HH:MM:SS \(hours 0-999\)"):
        parse_chbmit_summary(p)
    p.write_text("File Name: chb01_01.edf\nFile Start Time: 999:59:59\n")
    assert parse_chbmit_summary(p).files["chb01_01.edf"].start_clock_s == 999 * 3600 + 59 * 60 + 59


# -- 9. EDF+ seizures past the end ------------------------------------------------------------

def test_an_edf_plus_seizure_past_the_end_is_an_error(tmp_path):
    from eegctl.io.edf import info_from_reader, open_mne_raw, read_edf_header

    path = fh.edf_plus(tmp_path / "p.edf", seconds=60, annotations=((500.0, 5.0, "seizure"), (20.0, 1.0, "eye")))
    info = read_info(path)
    assert info.annotations == ((20.0, 1.0, "eye"),) and info.annotations_beyond == ((500.0, 5.0, "seizure"),)
    mne_info = info_from_reader(path, read_edf_header(path), open_mne_raw(path))  # MNE's reader, same answer
    assert mne_info.annotations_beyond == info.annotations_beyond
    with pytest.raises(InputError, match=r"seizure at 500 s \(EDF\+ annotation\) is beyond the end of p.edf "
                                         r"\(it lasts 60.00 s\)"):
        describe_recording(path)
    inside = fh.edf_plus(tmp_path / "q.edf", seconds=60, annotations=((30.0, 5.0, "seizure"),))
    assert describe_recording(inside)["seizures"][0]["start_s"] == 30.0


# -- 12. messages in the user's terms -------------------------------------------------------

def test_window_messages_say_what_is_wrong(tmp_path):
    from eegctl.preprocess.window import choose_window

    with pytest.raises(InputError, match=r"^r.edf: --start 1000000 s lies beyond the recording's end \(240 s\)"):
        choose_window(240.0, 0.0625, start_s=1_000_000.0, recording="r.edf")
    with pytest.raises(InputError, match=r"\[239.00, 240.00\) s \(clipped to the recording's 240 s\) holds 16 samples"):
        choose_window(240.0, 0.0625, start_s=239.0)
    with pytest.raises(InputError, match=r"from 300 s to the end starts beyond the recording's end"):
        read_recording(fh.edf_plus(tmp_path / "s.edf", seconds=60), tmin=300.0)
