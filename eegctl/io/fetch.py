"""Download public recordings with pooch, every file verified against the database's checksums.

``fetch("chbmit", ["chb01_03"], out="data")`` downloads ``chb01/chb01_03.edf`` (and its
``.seizures`` file) from PhysioNet into ``data/chb01/``. The database's folder URL
(``base_url``) holds ``SHA256SUMS.txt``; relative paths below it are the database's own, so a
mirror only has to copy the folder.

Trust: a checksum list fetched from the same server only guards against corruption, so the
sha256 of each supported version's ``SHA256SUMS.txt`` is pinned here (:data:`DATASETS`) and a
list that does not match the pin is refused. For EEGMMIDB the per-file sha256 list MNE ships
for ``mne.datasets.eegbci`` (``mne/data/eegbci_checksums.txt``, installed from the package
index, not from the download server) is the trusted list instead, so nothing is read from the
server before the files themselves. ``sha256sums`` gives a local list instead (for a private
mirror); it is trusted as given.

- Every file is verified (by pooch) against its listed sha256; a mismatch deletes the file and
  is an error.
- Paths that would land outside ``out`` are refused.
- A file already present with the right sha256 is skipped.
- An interrupted download resumes where it stopped when the server honours HTTP ranges (it
  restarts otherwise): the bytes so far are kept in ``<file>.part``.
"""

from __future__ import annotations

import hashlib
import logging
import os
import re
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from eegctl.errors import InputError

__all__ = ["Dataset", "DATASETS", "FetchResult", "parse_sha256sums", "resolve_records", "fetch"]

logger = logging.getLogger("eegctl")

Progress = Callable[[str, int, int | None], None]  # (relative path, bytes so far, total or None)


@dataclass(frozen=True)
class Dataset:
    """A public database eegctl can fetch: its folder URL and where its trusted checksums come
    from: the pinned sha256 of its ``SHA256SUMS.txt``, or a per-file list shipped in a package
    (``packaged_sums``: (package, resource) of a ``path  sha256`` registry, as pooch writes them)."""

    name: str
    base_url: str
    sums_sha256: str | None
    record_pattern: str
    patient_pattern: str
    packaged_sums: tuple[str, str] | None = None


DATASETS = {
    "chbmit": Dataset(
        "chbmit", "https://physionet.org/files/chbmit/1.0.0/",
        "f1698efeb9fef887e55cedf6eda13386d9a888db663aec48b2aa194b7b753d2b",
        record_pattern=r"^(chb\d+)_\w+$", patient_pattern=r"^chb\d+$",
    ),
    "eegmmidb": Dataset(
        "eegmmidb", "https://physionet.org/files/eegmmidb/1.0.0/", None,
        record_pattern=r"^(S\d{3})R\d{2}$", patient_pattern=r"^S\d{3}$",
        packaged_sums=("mne", "data/eegbci_checksums.txt"),
    ),
}
SUMS_NAME = "SHA256SUMS.txt"
MAX_SUMS_BYTES = 16 * 2**20
_HEX = re.compile(r"^[0-9a-f]{64}$")
_CHUNK = 1 << 16
_ATTEMPTS = 5
_TIMEOUT_S = 30.0


@dataclass(frozen=True)
class FetchResult:
    """What :func:`fetch` did: files downloaded now and files already verified (relative paths)."""

    out_dir: Path
    downloaded: tuple[str, ...]
    skipped: tuple[str, ...]


def parse_sha256sums(text: str, source: str) -> dict[str, str]:
    """``{relative path: sha256}`` from ``sha256sum`` output (``HASH  path`` per line)."""
    out: dict[str, str] = {}
    for lineno, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        parts = line.strip().split(None, 1)
        if len(parts) != 2 or not _HEX.match(parts[0].lower()):
            raise InputError(f"{source} line {lineno}: expected 'SHA256  path', got {line.strip()[:60]!r}.")
        out[parts[1].strip().lstrip("*")] = parts[0].lower()
    if not out:
        raise InputError(f"{source} lists no files; give the database's SHA256SUMS.txt.")
    return out


