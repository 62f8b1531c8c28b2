"""The optimized identification (shared Gram statistics, batched exact Lasso, Gram-based
Cragg-Donald, cached targets, moment-based normality test, restructured simulation loop)
gives the results of the previous, direct implementation up to floating-point noise.

REFERENCE was computed with the code BEFORE the optimization (eegctl at commit 01c1caf,
``identify_series(x, dt, estimator=E, block_size=B, random_state=5, n_paths=8)``) on the
seeded series below, and is pasted here verbatim; the tolerance (rtol 1e-8) is far above the
rounding differences measured (<= 5e-13 relative) and far below any algorithmic change.
"""

import numpy as np
import pytest

from eegctl.identify import identify_series


def ou(n, theta, g, dt, block, seed):
    rng = np.random.default_rng(seed)
    h = dt / block
    a = np.exp(-theta * h)
    s = g * np.sqrt((1 - a * a) / (2 * theta))
    m = n * block
    e = rng.standard_normal(m) * s
    x = np.empty(m)
    v = 0.0
    for i in range(m):
        v = a * v + e[i]
        x[i] = v
    return x.reshape(n, block).mean(axis=1)


def double_well(n, dt, seed, sub=10):
    rng = np.random.default_rng(seed)
    h = dt / sub
    v = 1.0
    out = np.empty(n)
    dw = rng.standard_normal((n, sub)) * np.sqrt(h)
    for i in range(n):
        for k in range(sub):
            v = v + (v - v**3) * h + np.sqrt(0.5 + 0.2 * v * v) * dw[i, k]
        out[i] = v
    return out


def ar2(n, seed):
    rng = np.random.default_rng(seed)
    x = np.zeros(n)
    e = rng.standard_normal(n)
    for i in range(2, n):
        x[i] = 1.6 * x[i - 1] - 0.9 * x[i - 2] + e[i]
    return x


SERIES = {
    "ou_plain": (lambda: ou(4000, 5.89, 1.0, 0.0625, 1, 11), 0.0625, 1),
    "ou_block": (lambda: ou(4000, 5.89, 1.0, 0.0625, 16, 12), 0.0625, 16),
    "double_well": (lambda: double_well(4000, 0.01, 13), 0.01, 1),
    "ar2_block": (lambda: ar2(4000, 14), 0.0625, 16),
}

