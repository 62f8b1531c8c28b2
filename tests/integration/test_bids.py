"""BIDS datasets built from the shared recordings with mne-bids ``write_raw_bids`` and a
hand-written ``events.tsv``: discovery, seizures from events.tsv, identifiers, batch."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest

from eegctl.errors import InputError
from eegctl.io import describe_recording, read_info
from eegctl.io.bids import bids_recordings
from tests.helpers import shared_file

ONSET = 200.0  # the hand-written seizure (the EDF's own annotation says 163.39 s)
EVENTS = ("onset\tduration\teventType\tconfidence\tchannels\n"
          "0.0\t200.0\tbckg\tn/a\tn/a\n"
          f"{ONSET}\t60.0\tsz_foc_ia\t0.9\tT5,Cz\n"
          "260.0\t66.0\tbckg\tn/a\tn/a\n")


def _write(root: Path, subject: str, source: Path, events: str | None = EVENTS) -> Path:
    import mne
    import mne_bids

    raw = mne.io.read_raw_edf(source, verbose="error")
    bp = mne_bids.BIDSPath(subject=subject, task="rest", datatype="eeg", root=root)
    mne_bids.write_raw_bids(raw, bp, verbose="error", overwrite=True)
    rec = next((root / f"sub-{subject}" / "eeg").glob("*_eeg.edf"))
    if events is not None:
        rec.with_name(rec.name.replace("_eeg.edf", "_events.tsv")).write_text(events)
    return rec


@pytest.fixture(scope="module")
def bids_root(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("bids") / "ds"
    rec = _write(root, "01", shared_file("ombao", "ombao_8ch_preictal_ictal.edf"))
    (root / "participants.tsv").write_text("participant_id\tage\tsex\nsub-01\t42\tF\n")
    # copies under sourcedata/ and derivatives/ must not be run
    for skip in ("sourcedata/sub-01/eeg", "derivatives/other/sub-01/eeg"):
        (root / skip).mkdir(parents=True)
        (root / skip / rec.name).write_bytes(rec.read_bytes())
    return root


def test_discovery_skips_sourcedata_and_derivatives(bids_root):
    found = bids_recordings(bids_root)
    assert [p.relative_to(bids_root).as_posix() for p in found] == ["sub-01/eeg/sub-01_task-rest_eeg.edf"]


def test_info_shows_the_seizure_from_events_tsv(bids_root, run_cli):
    rec = bids_recordings(bids_root)[0]
    for target in (rec, bids_root, bids_root / "sub-01"):  # a recording, the root, a folder inside
        desc = describe_recording(target)
        assert desc["seizures"] == [{"start_s": ONSET, "stop_s": ONSET + 60.0, "source": "bids events.tsv",
                                     "channels": ["T5", "Cz"], "confidence": 0.9, "label": "sz_foc_ia"}]
    code, out, err = run_cli("info", bids_root)
    assert code == 0, err
    assert "bids events.tsv (channels: T5, Cz)" in out and "200" in out


def test_participant_identifiers_hidden_by_default(bids_root, run_cli):
    rec = bids_recordings(bids_root)[0]
    code, out, _ = run_cli("info", rec, "--json")
    assert code == 0 and "identifiers" not in json.loads(out) and '"42"' not in out
    assert read_info(rec).identifiers["participant"] == {"age": "42", "sex": "F"}
    code, out, _ = run_cli("info", rec, "--json", "--show-identifiers")
    assert json.loads(out)["identifiers"]["participant"] == {"age": "42", "sex": "F"}


def test_a_folder_with_several_recordings_needs_batch(tmp_path):
    root = tmp_path / "ds2"
    _write(root, "01", shared_file("eegmmidb", "S001R03.edf"), events=None)
    _write(root, "02", shared_file("eegmmidb", "S001R03.edf"), events=None)
    with pytest.raises(InputError, match="holds 2 EEG recordings"):
        read_info(root)
    assert read_info(root / "sub-02").path.name == "sub-02_task-rest_eeg.edf"


def test_events_tsv_with_trial_type_and_errors(tmp_path):
    root = tmp_path / "ds3"
    rec = _write(root, "01", shared_file("eegmmidb", "S001R03.edf"),
                 events="onset\tduration\ttrial_type\n10.5\t4.0\tsz\n50\t2\tT1\n")
    (s,) = describe_recording(rec)["seizures"]
    assert (s["start_s"], s["stop_s"], s["source"]) == (10.5, 14.5, "bids events.tsv")
    rec.with_name("sub-01_task-rest_events.tsv").write_text("onset\tduration\ttrial_type\nsoon\t4.0\tsz\n")
    with pytest.raises(InputError, match="not a number"):
        describe_recording(rec)
    rec.with_name("sub-01_task-rest_events.tsv").write_text("onset\tduration\ttrial_type\n500\t4.0\tsz\n")
    with pytest.raises(InputError, match="beyond the end"):
        describe_recording(rec)
    # background only: authoritative, no seizure (the EDF+ annotations are not consulted)
    rec.with_name("sub-01_task-rest_events.tsv").write_text("onset\tduration\teventType\n0\t125\tbckg\n")
    assert describe_recording(rec)["seizures"] == []


def test_batch_bids_root_with_regimes(bids_root, tmp_path, run_cli):
    out = tmp_path / "out"
    before = sorted(p.relative_to(bids_root) for p in bids_root.rglob("*"))
    code, stdout, err = run_cli("batch", bids_root, "--regimes", "-c", "T5", "-c", "Cz", "--workers", "1",
                                "--out", out, "--no-report")
    assert code == 0, err
    from eegctl.pipeline.batch_rows import read_batch_results

    rows = read_batch_results(out)
    assert set(rows["recording_name"]) == {"sub-01_task-rest_eeg.edf"}
    assert not rows["recording"].str.contains("sourcedata|derivatives").any()
    ictal = rows[rows["regime"] == "ictal"]
    assert sorted(ictal["channel"]) == ["Cz", "T5"]
    assert (ictal["onset_s"] == ONSET).all()
    assert "skipped" not in ictal or ictal["skipped"].isna().all()
    assert isinstance(rows, pd.DataFrame)
    assert sorted(p.relative_to(bids_root) for p in bids_root.rglob("*")) == before  # nothing written into the input