def _packaged_sums(dataset: Dataset) -> dict[str, str]:
    """The per-file sha256 list a package ships for ``dataset`` (``path  sha256`` per line)."""
    from importlib import resources

    assert dataset.packaged_sums is not None
    package, resource = dataset.packaged_sums
    source = f"{package}'s {resource}"
    try:
        text = resources.files(package).joinpath(resource).read_text(encoding="utf-8")
    except (ModuleNotFoundError, OSError) as exc:
        raise InputError(f"cannot read the checksum list {source} ({exc}); reinstall {package} or give "
                         "--sha256sums FILE.") from None
    flipped = "\n".join(" ".join(reversed(line.split())) for line in text.splitlines() if line.strip())
    return parse_sha256sums(flipped, source)


def resolve_records(dataset: Dataset, records: Sequence[str], sums: dict[str, str]) -> list[str]:
    """Relative paths of the files that ``records`` name.

    A record (``chb01_03``, ``S001R03``) gives its files (``chb01/chb01_03.edf`` and any
    annotation file named after it); a patient (``chb01``, ``S001``) every file of its folder;
    a relative path listed in the checksums itself.
    """
    if not records:
        raise InputError(f"name the records to fetch, e.g. 'eegctl fetch {dataset.name} "
                         f"{'chb01_03' if dataset.name == 'chbmit' else 'S001R03'}' (a whole database is large).")
    out: list[str] = []
    for rec in records:
        rec = rec.strip()
        if rec in sums:
            hits = [rec]
        elif re.match(dataset.patient_pattern, rec):
            hits = [p for p in sums if p.startswith(f"{rec}/")]
        elif (m := re.match(dataset.record_pattern, rec)) is not None:
            hits = [p for p in sums if p.startswith(f"{m.group(1)}/{rec}.")]
        else:
            hits = []
        if not hits:
            raise InputError(f"{rec!r} is not a record, patient or file of {dataset.name} (not in {SUMS_NAME}).")
        out.extend(h for h in sorted(hits) if h not in out)
    return out


def _target(out: Path, rel: str) -> Path:
    if os.path.isabs(rel) or "\\" in rel or any(part in ("..", "") for part in rel.split("/")):
        raise InputError(f"refusing {rel!r}: the path would land outside the output folder {out}.")
    target = (out / rel).resolve()
    if out not in target.parents:
        raise InputError(f"refusing {rel!r}: the path would land outside the output folder {out}.")
    return target


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        while block := fh.read(1 << 20):
            h.update(block)
    return h.hexdigest()


class _ResumingDownloader:
    """A pooch downloader that keeps partial bytes in ``<target>.part`` and resumes them with
    an HTTP ``Range`` request (restarting when the server answers with the whole file)."""

    def __init__(self, target: Path, rel: str, progress: Progress | None) -> None:
        self.part = target.with_name(target.name + ".part")
        self.rel = rel
        self.progress = progress

    def __call__(self, url: str, output_file: Any, pooch: Any, check_only: bool = False) -> bool | None:
        import requests

        if check_only:
            return True
        for attempt in range(_ATTEMPTS):
            have = self.part.stat().st_size if self.part.exists() else 0
            headers = {"Range": f"bytes={have}-"} if have else {}
            try:
                with requests.get(url, headers=headers, stream=True, timeout=_TIMEOUT_S) as resp:
                    if resp.status_code == 416 and have:  # nothing left to send
                        break
                    if resp.status_code == 404:
                        raise InputError(f"{self.rel}: not found at {url} (HTTP 404); check --base-url.")
                    resp.raise_for_status()
                    mode = "ab" if resp.status_code == 206 and have else "wb"
                    done = have if mode == "ab" else 0
                    length = resp.headers.get("Content-Length")
                    total = done + int(length) if length and length.isdigit() else None
                    with open(self.part, mode) as fh:
                        for block in resp.iter_content(_CHUNK):
                            fh.write(block)
                            done += len(block)
                            if self.progress:
                                self.progress(self.rel, done, total)
                    if total is not None and done < total:
                        raise requests.exceptions.ConnectionError(f"connection closed after {done} of {total} bytes")
                break
            except (requests.exceptions.RequestException, OSError) as exc:
                if attempt == _ATTEMPTS - 1:
                    raise InputError(f"{self.rel}: download from {url} failed after {_ATTEMPTS} attempts ({exc}); "
                                     "run the command again to resume.") from None
                logger.info("%s: %s; resuming (attempt %d)", self.rel, exc, attempt + 2)
                time.sleep(min(0.2 * (attempt + 1), 2.0))
        os.replace(self.part, output_file if isinstance(output_file, (str, os.PathLike)) else output_file.name)
        return None