REFERENCE = {
    "ou_plain/corrected": {
        "drift_coef": [0.0, -5.714402113728218, 0.0, 0.0],
        "drift_alpha": 0.057465500081971536,
        "drift_rmse": [3.386377051326678, 3.2723774728278756],
        "diffusion_coef": [1.0029172212146846, 0.0, 0.0, 0.0],
        "diffusion_alpha": 0.023168688594529183,
        "diffusion_rmse": [1.4613538409971445, 1.3326191792614916],
        "map_coef": [0.0, -4.80532084319496, 0.0, 0.0],
        "other_drift_coef": [0.04220472197836463, -4.731456969922701, 0.0, 0.0],
        "other_diffusion_coef": [0.72368018068181, -0.04163171530391305, 1.3395160503095556, 0.0],
        "drift_method": "lag-1",
        "first_stage_cd": None,
        "verdict": "usable",
        "behaviour": "stationary",
        "residual_verdict": "close to normal",
        "diag": [
            0.005100426743209361,
            0.9825077434096955,
            0.7070195399185741,
            0.6906213353494153,
            -0.04868324145911951,
            0.10113445040020075,
            0.1934430610845186,
            0.0,
        ],
        "targets_sum": [
            3.4523242685786784,
            -160.47940117552238,
            -190.83925074137613,
            3955.549595116304,
            4008.6601331950933,
        ],
        "n_train": 3197,
    },
    "ou_plain/paper": {
        "drift_coef": [0.04220472197836463, -4.731456969922701, 0.0, 0.0],
        "drift_alpha": 0.006867522699284876,
        "drift_rmse": [3.385788133088294, 3.2761495254517574],
        "diffusion_coef": [0.72368018068181, -0.04163171530391305, 1.3395160503095556, 0.0],
        "diffusion_alpha": 0.0024012794790039373,
        "diffusion_rmse": [1.201263380082382, 1.0975798727219825],
        "map_coef": [0.04220472197836463, -4.731456969922701, 0.0, 0.0],
        "other_drift_coef": [0.0, -5.714402113728218, 0.0, 0.0],
        "other_diffusion_coef": [1.0029172212146846, 0.0, 0.0, 0.0],
        "drift_method": "naive",
        "first_stage_cd": None,
        "verdict": "usable",
        "behaviour": "stationary",
        "residual_verdict": "close to normal",
        "diag": [
            0.016192589380670207,
            0.9611899254854424,
            0.7070195399185741,
            0.7316785554520757,
            -0.04164647946527537,
            0.2155790845901926,
            0.019984194840448236,
            0.0,
        ],
        "targets_sum": [
            -5.728445254754988,
            10.474808849757196,
            10.474808849757196,
            3313.224793497287,
            3366.481443389163,
        ],
        "n_train": 3199,
    },
    "ou_block/corrected": {
        "drift_coef": [0.0, -6.401582408050371, 0.0, 0.0],
        "drift_alpha": 0.014306470599789598,
        "drift_rmse": [2.7958017121965413, 2.8360070129873756],
        "diffusion_coef": [1.0738149950043072, 0.0, 0.0, 0.0],
        "diffusion_alpha": 0.03770370334535388,
        "diffusion_rmse": [1.5313168237298158, 1.4720301790040513],
        "map_coef": [0.0, -5.275939930815809, 0.0, 0.0],
        "other_drift_coef": [0.056329421289577894, -3.5132798124729345, -0.24147990917678022, 0.0],
        "other_diffusion_coef": [0.47784779428235064, 0.0, 0.7126031765230969, 0.0],
        "drift_method": "lag-1",
        "first_stage_cd": 262.8615173066348,
        "verdict": "usable",
        "behaviour": "stationary",
        "residual_verdict": "close to normal",
        "diag": [
            0.008147052329587508,
            0.9793963857146812,
            0.7894243735146959,
            0.6613263700821166,
            -0.01763136540947145,
            -0.002158113190284361,
            0.900853166691435,
            0.0,
        ],
        "targets_sum": [
            -3.0503796545491317,
            -214.11021013447623,
            -259.79146323769663,
            4315.849736369277,
            4290.964720037212,
        ],
        "n_train": 3196,
    },
    "ou_block/paper": {
        "drift_coef": [0.056329421289577894, -3.5132798124729345, -0.24147990917678022, 0.0],
        "drift_alpha": 0.0017487872408699357,
        "drift_rmse": [2.75434411161472, 2.740648354318792],
        "diffusion_coef": [0.47784779428235064, 0.0, 0.7126031765230969, 0.0],
        "diffusion_alpha": 0.0015180250791322113,
        "diffusion_rmse": [0.7337074747378025, 0.7088832847750907],
        "map_coef": [0.056329421289577894, -3.5132798124729345, -0.24147990917678022, 0.0],
        "other_drift_coef": [0.0, -6.401582408050371, 0.0, 0.0],
        "other_diffusion_coef": [1.0738149950043072, 0.0, 0.0, 0.0],
        "drift_method": "naive",
        "first_stage_cd": None,
        "verdict": "usable",
        "behaviour": "stationary",
        "residual_verdict": "close to normal",
        "diag": [
            0.016072682389963244,
            0.9600873313693657,
            0.7894243735146959,
            0.7906079756994668,
            -0.013240748400129529,
            -0.025998315212863332,
            0.9060173148015347,
            0.0,
        ],
        "targets_sum": [
            -2.4122890491220144,
            6.615231109431619,
            6.615231109431619,
            2114.5316061635494,
            2134.8386412582277,
        ],
        "n_train": 3199,
    },
    "double_well/corrected": {
        "drift_coef": [0.0, 1.2553027760231228, 0.0, -1.1922867054878417],
        "drift_alpha": 0.015395975208957566,
        "drift_rmse": [8.097055882428682, 7.927567838636327],
        "diffusion_coef": [0.5161382658521966, 0.0, 0.1918908319634582, 0.0],
        "diffusion_alpha": 0.02708410133717571,
        "diffusion_rmse": [0.9785217538262829, 0.8671457661690006],
        "map_coef": [0.0, 1.263214773165985, 0.0, -1.1922867054878417],
        "other_drift_coef": [
            -0.10858118339939751,
            1.048713981545991,
            0.14884527491868824,
            -1.0460910543851614,
        ],
        "other_diffusion_coef": [0.5099089240680256, 0.0, 0.18825864379390492, 0.0],
        "drift_method": "lag-1",
        "first_stage_cd": None,
        "verdict": "poor fit",
        "behaviour": "stationary",
        "residual_verdict": "close to normal",
        "diag": [
            0.8562526280991584,
            0.5248889710146304,
            0.9951135212197032,
            0.9820371701294563,
            -0.08183303407231725,
            0.08297522279605207,
            0.0592484917370586,
            0.0,
        ],
        "targets_sum": [
            -168.04735273134372,
            -128.46029735947093,
            -120.42604726491163,
            2655.606882984002,
            2666.0085020498664,
        ],
        "n_train": 3197,
    },
    "double_well/paper": {
        "drift_coef": [
            -0.10858118339939751,
            1.048713981545991,
            0.14884527491868824,
            -1.0460910543851614,
        ],
        "drift_alpha": 0.01891219342279432,
        "drift_rmse": [8.094666949540523, 7.923018118765884],
        "diffusion_coef": [0.5099089240680256, 0.0, 0.18825864379390492, 0.0],
        "diffusion_alpha": 0.0006623116693623062,
        "diffusion_rmse": [0.9728383393452573, 0.8636098146379102],
        "map_coef": [
            -0.10858118339939751,
            1.048713981545991,
            0.14884527491868824,
            -1.0460910543851614,
        ],
        "other_drift_coef": [0.0, 1.2553027760231228, 0.0, -1.1922867054878417],
        "other_diffusion_coef": [0.5161382658521966, 0.0, 0.1918908319634582, 0.0],
        "drift_method": "naive",
        "first_stage_cd": None,
        "verdict": "poor fit",
        "behaviour": "stationary",
        "residual_verdict": "close to normal",
        "diag": [
            0.7677174226706958,
            0.5810711587940192,
            0.9951135212197032,
            0.9857139489397431,
            -0.08135641794990098,
            0.0839149331809228,
            0.06005723184990597,
            0.0,
        ],
        "targets_sum": [
            -170.15809243070527,
            -19.365196671008164,
            -19.365196671008164,
            2626.123186206836,
            2630.845264161143,
        ],
        "n_train": 3199,
    },
    "ar2_block/corrected": {
        "drift_coef": [0.0, -9.91692933799556, 0.0, 0.0],
        "drift_alpha": 0.029641174661941265,
        "drift_rmse": [42.061639983692366, 34.84643315239598],
        "diffusion_coef": [225.9087153508965, 0.0, 3.872515994542215, 0.0],
        "diffusion_alpha": 0.2960782424682633,
        "diffusion_rmse": [399.566563374887, 291.0204519254005],
        "map_coef": [0.0, -7.391236994421942, 0.0, 0.0],
        "other_drift_coef": [0.0, -2.1612672534788553, 0.0, -0.003616261495475289],
        "other_diffusion_coef": [
            81.7608151812385,
            -0.1746647357530015,
            0.36781833657772883,
            0.0014573936284495745,
        ],
        "drift_method": "lag-1",
        "first_stage_cd": 561.180793411543,
        "verdict": "usable",
        "behaviour": "stationary",
        "residual_verdict": "close to normal",
        "diag": [
            0.3793925390955837,
            0.9272537921947417,
            0.8434728526152173,
            0.5298079339525298,
            -0.035923553296041105,
            -0.37160157363842217,
            1.9140103936050073e-08,
            0.0,
        ],
        "targets_sum": [
            27.34458482851598,
            -1247.9804096111352,
            -1674.4333251195274,
            1108836.187654216,
            1165213.4077996563,
        ],
        "n_train": 3196,
    },
    "ar2_block/paper": {
        "drift_coef": [0.0, -2.1612672534788553, 0.0, -0.003616261495475289],
        "drift_alpha": 2.400553359492439,
        "drift_rmse": [36.509823544170615, 30.535179983294146],
        "diffusion_coef": [
            81.7608151812385,
            -0.1746647357530015,
            0.36781833657772883,
            0.0014573936284495745,
        ],
        "diffusion_alpha": 1.8403781270549644,
        "diffusion_rmse": [123.27364642740275, 92.62864862099387],
        "map_coef": [0.0, -2.1612672534788553, 0.0, -0.003616261495475289],
        "other_drift_coef": [0.0, -9.91692933799556, 0.0, 0.0],
        "other_diffusion_coef": [225.9087153508965, 0.0, 3.872515994542215, 0.0],
        "drift_method": "naive",
        "first_stage_cd": None,
        "verdict": "usable",
        "behaviour": "stationary",
        "residual_verdict": "close to normal",
        "diag": [
            0.248123263400217,
            0.9724227229161149,
            0.8434728526152173,
            0.8539855544771044,
            -0.008056064467069217,
            -0.03468569131932586,
            0.9036665805803952,
            0.0,
        ],
        "targets_sum": [
            14.346006634201714,
            -359.340992266131,
            -359.340992266131,
            339489.68666463206,
            351859.3578091123,
        ],
        "n_train": 3199,
    },
}

