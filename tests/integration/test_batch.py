"""eegctl batch on a LocalCluster of 2 workers: rows, failures, cohort report, CLI in-process."""

from __future__ import annotations

import datetime as dt
import importlib
import json
import logging
import time
import warnings
from contextlib import contextmanager
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
import psutil
import pytest

from eegctl.errors import InputError
from eegctl.io.edf_write import SummaryEntry, write_chbmit_summary, write_edf
from eegctl.pipeline.batch import batch_folder, run_batch
from eegctl.pipeline.batch_inputs import expand_inputs
from eegctl.pipeline.batch_rows import config_hash, read_manifest
from eegctl.pipeline.identify import load_eeg_config, run_identify
from eegctl.report.render import render_result
from eegctl.results import load
from eegctl.results.batch import BatchResult, Counts, identify_rows
from eegctl.results.identify import RegimeFits
from eegctl.simulate.eeg_model import generate_sample
from tests.helpers import ROOT

CHANNELS = ["FP1-F7", "F7-T7"]
V1 = Path(__file__).resolve().parents[1] / "fixtures" / "v1"
#: Cheaper identification settings (these tests check the batch machinery, not the science).
FAST = {"n_alphas": 20, "cv": 3, "diagnostic_paths": 5}


def make_cohort(folder: Path, n: int = 3, duration_s: float = 60.0, corrupt: bool = True) -> list[Path]:
    """``n`` generated CHB-MIT-like recordings (seeds 100..) + their summary (+ one corrupt file)."""
    folder.mkdir(parents=True, exist_ok=True)
    entries, paths = [], []
    for i in range(n):
        data, names, meta = generate_sample(seed=100 + i, duration_s=duration_s)
        name = f"chb98_{i + 1:02d}.edf"
        paths.append(write_edf(folder / name, data, meta["sfreq"], names))
        entries.append(SummaryEntry(name, dt.time(9, 0, 0), meta["duration_s"], ((meta["onset_s"], meta["offset_s"]),)))
    write_chbmit_summary(folder / "chb98-summary.txt", entries, sfreq=meta["sfreq"], ch_names=names)
    if corrupt:
        good = (folder / "chb98_01.edf").read_bytes()
        (folder / "chb98_99.edf").write_bytes(good[:256] + b"\x00" * 100)  # header only, truncated
    return paths


def _alive_worker(p: psutil.Process) -> bool:
    """A live child that is not multiprocessing's own helper (resource tracker / forkserver)."""
    try:
        cmd = " ".join(p.cmdline())
        return p.status() != psutil.STATUS_ZOMBIE and "resource_tracker" not in cmd and "forkserver" not in cmd
    except psutil.NoSuchProcess:
        return False


def fast_toml(folder: Path) -> Path:
    """A pipeline file with :data:`FAST` identification settings (for the CLI)."""
    path = folder / "fast.toml"
    path.write_text("[identify]\n" + "".join(f"{k} = {v}\n" for k, v in FAST.items()))
    return path


def child_processes(allowed: set[int] = frozenset()) -> list[psutil.Process]:
    """Live children of this process other than ``allowed`` pids, after a short grace period."""
    deadline = time.monotonic() + 10
    while True:
        kids = [p for p in psutil.Process().children(recursive=True) if p.pid not in allowed and _alive_worker(p)]
        if not kids or time.monotonic() > deadline:
            return kids
        time.sleep(0.2)


@pytest.fixture(scope="module")
def cohort(tmp_path_factory) -> tuple[Path, list[Path]]:
    folder = tmp_path_factory.mktemp("cohort")
    return folder, make_cohort(folder)


@contextmanager
def local_cluster(n_workers: int = 2):
    """A LocalCluster of single-threaded worker processes (eegctl imported on each), then shut down."""
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True, scheduler_kwargs={"dashboard": False},
                      silence_logs=logging.ERROR) as cluster, Client(cluster) as client:
        client.run(importlib.import_module, "eegctl.pipeline.identify")
        yield cluster.scheduler_address


@pytest.fixture(scope="module")
def scheduler():
    with local_cluster(2) as address:
        yield address


