"""Pipeline configuration: defaults < file < overrides, unknown keys, types, the case files."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Literal

import pytest

from eegctl.control.vdp_config import VdPConfig
from eegctl.errors import ConfigError
from eegctl.pipeline.config import (
    apply_overrides,
    build,
    config_to_dict,
    load_config,
    load_toml,
    parse_override,
)
from eegctl.pipeline.validate import load_case, pipelines_dir
from eegctl.pipeline.validate_config import CASES


@dataclass(frozen=True)
class Inner:
    gain: float = 0.5
    modes: tuple[Literal["a", "b"], ...] = ("a",)
    limit: float | None = None


@dataclass(frozen=True)
class Outer:
    name: str = "x"
    n: int = 3
    flag: bool = False
    inner: Inner = field(default_factory=Inner)


def test_defaults_file_overrides_precedence(tmp_path):
    f = tmp_path / "p.toml"
    f.write_text('n = 4\n[inner]\ngain = 0.2\n')
    assert load_config(Outer) == Outer()
    cfg = load_config(Outer, f)
    assert cfg.n == 4 and cfg.inner.gain == 0.2 and cfg.name == "x"
    cfg = load_config(Outer, f, ["inner.gain=0.7", "name=hello world", 'inner.modes=["a", "b"]'])
    assert cfg.inner.gain == 0.7 and cfg.name == "hello world" and cfg.inner.modes == ("a", "b")
    assert cfg.n == 4


def test_unknown_key_suggests(tmp_path):
    with pytest.raises(ConfigError, match="unknown setting 'inner.gian'.*Did you mean 'gain'"):
        build(Outer, {"inner": {"gian": 1}})
    with pytest.raises(ConfigError, match="Did you mean 'flag'"):
        load_config(Outer, None, ["flga=true"])


def test_type_checks_and_coercion():
    assert build(Outer, {"inner": {"gain": 1}}).inner.gain == 1.0
    assert isinstance(build(Outer, {"inner": {"gain": 1}}).inner.gain, float)
    assert build(Outer, {"inner": {"limit": 2}}).inner.limit == 2.0
    with pytest.raises(ConfigError, match="n must be an integer"):
        build(Outer, {"n": 2.5})
    with pytest.raises(ConfigError, match="inner.gain must be a number"):
        build(Outer, {"inner": {"gain": "fast"}})
    with pytest.raises(ConfigError, match="flag must be true or false"):
        build(Outer, {"flag": 1})
    with pytest.raises(ConfigError, match=r"inner.modes\[0\] must be one of 'a', 'b'"):
        build(Outer, {"inner": {"modes": ["c"]}})
    with pytest.raises(ConfigError, match="must be a table"):
        build(Outer, {"inner": 3})


def test_parse_override():
    assert parse_override("a.b=1e-3") == (["a", "b"], 1e-3)
    assert parse_override("a=[1, 2]") == (["a"], [1, 2])
    assert parse_override("a=low-noise") == (["a"], "low-noise")
    assert parse_override("a=inf") == (["a"], float("inf"))
    with pytest.raises(ConfigError, match="KEY=VALUE"):
        parse_override("gain")
    assert apply_overrides({"a": {"b": 1}}, ["a.c=2"]) == {"a": {"b": 1, "c": 2}}


def test_extends_and_bad_files(tmp_path):
    (tmp_path / "base.toml").write_text('n = 5\n[inner]\ngain = 0.1\nlimit = 3.0\n')
    (tmp_path / "child.toml").write_text('extends = "base.toml"\n[inner]\ngain = 0.3\n')
    cfg = build(Outer, load_toml(tmp_path / "child.toml"))
    assert cfg.n == 5 and cfg.inner.gain == 0.3 and cfg.inner.limit == 3.0
    (tmp_path / "bad.toml").write_text("n = = 3")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_toml(tmp_path / "bad.toml")
    with pytest.raises(ConfigError, match="not found"):
        load_toml(tmp_path / "missing.toml")


def test_resolved_config_is_json():
    d = config_to_dict(VdPConfig())
    json.dumps(d)
    assert d["control"]["u_max"] == "inf" and d["dt"] == 0.02


@pytest.mark.parametrize("case", CASES)
def test_case_files_load(case):
    cfg = load_case(case)
    assert cfg.name == case and cfg.dt == 0.02 and cfg.n_seeds == 5
    assert (pipelines_dir() / "vdp.toml").is_file()


def test_case_values_and_vdp_defaults_agree():
    assert build(VdPConfig, {k: v for k, v in load_toml(pipelines_dir() / "vdp.toml").items() if k != "execution"}) == VdPConfig()
    assert len(load_case("robustness").settings()) == 12
    m = load_case("multiplicative")
    assert m.system.noise == "multiplicative" and (m.system.s1, m.system.s2, m.system.eps) == (0.8, 1.0, 0.1)
    assert load_case("ngrc-vs-sngrc").perturbation.amplitude < load_case("low-noise").perturbation.amplitude


def test_validation_of_science_settings():
    with pytest.raises(ConfigError, match="spectral radius"):
        build(VdPConfig, {"control": {"gain": 1.0}})
    with pytest.raises(ConfigError, match="scales"):
        build(VdPConfig, {"control": {"scales": [1.0]}})
    with pytest.raises(ConfigError, match="case must be one of"):
        load_case("low-nosie")
