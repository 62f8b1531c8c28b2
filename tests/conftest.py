"""Shared fixtures. Real recordings are read in place from ../shared/data (never copied)."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.helpers import shared_file


@pytest.fixture
def chb01_excerpt() -> Path:
    return shared_file("chbmit", "chb01_03_NonSeizure.edf")


@pytest.fixture
def chb05_summary() -> Path:
    return shared_file("chbmit", "chb05-summary.txt")


@pytest.fixture
def eegmmidb_s001() -> Path:
    return shared_file("eegmmidb", "S001R03.edf")


@pytest.fixture
def run_cli(capsys):
    """Run the CLI in-process: returns (exit_code, stdout, stderr)."""
    from eegctl.cli.main import main

    def _run(*args: str):
        code = main([str(a) for a in args])
        out = capsys.readouterr()
        return code, out.out, out.err

    return _run


@pytest.fixture(scope="session")
def sample_edf() -> Path:
    """The bundled synthetic sample recording (data/chb00_01.edf, committed)."""
    path = Path(__file__).resolve().parents[1] / "data" / "chb00_01.edf"
    assert path.is_file(), "data/chb00_01.edf is missing: run 'eegctl sample-data --out data'"
    return path


@pytest.fixture
def make_edf(tmp_path):
    """Write a small EDF: make_edf(name, data_uv (n, ch), ch_names, sfreq=256) -> Path."""
    from eegctl.io.edf_write import write_edf

    def _make(name: str, data_uv, ch_names, sfreq: float = 256.0, **kw) -> Path:
        return write_edf(tmp_path / name, data_uv, sfreq, ch_names, **kw)

    return _make
