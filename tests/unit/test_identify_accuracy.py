"""Accuracy of the Kramers-Moyal estimators on simulated series (issue 3, item 3).

Data: fine-step Euler-Maruyama, sampled. The OU series (linear, exactly stationary start) are
the concatenation of ``N_SEG`` independent segments simulated in parallel (63 joints in 57,600
increments). The double-well series are independent continuous paths, each fitted on its own: joints
between concatenated segments would be spurious jumps that bias a Kramers-Moyal fit of a
nonlinear drift. Seeds were fixed before looking at any result.
"""

import numpy as np
import pytest

from eegctl.identify import ESTIMATORS, KramersMoyal, diagnose
from eegctl.simulate import PolynomialSDE, euler_maruyama

THETA, G2 = 5.89, 0.12  # EEG-like: stationary std sqrt(G2 / (2 THETA)) = 0.10
DT = 0.0625
N = 57_600
N_SEG = 64


def _segments(system, x0, dt, n_total, substeps, seed, burn=0):
    rng = np.random.default_rng(seed)
    m = n_total // N_SEG
    p = euler_maruyama(system, x0, dt, m - 1 + burn, rng=rng, substeps=substeps)
    return p.x[burn:, :, 0].T.reshape(-1)


@pytest.fixture(scope="module")
def ou_fine():
    """OU at 256 Hz (fine Euler step 1/1024 s), N * 16 samples."""
    rng = np.random.default_rng(1234)
    x0 = rng.normal(0.0, np.sqrt(G2 / (2 * THETA)), (N_SEG, 1))
    system = PolynomialSDE((0.0, -THETA), (G2,))
    return _segments(system, x0, DT / 16, N * 16, substeps=4, seed=1235)


def test_ou_drift_corrected_within_3pct_paper_biased(ou_fine):
    x = ou_fine[::16]
    corr = KramersMoyal(estimator="corrected").fit(x, DT)
    paper = KramersMoyal(estimator="paper").fit(x, DT)
    err_c = corr.drift_coef_[1] / -THETA - 1
    err_p = paper.drift_coef_[1] / -THETA - 1
    print(f"OU drift slope rel. error: corrected {err_c:+.4f}, paper {err_p:+.4f}")
    assert abs(err_c) < 0.03
    assert err_p < -0.10  # the naive estimate is ~16 % short: the test discriminates


def test_ou_block_averaged_diffusion_within_10pct(ou_fine):
    x = ou_fine.reshape(-1, 16).mean(axis=1)
    corr = KramersMoyal(estimator="corrected", block_size=16).fit(x, DT)
    paper = KramersMoyal(estimator="paper", block_size=16).fit(x, DT)
    # g^2 is constant: compare the fitted g^2 averaged over the data
    g2_c = float(np.mean(corr.predict_diffusion(x)))
    g2_p = float(np.mean(paper.predict_diffusion(x)))
    print(f"block OU g^2 rel. error: corrected {g2_c / G2 - 1:+.4f}, paper {g2_p / G2 - 1:+.4f}")
    print(f"block OU drift slope: corrected {corr.drift_coef_[1]:.3f}, paper {paper.drift_coef_[1]:.3f}")
    assert abs(g2_c / G2 - 1) < 0.10
    assert g2_p / G2 - 1 < -0.20


def test_ou_block_ignoring_block_size_is_biased(ou_fine):
    """Without block_size the corrected estimator cannot undo the averaging bias."""
    x = ou_fine.reshape(-1, 16).mean(axis=1)
    naive = KramersMoyal(estimator="corrected", block_size=1).fit(x, DT)
    g2 = float(np.mean(naive.predict_diffusion(x)))
    assert g2 / G2 - 1 < -0.15


def _double_well_paths(seed: int, n_paths: int, n: int, dt: float, substeps: int = 10,
                       burn: int = 1000) -> np.ndarray:
    """``n_paths`` independent continuous paths of dX = (X - X^3) dt + sqrt(0.5 + 0.2 X^2) dW,
    fine Euler step dt / substeps, sampled every dt; shape (n, n_paths)."""
    rng = np.random.default_rng(seed)
    h = dt / substeps
    x = rng.choice([-1.0, 1.0], n_paths)
    out = np.empty((n + burn, n_paths))
    for i in range(n + burn):
        z = rng.standard_normal((substeps, n_paths)) * np.sqrt(h)
        for k in range(substeps):
            x = x + (x - x * x * x) * h + np.sqrt(0.5 + 0.2 * x * x) * z[k]
        out[i] = x
    return out[burn:]


