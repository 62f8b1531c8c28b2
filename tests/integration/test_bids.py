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


# --------------------------------------------------------------------------- --bids-derivatives
def _description(out: Path) -> dict:
    return json.loads((out / "dataset_description.json").read_text())


def test_identify_bids_derivatives_layout(bids_root, tmp_path, run_cli):
    from eegctl.results import load, load_arrays

    out = tmp_path / "deriv"
    before = sorted(p.relative_to(bids_root) for p in bids_root.rglob("*"))
    code, stdout, err = run_cli("identify", bids_root / "sub-01", "-c", "T5", "--bids-derivatives", "--out", out)
    assert code == 0, err
    desc = _description(out)
    assert desc["DatasetType"] == "derivative"
    assert desc["GeneratedBy"][0]["Name"] == "eegctl" and desc["GeneratedBy"][0]["Version"]
    folder = out / "sub-01" / "eeg"
    names = sorted(p.name for p in folder.iterdir())
    stems = {n.rsplit("_", 1)[0] for n in names}
    assert len(stems) == 1, names  # one run: one set of entities, one desc
    (stem,) = stems
    assert stem.startswith("sub-01_task-rest_desc-identify"), stem
    assert {f"{stem}_report.html", f"{stem}_sde.json", f"{stem}_sde.npz", f"{stem}_models.csv",
            f"{stem}_seriesT5.csv"} <= set(names)
    assert all(n.endswith(".csv") for n in set(names) - {f"{stem}_report.html", f"{stem}_sde.json", f"{stem}_sde.npz"})
    page = (folder / f"{stem}_report.html").read_text()
    for linked in (f"{stem}_sde.json", f"{stem}_sde.npz", f"{stem}_models.csv", f"{stem}_seriesT5.csv"):
        assert f'href="{linked}"' in page, linked  # the report links its files by their BIDS names
    result = load(folder / f"{stem}_sde.json")
    assert list(result.channels) == ["T5"]
    assert load_arrays(folder / f"{stem}_sde.json")  # the arrays are found beside the BIDS-named result
    assert not (out / "sub-01_task-rest_eeg").exists()  # nothing in the plain layout
    # the report command re-renders the BIDS-named result (with its arrays)
    code, _, err = run_cli("report", folder / f"{stem}_sde.json", "--out", tmp_path / "again.html")
    assert code == 0, err
    assert sorted(p.relative_to(bids_root) for p in bids_root.rglob("*")) == before  # nothing written into the input
    # the BIDS validator's naming rule for derivatives: every file name is entity-value pairs and a suffix
    import re

    pair = r"[a-z]+-[0-9A-Za-z]+"
    for n in names:
        assert re.fullmatch(rf"{pair}(_{pair})*_[0-9A-Za-z]+\.[a-z]+", n), n


def test_bids_derivatives_never_write_into_the_input(bids_root, tmp_path, run_cli):
    inside = bids_root / "derivatives" / "eegctl"
    code, _, err = run_cli("identify", bids_root / "sub-01", "-c", "T5", "--bids-derivatives", "--out", inside)
    assert code == 2 and "inside the input BIDS dataset" in err and err.count("\n") == 1, err
    assert not inside.exists()
    raw = tmp_path / "raw"  # a folder holding a raw dataset is not a derivatives folder
    raw.mkdir()
    (raw / "dataset_description.json").write_text('{"Name": "x", "BIDSVersion": "1.8.0", "DatasetType": "raw"}')
    code, _, err = run_cli("identify", bids_root / "sub-01", "-c", "T5", "--bids-derivatives", "--out", raw)
    assert code == 2 and "not a BIDS derivative" in err, err
    assert sorted(p.name for p in raw.iterdir()) == ["dataset_description.json"]


def test_bids_derivatives_need_a_bids_recording(tmp_path, run_cli):
    code, _, err = run_cli("identify", shared_file("eegmmidb", "S001R03.edf"), "-c", "Fc5.", "--bids-derivatives",
                           "--out", tmp_path / "o")
    assert code == 2 and "needs a BIDS recording" in err and err.count("\n") == 1, err
    assert not (tmp_path / "o").exists() or not any((tmp_path / "o").rglob("*.json"))


def test_batch_bids_derivatives_layout_and_resume(bids_root, tmp_path, run_cli):
    from eegctl.pipeline.batch_rows import read_batch_results

    out = tmp_path / "deriv"
    args = ("batch", bids_root, "-c", "T5", "--workers", "1", "--out", out, "--bids-derivatives")
    code, stdout, err = run_cli(*args)
    assert code == 0, err
    assert _description(out)["DatasetType"] == "derivative"
    (rows_file,) = (out / "sub-01" / "eeg").glob("*_sde.parquet")
    assert rows_file.name.startswith("sub-01_task-rest_desc-batch")
    rows = read_batch_results(out)
    assert list(rows["channel"]) == ["T5"] and set(rows["recording_name"]) == {"sub-01_task-rest_eeg.edf"}
    (report,) = out.glob("batch*/report.html")  # the cohort files stay in the batch folder
    from eegctl.report.batch import load_rows
    from eegctl.results import load

    assert list(load_rows(report.parent, load(report.parent))["channel"]) == ["T5"]  # the cohort report finds the rows
    code, stdout, err = run_cli(*args)  # a rerun resumes: the recording is reused, not recomputed
    assert code == 0 and "1 skipped" in stdout, stdout + err