def _read_sums(dataset: Dataset, base_url: str, sha256sums: str | os.PathLike | None) -> dict[str, str]:
    if sha256sums is not None:
        path = Path(sha256sums)
        if not path.is_file():
            raise InputError(f"checksum list not found: {os.fspath(path)!r}; give a SHA256SUMS.txt file.")
        if path.stat().st_size > MAX_SUMS_BYTES:
            raise InputError(f"{path.name} is too large for a checksum list ({MAX_SUMS_BYTES} bytes at most).")
        return parse_sha256sums(path.read_text(encoding="utf-8", errors="replace"), path.name)
    if dataset.sums_sha256 is None and dataset.packaged_sums is not None:
        return _packaged_sums(dataset)
    if dataset.sums_sha256 is None:
        raise InputError(f"eegctl has no pinned checksum list for {dataset.name} yet; give --sha256sums FILE "
                         f"(the database's {SUMS_NAME}, obtained from a source you trust).")
    import requests

    url = base_url + SUMS_NAME
    try:
        resp = requests.get(url, timeout=_TIMEOUT_S)
        resp.raise_for_status()
    except requests.exceptions.RequestException as exc:
        raise InputError(f"cannot download {url} ({exc}); check --base-url and the connection.") from None
    body = resp.content[: MAX_SUMS_BYTES + 1]
    digest = hashlib.sha256(body).hexdigest()
    if digest != dataset.sums_sha256:
        raise InputError(f"{url} does not match the checksum list eegctl pins for {dataset.name} (sha256 "
                         f"{digest[:12]}..., expected {dataset.sums_sha256[:12]}...); refusing it. For a private "
                         "mirror give --sha256sums FILE.")
    return parse_sha256sums(body.decode("utf-8", errors="replace"), SUMS_NAME)


def fetch(
    dataset: str,
    records: Sequence[str],
    *,
    out: str | os.PathLike = "data",
    base_url: str | None = None,
    sha256sums: str | os.PathLike | None = None,
    progress: Progress | None = None,
) -> FetchResult:
    """Download and verify the files of ``records`` of ``dataset`` into ``out``.

    Parameters
    ----------
    dataset : {"chbmit", "eegmmidb"}
    records : records (``chb01_03``), patients (``chb01``) or relative paths of the database.
    out : output folder (files keep the database's relative paths below it).
    base_url : URL of the database's folder (default: its PhysioNet folder).
    sha256sums : a local checksum list to use instead of the pinned server list.
    progress : callable(relative path, bytes so far, total bytes or None), optional.

    Raises
    ------
    InputError
        An unknown dataset or record, a checksum list that does not match the pin, a path
        outside ``out``, a file whose sha256 differs from the list (deleted), a failed download.
    """
    import pooch

    if dataset not in DATASETS:
        from eegctl.errors import suggest

        raise InputError(f"unknown dataset {dataset!r}; choose one of {', '.join(DATASETS)}." + suggest(dataset, list(DATASETS)))
    ds = DATASETS[dataset]
    url = (base_url or ds.base_url).rstrip("/") + "/"
    if not re.match(r"^https?://", url):
        raise InputError(f"--base-url must be an http(s) URL of the database's folder, got {url!r}.")
    root = Path(out).resolve()
    if root.exists() and not root.is_dir():
        raise InputError(f"--out {os.fspath(out)!r} is a file; give a folder.")
    sums = _read_sums(ds, url, sha256sums)
    rels = resolve_records(ds, records, sums)
    targets = {rel: _target(root, rel) for rel in rels}
    pooch.get_logger().setLevel(logging.WARNING)
    downloaded, skipped = [], []
    for rel, target in targets.items():
        if target.is_file() and _sha256(target) == sums[rel]:
            skipped.append(rel)
            continue
        target.parent.mkdir(parents=True, exist_ok=True)
        try:
            pooch.retrieve(url + rel, known_hash=f"sha256:{sums[rel]}", fname=target.name, path=target.parent,
                           downloader=_ResumingDownloader(target, rel, progress), progressbar=False)
        except InputError:
            raise
        except ValueError as exc:  # pooch: the sha256 does not match (its temporary file is deleted)
            if target.is_file() and _sha256(target) != sums[rel]:
                target.unlink()
            raise InputError(f"{rel}: the downloaded file does not match its sha256 in {SUMS_NAME}; it was "
                             f"deleted ({' '.join(str(exc).split())[:160]}).") from None
        downloaded.append(rel)
    return FetchResult(out_dir=root, downloaded=tuple(downloaded), skipped=tuple(skipped))