DIAG = (
    "wasserstein",
    "kde_overlap",
    "acf1_data",
    "acf1_model",
    "residual_skew",
    "residual_excess_kurtosis",
    "residual_normaltest_p",
    "negative_g2_fraction",
)


@pytest.fixture(scope="module")
def series():
    return {name: make() for name, (make, _, _) in SERIES.items()}


@pytest.mark.parametrize("key", list(REFERENCE))
def test_same_results_as_before_optimization(series, key):
    name, est = key.split("/")
    _, dt, block = SERIES[name]
    r = identify_series(
        series[name], dt, estimator=est, block_size=block, random_state=5, n_paths=8
    )
    ref = REFERENCE[key]
    d = r.to_dict()
    close = dict(rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(d["drift"]["coef"], ref["drift_coef"], **close)
    np.testing.assert_allclose(d["diffusion"]["coef"], ref["diffusion_coef"], **close)
    np.testing.assert_allclose(r.model.drift_map_coef_, ref["map_coef"], **close)
    np.testing.assert_allclose(
        d["other_estimator"]["drift"]["coef"], ref["other_drift_coef"], **close
    )
    np.testing.assert_allclose(
        d["other_estimator"]["diffusion"]["coef"], ref["other_diffusion_coef"], **close
    )
    assert d["drift"]["alpha"] == pytest.approx(ref["drift_alpha"], rel=1e-8)
    assert d["diffusion"]["alpha"] == pytest.approx(ref["diffusion_alpha"], rel=1e-8)
    np.testing.assert_allclose(
        [d["drift"]["rmse_train"], d["drift"]["rmse_test"]], ref["drift_rmse"], rtol=1e-8
    )
    np.testing.assert_allclose(
        [d["diffusion"]["rmse_train"], d["diffusion"]["rmse_test"]],
        ref["diffusion_rmse"],
        rtol=1e-8,
    )
    c = d["corrections"]
    assert c.get("drift") == ref["drift_method"]
    if ref["first_stage_cd"] is None:
        assert c.get("first_stage_cd") is None
    else:
        assert c["first_stage_cd"] == pytest.approx(ref["first_stage_cd"], rel=1e-8)
    g = d["diagnostics"]
    assert (g["verdict"], g["behaviour"], g["residual_verdict"]) == (
        ref["verdict"],
        ref["behaviour"],
        ref["residual_verdict"],
    )
    np.testing.assert_allclose([g[k] for k in DIAG], ref["diag"], rtol=1e-8, atol=1e-12)
    t = r.targets
    sums = [float(np.sum(getattr(t, a))) for a in ("y1", "y1_fit", "f", "y2", "y2_fit")]
    np.testing.assert_allclose(sums, ref["targets_sum"], rtol=1e-8, atol=1e-9)
    assert t.n_train == ref["n_train"]


def test_cached_targets_equal_recomputed(series):
    """The targets kept from the fit equal :meth:`KramersMoyal.targets` recomputed."""
    for name in ("ou_block", "double_well"):
        _, dt, block = SERIES[name]
        r = identify_series(series[name], dt, block_size=block, random_state=1, n_paths=4)
        for model, kept in ((r.model, r.targets), (r.other, r.other_targets)):
            fresh = model.targets(series[name])
            np.testing.assert_array_equal(kept.index, fresh.index)
            assert kept.n_train == fresh.n_train
            for a in ("x", "y1", "y1_fit", "f", "y2", "y2_fit"):
                np.testing.assert_allclose(
                    getattr(kept, a), getattr(fresh, a), rtol=1e-9, atol=1e-12
                )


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


def test_normality_matches_scipy():
    from scipy import stats

    from eegctl.identify.diagnostics import _normality

    z = np.random.default_rng(8).standard_t(6, 5000)
    ours = _normality(z)
    ref = (stats.skew(z), stats.kurtosis(z), stats.normaltest(z).pvalue)
    np.testing.assert_allclose(ours, ref, rtol=1e-10)


def test_batched_fits_report_errors_per_series(series):
    """A fit that fails inside the batched Lasso driver (too few rows per fold) is reported for
    that series only; the others get exactly their single-series result."""
    from eegctl.errors import InputError
    from eegctl.identify import identify_many

    x = series["ou_plain"]
    res = identify_many(
        {"ok": x, "few": x[:60]}, 0.0625, random_state={"ok": 3, "few": 4}, cv=25, n_paths=4
    )
    assert isinstance(res["few"], InputError) and "fewer than 2 per fold" in str(res["few"])
    alone = identify_series(x, 0.0625, random_state=3, cv=25, n_paths=4)
    assert res["ok"].to_dict() == alone.to_dict()
