"""Known truths of the identification: closed-form values of both estimators on exactly
sampled Ornstein-Uhlenbeck series, and the batched computation equal to the single fits.

The OU series are sampled exactly (AR(1) with ``a = e^{-theta h}``), so the population
values of every regression are known:

- the lag-1 rate (the paper's drift, the corrected ``drift_map_coef_``) has slope
  ``(a - 1) / dt``;
- the corrected drift has slope ``-theta`` (``ln(a) / dt``), plain or block-averaged;
- the paper's ``g^2`` averages ``E[(dX)^2] / dt = g^2 (1 - a) / (theta dt)`` over the data;
  the corrected ``g^2`` is ``g^2``.

Tolerances are 4 standard errors of the estimate (stated per test, from the AR(1) sampling
variance); each truth is also compared with the other estimator's, so that the test fails when
the correction is wrong. Seeds were fixed before looking at any result.
"""

import numpy as np
import pytest
from scipy import stats
from scipy.signal import lfilter

from eegctl.errors import InputError
from eegctl.identify import KramersMoyal, identify_many, identify_series

THETA, G2, DT = 5.89, 1.0, 0.0625
N = 40_000  # samples; 80 % train


def exact_ou(n: int, block: int, seed: int) -> np.ndarray:
    """OU sampled exactly every ``DT / block`` s (stationary start), averaged over blocks of
    ``block`` samples: ``n`` samples spaced ``DT``."""
    rng = np.random.default_rng(seed)
    h = DT / block
    a = np.exp(-THETA * h)
    s = np.sqrt(G2 * (1 - a * a) / (2 * THETA))
    e = rng.standard_normal(n * block) * s
    e[0] = rng.standard_normal() * np.sqrt(G2 / (2 * THETA))  # stationary first sample
    fine = lfilter([1.0], [1.0, -a], e)
    return fine.reshape(n, block).mean(axis=1)


@pytest.fixture(scope="module")
def plain():
    x = exact_ou(N, 1, 31)
    return x, KramersMoyal(estimator="corrected").fit(x, DT), KramersMoyal(estimator="paper").fit(x, DT)


def test_ou_drift_slopes(plain):
    """SE of the lag-1 factor a: sqrt((1 - a^2) / n_train) = 0.0040, i.e. 0.065 on the rate
    ``(a - 1) / dt`` and 0.094 on ``ln(a) / dt``."""
    x, corr, paper = plain
    a = np.exp(-THETA * DT)
    se_a = np.sqrt((1 - a * a) / corr.n_train_)
    naive = (a - 1) / DT  # -4.93: 16 % short of -theta
    assert paper.drift_coef_[1] == pytest.approx(naive, abs=4 * se_a / DT)
    assert corr.drift_map_coef_[1] == pytest.approx(naive, abs=4 * se_a / DT)
    assert corr.drift_coef_[1] == pytest.approx(-THETA, abs=4 * se_a / (a * DT))
    assert corr.drift_coef_.tolist()[::2] == [0.0, 0.0]  # no constant, no x^2 term
    assert abs(paper.drift_coef_[1] + THETA) > 10 * se_a / DT  # the paper's bias is resolved


def test_ou_diffusion(plain):
    """Relative SE of a mean of squared Gaussian increments: sqrt(2 / n_train) = 0.8 %."""
    x, corr, paper = plain
    a = np.exp(-THETA * DT)
    rel = 4 * np.sqrt(2 / corr.n_train_)
    assert np.mean(corr.predict_diffusion(x)) == pytest.approx(G2, rel=rel)
    assert corr.diffusion_coef_[1:].tolist() == [0.0, 0.0, 0.0]  # constant g^2
    paper_truth = G2 * (1 - a) / (THETA * DT)  # 0.84 g^2
    assert np.mean(paper.predict_diffusion(x)) == pytest.approx(paper_truth, rel=rel)


def test_ou_diagnostics_of_the_fitted_model(plain):
    """The fitted OU is a usable generator whose lag-1 autocorrelation is e^{-theta dt}."""
    x, corr, _ = plain
    r = identify_series(x, DT, random_state=7, n_paths=8)
    d = r.diagnostics
    assert d.verdict == "usable" and d.behaviour == "stationary"
    assert d.acf1_data == pytest.approx(np.exp(-THETA * DT), abs=0.02)
    assert d.acf1_model == pytest.approx(np.exp(-THETA * DT), abs=0.03)
    assert d.residual_verdict == "close to normal"


def test_block_averaged_ou_drift_is_instrumented():
    """Block means (B = 16): 2SLS with the previous sample as instrument removes the averaging
    bias of the slope. The instrumented estimates are noisier than plain regression; their
    spread over 12 other seeds (1000-1011) is 2.2 % (slope) and 1.3 % (g^2): tolerances are
    4 of those."""
    x = exact_ou(N, 16, 32)
    corr = KramersMoyal(block_size=16).fit(x, DT)
    plain_ols = KramersMoyal(block_size=1).fit(x, DT)
    c = corr.corrections_
    assert c["instrument"] == "previous sample (2SLS)" and c["first_stage_cd"] > 100
    assert corr.drift_coef_[1] == pytest.approx(-THETA, rel=0.09)
    assert plain_ols.drift_coef_[1] > -0.8 * THETA  # ignoring the blocks: far too slow
    assert np.mean(corr.predict_diffusion(x)) == pytest.approx(G2, rel=0.053)


