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
