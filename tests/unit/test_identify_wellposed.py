"""Analytic well-posedness (issue 19): the check, the constrained fit, the verdict, the
record of each fitting step, a known truth with g^2 near zero, and the shared real
recordings (S001R03) under both estimators."""

from __future__ import annotations

import numpy as np
import pytest

from eegctl.identify import KramersMoyal, diagnose
from eegctl.identify.basis import polyval
from eegctl.identify.diagnostics import model_verdict
from eegctl.identify.wellposed import (
    G2_MARGIN,
    check_well_posed,
    min_on_range,
    project_well_posed,
)
from tests.helpers import shared_file

X = np.random.default_rng(0).uniform(-0.5, 0.5, 2000)
GRAM = np.vander(X, 4, increasing=True).T @ np.vander(X, 4, increasing=True) / X.size
FAR = np.linspace(-50.0, 50.0, 20001)


# ------------------------------------------------------------------ the check
def test_confining_cubic_with_positive_diffusion_is_well_posed():
    w = check_well_posed([0.0, -1.0, 0.0, -1.0], [0.5, 0.0, 0.2], X)
    assert w.well_posed and w.drift_confining and w.g2_ok and not w.problems
    assert w.drift_leading == "-1 x^3" and w.drift_sign_changes_beyond == ()
    assert w.g2_min == pytest.approx(0.5) and w.g2_argmin == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("drift, why", [
    ([0.0, -1.0, 0.0, 2.0], "positive cubic"),
    ([0.0, -1.0, -5.0, 0.0], "even leading power"),
    ([0.3, 0.0, 0.0, 0.0], "constant"),
])
def test_non_confining_drifts(drift, why):
    w = check_well_posed(drift, [1.0], X)
    assert not w.drift_confining and not w.well_posed and w.drift_outward, why
    assert "not confining" in w.problems[0]


def test_sign_changes_beyond_the_data_range_are_reported():
    # f = -x + 2 x^3: roots at 0 and +-1/sqrt(2), both of the latter beyond [-0.5, 0.5]
    w = check_well_posed([0.0, -1.0, 0.0, 2.0], [1.0], X)
    assert sorted(w.drift_sign_changes_beyond) == pytest.approx([-2**-0.5, 2**-0.5])
    # a confining double well on a narrow range: its outer roots +-1 lie beyond it
    w = check_well_posed([0.0, 1.0, 0.0, -1.0], [1.0], X)
    assert w.drift_confining and sorted(w.drift_sign_changes_beyond) == pytest.approx([-1.0, 1.0])


def test_papers_model_is_ill_posed_by_its_diffusion():
    """METHOD.md: the paper's g^2 = -0.115 x + 4.0277 x^2 + 0.0375 x^3 is negative for
    0 < x < 0.0286; its drift -5.8878 x is confining."""
    w = check_well_posed([0.0, -5.8878, 0.0, 0.0], [0.0, -0.1150, 4.0277, 0.0375], X)
    assert w.drift_confining and not w.g2_ok and not w.well_posed
    assert w.g2_min < 0 and 0 < w.g2_argmin < 0.0286


def test_min_on_range_is_exact():
    rng = np.random.default_rng(3)
    for _ in range(20):
        c = rng.normal(size=4)
        grid = np.linspace(-0.7, 0.4, 200001)
        m, at = min_on_range(c, -0.7, 0.4)
        assert m == pytest.approx(polyval(c, grid).min(), abs=1e-9)
        assert polyval(c, np.array([at]))[0] == pytest.approx(m)


def test_margin_is_relative_to_the_mean_of_g2():
    g2 = [0.05, 0.0, 1.0]  # min 0.05 at 0, mean 0.05 + E[x^2]
    w = check_well_posed([0.0, -1.0], g2, X)
    assert w.g2_margin == pytest.approx(G2_MARGIN * (0.05 + np.mean(X**2)))
    assert not check_well_posed([0.0, -1.0], [0.0, 0.0, 1.0], X).g2_ok  # min 0: below any margin


# ------------------------------------------------------------------ the constrained fit
def test_well_posed_estimates_are_returned_unchanged():
    for kind, c in (("drift", np.array([0.1, -3.0, 0.5, -4.0])), ("diffusion", np.array([0.05, 0.0, 1.0, 0.0]))):
        p = project_well_posed(kind, c, GRAM, X)
        assert not p.changed and p.change_rms == 0.0 and p.coef is c


