"""eegctl's MNE-free EDF/BDF reader gives what ``mne.io.read_raw_edf``/``read_raw_bdf`` give.

Every EDF/BDF at hand is opened both ways (real recordings, the bundled sample, the fuzz
corpus, and fixtures with duplicated labels, EDF+ annotations, odd labels, dummy channels and
BDF): channel names, sampling rate, length, start, annotations, samples and the finished
:class:`RecordingInfo` (duplicate flags included) must be equal. A file MNE cannot read must
not be accepted by the fast reader (it defers to MNE with :class:`NeedsMNE`).
"""

from __future__ import annotations

import datetime as dt
from pathlib import Path

import edfio
import numpy as np
import pytest

from eegctl.errors import InputError
from eegctl.io.consistency import check_edf_continuity, check_edf_rates
from eegctl.io.edf import info_from_reader, open_mne_raw, read_edf_header
from eegctl.io.edf_fast import EDFReader, NeedsMNE
from eegctl.io.formats import _finish
from tests import format_helpers
from tests.fuzz import corpus
from tests.helpers import ROOT, SHARED

SMALL = corpus.seed_edf("small")
FUZZ = (
    [("seed small", SMALL), ("seed data", corpus.seed_edf("data")), ("single sample", corpus.single_sample_edf()),
     ("year 83", corpus.set_fixed(SMALL, "startdate", "01.01.83")),
     ("EDF+ start date", corpus.set_fixed(SMALL, "recording", "Startdate 02-MAR-2002 X X X")),
     ("bad EDF+ start date", corpus.set_fixed(SMALL, "recording", "Startdate 31-FOO-2002 X X X"))]
    + corpus.header_mutations(SMALL) + corpus.label_mutations(SMALL) + corpus.data_mutations(SMALL)
    + corpus.byte_flips(SMALL, np.random.default_rng(9), 40)
)
REAL = sorted(SHARED.rglob("*.edf")) + sorted(SHARED.rglob("*.bdf")) + [ROOT / "data" / "chb00_01.edf"]


def _finished(path: Path, header, reader):
    try:
        return _finish(info_from_reader(path, header, reader), reader)
    except InputError as exc:
        return f"error: {exc}"