@pytest.fixture(scope="module")
def batch_run(cohort, scheduler, tmp_path_factory):
    folder, _ = cohort
    out = tmp_path_factory.mktemp("out")
    cfg = load_eeg_config(data={"identify": {"regimes": True, **FAST}})
    seen = []
    res = run_batch([folder], channels=CHANNELS, config=cfg, out=out, scheduler=scheduler, progress=lambda d, t: seen.append((d, t)))
    return res, cfg, out, seen


@pytest.mark.timeout(120)
def test_rows_for_every_good_file_and_the_corrupt_one_in_failures(cohort, batch_run):
    folder, good = cohort
    res, cfg, out, seen = batch_run
    assert res.counts == Counts(done=3, skipped=0, failed=1, total=4)
    assert res.exit_code == 1
    assert res.result.run.n_workers == 2
    assert seen[0] == (0, 4) and seen[-1] == (4, 4)
    files = sorted(res.results_dir.glob("*.parquet"))
    assert len(files) == 3
    rows = pd.read_parquet(res.results_dir)  # the folder reads as one Parquet dataset
    assert sorted(rows["recording"].unique()) == sorted(str(p.resolve()) for p in good)
    assert len(rows) == 3 * len(CHANNELS) * 3  # recording x channel x regime
    assert set(rows["regime"]) == {"window", "pre-ictal", "ictal"}
    assert {f"drift_c{k}" for k in range(4)} | {f"diffusion_c{k}" for k in range(4)} <= set(rows.columns)
    assert rows["config_hash"].unique().tolist() == [config_hash(cfg, "identify", CHANNELS)]
    failures = pd.read_csv(res.failures_path)
    assert list(failures.columns) == ["path", "error", "stage"]
    assert failures["path"].tolist() == [str((folder / "chb98_99.edf").resolve())]
    assert failures["stage"].tolist() == ["read"]
    assert "truncated" in failures["error"][0]
    manifest = read_manifest(files[0])
    assert manifest["n_rows"] == 6 and len(manifest["sha256"]) == 64


@pytest.mark.timeout(120)
def test_rows_equal_a_direct_identify_run(cohort, batch_run, tmp_path):
    """The flattened rows hold exactly what run_identify computes for that recording."""
    _, good = cohort
    res, cfg, _, _ = batch_run
    direct = run_identify(good[1], channels=CHANNELS, config=cfg, out=tmp_path, report=False).result
    rows = pd.read_parquet(res.results_dir)
    mine = rows[rows["recording"] == str(good[1].resolve())].set_index(["channel", "regime"])
    for ch in CHANNELS:
        fit = direct.channels[ch]
        np.testing.assert_allclose(mine.loc[(ch, "window"), [f"drift_c{k}" for k in range(4)]].to_numpy(float), fit.drift.coef)
        np.testing.assert_allclose(mine.loc[(ch, "window"), [f"diffusion_c{k}" for k in range(4)]].to_numpy(float), fit.diffusion.coef)
        assert mine.loc[(ch, "window"), "verdict"] == fit.diagnostics.verdict
        ictal = fit.regimes.ictal
        assert mine.loc[(ch, "ictal"), "drift_rmse_test"] == pytest.approx(ictal.drift.rmse_test)
        assert mine.loc[(ch, "pre-ictal"), "sha256"] == direct.input.sha256


@pytest.mark.timeout(120)
def test_cohort_report_and_result(batch_run):
    res, _, _, _ = batch_run
    result = json.loads(res.result_path.read_text())
    assert result["kind"] == "batch" and result["schema_version"] == 2 and result["input"] is None
    assert result["run"]["counts"]["failed"] == 1 and len(result["inputs"]) == 1
    assert [r["status"] for r in result["recordings"]].count("done") == 3
    assert load(res.result_path) == res.result  # the file reads back as the object the run returned
    html = res.report_path.read_text()
    for heading in ("Coefficient distributions across recordings", "Pre-ictal vs ictal", "Degenerate models", "Failures", "Provenance"):
        assert heading in html
    assert "chb98_99.edf" in html
    assert html.count("<img") >= 2




