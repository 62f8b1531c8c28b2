"""Unit tests of the typed identify result (eegctl.results.identify)."""

from __future__ import annotations

import copy
import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from eegctl.errors import InputError
from eegctl.identify import identify_series
from eegctl.results import from_json, load, save, to_json
from eegctl.results.identify import ChannelFit, IdentifyResult, RegimeFits, SeriesFit, upgrade_v1
from eegctl.simulate import PolynomialSDE, euler_maruyama

V1 = Path(__file__).resolve().parents[1] / "fixtures" / "v1" / "identify" / "result.json"


@pytest.fixture(scope="module")
def v1() -> dict:
    return json.loads(V1.read_text())


@pytest.fixture(scope="module")
def ou_fit():
    """One identified OU series (theta = 5, g^2 = 0.5) and its typed fit."""
    sde = PolynomialSDE([0.0, -5.0], [0.5])
    x = euler_maruyama(sde, np.array([0.0]), 0.01, 20000, rng=1).x.reshape(-1)
    ident = identify_series(x, 0.01, random_state=0, n_paths=4)
    return ident, SeriesFit.from_identification(ident)


def test_version_1_fixture_upgrades_field_by_field(v1):
    res = load(V1)
    assert isinstance(res, IdentifyResult) and res.schema_version == 2
    assert res.input.sha256 == v1["input"]["sha256"] and res.input.identifiers == v1["input"]["identifiers"]
    assert res.provenance.command_line == v1["provenance"]["command_line"]
    assert res.config == v1["config"] and res.skipped == v1["skipped"]
    assert res.recording.channels == tuple(v1["recording"]["channels"])
    assert res.recording.window.placement == v1["recording"]["window"]["placement"]
    assert res.recording.seizures[0].source == v1["recording"]["seizures"][0]["source"]
    for name, c in v1["channels"].items():
        ch = res.channels[name]
        assert isinstance(ch, ChannelFit) and ch.index == c["index"]
        assert ch.drift.coef == tuple(c["drift"]["coef"]) and ch.diffusion.alpha == c["diffusion"]["alpha"]
        assert ch.other.estimator == c["other_estimator"]["estimator"]
        assert ch.other.diffusion.coef == tuple(c["other_estimator"]["diffusion"]["coef"])
        assert ch.equations == tuple(c["equations"])
        assert ch.corrections.fallbacks == tuple(c["corrections"]["fallbacks"])
        assert ch.corrections.diffusion.method == c["corrections"]["diffusion"]["method"]
        assert ch.diagnostics.kde_overlap == c["diagnostics"]["kde_overlap"]
        assert ch.window.start_s == c["window"]["start_s"] and ch.window.onset_s == c["window"]["onset_s"]
        reg = ch.regimes
        assert reg.pre_ictal.drift.coef == tuple(c["regimes"]["pre-ictal"]["drift"]["coef"])
        assert reg.ictal.diagnostics.verdict == c["regimes"]["ictal"]["diagnostics"]["verdict"]
        assert reg.change.drift_coef == tuple(c["regimes"]["change"]["drift_coef"]) and reg.skipped == {}


def test_version_1_skipped_regimes(v1):
    d = copy.deepcopy(v1)
    d["channels"]["FP1-F7"]["regimes"] = {"skipped": "no seizure onset inside the window"}
    d["channels"]["F8-T8"]["regimes"] = {"pre-ictal": {"skipped": "only 50 samples (need 100)"},
                                         "ictal": v1["channels"]["F8-T8"]["regimes"]["ictal"]}
    res = from_json(IdentifyResult, upgrade_v1(d))
    a, b = res.channels["FP1-F7"].regimes, res.channels["F8-T8"].regimes
    assert a.pre_ictal is None and a.ictal is None and a.change is None
    assert a.skipped == {"pre-ictal": "no seizure onset inside the window", "ictal": "no seizure onset inside the window"}
    assert b.pre_ictal is None and b.ictal is not None and b.change is None
    assert b.skipped == {"pre-ictal": "only 50 samples (need 100)"}


def test_version_1_without_regimes(v1):
    d = copy.deepcopy(v1)
    for c in d["channels"].values():
        del c["regimes"]
    res = from_json(IdentifyResult, upgrade_v1(d))
    assert all(c.regimes is None for c in res.channels.values())