# One T = 1000 s path (1e5 samples at dt = 0.01, 80 % for training) carries a sampling noise
# comparable to the 0.10 target: on exploration paths (other seeds) least squares on the TRUE
# support {x, x^3}, and PyDaddy, exceed 0.10 on about 3 paths in 10. A single path therefore
# tests its seed, not the estimator; the target is asserted for the typical path of an
# ensemble. Seed and size were fixed before any result of this ensemble was seen.
DW_SEED, DW_PATHS, DW_DT, DW_N = 48_048, 48, 0.01, 100_000


@pytest.fixture(scope="module")
def double_well():
    x = _double_well_paths(DW_SEED, DW_PATHS, DW_N, DW_DT)
    fits = {est: [KramersMoyal(estimator=est).fit(x[:, j], DW_DT) for j in range(DW_PATHS)]
            for est in ESTIMATORS}
    return x, fits


def _dw_error(x, model):
    lo, hi = np.quantile(x, [0.05, 0.95])
    grid = np.linspace(lo, hi, 400)
    f_true = grid - grid**3
    return np.linalg.norm(model.predict_drift(grid) - f_true) / np.linalg.norm(f_true)


def test_double_well_drift_l2_error(double_well):
    """Relative L2 error of f on the 5-95 % data range: at most 0.10 on the typical path."""
    x, fits = double_well
    errs = {est: np.array([_dw_error(x[:, j], m) for j, m in enumerate(fits[est])]) for est in fits}
    for est, e in errs.items():
        q = np.quantile(e, [0.1, 0.5, 0.9])
        print(f"double well, {DW_PATHS} paths, {est}: rel. L2 error of f quantiles 10/50/90 % "
              f"{q.round(3).tolist()}, {np.mean(e > 0.10):.0%} of paths above 0.10")
    assert np.median(errs["corrected"]) <= 0.10
    assert np.median(errs["paper"]) > np.median(errs["corrected"])


def test_double_well_corrected_drift_is_unbiased(double_well):
    """The finite-dt bias of the lag-1 rate (about -3.5 % on both terms at dt = 0.01) is
    removed: the mean over the paths of each coefficient is within 3 standard errors of it."""
    _, fits = double_well
    c = np.array([m.drift_coef_[[1, 3]] for m in fits["corrected"]])
    mean, se = c.mean(axis=0), c.std(axis=0, ddof=1) / np.sqrt(len(c))
    used = sum(m.corrections_["drift"] == "multi-lag" for m in fits["corrected"])
    print(f"double well mean (x, x^3) coefficients {mean.round(4)} +- {se.round(4)} (SE); "
          f"lag-0 extrapolation used on {used}/{len(c)} paths")
    assert np.all(np.abs(mean - [1.0, -1.0]) < 3 * se)


def test_double_well_corrected_recovers_odd_support(double_well):
    """Thresholding + least-squares refit keeps exactly x and x^3 (true f = x - x^3)."""
    for m in double_well[1]["corrected"]:
        assert (m.drift_coef_ != 0).tolist() == [False, True, False, True]
        assert m.drift_coef_[1] == pytest.approx(1.0, abs=0.25)
        assert m.drift_coef_[3] == pytest.approx(-1.0, abs=0.25)


def test_paper_coefficients_flagged_collapsing(ou_fine):
    x = ou_fine[::16][:1500]  # an EEG-like window of the paper's length
    d = diagnose(
        [0, -5.8878, 0, 0], [0, -0.1150, 4.0277, 0.0375], x, DT, random_state=99, n_paths=8
    )
    print(d.messages)
    assert d.verdict == "collapses"
    assert d.collapse_fraction == 1.0
    assert d.collapse_time_s is not None and d.collapse_time_s <= 3.0
    assert d.log_growth_per_sample < 0
    (a, b), = d.negative_g2_intervals
    assert a == pytest.approx(max(0.0, x.min()), abs=1e-9)
    assert b == pytest.approx(0.02855, abs=5e-4)  # root of -0.115 + 4.0277 x + 0.0375 x^2
    assert 0 < d.negative_g2_fraction < 0.5