def test_identify_rows_keeps_skipped_channels_and_regimes():
    result = load(V1 / "identify" / "result.json")  # FP1-F7 and F8-T8 with regimes
    fp1 = result.channels["FP1-F7"]
    regimes = RegimeFits.of({"pre-ictal": fp1.regimes.pre_ictal}, {"ictal": "only 50 samples"})
    result = replace(result, channels={"FP1-F7": replace(fp1, regimes=regimes)},
                     skipped={"T8-P8-1": "duplicate of T8-P8-0"})
    rows = [r.record() for r in identify_rows(result, recording="/x/r.edf", config_hash="h")]
    by = {(r["channel"], r["regime"]): r for r in rows}
    assert set(by) == {("FP1-F7", "window"), ("FP1-F7", "pre-ictal"), ("FP1-F7", "ictal"), ("T8-P8-1", "window")}
    win = by[("FP1-F7", "window")]
    assert [win[f"drift_c{k}"] for k in range(4)] == list(fp1.drift.coef)
    assert [win[f"other_diffusion_c{k}"] for k in range(4)] == list(fp1.other.diffusion.coef)
    assert win["negative_g2_fraction"] == fp1.diagnostics.negative_g2_fraction and win["verdict"] == "usable"
    assert win["window_start_s"] == fp1.window.start_s and win["sha256"] == result.input.sha256
    assert win["recording_name"] == "r.edf" and win["config_hash"] == "h" and win["skipped"] is None
    assert by[("FP1-F7", "pre-ictal")]["drift_rmse_test"] == fp1.regimes.pre_ictal.drift.rmse_test
    assert by[("FP1-F7", "ictal")]["skipped"] == "only 50 samples" and "drift_c0" not in by[("FP1-F7", "ictal")]
    assert by[("T8-P8-1", "window")]["skipped"].startswith("duplicate")


def test_version_1_fixture_loads_and_renders(tmp_path):
    """A cohort result.json written by eegctl 0.1 (schema 1) upgrades and renders with its rows."""
    res = load(V1 / "batch" / "result.json")
    assert isinstance(res, BatchResult) and res.schema_version == 2
    assert res.run.counts == Counts(done=1, skipped=0, failed=1, total=2) and res.run.stage == "identify"
    assert [r.status for r in res.recordings] == ["done", "failed"] and res.failures[0].stage == "read"
    html = render_result(V1 / "batch" / "result.json", tmp_path / "report.html").read_text()
    for heading in ("Coefficient distributions across recordings", "Pre-ictal vs ictal", "Degenerate models", "Provenance"):
        assert heading in html
    assert "broken.edf" in html and "not an EDF file" in html and html.count("<img") >= 2


def test_config_hash_tracks_what_changes_rows():
    a = load_eeg_config()
    assert config_hash(a, "identify", None) == config_hash(load_eeg_config(), "identify", None)
    assert config_hash(a, "identify", None) != config_hash(load_eeg_config(data={"identify": {"regimes": True}}), "identify", None)
    assert config_hash(a, "identify", None) != config_hash(a, "identify", ["FP1-F7"])
    assert config_hash(a, "identify", None) != config_hash(a, "control", None)


def test_expand_inputs(cohort, tmp_path, monkeypatch):
    folder, good = cohort
    assert len(expand_inputs([folder])) == 4
    monkeypatch.chdir(folder)
    assert expand_inputs(["chb98_0*.edf", "chb98_01.edf"]) == [str(p.resolve()) for p in good]  # deduplicated
    with pytest.raises(InputError, match="not found"):
        expand_inputs([tmp_path / "nope.edf"])
    with pytest.raises(InputError, match="matches no EDF"):
        expand_inputs([str(tmp_path / "*.edf")])


@pytest.mark.timeout(120)
def test_cli_in_process(cohort, tmp_path, run_cli):
    folder, _ = cohort
    before = {p.pid for p in child_processes()}
    code, out, err = run_cli("batch", str(folder / "chb98_0*.edf"), "-c", "FP1-F7", "--workers", "2", "--out", tmp_path, "--no-report",
                          "--config", fast_toml(tmp_path))
    assert code == 0, err
    assert "3 done, 0 skipped (already done), 0 failed" in " ".join(out.split())
    batch_dir = tmp_path / batch_folder(load_eeg_config(fast_toml(tmp_path)), "identify", ["FP1-F7"])
    assert batch_dir.name.startswith("batch-") and "FP1-F7" in batch_dir.name  # not the default batch/
    assert not (batch_dir / "report.html").exists()
    assert pd.read_csv(batch_dir / "failures.csv").empty
    assert child_processes(before) == []  # the embedded cluster's workers are gone
    code, out, err = run_cli("batch", str(tmp_path / "none*.edf"), "--out", tmp_path)
    assert code == 2 and err.startswith("error:") and "matches no EDF" in err


