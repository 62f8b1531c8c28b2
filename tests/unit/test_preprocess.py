import logging

import numpy as np
import pytest

from eegctl.errors import ConfigError, InputError
from eegctl.options import NORMALIZATIONS
from eegctl.preprocess import block_average, choose_window, normalize, prepare_recording


def test_minmax_range_and_flat():
    rng = np.random.default_rng(0)
    x = np.column_stack([rng.normal(size=500) * 30, np.full(500, 7.0)])
    y, flat = normalize(x, "minmax")
    assert y[:, 0].min() == pytest.approx(-0.5) and y[:, 0].max() == pytest.approx(0.5)
    assert list(flat) == [False, True] and np.all(y[:, 1] == 0)
    z, _ = normalize(x, "zscore")
    assert z[:, 0].mean() == pytest.approx(0, abs=1e-12) and z[:, 0].std() == pytest.approx(1)
    with pytest.raises(ConfigError, match="did you mean|Did you mean"):
        normalize(x, "minmx")


def test_block_average_drops_partial_block():
    x = np.arange(35, dtype=float)[:, None]
    y = block_average(x, 16)
    assert y.shape == (2, 1)
    assert y[0, 0] == pytest.approx(np.arange(16).mean())
    assert y[1, 0] == pytest.approx(np.arange(16, 32).mean())


def test_paper_window_layout():
    w = choose_window(3600, 0.0625, onset_s=417)
    assert w.start_s == pytest.approx(417 - 600 * 0.0625)
    assert (w.stop_s - w.start_s) / 0.0625 == pytest.approx(1500)
    assert not w.clipped


def test_window_from_start_without_seizure_and_250hz():
    dt = 16 / 250
    w = choose_window(600, dt)
    assert w.start_s == 0 and w.duration_s == pytest.approx(1500 * dt)
    assert "no seizure" in w.placement


def test_window_clipped_with_warning(caplog):
    with caplog.at_level(logging.WARNING, logger="eegctl"):
        w = choose_window(100, 0.0625, onset_s=20)
    assert w.clipped and w.start_s == 0
    assert "clipped" in caplog.text


def test_window_too_short():
    with pytest.raises(InputError, match="at least 200"):
        choose_window(10, 0.0625)


def test_prepare_real_excerpt(chb01_excerpt):
    p = prepare_recording(chb01_excerpt, ["FP1-F7", "F7-T7"])
    assert p.dt == 0.0625
    assert p.data.shape == (41 * 16, 2)
    # normalized to [-0.5, 0.5] before averaging: averages stay inside
    assert p.data.min() >= -0.5 and p.data.max() <= 0.5
    assert p.window.clipped and p.onset_index is None


def test_prepare_eegmmidb_dt(eegmmidb_s001):
    p = prepare_recording(eegmmidb_s001, ["Cz"])
    assert p.dt == pytest.approx(0.1)
    assert p.data.shape == (1250, 1)


def test_average_then_normalize_equals_normalize_then_average():
    from eegctl.preprocess.transforms import apply_normalization, normalization_params

    rng = np.random.default_rng(5)
    x = np.asfortranarray(rng.normal(size=(1600, 3)) * [10, 50, 1])  # samples-first view, like the loader's
    for method in NORMALIZATIONS:
        direct = block_average(normalize(x, method)[0], 16)
        c, s, flat = normalization_params(x, method)
        np.testing.assert_allclose(apply_normalization(block_average(x, 16), c, s, flat), direct, atol=1e-12)
    np.testing.assert_allclose(block_average(x, 16), block_average(np.ascontiguousarray(x), 16), atol=1e-12)


def test_normalization_none_keeps_microvolts(chb01_excerpt):
    from eegctl.io import read_recording

    p = prepare_recording(chb01_excerpt, ["FP1-F7"], normalization="none")
    raw = read_recording(chb01_excerpt, ["FP1-F7"], tmin=p.window.start_s, tmax=p.window.stop_s)
    np.testing.assert_allclose(p.data[:, 0], block_average(raw.data, 16)[:, 0], rtol=1e-12)
    np.testing.assert_allclose(p.raw_overview, p.data, rtol=1e-12)
    assert 10 < np.abs(p.data).max() < 800  # microvolts, not volts
