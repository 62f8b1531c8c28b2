"""``eegctl demo``: the main job on the bundled sample, reading and hashing the recording once."""

import pytest

from eegctl.results import load
from tests.helpers import count_calls, result_dir


@pytest.mark.slow
def test_demo_summarizes_typed_results_and_reads_the_sample_once(run_cli, tmp_path, monkeypatch):
    import mne

    import eegctl.pipeline.control as control_pipeline
    import eegctl.pipeline.identify as identify_pipeline

    calls = count_calls(monkeypatch, (mne.io, "read_raw_edf", "open"), (identify_pipeline, "file_sha256", "hash"),
                        (control_pipeline, "file_sha256", "hash"))
    code, out, err = run_cli("demo", "--out", tmp_path)
    assert code == 0, err
    assert calls == {"open": 1, "hash": 1}  # identify and both control runs share one header and one hash
    ident = load(tmp_path / "chb00_01" / "identify")
    causal = load(result_dir(tmp_path / "chb00_01", "control-P8-O2-model"))  # the most involved channel, the demo's model file
    lines = out.splitlines()
    assert lines[0].startswith("chb00_01.edf: 23 channels, 256 Hz, 240 s; seizures: 100-180 s")
    assert f"identify: {len(ident.channels)} channels modelled" in out and f"{len(ident.skipped)} skipped" in out
    assert f"RMSE {causal.control.rmse:.4g} vs uncontrolled {causal.control.uncontrolled_rmse:.4g}" in out
    assert causal.input.sha256 == ident.input.sha256
    assert causal.channel_choice is not None and "P8-O2 was chosen" in causal.channel_choice
    assert "P8-O2 was chosen because no --channel was given" in err + out
    assert (result_dir(tmp_path / "chb00_01", "control-P8-O2-oracle") / "report.html").is_file()