@pytest.mark.timeout(120)
def test_stage_control(cohort, scheduler, tmp_path):
    """--stage control: one row per recording x channel; a degenerate channel model is a skipped row, not a failure."""
    _, good = cohort
    sample = ROOT / "data" / "chb00_01.edf"
    with pytest.raises(InputError, match="--channel"):
        run_batch([sample], stage="control", out=tmp_path, scheduler=scheduler)
    res = run_batch([sample, good[0]], stage="control", channels=["FP1-F7"], out=tmp_path, scheduler=scheduler)
    assert res.counts.done == 2, res.outcomes
    rows = pd.read_parquet(res.results_dir).set_index("recording_name")
    assert rows["stage"].tolist() == ["control", "control"] and set(rows["channel"]) == {"FP1-F7"}
    for name, row in rows.iterrows():
        if pd.notna(row["skipped"]):
            assert "in simulation" in row["skipped"], name  # run_control refused a degenerate model
        else:
            assert np.isfinite(row["drift_c1"]) and np.isfinite(row["control_rmse"]), name
            assert row["verdict"] not in ("collapses", "blows up")
    assert pd.isna(rows.loc["chb00_01.edf", "skipped"])  # the bundled sample's FP1-F7 model is usable


def test_task_in_process_hashes_once_and_needs_no_warning_filter(monkeypatch):
    """process_recording (the Dask task) run here: one hash of the file, rows from the typed
    result computed in memory, and no RuntimeWarning to silence on the way."""
    from eegctl.pipeline import batch

    sample = str(ROOT / "data" / "chb00_01.edf")
    hashed = []
    real = batch.file_sha256
    monkeypatch.setattr(batch, "file_sha256", lambda p: hashed.append(p) or real(p))
    cfg = load_eeg_config(data={"identify": FAST})
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        outcome, rows = batch.process_recording(sample, stage="identify", channels=["FP1-F7"], config=cfg,
                                                config_hash="h")
    assert outcome.status == "done" and outcome.error is None and len(hashed) == 1
    assert [r.regime for r in rows] == ["window"] and rows[0].sha256 == outcome.sha256
    assert not [w for w in seen if issubclass(w.category, RuntimeWarning)]
    skipped, none = batch.process_recording(sample, stage="identify", channels=["FP1-F7"], config=cfg,
                                            config_hash="h", known_sha256=outcome.sha256)
    assert skipped.status == "skipped" and none == []


def test_regimes_without_a_known_seizure_give_regime_none_and_are_not_counted(make_edf, sample_edf, tmp_path):
    """Issue 12 item 9: no onset -> no pre-ictal / ictal rows, one ``none`` row, not in the cohort counts."""
    rng = np.random.default_rng(4)
    x = np.cumsum(rng.normal(size=256 * 120)) * 0.5
    quiet = make_edf("rec_03.edf", (40 * (x - x.mean()) / x.std())[:, None], ["FP1-F7"])
    cfg = load_eeg_config(data={"identify": {"regimes": True, **FAST}})
    res = run_batch([quiet, sample_edf], channels=["FP1-F7"], config=cfg, out=tmp_path / "out", n_workers=1)
    rows = pd.read_parquet(res.results_dir)
    mine = rows[rows["recording"] == str(quiet.resolve())]
    assert sorted(mine["regime"]) == ["none", "window"]
    none = mine[mine["regime"] == "none"].iloc[0]
    assert none["skipped"] == "no seizure onset inside the window" and pd.isna(none["drift_c0"])
    ictal = rows[rows["regime"] == "ictal"]
    assert len(ictal) == 1 and ictal["onset_s"].notna().all() and ictal["skipped"].isna().all()
    html = res.report_path.read_text()
    assert "pre-ictal: 1 channel model(s) from 1 recording(s)" in html
    assert "ictal: 1 channel model(s) from 1 recording(s)" in html and "none: " not in html