def ar2(n: int, seed: int) -> np.ndarray:
    """An oscillating AR(2) series: a 1-D SDE cannot represent it (lag-k corrections fail)."""
    e = np.random.default_rng(seed).standard_normal(n)
    return lfilter([1.0], [1.0, -1.6, 0.9], e)


def _targets_equal(a, b):
    for f in ("index", "x", "y1", "y1_fit", "f", "y2", "y2_fit"):
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f))
    assert a.n_train == b.n_train


@pytest.mark.parametrize("estimator", ["corrected", "paper"])
def test_identify_many_is_identify_series_per_series(estimator):
    """Batching changes nothing: every series gets exactly its single-series result, whether
    its drift is instrumented, falls back (a second batched round) or is naive, and whatever
    fails next to it."""
    series = {
        "ou_block": exact_ou(6000, 16, 41),
        "ar2": ar2(6000, 42),
        "flat": np.ones(6000),
        "ou_short": exact_ou(3000, 16, 43),
        "tiny": exact_ou(30, 1, 44),
    }
    seeds = {name: 100 + i for i, name in enumerate(series)}
    kw = dict(estimator=estimator, block_size=16, n_paths=4)
    many = identify_many(series, DT, random_state=seeds, **kw)
    assert list(many) == list(series)
    assert isinstance(many["flat"], InputError) and isinstance(many["tiny"], InputError)
    fallbacks = 0
    for name in ("ou_block", "ar2", "ou_short"):
        one = identify_series(series[name], DT, random_state=seeds[name], **kw)
        assert many[name].to_dict() == one.to_dict()
        _targets_equal(many[name].targets, one.targets)
        _targets_equal(many[name].other_targets, one.other_targets)
        np.testing.assert_array_equal(many[name].simulated, one.simulated)
        corrected = one.model if estimator == "corrected" else one.other
        fallbacks += len(corrected.corrections_["fallbacks"]) > 0
        # the estimator's own fit is the same computation
        alone = KramersMoyal(**one.model.get_params()).fit(series[name], DT)
        assert alone.to_dict() == one.model.to_dict()
    assert fallbacks >= 1  # the AR(2) series exercises the fallback round


def test_kept_targets_equal_recomputed():
    """The targets kept from the fit equal :meth:`KramersMoyal.targets` recomputed."""
    x = exact_ou(4000, 16, 45)
    r = identify_series(x, DT, block_size=16, random_state=1, n_paths=4)
    for model, kept in ((r.model, r.targets), (r.other, r.other_targets)):
        _targets_equal(kept, model.targets(x))


def test_batched_fits_report_errors_per_series():
    """Too few rows per fold is reported for that series only; the others get exactly their
    single-series result."""
    x = exact_ou(4000, 1, 46)
    res = identify_many(
        {"ok": x, "few": x[:60]}, DT, random_state={"ok": 3, "few": 4}, cv=25, n_paths=4
    )
    assert isinstance(res["few"], InputError) and "fewer than 2 per fold" in str(res["few"])
    alone = identify_series(x, DT, random_state=3, cv=25, n_paths=4)
    assert res["ok"].to_dict() == alone.to_dict()


def test_gram_cragg_donald_matches_rows():
    from eegctl.identify.corrections import cragg_donald, cragg_donald_gram

    rng = np.random.default_rng(3)
    z = rng.normal(size=3000)
    x = 0.6 * z + rng.normal(size=3000)
    zb = np.column_stack([z**k for k in range(4)])
    xb = np.column_stack([x**k for k in range(4)])
    direct = cragg_donald(zb, xb)
    # the same statistic the slow way: centred first stage by lstsq
    zc, xc = zb[:, 1:] - zb[:, 1:].mean(0), xb[:, 1:] - xb[:, 1:].mean(0)
    fit = zc @ np.linalg.lstsq(zc, xc, rcond=None)[0]
    s = (xc - fit).T @ (xc - fit) / (3000 - 3 - 1)
    w, v = np.linalg.eigh(s)
    sh = v @ np.diag(w**-0.5) @ v.T
    slow = np.linalg.eigvalsh(sh @ fit.T @ fit @ sh / 3).min()
    assert direct == pytest.approx(slow, rel=1e-9)
    assert cragg_donald_gram(zb.T @ zb, zb.T @ xb, xb.T @ xb, 3000) == pytest.approx(slow, rel=1e-9)


def test_residual_normality_matches_scipy():
    from eegctl.identify.diagnostics import _normality

    z = np.random.default_rng(8).standard_t(6, 5000)
    ours = _normality(z)
    ref = (stats.skew(z), stats.kurtosis(z), stats.normaltest(z).pvalue)
    np.testing.assert_allclose(ours, ref, rtol=1e-10)
    assert np.isnan(_normality(np.full(50, 2.0))).all()
