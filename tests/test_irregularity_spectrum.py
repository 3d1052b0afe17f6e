"""German irregularity spectra and samples: PSD per octave band, RMS vs the spectrum integral, seeds,
left/right composition, compatibility with MeasuredIrregularity and its CSV format, the CLI."""
from __future__ import annotations

import argparse

import numpy as np
import pytest
from scipy.signal import welch

from ttb_core.track.irregularity import MeasuredIrregularity, read_irregularity_csv
from ttb_core.track.spectrum import (COMPONENTS, GERMAN_HIGH, GERMAN_LOW, SpectrumError, get_spectrum, sample_german)

DX = 0.25


@pytest.fixture(scope="module", params=["german-low", "german-high"])
def long_sample(request):
    return sample_german(request.param, length_m=40000.0, seed=11, dx_m=DX)


def test_psd_follows_spectrum_per_octave_band(long_sample):
    """Welch PSD (one-sided, converted to m^2/(rad/m) of Omega) averaged per octave band within 10 % of the target."""
    spec = get_spectrum(long_sample.spectrum)
    edges = [64.0, 32.0, 16.0, 8.0, 4.0, 2.0, 1.25]                  # wavelengths [m], inside the 1-80 m band
    for c in COMPONENTS:
        f, p = welch(long_sample.components[c], fs=1 / DX, nperseg=4096)
        omega, s = 2 * np.pi * f, p / (2 * np.pi)
        for lmax, lmin in zip(edges[:-1], edges[1:]):
            sel = (omega >= 2 * np.pi / lmax) & (omega < 2 * np.pi / lmin)
            ratio = s[sel].mean() / spec.component(c)(omega[sel]).mean()
            assert ratio == pytest.approx(1.0, abs=0.10), (c, lmax, lmin, ratio)
    # and nothing outside the band (below 1/80 1/m and above 1 1/m)
    f, p = welch(long_sample.components["vertical"], fs=1 / DX, nperseg=4096)
    out = (f > 1.3) | ((f > 0) & (f < 1 / 120))
    assert p[out].max() < 2e-3 * p.max()          # window leakage only


def test_rms_equals_band_integral(long_sample):
    spec = get_spectrum(long_sample.spectrum)
    rms = long_sample.rms()
    for c in COMPONENTS:
        assert rms[c] == pytest.approx(spec.band_rms(c, (1.0, 80.0)), rel=0.02), c


def test_spectrum_constants_match_reference_table():
    """Band standard deviations of german_spectrum.txt (integrated numerically there) [mm]."""
    assert 1e3 * GERMAN_LOW.band_rms("vertical") == pytest.approx(2.07, abs=0.01)
    assert 1e3 * GERMAN_LOW.band_rms("alignment") == pytest.approx(1.50, abs=0.01)
    assert GERMAN_LOW.band_rms("cross_level_angle") == pytest.approx(1.17e-3, rel=0.01)
    assert 1e3 * GERMAN_LOW.band_rms("gauge") == pytest.approx(0.32, abs=0.005)
    assert 1e3 * GERMAN_LOW.band_rms("vertical", (0.5, 120.0)) == pytest.approx(2.57, abs=0.01)
    assert 1e3 * GERMAN_HIGH.band_rms("vertical") == pytest.approx(3.39, abs=0.01)
    assert 1e3 * GERMAN_HIGH.band_rms("alignment") == pytest.approx(2.56, abs=0.01)
    assert 1e3 * GERMAN_HIGH.band_rms("gauge") == pytest.approx(0.44, abs=0.01)
    # cross level as a height difference: 2 b phi_c with 2 b = 1.5 m (the reference quotes 1.435 m x angle)
    o = np.linspace(0.1, 5.0, 7)
    np.testing.assert_allclose(GERMAN_LOW.cross_level(o), 1.5 ** 2 * GERMAN_LOW.cross_level_angle(o))


def test_left_right_rails_from_components():
    s = sample_german("german-low", 500.0, seed=2)
    c = s.components
    np.testing.assert_allclose((s.z_left_m + s.z_right_m) / 2, c["vertical"], atol=1e-15)
    np.testing.assert_allclose(s.z_left_m - s.z_right_m, c["cross_level"], atol=1e-15)
    np.testing.assert_allclose((s.y_left_m + s.y_right_m) / 2, c["alignment"], atol=1e-15)
    np.testing.assert_allclose(s.y_left_m - s.y_right_m, c["gauge"], atol=1e-15)
    assert s.x_m[0] == 0.0 and s.x_m[-1] == pytest.approx(500.0) and np.allclose(np.diff(s.x_m), DX)
    # the components are independent draws (nearly uncorrelated)
    r = np.corrcoef(np.vstack([c[k] for k in COMPONENTS]))
    assert np.abs(r - np.eye(4)).max() < 0.2