@pytest.mark.parametrize("c_hat", [[-0.2, -3.4, 5.0, 20.3], [0.0, -2.0, -6.0, 0.0], [0.3, -1.0, 0.0, 8.0]])
def test_constrained_drift_is_confining_and_points_inward(c_hat):
    p = project_well_posed("drift", np.array(c_hat), GRAM, X)
    assert p.changed and p.failure is None
    w = check_well_posed(p.coef, [1.0], X)
    assert w.drift_confining
    f = polyval(p.coef, FAR)
    assert np.all(f[FAR > X.max()] < 0) and np.all(f[FAR < X.min()] > 0)


def test_constrained_diffusion_is_the_closest_feasible_model():
    """g^2 = -0.137 + 39.3 x^2 + 131.5 x^3 (issue 19's Fp1.): after the constraint g^2 is above
    its margin, and no other model that satisfies the fit's constraint (g^2 >= twice the
    check's margin on the data range) is closer in the data metric."""
    c_hat = np.array([-0.137, 0.0, 39.3, 131.5])
    p = project_well_posed("diffusion", c_hat, GRAM, X)
    assert p.changed and p.failure is None and check_well_posed([0, -1.0], p.coef, X).g2_ok
    dist = lambda c: float((c - c_hat) @ GRAM @ (c - c_hat))  # noqa: E731
    rng = np.random.default_rng(1)
    tried = 0
    for _ in range(2000):
        c = p.coef + rng.normal(scale=0.05, size=4) * np.array([0.1, 1, 3, 10])
        if min_on_range(c, X.min(), X.max())[0] >= 2 * G2_MARGIN * np.mean(polyval(c, X)):
            tried += 1
            assert dist(c) >= dist(p.coef) * (1 - 1e-6)
    assert tried > 50  # the comparison is not vacuous


# ------------------------------------------------------------------ the verdict
def test_verdict_function():
    ok = check_well_posed([0.0, -1.0], [1.0], X)
    bad = check_well_posed([0.0, -1.0, 0.0, 2.0], [1.0], X)
    assert model_verdict("usable", ok) == "usable"
    assert model_verdict("usable", bad) == "ill-posed"
    assert model_verdict("poor fit", bad) == "ill-posed"
    assert model_verdict("blows up", bad) == "blows up"
    assert model_verdict("collapses", bad) == "collapses"
    assert model_verdict("usable", None) == "usable"  # no check: the simulated verdict


def test_ill_posed_model_is_not_usable_although_its_paths_stay_bounded():
    """f = -5 x + 0.5 x^3 escapes only beyond |x| = sqrt(10): 300 steps from the data never
    get there, so the simulated check alone calls it usable."""
    x = np.random.default_rng(2).normal(0, 0.1, 2000)
    d = diagnose([0.0, -5.0, 0.0, 0.5], [0.1], x, 0.0625, random_state=1, n_paths=8, horizon=300, substeps="auto")
    assert d.simulated_verdict in ("usable", "poor fit")
    assert d.verdict == "ill-posed" and not d.well_posedness.drift_confining
    assert any("ILL-POSED" in m for m in d.messages)


# ------------------------------------------------------------------ known truth, g^2 near 0
def _euler(f, g2, n, dt, substeps, seed):
    rng = np.random.default_rng(seed)
    h = dt / substeps
    z = rng.standard_normal((n, substeps)) * np.sqrt(h)
    out = np.empty(n)
    x = 0.0
    for i in range(n):
        for k in range(substeps):
            x += f(x) * h + np.sqrt(max(g2(x), 0.0)) * z[i, k]
        out[i] = x
    return out


@pytest.fixture(scope="module")
def near_zero():
    """dX = (-X - X^3) dt + sqrt(0.05 + X^2) dW, dt = 0.01 s, 1e5 samples (Euler, 4 substeps)."""
    return _euler(lambda x: -x - x**3, lambda x: 0.05 + x * x, 100_000, 0.01, 4, seed=19)