def test_round_trip(tmp_path):
    res = load(V1)
    path = save(tmp_path, res)
    again = load(path)
    assert again == res
    text = path.read_text()
    assert '"kind": "identify"' in text and '"other_estimator"' not in text and '"other"' in text


def test_from_identification_matches_the_estimators(ou_fit):
    ident, fit = ou_fit
    m = ident.model
    assert fit.estimator == "corrected" and fit.other.estimator == "paper"
    assert fit.drift.coef == tuple(float(c) for c in m.drift_coef_)
    assert fit.diffusion.coef == tuple(float(c) for c in m.diffusion_coef_)
    assert fit.drift.alpha == float(m.drift_alpha_)
    assert fit.equations == tuple(m.equations()) and fit.other.equations == tuple(ident.other.equations())
    assert fit.diagnostics.verdict == ident.diagnostics.verdict
    assert fit.diagnostics.n_paths == 4 and fit.dt == 0.01 and fit.basis == ("1", "x", "x^2", "x^3")
    # the known truth: theta = 5, g^2 = 0.5
    assert fit.drift.coef[1] == pytest.approx(-5.0, rel=0.25)
    assert fit.diffusion.coef[0] == pytest.approx(0.5, rel=0.1)
    assert from_json(SeriesFit, json.loads(json.dumps(to_json(fit)))) == fit


def test_sde_is_the_identified_plant(ou_fit):
    ident, fit = ou_fit
    sde = fit.sde()
    assert isinstance(sde, PolynomialSDE)
    x = np.linspace(-0.5, 0.5, 7)
    np.testing.assert_allclose(sde.f(x), ident.model.predict_drift(x))
    np.testing.assert_allclose(sde.g2(x), ident.model.predict_diffusion(x))


def test_regime_change_is_ictal_minus_pre_ictal(ou_fit):
    _, fit = ou_fit
    other = dataclasses.replace(fit, drift=dataclasses.replace(fit.drift, coef=(1.0, 2.0, 3.0, 4.0)))
    reg = RegimeFits.of({"pre-ictal": fit, "ictal": other}, {})
    assert reg.change.drift_coef == tuple(b - a for a, b in zip(fit.drift.coef, (1.0, 2.0, 3.0, 4.0), strict=True))
    assert reg.change.diffusion_coef == (0.0, 0.0, 0.0, 0.0)
    assert RegimeFits.of({"ictal": other}, {"pre-ictal": "too short"}).change is None


def test_channel_fit_of_keeps_every_field(ou_fit):
    _, fit = ou_fit
    res = load(V1)
    ch = ChannelFit.of(fit, index=3, window=res.recording.window)
    assert all(getattr(ch, f.name) == getattr(fit, f.name) for f in dataclasses.fields(SeriesFit))
    assert ch.index == 3 and ch.regimes is None


def test_channel_lookup_is_case_insensitive():
    res = load(V1)
    assert res.channel("fp1-f7") is res.channels["FP1-F7"] and res.channel("nope") is None


@pytest.mark.parametrize("edit, message", [
    (lambda d: d["channels"]["F8-T8"]["drift"]["coef"].__setitem__(2, "abc"),
     r"channels\.F8-T8\.drift\.coef\[2\] must be a number, got 'abc'"),
    (lambda d: d["channels"]["FP1-F7"]["diagnostics"].pop("verdict"), r"channels\.FP1-F7\.diagnostics\.verdict is missing"),
    (lambda d: d["channels"]["FP1-F7"].update(estimator="naive"), r"channels\.FP1-F7\.estimator must be one of"),
    (lambda d: d["channels"]["FP1-F7"]["regimes"]["ictal"]["corrections"].update(bogus=1),
     r"channels\.FP1-F7\.regimes\.ictal\.corrections has an unknown field 'bogus'"),
    (lambda d: d["recording"]["window"].update(onset_s="100"), r"recording\.window\.onset_s must be a number or null"),
])
def test_hand_edited_version_1_file_names_the_field(v1, tmp_path, edit, message):
    d = copy.deepcopy(v1)
    edit(d)
    p = tmp_path / "result.json"
    p.write_text(json.dumps(d))
    with pytest.raises(InputError, match=message):
        load(p)
