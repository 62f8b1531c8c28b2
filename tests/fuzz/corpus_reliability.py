"""Corpus classes of the second reliability pass (issue 17): inputs MNE or eegctl read wrongly,
or that hung, or that gave a traceback. Each case states what it must end in.

A case is ``(klass, name, files, argv, expect)``: ``files`` go to the sandbox's ``inputs/``
(a value of ``None`` makes a FIFO of that name, ``int`` a sparse file of that many bytes,
:data:`DIR` a folder),
``argv`` names inputs as ``{name}``, and ``expect`` is the regex the one ``error:`` line must
match (``None``: the run must succeed, and the test checks the result).
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass
from pathlib import Path

import edfio
import numpy as np

from tests import format_helpers as fh

DIR = "<folder>"
RATES = "different rates"
GAP = r"discontinuous|marked continuous but its records are not"


@dataclass(frozen=True)
class Case:
    klass: str
    name: str
    files: dict
    argv: tuple[str, ...]
    expect: str | None


def _edf(labels: list[str], sfreq: int = 256, seconds: int = 120, seed: int = 0) -> bytes:
    from eegctl.io.edf_write import write_edf

    x = 50 * np.random.default_rng(seed).standard_normal((sfreq * seconds, len(labels)))
    with tempfile.TemporaryDirectory() as tmp:
        return write_edf(Path(tmp) / "r.edf", x, sfreq, labels).read_bytes()


def _edfio(signals: list[tuple[np.ndarray, int, str]], annotations=()) -> bytes:
    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / "r.edf"
        anns = [edfio.EdfAnnotation(o, d, t) for o, d, t in annotations]
        edfio.Edf([fh._signal(x, f, lab) for x, f, lab in signals], annotations=anns).write(p)
        return p.read_bytes()


def _mixed_bdf() -> bytes:
    """A BDF whose second signal declares 128 samples per 1 s record beside 256."""
    data = (np.random.default_rng(1).standard_normal((256 * 30, 2)) * 1000).astype(int)
    with tempfile.TemporaryDirectory() as tmp:
        buf = bytearray(fh.bdf(Path(tmp) / "r.bdf", data, 256, ["FP1-F7", "C3"]).read_bytes())
    ns = 2
    buf[256 + 216 * ns + 8: 256 + 216 * ns + 16] = b"128".ljust(8)
    return bytes(buf)


def _gapped(seconds: int, from_record: int, gap: float, reserved: str, annotations=()) -> bytes:
    with tempfile.TemporaryDirectory() as tmp:
        p = fh.edf_plus(Path(tmp) / "r.edf", seconds=seconds, annotations=annotations)
        return fh.with_gap(p, from_record=from_record, gap_s=gap, reserved=reserved).read_bytes()


def _summary(hour: str) -> bytes:
    return (f"File Name: chb01_01.edf\nFile Start Time: {hour}:00:00\nFile End Time: 11:00:00\n"
            "Number of Seizures in File: 1\nSeizure Start Time: 30 seconds\nSeizure End Time: 40 seconds\n").encode()


def cases() -> list[Case]:
    """Every case of the new classes."""
    t = np.arange(256 * 60) / 256
    fast, slow = 100 * np.sin(2 * np.pi * 3 * t), 100 * np.sin(2 * np.pi * 3 * t[::2])
    mixed = {"rec.edf": _edfio([(fast, 256, "FP1-F7"), (slow, 128, "F7-T7")])}
    dummy = {"rec.edf": _edfio([(fast, 256, "FP1-F7"), (fast, 256, "F7-T7"), (np.zeros(512 * 60), 512, "-")])}
    ecg = {"rec.edf": _edfio([(fast, 256, "FP1-F7"), (slow, 128, "ECG")])}
    gdf = fh.gdf
    with tempfile.TemporaryDirectory() as tmp:
        x = [(np.random.default_rng(2).standard_normal(64 * 20) * 1000).astype(int) for _ in range(2)]
        mixed_gdf = {"rec.gdf": gdf(Path(tmp) / "m.gdf", [x[0], x[1][: 32 * 20]], [64, 32], ["FP1-F7", "C3"], 20)
                     .read_bytes()}
    out: list[Case] = []
    for files, what in ((mixed, "EDF 256/128 Hz"), (dummy, "EDF dummy at 512 Hz"), (ecg, "EDF ECG at 128 Hz"),
                        ({"rec.bdf": _mixed_bdf()}, "BDF 256/128 Hz"), (mixed_gdf, "GDF 64/32 Hz")):
        rec = next(iter(files))
        out.append(Case("mixed-rates", f"{what} info", files, ("info", f"{{{rec}}}"), RATES))
        out.append(Case("mixed-rates", f"{what} identify", files,
                        ("identify", f"{{{rec}}}", "--start", "10", "--duration", "40", "--downsample", "1"), RATES))
    seizure_after_gap = ((110.0, 5.0, "seizure"),)
    for name, args in (("EDF+D gap 40 s, seizure after it", (200, 60, 40.0, "EDF+D", seizure_after_gap)),
                       ("EDF+D gap 400 s", (200, 60, 400.0, "EDF+D", seizure_after_gap)),
                       ("EDF+D backwards", (120, 30, -3.0, "EDF+D", ())),
                       ("EDF+C gap 3 s", (200, 60, 3.0, "EDF+C", ())),
                       ("EDF+C gap of 1 s", (120, 60, 1.0, "EDF+C", ()))):
        files = {"rec.edf": _gapped(*args)}
        out.append(Case("discontinuous", f"{name} info", files, ("info", "{rec.edf}"), GAP))
        out.append(Case("discontinuous", f"{name} identify", files, ("identify", "{rec.edf}", "--no-report"), GAP))
    out.append(Case("discontinuous", "EDF+D without gaps, seizure at 110 s", {"rec.edf": _gapped(
        200, 60, 0.0, "EDF+D", seizure_after_gap)}, ("info", "{rec.edf}"), None))
    case_file = {"rec.edf": _edf(["FP1-F7", "fp1-f7", "C3"])}
    dot_file = {"rec.edf": _edf(["C3", "C3.", "F7-T7"])}
    for files, chan, expect in ((case_file, "FP1-F7", None), (case_file, "fp1-f7", None),
                                (case_file, "Fp1-F7", r"ambiguous.*'FP1-F7', 'fp1-f7'"),
                                (dot_file, "C3", None), (dot_file, "C3.", None),
                                (dot_file, "c3", r"ambiguous.*'C3', 'C3\.'")):
        out.append(Case("channel-ambiguity", f"--channel {chan} in {'/'.join(_labels(files))}", files,
                        ("identify", "{rec.edf}", "--channel", chan, "--no-report"), expect))
    out.append(Case("channel-ambiguity", "default identify, case twins", case_file,
                    ("identify", "{rec.edf}", "--no-report"), None))
    rec = {"chb01_01.edf": _edf(["FP1-F7", "F7-T7", "C3"])}
    for name, extra, argv, expect in (
        ("FIFO *-summary.txt beside, info", {"other-summary.txt": None}, ("info", "{chb01_01.edf}"), None),
        ("FIFO *-summary.txt beside, identify", {"other-summary.txt": None},
         ("identify", "{chb01_01.edf}", "--channel", "C3", "--no-report"), None),
        ("FIFO *-summary.txt beside, control", {"other-summary.txt": None},
         ("control", "{chb01_01.edf}", "--onset", "60", "--channel", "C3", "--no-report"), None),
        ("FIFO patient summary", {"chb01-summary.txt": None}, ("info", "{chb01_01.edf}"), None),
        ("FIFO --summary", {"chb01-summary.txt": None},
         ("info", "{chb01_01.edf}", "--summary", "{chb01-summary.txt}"), "not a regular file"),
        ("FIFO .seizures", {"chb01_01.edf.seizures": None}, ("info", "{chb01_01.edf}"), "not a regular file"),
        ("FIFO .csv_bi", {"chb01_01.csv_bi": None}, ("info", "{chb01_01.edf}"), "not a regular file"),
        ("64 MiB summary beside", {"chb99-summary.txt": 64 * 2**20}, ("info", "{chb01_01.edf}"), None),
        ("64 MiB patient summary", {"chb01-summary.txt": 64 * 2**20}, ("info", "{chb01_01.edf}"), "more than a CHB-MIT summary"),
        ("64 MiB .seizures", {"chb01_01.edf.seizures": 64 * 2**20}, ("info", "{chb01_01.edf}"), "more than a WFDB"),
        ("batch FIFO named", {"pipe.edf": None}, ("batch", "{pipe.edf}"), "not a regular file"),
        ("batch /dev/zero", {}, ("batch", "/dev/zero"), "not a regular file"),
        ("info /dev/zero", {}, ("info", "/dev/zero"), "not a (regular )?file"),
        ("info FIFO recording", {"pipe.edf": None}, ("info", "{pipe.edf}"), "not a (regular )?file"),
        ("identify FIFO .vhdr", {"pipe.vhdr": None}, ("identify", "{pipe.vhdr}"), "not a regular file"),
        ("info folder named .edf", {"dir.edf": DIR}, ("info", "{dir.edf}"), "is a folder, not a recording"),
        ("folder as *-summary.txt beside", {"x-summary.txt": DIR}, ("info", "{chb01_01.edf}"), None),
        ("folder as --summary", {"s.txt": DIR}, ("info", "{chb01_01.edf}", "--summary", "{s.txt}"),
         "not a regular file"),
    ):
        out.append(Case("irregular-files", name, {**rec, **extra}, argv, expect))
    beyond = _edfio([(fast, 256, "FP1-F7"), (fast, 256, "F7-T7")], annotations=((500.0, 5.0, "seizure"),))
    inside = _edfio([(fast, 256, "FP1-F7"), (fast, 256, "F7-T7")], annotations=((30.0, 5.0, "seizure"),))
    for name, files, argv in (("info", {"rec.edf": beyond}, ("info", "{rec.edf}")),
                              ("identify", {"rec.edf": beyond}, ("identify", "{rec.edf}", "--no-report")),
                              ("control", {"rec.edf": beyond}, ("control", "{rec.edf}", "--channel", "FP1-F7",
                                                                 "--no-report"))):
        out.append(Case("seizure-beyond-end", f"EDF+ seizure at 500 s of 60 s, {name}", files, argv,
                        r"seizure at 500 s \(EDF\+ annotation\) is beyond the end"))
    out.append(Case("seizure-beyond-end", "EDF+ seizure at 30 s of 60 s", {"rec.edf": inside},
                    ("info", "{rec.edf}"), None))
    long = {"rec.edf": _edf(["FP1-F7", "F7-T7"], seconds=240)}
    for name, argv, expect in (
        ("--start 1000000", ("identify", "{rec.edf}", "--start", "1000000"), r"--start 1000000 s lies beyond the recording's end \(240 s\)"),
        ("--start 240", ("identify", "{rec.edf}", "--start", "240"), r"--start 240 s lies beyond the recording's end"),
        ("--start 239", ("identify", "{rec.edf}", "--start", "239"), r"\[239\.00, 240\.00\) s \(clipped to the recording's 240 s\) holds 16 samples"),
        ("control --onset 0", ("control", "{rec.edf}", "--onset", "0", "--channel", "FP1-F7"), "onset \\(0 s\\) is at the start of the recording"),
    ):
        out.append(Case("user-terms", name, long, (*argv, "--no-report"), expect))
    for hour, expect in (("9" * 400, r"clock time '9{24}\.\.\.' is not HH:MM:SS"), ("1" * 4, "is not HH:MM:SS"),
                         ("-1", "is not HH:MM:SS")):
        out.append(Case("summary-values", f"File Start Time hour {hour[:12]} ({len(hour)} chars)",
                        {**rec, "chb01-summary.txt": _summary(hour)}, ("info", "{chb01_01.edf}"), expect))
    return out


def _labels(files: dict) -> list[str]:
    buf = next(iter(files.values()))
    ns = int(buf[252:256].decode())
    return [buf[256 + 16 * i: 256 + 16 * (i + 1)].decode().strip() for i in range(ns)]