@pytest.mark.parametrize("estimator", ["corrected", "paper"])
def test_constraint_does_not_bias_g2_near_zero(near_zero, estimator):
    """Criterion fixed before the run: g^2 within 10 % of the truth (0.05 + x^2) on the 5-95 %
    data range (relative L2), the constant within 10 % of 0.05; the constraints are inactive
    (the fit is the unconstrained one, bit for bit)."""
    x = near_zero
    km = KramersMoyal(estimator=estimator).fit(x, 0.01)
    cons = km.corrections_["constrained"]
    assert not cons["diffusion_changed"] and not cons["drift_changed"]
    steps = km.corrections_["steps"]
    assert steps[-1]["diffusion_coef"] == steps[-2]["diffusion_coef"] == list(km.diffusion_coef_)
    lo, hi = np.quantile(x, [0.05, 0.95])
    grid = np.linspace(lo, hi, 201)
    truth = 0.05 + grid**2
    err = np.linalg.norm(polyval(km.diffusion_coef_, grid) - truth) / np.linalg.norm(truth)
    assert err < 0.10, (err, km.diffusion_coef_)
    assert km.diffusion_coef_[0] == pytest.approx(0.05, rel=0.10)
    assert check_well_posed(km.drift_coef_, km.diffusion_coef_, x).well_posed


# ------------------------------------------------------------------ steps of the fit
def test_every_step_is_recorded_for_both_estimators(near_zero):
    x = near_zero[:20_000]
    corr = KramersMoyal(estimator="corrected").fit(x, 0.01).corrections_["steps"]
    names = [s["step"] for s in corr]
    assert names[0].startswith("drift: Lasso lag-1 rate") and names[-1] == "g^2: well-posedness constraint"
    assert "drift: well-posedness constraint" in names and "g^2: least squares, Brownian-limit factor" in names
    assert all(("g2_min" in s) == ("diffusion_coef" in s) for s in corr)
    paper = [s["step"] for s in KramersMoyal(estimator="paper").fit(x, 0.01).corrections_["steps"]]
    assert paper == ["drift: Lasso of the naive rate + sparsity threshold", "drift: well-posedness constraint",
                     "g^2: Lasso + sparsity threshold", "g^2: well-posedness constraint"]


# ------------------------------------------------------------------ the shared real recording
#: Measured on S001R03 (default configuration) before issue 19 (commit 064d823,
#: benchmarks/wellposed_table.py): the paper estimator's verdicts.
PAPER_BEFORE = {"blows up": 0, "collapses": 0, "poor fit": 1}


@pytest.fixture(scope="module")
def s001r03():
    from eegctl.pipeline.identify import identify_recording, load_eeg_config

    path = shared_file("eegmmidb", "S001R03.edf")
    out = {}
    for est in ("corrected", "paper"):
        result, arrays = identify_recording(path, config=load_eeg_config(overrides=[f"identify.estimator={est}"]))
        out[est] = (result, arrays["overview_normalized"])
    return out


def test_s001r03_every_model_is_well_posed(s001r03):
    for est, (result, data) in s001r03.items():
        assert len(result.channels) == 64
        for name, fit in result.channels.items():
            w = check_well_posed(fit.drift.coef, fit.diffusion.coef, data[:, fit.index].astype(float))
            assert w.well_posed, (est, name, w.problems)
            assert fit.diagnostics.well_posedness.well_posed and fit.diagnostics.verdict != "ill-posed"


def test_s001r03_corrected_is_no_more_degenerate_than_paper(s001r03):
    def count(est, verdict):
        return sum(f.diagnostics.verdict == verdict for f in s001r03[est][0].channels.values())

    for verdict in ("blows up", "collapses"):
        assert count("corrected", verdict) <= min(PAPER_BEFORE[verdict], count("paper", verdict))
    assert count("corrected", "poor fit") <= min(PAPER_BEFORE["poor fit"], count("paper", "poor fit")) + 2


def test_typed_result_holds_the_checks_and_steps(near_zero, tmp_path):
    from eegctl.identify import identify_series
    from eegctl.identify.wellposed import WellPosedness
    from eegctl.results.base import from_json, to_json
    from eegctl.results.identify import ConstrainedFit, CorrectionStep, SeriesFit

    fit = SeriesFit.from_identification(identify_series(near_zero[:5000], 0.01, random_state=0, n_paths=4))
    assert isinstance(fit.diagnostics.well_posedness, WellPosedness)
    assert fit.diagnostics.simulated_verdict in ("usable", "poor fit", "collapses", "blows up")
    assert isinstance(fit.corrections.constrained, ConstrainedFit)
    assert fit.corrections.steps and all(isinstance(s, CorrectionStep) for s in fit.corrections.steps)
    again = from_json(SeriesFit, to_json(fit))
    assert again.diagnostics.well_posedness == fit.diagnostics.well_posedness
    assert again.corrections == fit.corrections