def test_seeds_reproducible_and_distinct():
    a = sample_german("german-high", 300.0, seed=5)
    b = sample_german("german-high", 300.0, seed=5)
    c = sample_german("german-high", 300.0, seed=6)
    for f in ("z_left_m", "z_right_m", "y_left_m", "y_right_m"):
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f))
        assert np.abs(getattr(a, f) - getattr(c, f)).max() > 1e-4
    # a shorter sample with the same seed is a different record (its own period), still on the spectrum
    assert sample_german("german-high", 100.0, seed=5).period_m >= 4 * 80.0


def test_measured_irregularity_and_csv_roundtrip(tmp_path):
    s = sample_german("german-low", 200.0, seed=9)
    m = s.to_measured()
    assert isinstance(m, MeasuredIrregularity)
    xq = np.array([0.1, 50.37, 199.9])
    for got, want in zip(m.at(xq), s.at(xq)):
        np.testing.assert_allclose(got, want)
    p = s.write_csv(tmp_path / "irr.csv")
    with pytest.raises(FileExistsError):
        s.write_csv(p)
    back = read_irregularity_csv(p)
    np.testing.assert_allclose(back.x_m, s.x_m, atol=1e-4)
    for f in ("z_left_m", "z_right_m", "y_left_m", "y_right_m"):
        np.testing.assert_allclose(getattr(back, f), getattr(s, f), atol=1e-9)


def test_bad_inputs_raise_clear_errors():
    with pytest.raises(SpectrumError, match="german-mid"):
        get_spectrum("german-mid")
    with pytest.raises(SpectrumError, match="Nyquist"):
        sample_german("german-low", 100.0, dx_m=0.8)
    with pytest.raises(SpectrumError, match="wavelength band"):
        sample_german("german-low", 100.0, wavelength_band_m=(80.0, 1.0))
    with pytest.raises(SpectrumError, match="length"):
        sample_german("german-low", -5.0)


def test_cli_irregularity(tmp_path, capsys):
    from ttb_nodes.cli_bridge import BridgeCliError, register

    p = argparse.ArgumentParser(prog="ttb")
    register(p.add_subparsers(dest="command", required=True))
    out = tmp_path / "irr.csv"
    png = tmp_path / "irr.png"
    try:
        import matplotlib  # noqa: F401  (optional dependency: the plot part runs only where it is installed)
        plot = ["--plot", str(png)]
    except ImportError:
        plot = []
    a = p.parse_args(["irregularity", "--spectrum", "german-high", "--length", "400", "--seed", "3", "--csv", str(out)] + plot)
    assert a.fn(a) == 0
    assert not plot or png.stat().st_size > 1000
    back = read_irregularity_csv(out)
    ref = sample_german("german-high", 400.0, seed=3)
    np.testing.assert_allclose(back.z_left_m, ref.z_left_m, atol=1e-9)
    assert "RMS" in capsys.readouterr().out
    with pytest.raises(BridgeCliError, match="exists already"):
        a.fn(a)
    a = p.parse_args(["irregularity", "--length", "0"])
    with pytest.raises(BridgeCliError, match="--length"):
        a.fn(a)
    with pytest.raises(SystemExit):
        p.parse_args(["irregularity", "--spectrum", "german-mid", "--length", "10"])


def test_a_refined_sample_is_the_same_record():
    """One phase per spectral line in the band: dx / 4 gives the same record (same period) at more points."""
    a = sample_german("german-low", 300.0, seed=4, dx_m=0.25)
    b = sample_german("german-low", 300.0, seed=4, dx_m=0.0625)
    assert a.period_m == b.period_m
    for f in ("z_left_m", "z_right_m", "y_left_m", "y_right_m"):
        np.testing.assert_allclose(getattr(b, f)[::4], getattr(a, f), atol=1e-12)


def test_the_interpolated_rail_profile_has_a_continuous_slope():
    """A 1 m harmonic sampled at 1/16 m: the spline reproduces it and its slope to 0.1 % (the wheel's vertical
    velocity V dz/dx); linear interpolation has slope kinks of 20 % of the slope amplitude at every sample."""
    dx, lam, amp = 1.0 / 16, 1.0, 1e-4
    x = np.arange(0.0, 20.0 + dx / 2, dx)
    z = amp * np.sin(2 * np.pi * x / lam)
    m = MeasuredIrregularity(x, z, z, 0 * z, 0 * z)
    xq = np.linspace(2.0, 18.0, 4001)
    np.testing.assert_allclose(m.at(xq)[0], amp * np.sin(2 * np.pi * xq / lam), atol=1e-3 * amp)
    h = 1e-7
    slope = (m.at(xq + h)[0] - m.at(xq - h)[0]) / (2 * h)
    exact = amp * 2 * np.pi / lam * np.cos(2 * np.pi * xq / lam)
    np.testing.assert_allclose(slope, exact, atol=1e-3 * amp * 2 * np.pi / lam)
    knots = x[(x > 2.0) & (x < 18.0)]                  # left and right slopes at the samples agree
    left = (m.at(knots)[0] - m.at(knots - h)[0]) / h
    right = (m.at(knots + h)[0] - m.at(knots)[0]) / h
    assert np.abs(left - right).max() < 1e-3 * amp * 2 * np.pi / lam
    assert np.all(m.at(np.array([-0.01, 20.01]))[0] == 0.0)
