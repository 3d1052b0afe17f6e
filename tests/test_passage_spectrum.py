"""Quasi-static passage spectrum (ttb_core.analysis.passage) against closed forms and a time-domain passage.

Every expected value is analytic or computed here independently of the module: the half-sine pulse transform,
the Dirichlet kernel of equally spaced equal axles, and a moving-load response u(t) built sample by sample,
differentiated and Fourier transformed with numpy. The last test runs the real bridge and train models.
"""
from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from ttb_core.analysis import passage as ps

V = 350.0 / 3.6          # m/s
L = 180.0                # m


def half_sine_hat(f, span_m, v):
    """I_hat of I(x) = sin(pi x / L) on [0, L] (a half-sine pulse of duration T = L / v):
    int_0^T sin(pi t / T) exp(-i 2 pi f t) dt = (2 T / pi) exp(-i pi f T) cos(pi f T) / (1 - 4 f^2 T^2)."""
    t = span_m / v
    f = np.asarray(f, float)
    return (2 * t / np.pi) * np.exp(-1j * np.pi * f * t) * np.cos(np.pi * f * t) / (1 - 4 * (f * t) ** 2)


def test_half_sine_influence_spectrum_matches_closed_form():
    """I_hat of a half sine equals the half-sine pulse transform (complex: modulus and phase), to 1e-6 of I_hat(0)
    on a uniform and on a non-uniform grid."""
    x = np.linspace(0.0, L, 4001)
    t = L / V
    f = np.array([0.0, 0.1, 0.3, 0.45, 0.7, 1.1, 1.7, 2.9])      # avoids f T = 1/2 (removable 0/0 of the formula)
    got = ps.influence_spectrum(x, np.sin(np.pi * x / L), V, f)
    ref = half_sine_hat(f, L, V)
    assert abs(ref[0] - 2 * t / np.pi) < 1e-12                     # the formula's own check: int sin = 2 T / pi
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-6 * 2 * t / np.pi)
    # a non-uniform grid (smoothstep spacing, steps 0 .. 0.07 m): the trapezoid weights follow the steps
    sg = np.linspace(0.0, 1.0, 4001)
    xn = L * sg ** 2 * (3 - 2 * sg)
    got = ps.influence_spectrum(xn, np.sin(np.pi * xn / L), V, f)
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-6 * 2 * t / np.pi)
    # a scalar frequency gives a scalar
    assert np.ndim(ps.influence_spectrum(x, np.sin(np.pi * x / L), V, 0.3)) == 0


def test_half_sine_span_line_where_closed_form_derivative_vanishes():
    """Single unit axle: the maximum of (2 pi f)^2 |I_hat| (first lobe, 0 < f T < 3/2) is where d/du of
    u^2 cos(pi u) / (1 - 4 u^2), u = f T, vanishes (solved here with brentq), to 1e-6 relative."""
    def dg(u):       # derivative numerator of g(u) = u^2 cos(pi u) / (1 - 4 u^2)
        return ((2 * u * np.cos(np.pi * u) - np.pi * u ** 2 * np.sin(np.pi * u)) * (1 - 4 * u ** 2)
                + 8 * u ** 3 * np.cos(np.pi * u))

    u_star = brentq(dg, 0.6, 1.4, xtol=1e-14)
    t = L / V
    x = np.linspace(0.0, L, 4001)
    r = ps.passage_lines(x, np.sin(np.pi * x / L), [0.0], [1.0], V, span_m=L)
    assert r["span_line_interior"]
    assert abs(r["span_line_hz"] * t - u_star) < 1e-6 * u_star
    # the default band is the first lobe: it ends at the first zero of cos(pi f T), f T = 3/2
    assert abs(r["span_band_hz"][1] * t - 1.5) < 1.5 * r["df_hz"] * t
    assert abs(r["v_over_span_hz"] - V / L) < 1e-12
    # a single axle has no train notch, and the product is the span factor: its first peak is the span line
    assert np.isnan(r["train_notch_hz"])
    assert abs(r["peaks"][0]["f_hz"] * t - u_star) < 1e-6 * u_star


def test_equal_axles_dirichlet_kernel():
    """N equal loads P every d: |S| = P |sin(N pi f d / v) / sin(pi f d / v)|, zeros at k v / (N d), maxima N P
    at k v / d; the first zero found by passage_lines is v / (N d) to 1e-6 relative."""
    n, d, p = 8, 25.0, 130e3
    xa = d * np.arange(n)
    f = np.array([0.05, 0.21, 0.33, 0.77, 1.3, 2.05, 2.9])
    u = np.pi * f * d / V
    np.testing.assert_allclose(np.abs(ps.axle_pattern_spectrum(xa, np.full(n, p), V, f)),
                               p * np.abs(np.sin(n * u) / np.sin(u)), rtol=1e-12)
    zeros = np.arange(1, n) * V / (n * d)
    assert np.all(np.abs(ps.axle_pattern_spectrum(xa, p, V, zeros)) < 1e-9 * n * p)
    peaks = np.arange(0, 3) * V / d
    np.testing.assert_allclose(np.abs(ps.axle_pattern_spectrum(xa, p, V, peaks)), n * p, rtol=1e-12)
    x = np.linspace(0.0, L, 2001)
    r = ps.passage_lines(x, np.sin(np.pi * x / L), xa, p, V, train_length_m=n * d)
    assert abs(r["train_notch_hz"] - V / (n * d)) < 1e-6 * V / (n * d)
    assert r["train_notch_rel"] < 1e-6
    assert abs(r["v_over_train_hz"] - V / (n * d)) < 1e-12


