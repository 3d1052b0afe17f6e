"""German high-speed track irregularity spectra (low and high interference) and seeded rail samples.

One-sided PSDs of the spatial angular frequency Omega [rad/m], S in m^2/(rad/m) (cross level: rad^2/(rad/m)),
constants Omega_c = 0.8246, Omega_r = 0.0206, Omega_s = 0.4380 rad/m, b = 0.75 m (reference:
german_spectrum.txt; the same constants as in many public vehicle-track codes):
    vertical profile  S_v(O) = A_v Oc^2 / ((O^2 + Or^2)(O^2 + Oc^2))
    alignment         S_a(O) = A_a Oc^2 / ((O^2 + Or^2)(O^2 + Oc^2))
    cross level angle S_c(O) = (A_v / b^2) Oc^2 O^2 / ((O^2 + Or^2)(O^2 + Oc^2)(O^2 + Os^2))
    gauge             S_g(O) = A_g Oc^2 O^2 / ((O^2 + Or^2)(O^2 + Oc^2)(O^2 + Os^2))
Definitions (REP 103: z up, y left; rails L = left, R = right):
    profile      v  = (z_L + z_R) / 2            alignment  a = (y_L + y_R) / 2
    cross level  dz = z_L - z_R = 2 b phi_c      (phi_c the cross-level angle of S_c, 2 b = 1.5 m the
                                                 lateral distance of the rolling circles, consistent with the
                                                 A_v / b^2 scaling: S_dz = 4 A_v Oc^2 O^2 / (...))
    gauge        g  = y_L - y_R                  (positive: wider gauge; the left rail moves +y, the right -y)
so  z_L = v + dz/2, z_R = v - dz/2, y_L = a + g/2, y_R = a - g/2, the four components independent.
Sample: spectral representation on an FFT grid (Shinozuka & Deodatis, Appl. Mech. Rev. 44 (1991)):
    eta(x) = sum_k sqrt(2 S(O_k) dO) cos(O_k x + phi_k),  O_k = k dO,  dO = 2 pi / P,  phi_k ~ U(0, 2 pi)
for O_k in the wavelength band [lambda_min, lambda_max] (default 1-80 m), P >= max(length, 4 lambda_max)
the period of the generated record; the returned length is the first ``length_m`` of it. Over a full period
var(eta) = sum_k S(O_k) dO (the band integral of S up to the grid quadrature). One phase is drawn per line in
the band, so a sample refined by dx / 2^m (the same period P) is the same record at more points.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.integrate import quad

from .irregularity import CSV_COLUMNS, MeasuredIrregularity

OMEGA_C, OMEGA_R, OMEGA_S, B_HALF = 0.8246, 0.0206, 0.4380, 0.75


class SpectrumError(ValueError):
    """A spectrum name or sampling parameter that cannot be used (names the value and the expected form)."""


@dataclass(frozen=True)
class GermanSpectrum:
    """Constants of one German spectrum level; the PSD functions take Omega [rad/m]."""

    name: str
    a_v: float          # m rad
    a_a: float
    a_g: float
    omega_c: float = OMEGA_C
    omega_r: float = OMEGA_R
    omega_s: float = OMEGA_S
    b_m: float = B_HALF

    def _base(self, o):
        """Oc^2 / ((O^2 + Or^2)(O^2 + Oc^2))."""
        o = np.asarray(o, float)
        return self.omega_c ** 2 / ((o * o + self.omega_r ** 2) * (o * o + self.omega_c ** 2))

    def vertical(self, o):
        """S_v = A_v Oc^2 / ((O^2 + Or^2)(O^2 + Oc^2)) [m^2/(rad/m)]."""
        return self.a_v * self._base(o)

    def alignment(self, o):
        """S_a = A_a Oc^2 / ((O^2 + Or^2)(O^2 + Oc^2)) [m^2/(rad/m)]."""
        return self.a_a * self._base(o)

    def cross_level_angle(self, o):
        """S_c = (A_v / b^2) Oc^2 O^2 / ((O^2 + Or^2)(O^2 + Oc^2)(O^2 + Os^2)) [rad^2/(rad/m)]."""
        o = np.asarray(o, float)
        return self.a_v / self.b_m ** 2 * self._base(o) * o * o / (o * o + self.omega_s ** 2)

    def cross_level(self, o):
        """Height difference dz = z_L - z_R = 2 b phi_c: S_dz = (2 b)^2 S_c [m^2/(rad/m)]."""
        return (2 * self.b_m) ** 2 * self.cross_level_angle(o)

    def gauge(self, o):
        """S_g = A_g Oc^2 O^2 / ((O^2 + Or^2)(O^2 + Oc^2)(O^2 + Os^2)) [m^2/(rad/m)] (gauge deviation y_L - y_R)."""
        o = np.asarray(o, float)
        return self.a_g * self._base(o) * o * o / (o * o + self.omega_s ** 2)

    def component(self, name: str):
        """The PSD function of 'vertical', 'alignment', 'cross_level' (height difference) or 'gauge'."""
        try:
            return {"vertical": self.vertical, "alignment": self.alignment, "cross_level": self.cross_level,
                    "gauge": self.gauge, "cross_level_angle": self.cross_level_angle}[name]
        except KeyError:
            raise SpectrumError(f"component '{name}': expected vertical, alignment, cross_level or gauge") from None

    def band_rms(self, component: str, wavelength_band_m=(1.0, 80.0)) -> float:
        """sqrt( integral of S over O in [2 pi / lambda_max, 2 pi / lambda_min] ) (quadrature)."""
        lo, hi = _band(wavelength_band_m)
        return math.sqrt(quad(self.component(component), lo, hi, limit=400)[0])


GERMAN_LOW = GermanSpectrum("german-low", 4.032e-7, 2.119e-7, 0.532e-7)
GERMAN_HIGH = GermanSpectrum("german-high", 10.80e-7, 6.125e-7, 1.032e-7)
SPECTRA = {s.name: s for s in (GERMAN_LOW, GERMAN_HIGH)}
COMPONENTS = ("vertical", "alignment", "cross_level", "gauge")


def get_spectrum(name: str) -> GermanSpectrum:
    """'german-low' or 'german-high'."""
    try:
        return SPECTRA[name]
    except KeyError:
        raise SpectrumError(f"spectrum '{name}': expected one of {', '.join(SPECTRA)}") from None


def _band(band) -> tuple[float, float]:
    """(O_min, O_max) = (2 pi / lambda_max, 2 pi / lambda_min)."""
    lmin, lmax = float(band[0]), float(band[1])
    if not (0 < lmin < lmax and np.isfinite(lmax)):
        raise SpectrumError(f"wavelength band {band}: expected 0 < lambda_min < lambda_max [m]")
    return 2 * math.pi / lmax, 2 * math.pi / lmin


@dataclass(frozen=True)
class IrregularitySample:
    """A seeded sample: x [m] and the rails' vertical / lateral irregularities [m], plus the components."""

    x_m: np.ndarray
    z_left_m: np.ndarray
    z_right_m: np.ndarray
    y_left_m: np.ndarray
    y_right_m: np.ndarray
    components: dict = field(repr=False)         # vertical, alignment, cross_level, gauge [m]
    spectrum: str = ""
    seed: int = 0
    wavelength_band_m: tuple = (1.0, 80.0)
    period_m: float = 0.0

    def to_measured(self) -> MeasuredIrregularity:
        """The same sample as a ``MeasuredIrregularity`` (cubic spline through the samples, zero outside)."""
        return MeasuredIrregularity(self.x_m, self.z_left_m, self.z_right_m, self.y_left_m, self.y_right_m)

    def at(self, x):
        """(z_left, z_right, y_left, y_right) at x by the cubic spline of ``to_measured`` (zero outside the sample)."""
        return self.to_measured().at(np.asarray(x, float))

    def rms(self) -> dict:
        """RMS of each component [m] over the sample."""
        return {k: float(np.sqrt(np.mean(v ** 2))) for k, v in self.components.items()}

    def write_csv(self, path: str | Path, overwrite: bool = False) -> Path:
        """Write x_m, z_left_mm, z_right_mm, y_left_mm, y_right_mm (the format read by
        ``ttb_core.track.irregularity.read_irregularity_csv``); refuses to overwrite unless asked."""
        path = Path(path)
        if path.exists() and not overwrite:
            raise FileExistsError(f"{path}: exists already (nothing is overwritten)")
        a = np.column_stack((self.x_m, 1e3 * self.z_left_m, 1e3 * self.z_right_m, 1e3 * self.y_left_m, 1e3 * self.y_right_m))
        head = (f"# {self.spectrum} track irregularity sample, seed {self.seed}, wavelengths "
                f"{self.wavelength_band_m[0]:g}-{self.wavelength_band_m[1]:g} m (ttb_core.track.spectrum)\n{CSV_COLUMNS}")
        np.savetxt(path, a, delimiter=", ", fmt=["%.4f", "%.6f", "%.6f", "%.6f", "%.6f"], header=head, comments="")
        return path


