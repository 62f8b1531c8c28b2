"""Resource bounds (issue 8, item 6): lying headers are refused before any large allocation,
and one channel of a long recording is read without loading the others."""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest

from eegctl.errors import InputError
from tests.fuzz import corpus


def test_billion_records_header_rejected_without_allocation(tmp_path):
    buf = corpus.set_fixed(corpus.seed_edf("small"), "n_records", "99999999")  # 1e8 records x 3 x 64 x 2 B = 38 GB
    p = tmp_path / "liar.edf"
    p.write_bytes(buf)
    from eegctl.io import read_info

    tracemalloc.start()
    try:
        with pytest.raises(InputError, match="truncated"):
            read_info(p)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 5 * 2**20, f"peak {peak / 2**20:.1f} MiB"


@pytest.mark.slow
def test_one_channel_of_four_hours_stays_bounded(tmp_path):
    """4 h x 256 Hz x 23 channels (170 MB EDF): preparing one channel traces far less than the
    float64 size of all channels (4 h x 256 x 23 x 8 B = 678 MB)."""
    from eegctl.io.edf_write import write_edf
    from eegctl.preprocess import prepare_recording

    sfreq, hours, n_ch = 256, 4, 23
    n = sfreq * 3600 * hours
    rng = np.random.default_rng(4)
    data = (rng.standard_normal((n, n_ch)) * 40).astype(np.float32)
    path = write_edf(tmp_path / "long.edf", data, float(sfreq), [f"C{i}" for i in range(n_ch)])
    del data
    full = n * n_ch * 8
    tracemalloc.start()
    try:
        prep = prepare_recording(path, ["C3"], onset=7200.0)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert prep.data.shape[1] == 1
    assert peak < full / 20, f"peak {peak / 2**20:.1f} MiB vs all channels {full / 2**20:.0f} MiB"