def two_span_line(x, l1=120.0, l2=60.0, back=0.35):
    """A continuous-girder-like influence line: + half sine over [0, l1], - back x half sine over [l1, l1 + l2]."""
    x = np.asarray(x, float)
    return np.where((x >= 0) & (x <= l1), np.sin(np.pi * x / l1), 0.0) - \
        back * np.where((x > l1) & (x <= l1 + l2), np.sin(np.pi * (x - l1) / l2), 0.0)


def test_factorisation_against_time_domain_passage():
    """u(t) = sum_a P_a I(x_ref0 + v t - x_a) on a 2 ms grid; FT(u) = exp(i 2 pi f x_ref0 / v) I_hat S (complex,
    to 1e-5 of max |U|), and |FT(d2u/dt2)| (second differences) = (2 pi f)^2 |I_hat| |S| over 0-3 Hz, to 2e-4 of
    its maximum (the second difference's own error is (2 pi f dt)^2 / 12 < 1.2e-4) and to 1e-3 of the local
    value at four lines."""
    xa = np.array([0.0, 2.5, 17.5, 20.0, 25.0, 27.5, 42.5, 45.0, 61.0, 63.5])     # behind the leading axle
    pa = np.array([140, 140, 131, 131, 120, 125, 138, 138, 110, 112.0]) * 1e3
    x_ref0, dt = -5.0, 2e-3
    t = np.arange(0.0, (180.0 + xa.max() + 15.0) / V, dt)
    u = (pa[None, :] * two_span_line(x_ref0 + V * t[:, None] - xa[None, :])).sum(axis=1)
    assert u[0] == 0 and u[-1] == 0                              # the train starts and ends off the girder
    nfft = 1 << 15
    f = np.fft.rfftfreq(nfft, dt)
    band = (f > 0) & (f <= 3.0)
    fb = f[band]
    x = np.linspace(0.0, 180.0, 6001)                           # 0.03 m: the kink at 120 m on a node
    ih = ps.influence_spectrum(x, two_span_line(x), V, fb)
    s = ps.axle_pattern_spectrum(xa, pa, V, fb)
    u_num = np.fft.rfft(u, nfft)[band] * dt
    u_mod = np.exp(2j * np.pi * fb * x_ref0 / V) * ih * s
    assert np.max(np.abs(u_num - u_mod)) < 1e-5 * np.max(np.abs(u_mod))
    a_num = np.abs(np.fft.rfft(np.diff(u, 2) / dt ** 2, nfft)[band]) * dt
    a_mod, span, pattern = ps.quasi_static_acceleration_spectrum(x, two_span_line(x), xa, pa, V, fb)
    np.testing.assert_allclose(a_mod, span * pattern, rtol=1e-12)
    assert np.max(np.abs(a_num - a_mod)) < 2e-4 * a_mod.max()
    for f0 in (0.3, 0.7, 1.2, 2.2):                               # a few lines, each to 0.1 % of its own value
        k = int(np.argmin(np.abs(fb - f0)))
        assert abs(a_num[k] - a_mod[k]) < 1e-3 * a_mod[k]


def test_paper_bridge_span_line_cancelled_by_train():
    """Paper bridge main-span mid + the paper-new train: span line within 15 % of v / 180 m, train notch within
    3 % of v / (8 x 25 m), and the largest product peak below 1 Hz not within 0.05 Hz of 0.54 Hz; the
    product has a lobe below the notch and one between the notch and the second zero 2 v / (8 x 25 m)."""
    r = ps.paper_passage_lines("paper-new")
    assert abs(r["speed_ms"] - V) < 1e-9 and r["n_axles"] == 32 and r["train_length_m"] == 200.0
    f_span, f_notch = V / 180.0, V / 200.0
    assert r["span_line_interior"]
    assert abs(r["span_line_hz"] - f_span) < 0.15 * f_span
    assert abs(r["train_notch_hz"] - f_notch) < 0.03 * f_notch
    below = [p for p in r["peaks"] if p["f_hz"] < 1.0]
    top = max(below, key=lambda p: p["a_qs"])
    assert abs(top["f_hz"] - 0.54) > 0.05
    assert any(p["f_hz"] < r["train_notch_hz"] for p in below)
    assert any(r["train_notch_hz"] < p["f_hz"] < 2 * f_notch for p in below)
