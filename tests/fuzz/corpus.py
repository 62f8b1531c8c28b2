"""Generators of corrupt and hostile inputs for the fuzz suite (bytes only; no I/O policy).

Every function is deterministic given its arguments (an ``rng`` is a numpy Generator), so a
failing input can be rebuilt from the test id. Offsets follow the EDF specification:
the fixed header is 256 bytes; then ``ns`` entries of each per-signal field, in order
(label 16, transducer 80, physical dimension 8, physical min 8, physical max 8, digital
min 8, digital max 8, prefiltering 80, samples per record 8, reserved 32 bytes).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

FIXED = {  # name -> (offset, width)
    "version": (0, 8), "patient": (8, 80), "recording": (88, 80), "startdate": (168, 8),
    "starttime": (176, 8), "header_bytes": (184, 8), "reserved": (192, 44),
    "n_records": (236, 8), "duration": (244, 8), "ns": (252, 4),
}
SIGNAL = {  # name -> (offset in units of ns, width)
    "label": (0, 16), "transducer": (16, 80), "physdim": (96, 8), "physmin": (104, 8),
    "physmax": (112, 8), "digmin": (120, 8), "digmax": (128, 8), "prefilter": (136, 80),
    "samples": (216, 8), "sig_reserved": (224, 32),
}

# Values a hostile or broken writer might put in a numeric header field.
BAD_NUMBERS = [
    "0", "-1", "-0", "1e9", "999999999", "99999999", "", " ", "abc", "1.5", "+3", "0x10",
    "nan", "inf", "-inf", "1e308", "1e-300", "--1", "1,5", "\x00\x00\x00", "١٢٣", "½",
    "0.0", "-1e-9", "   7 7 ", "2147483648", "-2147483649", "1_000",
]

HOSTILE_LABELS = [
    "../../x", "..", ".", "/etc/passwd", "<script>", "<script>alert(1)</script>"[:16],
    "a/b\\c", "C:\\evil", "x;rm -rf ~", "$(reboot)", "`id`", "%s%s%n", "{0}{1}", "[/bold]",
    "[red]x[/red]", "[link=x]y", "\x1b[31mRED", "\x07\x08\x7f", "tab\there", "new\nline",
    "cr\rreturn", "-", "", "   ", "EDF Annotations", "CON", "nul", "x" * 16, "'\"quote",
    "&amp;&lt;", "FP1-F7", "fp1-f7.", "\x01\x02\x03", "..\\..\\x",
]
NON_ASCII_LABELS = ["Fp1–F7", "Ω-Ω", "\xff\xfe", "日本", "é"]


def pad(text: str | bytes, width: int) -> bytes:
    raw = text.encode("latin-1", "replace") if isinstance(text, str) else text
    return raw[:width].ljust(width, b" ")


def header_info(buf: bytes) -> dict:
    """ns, header size and record bytes of a valid EDF (for offsets)."""
    ns = int(buf[252:256].decode().strip())
    samples = [int(buf[256 + 216 * ns + 8 * i: 256 + 216 * ns + 8 * (i + 1)].decode().strip()) for i in range(ns)]
    return {"ns": ns, "header_bytes": 256 * (ns + 1), "samples": samples, "record_bytes": 2 * sum(samples),
            "n_records": int(buf[236:244].decode().strip())}


def set_fixed(buf: bytes, name: str, value: str | bytes) -> bytes:
    off, width = FIXED[name]
    return buf[:off] + pad(value, width) + buf[off + width:]


def set_signal(buf: bytes, name: str, index: int, value: str | bytes) -> bytes:
    ns = header_info(buf)["ns"]
    base, width = SIGNAL[name]
    off = 256 + base * ns + width * index
    return buf[:off] + pad(value, width) + buf[off + width:]


def set_labels(buf: bytes, labels: list[str | bytes]) -> bytes:
    for i, lab in enumerate(labels):
        buf = set_signal(buf, "label", i, lab)
    return buf


def set_data(buf: bytes, values: np.ndarray) -> bytes:
    """Replace every data sample by ``values`` (int16, cycled to the data length)."""
    h = header_info(buf)
    n = (len(buf) - h["header_bytes"]) // 2
    data = np.resize(np.asarray(values, dtype="<i2"), n)
    return buf[: h["header_bytes"]] + data.tobytes()


def truncations(buf: bytes, rng: np.random.Generator, n: int) -> list[tuple[str, bytes]]:
    """``n`` prefixes of ``buf`` cut at random offsets (header and data regions both hit)."""
    h = header_info(buf)
    cuts = set(rng.integers(0, h["header_bytes"] + 1, size=n // 2).tolist())
    cuts |= set(rng.integers(h["header_bytes"], len(buf), size=n - len(cuts)).tolist())
    cuts |= {0, 1, 255, 256, h["header_bytes"] - 1, h["header_bytes"], len(buf) - 1}
    return [(f"truncate@{c}", buf[:c]) for c in sorted(cuts)]


def header_mutations(buf: bytes) -> list[tuple[str, bytes]]:
    """Every listed bad value in every numeric field, plus structural oddities."""
    h = header_info(buf)
    ns = h["ns"]
    out: list[tuple[str, bytes]] = []
    for field in ("n_records", "duration", "ns", "header_bytes"):
        for v in BAD_NUMBERS:
            out.append((f"{field}={v!r}", set_fixed(buf, field, v)))
    out.append(("ns=ns+1", set_fixed(buf, "ns", str(ns + 1))))
    out.append(("ns=ns-1", set_fixed(buf, "ns", str(ns - 1))))
    out.append(("n_records=1e9-declared", set_fixed(buf, "n_records", "99999999")))
    out.append(("n_records+1", set_fixed(buf, "n_records", str(h["n_records"] + 1))))
    for v in ("1", "0       ", "0 ", "00000000", "\x000000000", "EDF", "\xff" * 8, "BIOSEMI"):
        out.append((f"version={v!r}", set_fixed(buf, "version", v)))
    for v in ("99.99.99", "aa.bb.cc", "00.00.00", "31.02.99", "", "\xff\xff", "01-01-01"):
        out.append((f"startdate={v!r}", set_fixed(buf, "startdate", v)))
    for v in ("25.61.61", "xx.yy.zz", "", "-1.-1.-1"):
        out.append((f"starttime={v!r}", set_fixed(buf, "starttime", v)))
    for v in ("EDF+C", "EDF+D", "EDF+X", "\xff" * 44):
        out.append((f"reserved={v!r}", set_fixed(buf, "reserved", v)))
    for v in ("\xff\xfe non-ascii patient", "\x1b[2J\x1b[H", "<script>alert(1)</script>"):
        out.append((f"patient={v!r}", set_fixed(buf, "patient", v)))
    for field in ("samples", "physmin", "physmax", "digmin", "digmax"):
        for v in BAD_NUMBERS:
            out.append((f"{field}[0]={v!r}", set_signal(buf, field, 0, v)))
    # zero-width ranges, inverted ranges, digital range beyond 16 bits
    out.append(("physmin=physmax", set_signal(set_signal(buf, "physmin", 0, "100"), "physmax", 0, "100")))
    out.append(("digmin=digmax", set_signal(set_signal(buf, "digmin", 0, "5"), "digmax", 0, "5")))
    out.append(("phys inverted", set_signal(set_signal(buf, "physmin", 0, "800"), "physmax", 0, "-800")))
    out.append(("dig inverted", set_signal(set_signal(buf, "digmin", 0, "32767"), "digmax", 0, "-32768")))
    out.append(("dig 32-bit", set_signal(set_signal(buf, "digmin", 0, "-99999999"), "digmax", 0, "99999999")))
    for i in range(ns):
        out.append((f"samples[{i}]*2", set_signal(buf, "samples", i, str(2 * h["samples"][i]))))
    # size mismatches: garbage appended, a byte short, header only
    out.append(("appended garbage", buf + b"\xde\xad" * 1000))
    out.append(("odd byte appended", buf + b"\x01"))
    out.append(("header only", buf[: h["header_bytes"]]))
    out.append(("empty", b""))
    out.append(("not edf text", b"hello, this is not an EDF file\n" * 20))
    out.append(("zip magic", b"PK\x03\x04" + b"\x00" * 600))
    return out


def label_mutations(buf: bytes) -> list[tuple[str, bytes]]:
    """One hostile label per file (first signal), plus all-same and all-hostile files."""
    ns = header_info(buf)["ns"]
    out = [(f"label={lab!r}", set_labels(buf, [lab])) for lab in HOSTILE_LABELS + NON_ASCII_LABELS]
    out.append(("all labels equal", set_labels(buf, ["FP1-F7"] * ns)))
    out.append(("all labels dummy", set_labels(buf, ["-"] * ns)))
    out.append(("all labels empty", set_labels(buf, [""] * ns)))
    out.append(("all labels hostile", set_labels(buf, HOSTILE_LABELS[:ns])))
    return out


def byte_flips(buf: bytes, rng: np.random.Generator, n: int, *, region: int | None = None) -> list[tuple[str, bytes]]:
    """``n`` copies with 1-8 random bytes overwritten, in the header (default) or anywhere."""
    limit = header_info(buf)["header_bytes"] if region is None else region
    out = []
    for k in range(n):
        b = bytearray(buf)
        pos = rng.integers(0, min(limit, len(buf)), size=int(rng.integers(1, 9)))
        for p in pos:
            b[int(p)] = int(rng.integers(0, 256))
        out.append((f"flip#{k}@{','.join(map(str, sorted(pos.tolist())))}", bytes(b)))
    return out


def data_mutations(buf: bytes) -> list[tuple[str, bytes]]:
    """Valid headers with hostile samples: constant, digital extremes, square waves at full scale."""
    return [
        ("all zero", set_data(buf, np.zeros(1))),
        ("all digital min", set_data(buf, np.array([-32768]))),
        ("all digital max", set_data(buf, np.array([32767]))),
        ("alternating extremes", set_data(buf, np.array([-32768, 32767]))),
        ("full-scale square", set_data(buf, np.repeat(np.array([-32768, 32767]), 97))),
        ("single spike", set_data(buf, np.r_[np.zeros(5000), 32767])),
    ]


def single_sample_edf() -> bytes:
    """A valid EDF holding one signal with one sample (one record of 1 s at 1 Hz)."""
    fixed = (pad("0", 8) + pad("X X X X", 80) + pad("Startdate X X X X", 80) + pad("01.01.00", 8)
             + pad("00.00.00", 8) + pad("512", 8) + pad("", 44) + pad("1", 8) + pad("1", 8) + pad("1", 4))
    sig = (pad("FP1-F7", 16) + pad("", 80) + pad("uV", 8) + pad("-800", 8) + pad("800", 8)
           + pad("-32768", 8) + pad("32767", 8) + pad("", 80) + pad("1", 8) + pad("", 32))
    return fixed + sig + np.array([123], dtype="<i2").tobytes()


# ---- CHB-MIT summaries and WFDB .seizures files -----------------------------------------

def summary_mutations(text: str, rng: np.random.Generator, n_random: int) -> list[tuple[str, bytes]]:
    """Malformed versions of a CHB-MIT summary (as bytes)."""
    lines = text.splitlines()
    out: list[tuple[str, bytes]] = []

    def enc(s: str) -> bytes:
        return s.encode("utf-8", "surrogatepass")

    drop_end = [ln for ln in lines if "End Time" not in ln or "File" in ln]
    out.append(("no seizure end lines", enc("\n".join(drop_end))))
    drop_start = [ln for ln in lines if "Start Time" not in ln or "File" in ln]
    out.append(("no seizure start lines", enc("\n".join(drop_start))))
    for old, new in (("Seizure Start Time: ", "Seizure Start Time: -"), ("Seizure End Time: ", "Seizure End Time: -"),
                     ("Seizure Start Time: ", "Seizure Start Time: 9" + "9" * 400),
                     ("Seizure End Time: ", "Seizure End Time: 9" + "9" * 400),
                     ("seconds", "minutes"), ("Seizure Start Time: ", "Seizure Start Time: x"),
                     ("Seizure Start Time: ", "Seizure Start Time: 99999"),
                     ("File Start Time: ", "File Start Time: 99:99:99"), ("File End Time: ", "File End Time: 1:2"),
                     ("File Name: ", "File Name:"), ("File Name: ", "File Name: ../../"),
                     ("Channel ", "Channel x"), ("256 Hz", "-256 Hz"), ("256 Hz", "1e999 Hz"),
                     ("256 Hz", "... Hz"), (": ", ":"), ("\n", "\r\n"), ("\n", "\r"), ("File Name", "FILE NAME"),
                     ("Seizure Start Time", "Seizure 1 Start Time"), ("Seizure End Time", "Seizure 9 End Time")):
        out.append((f"replace {old!r}->{new[:24]!r}", enc(text.replace(old, new))))
    # seizure start and end swapped (end before start)
    swapped = text.replace("Seizure Start Time", "@@").replace("Seizure End Time", "Seizure Start Time").replace("@@", "Seizure End Time")
    out.append(("start/end swapped", enc(swapped)))
    out.append(("BOM", b"\xef\xbb\xbf" + enc(text)))
    out.append(("utf-16", text.encode("utf-16")))
    out.append(("latin-1 bytes", enc(text).replace(b"Channel", b"Ch\xe9nnel")))
    out.append(("NUL bytes", enc(text).replace(b"\n", b"\x00\n", 5)))
    out.append(("empty", b""))
    out.append(("only stars", b"*" * 4000))
    out.append(("binary", bytes(rng.integers(0, 256, 3000, dtype=np.uint8))))
    out.append(("html", b"<html><script>alert(1)</script></html>"))
    out.append(("huge line", b"File Name: " + b"A" * 200_000 + b"\n"))
    out.append(("many seizures", enc("File Name: chb05_06.edf\n" + "".join(
        f"Seizure Start Time: {i} seconds\nSeizure End Time: {i + 1} seconds\n" for i in range(0, 20000, 2)))))
    out.append(("duplicate file block", enc(text + "\n" + text)))
    for k in range(n_random):  # delete / duplicate random lines
        idx = sorted(rng.choice(len(lines), size=int(rng.integers(1, 6)), replace=False).tolist())
        mode = k % 3
        if mode == 0:
            new = [ln for i, ln in enumerate(lines) if i not in idx]
        elif mode == 1:
            new = [ln + ("\n" + ln if i in idx else "") for i, ln in enumerate(lines)]
        else:
            new = [ln[: int(rng.integers(0, len(ln) + 1))] if i in idx else ln for i, ln in enumerate(lines)]
        out.append((f"lines {mode} {idx}", enc("\n".join(new))))
    return out


def seizures_mutations(raw: bytes, rng: np.random.Generator, n_random: int) -> list[tuple[str, bytes]]:
    """Malformed WFDB ``.seizures`` annotation files."""
    out = [("empty", b""), ("one byte", raw[:1]), ("text", b"Seizure at 2996 s\n"),
           ("zeros", b"\x00" * 64), ("ff", b"\xff" * 64), ("doubled", raw + raw)]
    out += [(f"truncate@{c}", raw[:c]) for c in range(2, len(raw), 5)]
    for k in range(n_random):
        b = bytearray(raw)
        for p in rng.integers(0, len(raw), size=int(rng.integers(1, 5))):
            b[int(p)] = int(rng.integers(0, 256))
        out.append((f"flip#{k}", bytes(b)))
    out.append(("random", bytes(rng.integers(0, 256, 200, dtype=np.uint8))))
    return out


def write_inputs(folder: Path, files: dict[str, bytes]) -> dict[str, Path]:
    folder.mkdir(parents=True, exist_ok=True)
    paths = {}
    for name, data in files.items():
        p = folder / name
        p.write_bytes(data)
        paths[name] = p
    return paths


# ---- valid seed recordings --------------------------------------------------------------

_SEED_SPECS = {  # name -> (n_channels, sfreq [Hz], seconds, seed)
    "small": (3, 64.0, 8.0, 0),      # cheap to parse: most header mutations
    "long": (2, 8.0, 3600.0, 0),     # 1 h, so CHB-MIT seizure times fit (summaries, .seizures)
    "data": (2, 256.0, 120.0, 1),    # long enough for the identify window (data-level hostility)
}
_SEED_CACHE: dict[str, bytes] = {}


def seed_edf(kind: str) -> bytes:
    """Bytes of a valid synthetic EDF (written once with eegctl's writer, then cached)."""
    if kind not in _SEED_CACHE:
        import tempfile

        from eegctl.io.edf_write import write_edf

        n_ch, sfreq, seconds, seed = _SEED_SPECS[kind]
        rng = np.random.default_rng(seed)
        n = int(round(sfreq * seconds))
        t = np.arange(n) / sfreq
        data = 50.0 * (np.sin(2 * np.pi * 3 * t)[:, None] + 0.5 * rng.standard_normal((n, n_ch)))
        labels = ["FP1-F7", "F7-T7", "T7-P7", "P7-O1"][:n_ch]
        with tempfile.TemporaryDirectory() as tmp:
            _SEED_CACHE[kind] = write_edf(Path(tmp) / f"{kind}.edf", data, sfreq, labels).read_bytes()
    return _SEED_CACHE[kind]
