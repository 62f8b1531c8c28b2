"""Sampling and aliasing checks of the downsampling, and --antialias (issue 13, item 4)."""

from __future__ import annotations

import numpy as np
import pytest

from eegctl.preprocess import prepare_recording
from eegctl.preprocess.sampling import (
    antialias_lowpass,
    block_transfer,
    check_sampling,
    max_downsample,
)
from tests.helpers import ROOT, shared_file

SAMPLE = ROOT / "data" / "chb00_01.edf"
OMBAO = ("ombao", "ombao_8ch_preictal_ictal.edf")


def test_block_average_gain_is_the_dirichlet_kernel():
    """The bundled sample's case (256 Hz / 16): 10 Hz at -6.5 dB, 60 Hz at -24 dB, zeros at
    multiples of 16 Hz (the issue rounds -23.6 to -24); and the closed form equals a direct block mean of a sinusoid."""
    db = 20 * np.log10(np.abs(block_transfer(np.array([10.0, 60.0]), 256.0, 16)))
    np.testing.assert_allclose(db, [-6.53, -23.63], atol=0.01)
    assert abs(block_transfer(np.array([16.0]), 256.0, 16)[0]) < 1e-12
    t = np.arange(256 * 64) / 256.0
    means = np.cos(2 * np.pi * 10.0 * t).reshape(-1, 16).mean(axis=1)
    amp = np.sqrt(2 * np.mean(means**2))
    assert amp == pytest.approx(abs(block_transfer(np.array([10.0]), 256.0, 16)[0]), rel=0.01)


def _signal(sfreq, seconds, onset_s, pre, ict, seed=0):
    """Noise plus sinusoids: ``pre``/``ict`` lists of (Hz, amplitude) before/after onset."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(seconds * sfreq)) / sfreq
    x = 0.05 * rng.standard_normal(t.size)
    for part, comps in ((t < onset_s, pre), (t >= onset_s, ict)):
        for f, a in comps:
            x[part] += a * np.sin(2 * np.pi * f * t[part])
    return x[:, None], int(onset_s * sfreq)


def test_rhythm_near_nyquist_warns_with_the_largest_factor():
    x, onset = _signal(256.0, 90, 40, pre=[], ict=[(7.0, 1.0)])
    s = check_sampling(x, 256.0, 16, ["c"], onset=onset)
    assert s.channels["c"].rhythm_hz == pytest.approx(7.0, abs=0.25)
    assert any("within 20% of the Nyquist frequency 8 Hz" in w for w in s.warnings), s.warnings
    assert s.max_downsample == max_downsample(7.0, 256.0) == 14  # 0.8 * 256 / 14 = 14.6 >= 2 * 7
    assert not any("Nyquist" in w for w in check_sampling(x, 256.0, 8, ["c"], onset=onset).warnings)


def test_background_alpha_alone_does_not_warn():
    """10 Hz alpha before and during the seizure, a 3 Hz ictal rhythm: the rhythm is 3 Hz."""
    x, onset = _signal(256.0, 90, 40, pre=[(10.0, 1.0)], ict=[(10.0, 1.0), (3.0, 0.5)])
    s = check_sampling(x, 256.0, 16, ["c"], onset=onset)
    assert s.channels["c"].rhythm_hz == pytest.approx(3.0, abs=0.25)
    assert not any("Nyquist" in w for w in s.warnings), s.warnings
    # no seizure known: the window's peak outside the alpha band
    w = check_sampling(x, 256.0, 16, ["c"])
    assert w.channels["c"].rhythm_source == "window"
    assert w.channels["c"].rhythm_hz == pytest.approx(3.0, abs=0.25)
    # ... but alpha does alias: 10 Hz lands on 6 Hz at -6.5 dB
    c = s.channels["c"]
    assert (c.alias_from_hz, c.alias_to_hz) == (pytest.approx(10.0, abs=0.25), pytest.approx(6.0, abs=0.25))
    assert c.alias_gain_db == pytest.approx(-6.5, abs=0.3)


def test_antialias_removes_the_aliased_power():
    x, onset = _signal(256.0, 90, 40, pre=[(10.0, 1.0)], ict=[(10.0, 1.0), (3.0, 0.5)])
    plain = check_sampling(x, 256.0, 16, ["c"], onset=onset)
    filtered = check_sampling(x, 256.0, 16, ["c"], onset=onset, antialias=True)
    assert plain.channels["c"].aliased_db > -10 and any("aliases power" in w for w in plain.warnings)
    assert filtered.channels["c"].aliased_db < plain.channels["c"].aliased_db - 30
    assert filtered.cutoff_hz == pytest.approx(6.4)
    y = antialias_lowpass(x, 256.0, 16)
    t = np.arange(x.shape[0]) / 256.0
    keep = np.abs(y[:, 0] @ np.exp(-2j * np.pi * 3.0 * t)) / np.abs(x[:, 0] @ np.exp(-2j * np.pi * 3.0 * t))
    drop = np.abs(y[:, 0] @ np.exp(-2j * np.pi * 10.0 * t)) / np.abs(x[:, 0] @ np.exp(-2j * np.pi * 10.0 * t))
    assert keep == pytest.approx(1.0, abs=0.01) and drop < 1e-3


def test_bundled_sample_alpha_aliases_to_6_hz():
    prep = prepare_recording(SAMPLE)
    s = prep.sampling
    comps = np.array([(c.alias_from_hz, c.alias_to_hz, c.alias_gain_db) for c in s.channels.values()])
    med = np.median(comps, axis=0)
    print("sample strongest aliased component (median over channels):", med, s.warnings)
    assert med[0] == pytest.approx(10.0, abs=0.5) and med[1] == pytest.approx(6.0, abs=0.5)
    assert med[2] == pytest.approx(-6.5, abs=0.6)
    assert any("aliases power" in w for w in s.warnings)
    assert not any("Nyquist" in w for w in s.warnings)  # its seizure rhythm (3.5 Hz) fits 16 Hz


def test_ombao_at_100hz_over_16_warns():
    prep = prepare_recording(shared_file(*OMBAO), downsample=16)
    s = prep.sampling
    print(s.warnings, {k: c.rhythm_hz for k, c in s.channels.items()})
    for ch in ("T5", "Cz", "P3"):
        assert 4.0 <= s.channels[ch].rhythm_hz <= 6.0
    assert any("lies above the Nyquist frequency 3.12 Hz" in w for w in s.warnings), s.warnings
    assert s.max_downsample is not None and 4 <= s.max_downsample <= 9
    assert any(f"the largest downsample factor that keeps it is {s.max_downsample}" in w for w in s.warnings)
    at4 = prepare_recording(shared_file(*OMBAO), downsample=4).sampling
    assert not any("Nyquist" in w for w in at4.warnings)


def test_antialias_changes_the_window_only_when_asked():
    plain = prepare_recording(SAMPLE, ["P8-O2"])
    again = prepare_recording(SAMPLE, ["P8-O2"], antialias=False)
    filt = prepare_recording(SAMPLE, ["P8-O2"], antialias=True)
    np.testing.assert_array_equal(plain.data, again.data)
    assert not np.allclose(plain.data, filt.data)
    assert filt.sampling.antialias and -0.5 <= filt.data.min() and filt.data.max() <= 0.5