def _compare(path: Path) -> str:
    """``"refused"`` (by eegctl's header checks), ``"mne"`` (deferred) or ``"fast"`` (equal)."""
    try:
        header = read_edf_header(path)
        check_edf_rates(path, header)
        check_edf_continuity(path, header)
    except InputError:
        return "refused"
    try:
        raw = open_mne_raw(path, bdf=header.is_bdf)
    except InputError:
        raw = None
    try:
        fast = EDFReader(path, header)
    except NeedsMNE:
        return "mne"
    assert raw is not None, "MNE cannot read this file, the fast reader accepts it"
    assert fast.ch_names == raw.ch_names
    assert fast.sfreq == raw.info["sfreq"] and fast.n_times == raw.n_times
    assert fast.meas_date == raw.info["meas_date"]
    mne_ann = [(float(a["onset"]), float(a["duration"]), str(a["description"])) for a in raw.annotations]
    assert list(fast.annotations) == mne_ann
    n = fast.n_times
    for a, b in ((0, min(n, 700)), (n // 3, min(n, n // 3 + 333)), (max(0, n - 129), n)):
        assert np.array_equal(fast.get_data(fast.ch_names, a, b), raw.get_data(start=a, stop=b), equal_nan=True)
    mine, theirs = _finished(path, header, fast), _finished(path, header, raw)
    assert mine == theirs
    return "fast"


def _write(tmp_path: Path, name: str, data: bytes) -> Path:
    p = tmp_path / name
    p.write_bytes(data)
    return p


@pytest.mark.parametrize("path", REAL, ids=[p.name for p in REAL])
def test_real_recordings(path):
    if not path.exists():
        pytest.skip(f"{path} is absent")
    assert _compare(path) == "fast"


def test_fuzz_corpus(tmp_path):
    outcomes: dict[str, list[str]] = {}
    for k, (case, data) in enumerate(FUZZ):
        try:
            outcome = _compare(_write(tmp_path, f"f{k}.edf", data))
        except AssertionError as exc:
            raise AssertionError(f"{case}: {exc}") from None
        outcomes.setdefault(outcome, []).append(case)
    assert len(outcomes["fast"]) > 40, outcomes  # most accepted files are read without MNE
    assert "seed small" in outcomes["fast"] and "all labels equal" in outcomes["fast"]


def _edf(path: Path, labels: list[str], sfreq: float = 64.0, seconds: int = 20, *, copies=(), annotations=()):
    rng = np.random.default_rng(1)
    x = [50 * rng.standard_normal(int(sfreq * seconds)) for _ in labels]
    for later, earlier in copies:  # identical samples under another label
        x[later] = x[earlier]
    sig = [edfio.EdfSignal(v, sampling_frequency=sfreq, label=lab, physical_dimension="uV",
                           physical_range=(-800.0, 800.0), digital_range=(-32768, 32767)) for v, lab in zip(x, labels, strict=True)]
    anns = [edfio.EdfAnnotation(o, d, t) for o, d, t in annotations]
    edfio.Edf(sig, annotations=anns or None, starttime=dt.time(9, 8, 7)).write(path)
    return path


def test_duplicated_odd_and_dummy_labels(tmp_path):
    cases = {
        "dup.edf": (["T8-P8", "FP1-F7", "T8-P8", "T8-P8-0"], [(2, 0)]),
        "odd.edf": (["FP1-F7.", " F7-T7 ", "fp1-f7", "T7-P7..", "-", "-", ""], [(2, 0)]),
        "stim.edf": (["FP1-F7", "STATUS", "ECG", "Trigger"], []),
        "same.edf": (["A", "A", "A-0", "A-1"], [(1, 0)]),
    }
    for name, (labels, copies) in cases.items():
        assert _compare(_edf(tmp_path / name, labels, copies=copies)) == "fast", name


def test_edf_plus_annotations(tmp_path):
    anns = (
        (0.0, None, "start"), (1.5, 2.25, "seizure"), (1.5, 2.25, "seizure"), (3.1234567, None, "µ-Ω text"),
        (19.5, 3.0, "crosses the end"), (25.0, 1.0, "after the end"), (4.0, 0.0, "FP1-F7@@FP1-F7"),
        (4.0, 0.0, "x@@nochannel"), (2.0, 1.0, "two\x15parts"),
    )
    path = _edf(tmp_path / "plus.edf", ["FP1-F7", "F7-T7"], annotations=anns)
    assert _compare(path) == "fast"
    assert _compare(format_helpers.edf_plus(tmp_path / "p2.edf", annotations=((5.0, 1.0, "x"),))) == "fast"
    assert _compare(format_helpers.edf_plus(tmp_path / "p3.edf", sfreq=256.0)) == "fast"


def _bdf_plus(path: Path, data: np.ndarray, labels: list[str], tals: list[bytes]) -> Path:
    """A BDF+C with an annotation signal (one TAL block per 1 s record, 60 samples wide)."""
    format_helpers.bdf(path, data, 64, labels)
    buf = bytearray(path.read_bytes())
    ns, n_rec = len(labels), int(buf[236:244])
    width = 60  # samples of the annotation signal: 180 bytes per record

    def f(text: str, w: int) -> bytes:
        return text.encode()[:w].ljust(w)

    def col(old: int, w: int, new: str) -> bytes:
        start = 256 + old * ns
        return bytes(buf[start: start + w * ns]) + f(new, w)

    fields = [(0, 16, "BDF Annotations"), (16, 80, ""), (96, 8, ""), (104, 8, "-8388608"), (112, 8, "8388607"),
              (120, 8, "-8388608"), (128, 8, "8388607"), (136, 80, ""), (216, 8, str(width)), (224, 32, "")]
    head = bytes(buf[:256]).replace(b"24BIT".ljust(44), f("BDF+C", 44))
    head = head[:184] + f(str(256 * (ns + 2)), 8) + head[192:252] + f(str(ns + 1), 4)
    sig = b"".join(col(o, w, new) for o, w, new in fields)
    rec = 3 * 64 * ns
    body = b"".join(
        bytes(buf[256 * (ns + 1) + k * rec: 256 * (ns + 1) + (k + 1) * rec]) + tals[k].ljust(3 * width, b"\x00")
        for k in range(n_rec)
    )
    path.write_bytes(head + sig + body)
    return path


def test_bdf_and_bdf_plus(tmp_path):
    rng = np.random.default_rng(4)
    data = rng.integers(-2**23, 2**23, size=(64 * 10, 4))
    data[:, 3] = data[:, 1]
    labels = ["Fp1", "Fz ", "Status", "Fz"]
    assert _compare(format_helpers.bdf(tmp_path / "a.bdf", data, 64, labels)) == "fast"
    tals = [f"+{k}\x14\x14\x00".encode() + (b"+2.5\x150.5\x14event\x14\x00" if k == 2 else b"") for k in range(10)]
    assert _compare(_bdf_plus(tmp_path / "b.bdf", data, labels, tals)) == "fast"
    shifted = [f"+{k + 0.25}\x14\x14\x00".encode() for k in range(10)]  # first record at 0.25 s
    assert _compare(_bdf_plus(tmp_path / "c.bdf", data, labels, shifted)) == "fast"


def test_reader_opens_mne_once_when_samples_are_read(tmp_path, monkeypatch):
    import mne

    from eegctl.io import read_info, read_recording
    from tests.helpers import count_calls

    calls = count_calls(monkeypatch, (mne.io, "read_raw_edf", "open"))
    info = read_info(ROOT / "data" / "chb00_01.edf")
    assert calls == {} and isinstance(info.reader, EDFReader)
    read_recording(info, ["FP1-F7"], tmax=2.0)
    read_recording(info, ["F7-T7"], tmin=2.0, tmax=4.0)
    assert calls == {"open": 1}


def test_files_outside_the_rebuilt_rules_go_to_mne(tmp_path):
    """Deferred files get MNE's answer: its error here (an impossible start time)."""
    from eegctl.io import read_info

    bad = _write(tmp_path, "late.edf", corpus.set_fixed(SMALL, "starttime", "25.61.61"))
    with pytest.raises(NeedsMNE):
        EDFReader(bad, read_edf_header(bad))
    with pytest.raises(InputError, match="MNE could not read"):
        read_info(bad)
    for name in ("rec.dat", "rec.bdf", "rec"):  # MNE reads an EDF only by the name .edf
        other = _write(tmp_path, name, SMALL)
        assert _compare(other) == "mne"
        with pytest.raises(InputError, match="MNE could not read"):
            read_info(other)
    auto = _edf(tmp_path / "auto.edf", ["FP1-F7", "auto"])
    with pytest.raises(NeedsMNE):
        EDFReader(auto, read_edf_header(auto))


def test_other_formats_keep_the_mne_reader(tmp_path):
    from eegctl.io import read_info

    edf = _edf(tmp_path / "x.edf", ["FP1-F7", "F7-T7"])
    fif = format_helpers.convert(edf, tmp_path, "fif")
    info = read_info(fif)
    assert info.file_format == "FIF" and hasattr(info.reader, "info")
    assert read_info(info.reader).reader is info.reader  # an in-memory raw is its own reader


def _second_tal(path: Path, texts: dict[int, bytes]) -> Path:
    """Add a second annotation signal to the EDF+ at ``path`` (``texts``: record -> its TALs)."""
    buf = path.read_bytes()
    ns = int(buf[252:256])
    ann = [buf[256 + 16 * i: 256 + 16 * (i + 1)].strip() for i in range(ns)].index(b"EDF Annotations")
    samples = [int(buf[256 + 216 * ns + 8 * i: 256 + 216 * ns + 8 * (i + 1)]) for i in range(ns)]
    widths = (16, 80, 8, 8, 8, 8, 8, 80, 8, 32)
    sig, pos = b"", 256
    for k, w in enumerate(widths):  # each field: the old entries, then the annotation signal's
        column = buf[pos: pos + w * ns]
        sig += column + (b"32".ljust(8) if k == 8 else column[w * ann: w * (ann + 1)])  # 32 samples wide
        pos += w * ns
    head = buf[:184] + str(256 * (ns + 2)).encode().ljust(8) + buf[192:252] + str(ns + 1).encode().ljust(4)
    rec, width = 2 * sum(samples), 64
    body = b"".join(
        buf[256 * (ns + 1) + k * rec: 256 * (ns + 1) + (k + 1) * rec] + texts.get(k, b"").ljust(width, b"\x00")
        for k in range(int(buf[236:244]))
    )
    path.write_bytes(head + sig + body)
    return path


def test_two_annotation_signals_and_clipped_onsets(tmp_path):
    path = format_helpers.edf_plus(tmp_path / "two.edf", seconds=30, annotations=((3.0, 1.0, "first"),))
    texts = {0: b"-0.5\x151\x14clipped left\x14\x00-3\x151\x14dropped\x14\x00", 4: b"+29.5\x152\x14clipped right\x14\x00",
             7: b"+3\x151\x14first\x14\x00+8.25\x14a\x14b\x14\x00"}
    assert _compare(_second_tal(path, texts)) == "fast"
    info = EDFReader(path, read_edf_header(path))
    assert [t for _, _, t in info.annotations] == ["clipped left", "first", "first", "a", "b", "clipped right"]
