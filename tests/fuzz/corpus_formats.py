"""Generators of corrupt inputs in the other formats eegctl reads (BDF, GDF, BrainVision, EEGLAB,
FIF) and of recordings MNE would read wrongly (mixed rates, discontinuous EDF+).

Seeds are the small synthetic EDF of :mod:`tests.fuzz.corpus` converted with MNE's writers
(BrainVision, EEGLAB via ``mne.export``; FIF via ``raw.save``) and a hand-written BDF and GDF. Every
case is ``(name, {file name: bytes})``: a recording may span several files.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from tests import format_helpers as fh
from tests.fuzz import corpus

_CACHE: dict[str, dict[str, bytes]] = {}


def seed_files(fmt: str) -> dict[str, bytes]:
    """The files of the small seed recording in ``fmt`` ("fif", "brainvision", "eeglab", "bdf", "gdf")."""
    if fmt not in _CACHE:
        with tempfile.TemporaryDirectory() as tmp:
            folder = Path(tmp)
            edf = folder / "rec.edf"
            edf.write_bytes(corpus.seed_edf("small"))
            if fmt == "bdf":
                digital = (np.random.default_rng(4).standard_normal((64 * 8, 3)) * 1e4).astype(int)
                fh.bdf(folder / "rec.bdf", digital, 64, ["FP1-F7", "F7-T7", "T7-P7"])
            elif fmt == "gdf":
                digital = (np.random.default_rng(5).standard_normal((3, 64 * 8)) * 1e3).astype(int)
                fh.gdf(folder / "rec.gdf", list(digital), [64] * 3, ["FP1-F7", "F7-T7", "T7-P7"], 8)
            else:
                fh.convert(edf, folder, fmt)
            edf.unlink()
            _CACHE[fmt] = {p.name: p.read_bytes() for p in folder.iterdir()}
    return dict(_CACHE[fmt])


def main_file(files: dict[str, bytes]) -> str:
    """The file eegctl is given (the .vhdr of a BrainVision set)."""
    for name in files:
        if name.endswith((".vhdr", ".set", ".fif", ".bdf", ".gdf", ".edf")):
            return name
    raise KeyError(files)


def binary_mutations(fmt: str, rng: np.random.Generator, n: int) -> list[tuple[str, dict[str, bytes]]]:
    """Truncations and byte flips of the main binary file of ``fmt``."""
    files = seed_files(fmt)
    target = {"brainvision": "rec.eeg"}.get(fmt, main_file(files))
    buf = files[target]
    out = []
    cuts = sorted({0, 1, 7, 8, 255, 256, len(buf) // 2, len(buf) - 1,
                   *rng.integers(0, len(buf), size=n).tolist()})
    for c in cuts:
        out.append((f"{fmt} truncate {target}@{c}", {**files, target: buf[:c]}))
    head = min(len(buf), 4096)
    for k in range(n):
        b = bytearray(buf)
        for p in rng.integers(0, head, size=int(rng.integers(1, 9))):
            b[int(p)] = int(rng.integers(0, 256))
        out.append((f"{fmt} flip#{k} {target}", {**files, target: bytes(b)}))
    out.append((f"{fmt} appended garbage", {**files, target: buf + b"\xde\xad\xbe"}))
    out.append((f"{fmt} empty", {**files, target: b""}))
    return out


def vhdr_mutations() -> list[tuple[str, dict[str, bytes]]]:
    """Malformed BrainVision headers and marker files, and missing companion files."""
    files = seed_files("brainvision")
    text = files["rec.vhdr"].decode("latin-1")
    out: list[tuple[str, dict[str, bytes]]] = []

    def with_vhdr(new: str) -> dict[str, bytes]:
        return {**files, "rec.vhdr": new.encode("latin-1", "replace")}

    for old, new in (("NumberOfChannels=3", "NumberOfChannels=99"), ("NumberOfChannels=3", "NumberOfChannels=0"),
                     ("NumberOfChannels=3", "NumberOfChannels=-1"), ("NumberOfChannels=3", "NumberOfChannels=x"),
                     ("SamplingInterval=", "SamplingInterval=0"), ("SamplingInterval=", "SamplingInterval=-"),
                     ("SamplingInterval=", "SamplingInterval=nan"),
                     ("DataFile=rec.eeg", "DataFile=../../etc/passwd"), ("DataFile=rec.eeg", "DataFile=missing.eeg"),
                     ("DataFile=rec.eeg", "DataFile=/dev/zero"), ("MarkerFile=rec.vmrk", "MarkerFile=missing.vmrk"),
                     ("BinaryFormat=IEEE_FLOAT_32", "BinaryFormat=INT_16"),
                     ("BinaryFormat=IEEE_FLOAT_32", "BinaryFormat=UINT_64"),
                     ("DataOrientation=MULTIPLEXED", "DataOrientation=VECTORIZED"),
                     ("DataFormat=BINARY", "DataFormat=ASCII"), ("Brain Vision", "Brain Vizion"),
                     ("Ch1=", "Ch1=\x1b[2J"), ("Ch1=", "Ch9="), ("[Channel Infos]", "[Channel Info]")):
        out.append((f"vhdr {old!r}->{new!r}", with_vhdr(text.replace(old, new, 1))))
    out.append(("vhdr without data file", {k: v for k, v in files.items() if k != "rec.eeg"}))
    out.append(("vhdr without marker file", {k: v for k, v in files.items() if k != "rec.vmrk"}))
    out.append(("vhdr binary", with_vhdr("Brain Vision Data Exchange Header File\n" + "\x00\xff" * 500)))
    out.append(("vhdr huge", {**files, "rec.vhdr": b"Brain Vision Data Exchange Header File\n" + b"x" * (5 * 2**20)}))
    vmrk = files["rec.vmrk"].decode("latin-1")
    gap = vmrk.rstrip("\n") + "\nMk9=New Segment,,200,1,0,20000101000000000000\n"
    out.append(("vmrk new segment (a gap)", {**files, "rec.vmrk": gap.encode()}))
    for k, line in enumerate(("Mk9=Stimulus,S 1,abc,1,0", "Mk9=Stimulus,S 1,-5,1,0", "Mk9=,,,,", "Mk9=Comment,\x1b]0;x\x07,10,1,0",
                              "Mk9=Stimulus,S 1,99999999999,1,0")):
        out.append((f"vmrk bad marker {k}", {**files, "rec.vmrk": (vmrk.rstrip("\n") + "\n" + line + "\n").encode("latin-1")}))
    return out


def inconsistent_edfs(folder: Path) -> list[tuple[str, dict[str, bytes]]]:
    """EDFs that MNE reads wrongly: mixed rates, EDF+D gaps, EDF+C that is not continuous."""
    folder.mkdir(parents=True, exist_ok=True)
    out = [("mixed rates", {"rec.edf": fh.mixed_rate_edf(folder / "m.edf").read_bytes()})]
    for name, rec, gap, reserved in (("EDF+D gap 40 s", 10, 40.0, "EDF+D"), ("EDF+D gap 0.5 s", 5, 0.5, "EDF+D"),
                                     ("EDF+C not continuous", 30, 2.0, "EDF+C"), ("EDF+D backwards", 20, -5.0, "EDF+D")):
        p = fh.with_gap(fh.edf_plus(folder / f"{rec}.edf", annotations=((45.0, 5.0, "seizure"),)),
                        from_record=rec, gap_s=gap, reserved=reserved)
        out.append((name, {"rec.edf": p.read_bytes()}))
    plain = fh.edf_plus(folder / "tal.edf").read_bytes()
    buf = bytearray(plain)  # the first record's time-keeping TAL wiped
    ns = int(buf[252:256].decode())
    buf[256 * (ns + 1) + 2 * 64 * 2: 256 * (ns + 1) + 2 * 64 * 2 + 8] = b"\x00" * 8
    out.append(("EDF+ record without TAL", {"rec.edf": bytes(buf)}))
    return out


# ---- annotation files of other databases (Siena, TUH, BIDS events.tsv) --------------------

def text_mutations(text: str, replacements: list[tuple[str, str]], rng: np.random.Generator,
                   n_random: int) -> list[tuple[str, bytes]]:
    """Replacements, encodings, binary junk and random line deletions/cuts of an annotation file."""
    enc = lambda s: s.encode("utf-8", "surrogatepass")  # noqa: E731
    out = [(f"replace {old!r}->{new[:24]!r}", enc(text.replace(old, new))) for old, new in replacements]
    out += [("BOM", b"\xef\xbb\xbf" + enc(text)), ("utf-16", text.encode("utf-16")), ("CRLF", enc(text.replace("\n", "\r\n"))),
            ("CR", enc(text.replace("\n", "\r"))), ("NUL", enc(text).replace(b"\n", b"\x00\n", 2)), ("empty", b""),
            ("binary", bytes(rng.integers(0, 256, 2000, dtype=np.uint8))), ("huge line", b"x" * 300_000),
            ("escape codes", enc(text.replace("\n", "\x1b[2J\n", 3))), ("doubled", enc(text + text))]
    lines = text.splitlines()
    for k in range(n_random):
        idx = set(rng.choice(len(lines), size=min(len(lines), int(rng.integers(1, 4))), replace=False).tolist())
        if k % 2:
            new = [ln for i, ln in enumerate(lines) if i not in idx]
        else:
            new = [ln[: int(rng.integers(0, len(ln) + 1))] if i in idx else ln for i, ln in enumerate(lines)]
        out.append((f"lines {k % 2} {sorted(idx)}", enc("\n".join(new))))
    return out


SIENA_REPLACEMENTS = [
    ("19.58.36", "19.58"), ("19.58.36", "19.78.36"), ("19.58.36", "99.99.99"), ("19.58.36", "9" * 400),
    ("19.58.36", "-1.00.00"), ("19.59.46", "19.50.00"), ("File name: PN00-1.edf", "File name:"),
    ("File name: PN00-1.edf", "File name: ../../PN00-1.edf"), ("Registration start time: 19.39.33", ""),
    ("Seizure start time: 19.58.36", ""), ("Seizure end time: 19.59.46", ""), ("Seizure start", "Seizure Start"),
    ("time:", "time"), ("Seizure n 1", "Seizure n 1\nSeizure start time: 19.58.40"),
]
TUH_CSV_REPLACEMENTS = [
    ("120.5000", "x"), ("120.5000", "-5"), ("120.5000", "1e999"), ("120.5000,190.2500", "190.2500,120.5000"),
    ("0.9500", "high"), ("0.9500", "nan"), (",seiz,", ",seiz,extra,"), (",seiz,", ","), ("channel,", "chan,"),
    ("190.2500,seiz", "99999,seiz"), ("TERM,120.5000", "\x1b[2J,120.5000"),
]
TUH_TSE_REPLACEMENTS = [
    ("120.5000 190.2500", "190.2500 120.5000"), ("120.5000", "abc"), (" seiz ", " "), ("1.0000\n", "1.0000 extra\n"),
    ("190.2500 seiz", "99999 seiz"), ("version = tse_v1.0.0", "version = tse_v9"),
]
EVENTS_REPLACEMENTS = [
    ("\t5.0\t", "\tx\t"), ("\t5.0\t", "\t-5\t"), ("2.0\t", "n/a\t"), ("2.0\t", "inf\t"), ("onset", "start"),
    ("sz_foc_ia", "SZ"), ("0.8", "very"), ("FP1-F7,F7-T7", "FP1-F7,,,"), ("2.0\t", "99999\t"),
    ("\t", ","), ("eventType", "trial_type"),
]
