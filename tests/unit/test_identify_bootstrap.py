"""Block-bootstrap intervals and stability selection (issue 13, item 2).

Hidden-truth series at the paper's 1500-sample window: OU block-averaged from 256 Hz to
16 Hz (the paper's preprocessing, corrected estimator with block_size 16) and a double well
with state-dependent noise sampled at 16 Hz. Each series is fitted with its own bootstrap;
over many series the 95 % intervals must cover the truth at roughly the nominal rate.

Tolerance: coverage >= 0.80 over 48 series. At the nominal 0.95, 38 or fewer hits in 48 has
probability 0.0006 (binomial); an interval built from the wrong spread (e.g. half as wide)
covers about 0.66 and fails. The width is checked too: the median interval width against
2 x 1.96 x the spread of the point estimates across the series, within a factor 2 either way.
Seeds were fixed before looking at any result.
"""

import numpy as np
import pytest
from test_identify_accuracy import _double_well_paths
from test_identify_known_truth import DT, G2, THETA, exact_ou

from eegctl.errors import ConfigError
from eegctl.identify import identify_many, identify_series
from eegctl.identify.bootstrap import block_length, block_resample
from eegctl.identify.km_batch import km_statistics
from eegctl.identify.km_data import KMSeries, KMSettings

N_SERIES, N_SAMPLES, RESAMPLES = 48, 1500, 30
MIN_COVERAGE = 0.80


@pytest.fixture(scope="module")
def ou_fits():
    series = {f"ou{k}": exact_ou(N_SAMPLES, 16, 5000 + k) for k in range(N_SERIES)}
    return identify_many(series, DT, block_size=16, random_state=11, intervals=RESAMPLES, n_paths=2)


@pytest.fixture(scope="module")
def dw_fits():
    x = _double_well_paths(6200, N_SERIES, N_SAMPLES, DT, substeps=16, burn=200)
    series = {f"dw{k}": x[:, k] for k in range(N_SERIES)}
    return identify_many(series, DT, random_state=12, intervals=RESAMPLES, n_paths=2)


def _coverage(fits, part: str, truth) -> np.ndarray:
    truth = np.asarray(truth, dtype=float)
    hits = [(getattr(r.intervals, part).low <= truth) & (truth <= getattr(r.intervals, part).high)
            for r in fits.values()]
    return np.mean(hits, axis=0)


def test_ou_intervals_cover_the_truth(ou_fits):
    drift = _coverage(ou_fits, "drift", [0.0, -THETA, 0.0, 0.0])
    diffusion = _coverage(ou_fits, "diffusion", [G2, 0.0, 0.0, 0.0])
    print(f"OU coverage: drift {drift.round(3)}, diffusion {diffusion.round(3)}")
    assert drift[1] >= MIN_COVERAGE
    assert diffusion[0] >= MIN_COVERAGE


def test_ou_interval_width_matches_the_spread(ou_fits):
    """The bootstrap spread of one series estimates the spread of the estimate across series."""
    slope = np.array([r.model.drift_coef_[1] for r in ou_fits.values()])
    width = np.array([r.intervals.drift.high[1] - r.intervals.drift.low[1] for r in ou_fits.values()])
    ratio = np.median(width) / (2 * 1.96 * slope.std(ddof=1))
    print(f"OU slope: median 95 % width {np.median(width):.3f}, across-series sd {slope.std(ddof=1):.3f}, "
          f"ratio {ratio:.2f}")
    assert 0.5 <= ratio <= 2.0


def test_ou_selection_frequencies(ou_fits):
    """The true term is kept in (nearly) every resample; the zero drift terms in far fewer.

    Measured (mean over the series): 0.29, 0.99, 0.33, 0.50. The x^3 term is kept about every
    other resample: on 1500 block-averaged samples it trades against x (METHOD.md section 2),
    so its frequency alone does not call it spurious. What the report must do is mark it
    uncertain (interval containing 0, or kept in fewer than half the resamples, the issue's
    rule), and every zero term is held to that, in at least MIN_COVERAGE of the series (the
    bound of the coverage tests; no bound here was chosen after seeing the frequencies)."""
    sel = np.mean([r.intervals.drift.selected_frac for r in ou_fits.values()], axis=0)
    print(f"OU drift selection frequencies (1, x, x^2, x^3): {sel.round(3)}")
    assert sel[1] >= 0.95
    assert np.all(sel[[0, 2]] < 0.5)
    flagged = np.mean([[lo <= 0.0 <= hi or f < 0.5 for lo, hi, f in zip(r.intervals.drift.low, r.intervals.drift.high,
                                                                       r.intervals.drift.selected_frac, strict=True)]
                       for r in ou_fits.values()], axis=0)
    print(f"OU drift: share of series marking each term uncertain {flagged.round(3)}")
    assert np.all(flagged[[0, 2, 3]] >= MIN_COVERAGE)
    assert flagged[1] <= 1 - MIN_COVERAGE  # the true term is not marked


def test_double_well_intervals_cover_the_truth(dw_fits):
    drift = _coverage(dw_fits, "drift", [0.0, 1.0, 0.0, -1.0])
    sel = np.mean([r.intervals.drift.selected_frac for r in dw_fits.values()], axis=0)
    print(f"double well coverage (drift) {drift.round(3)}; selection frequencies {sel.round(3)}")
    assert np.all(drift[[1, 3]] >= MIN_COVERAGE)
    assert np.all(sel[[1, 3]] >= 0.8)
    assert np.all(sel[[0, 2]] < 0.5)


def test_resampled_fit_leaves_the_fit_and_diagnostics_unchanged():
    x = exact_ou(N_SAMPLES, 16, 77)
    plain = identify_series(x, DT, block_size=16, random_state=3, n_paths=4)
    boot = identify_series(x, DT, block_size=16, random_state=3, n_paths=4, intervals=20)
    assert plain.intervals is None
    np.testing.assert_array_equal(plain.model.drift_coef_, boot.model.drift_coef_)
    np.testing.assert_array_equal(plain.simulated, boot.simulated)
    d = boot.to_dict()["drift"]
    assert len(d["ci_low"]) == len(d["ci_high"]) == len(d["selected_frac"]) == 4
    assert all(lo <= hi for lo, hi in zip(d["ci_low"], d["ci_high"], strict=True))
    again = identify_series(x, DT, block_size=16, random_state=3, n_paths=4, intervals=20)
    np.testing.assert_array_equal(again.intervals.drift.low, boot.intervals.drift.low)  # seeded


def test_identity_resample_gives_the_original_statistics():
    x = exact_ou(600, 16, 78)
    settings = KMSettings(block_size=16)
    series = KMSeries.from_array(x, DT, 3)
    a = km_statistics(series, settings)
    b = km_statistics(series, settings, rows=np.arange(a.n_train))
    np.testing.assert_allclose(b.s_f, a.s_f, rtol=1e-12)
    np.testing.assert_array_equal(b.xj, a.xj)


def test_block_resample_is_contiguous_blocks():
    rng = np.random.default_rng(0)
    idx = block_resample(1200, block_length(1200), rng)
    assert idx.shape == (1200,) and idx.min() >= 0 and idx.max() < 1200
    steps = np.diff(idx)
    assert np.mean(steps == 1) > 1 - 1.5 / block_length(1200)  # only block joints break the run
    assert block_length(1200) == 22


@pytest.mark.parametrize("bad", [5, 19, -1, 2.5, True])
def test_too_few_resamples_is_a_config_error(bad):
    with pytest.raises(ConfigError, match="resamples >= 20"):
        identify_series(exact_ou(300, 1, 1), DT, intervals=bad)