def sample_german(spectrum: str | GermanSpectrum = "german-low", length_m: float = 1000.0, seed: int = 0,
                  dx_m: float = 0.25, wavelength_band_m=(1.0, 80.0), x0_m: float = 0.0) -> IrregularitySample:
    """Seeded left/right rail irregularities from a German spectrum (see the module docstring)."""
    spec = get_spectrum(spectrum) if isinstance(spectrum, str) else spectrum
    o_min, o_max = _band(wavelength_band_m)
    if not (np.isfinite(length_m) and length_m > 0):
        raise SpectrumError(f"length {length_m!r} m: expected a positive length")
    if not (0 < dx_m <= wavelength_band_m[0] / 2):
        raise SpectrumError(f"dx = {dx_m!r} m: expected 0 < dx <= lambda_min / 2 = {wavelength_band_m[0] / 2:g} m (Nyquist)")
    try:
        seed = int(seed)
    except (TypeError, ValueError):
        raise SpectrumError(f"seed {seed!r}: expected an integer") from None
    n_out = int(round(length_m / dx_m)) + 1
    n = int(2 ** math.ceil(math.log2(max(n_out, 4.0 * wavelength_band_m[1] / dx_m))))
    period = n * dx_m
    d_omega = 2 * math.pi / period
    k = np.arange(n // 2 + 1)
    omega = k * d_omega
    band = np.flatnonzero((omega >= o_min) & (omega <= o_max))
    rng = np.random.default_rng(seed)
    comps = {}
    for name in COMPONENTS:                                   # fixed draw order: reproducible per seed
        phases = rng.uniform(0.0, 2 * math.pi, size=band.size)   # one per line in the band: the same record
        amp = np.sqrt(2.0 * spec.component(name)(omega[band]) * d_omega)   # for dx / 2^m (same period)
        spec_c = np.zeros(n, complex)
        spec_c[band] = amp * np.exp(1j * phases)
        comps[name] = np.real(np.fft.ifft(spec_c) * n)[:n_out]   # sum_k a_k cos(O_k x + phi_k)
    x = x0_m + dx_m * np.arange(n_out)
    v, a, dz, g = comps["vertical"], comps["alignment"], comps["cross_level"], comps["gauge"]
    return IrregularitySample(x, v + dz / 2, v - dz / 2, a + g / 2, a - g / 2, comps, spec.name, seed,
                              tuple(float(b) for b in wavelength_band_m), period)
