"""Track irregularities seen by the wheels: none, a harmonic profile, or a measured CSV file.

Every model returns, for wheel positions x [m], the vertical profile z (up positive) and the lateral
alignment y (left positive) of the left and right rails [m]. The spectral (German) samples come with the
track-bridge issue; this module holds the interface and the simple deterministic cases.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np


class IrregularityFileError(ValueError):
    """A measured irregularity file that cannot be used (names the file, line and expected form)."""


@dataclass(frozen=True)
class NoIrregularity:
    def at(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(z_left, z_right, y_left, y_right) = 0."""
        z = np.zeros_like(x)
        return z, z, z, z


@dataclass(frozen=True)
class HarmonicIrregularity:
    """z = (A/2)(1 - cos(2 pi (x - x0) / lambda)) on both rails for x0 <= x <= x1 (a train of raised-cosine bumps)."""

    amplitude_m: float
    wavelength_m: float
    start_m: float
    end_m: float

    def at(self, x):
        s = np.clip(x, self.start_m, self.end_m) - self.start_m   # constant (zero bump) outside [x0, x1]
        z = 0.5 * self.amplitude_m * (1.0 - np.cos((2.0 * np.pi / self.wavelength_m) * s))
        z[(x < self.start_m) | (x > self.end_m)] = 0.0
        zero = np.zeros_like(x)
        return z, z, zero, zero


@dataclass(frozen=True)
class MeasuredIrregularity:
    """A table x [m] -> left/right vertical and lateral [m], interpolated by a C2 cubic spline through the samples
    (not-a-knot ends; straight line for two samples), zero outside the table.

    The spline keeps the rail profile's slope and curvature continuous: linear interpolation puts a slope kink at
    every sample, i.e. a jump of the vertical / lateral velocity V dz/dx under a wheel at speed V (with 0.25 m
    samples of a 1 m wavelength, 0.1 m/s jumps every 2.6 ms at 350 km/h: impacts that are not on the track)."""

    x_m: np.ndarray
    z_left_m: np.ndarray
    z_right_m: np.ndarray
    y_left_m: np.ndarray
    y_right_m: np.ndarray

    def __post_init__(self):
        x = np.asarray(self.x_m, float)
        cols = np.column_stack([np.asarray(getattr(self, f), float)
                                for f in ("z_left_m", "z_right_m", "y_left_m", "y_right_m")])
        if x.ndim != 1 or x.size < 2 or cols.shape[0] != x.size or not np.all(np.diff(x) > 0):
            raise IrregularityFileError(f"irregularity table: x_m must be increasing with >= 2 samples and every "
                                        f"column as long as x_m (got {x.size} x values, columns of {cols.shape[0]})")
        if x.size == 2:
            slope = (cols[1] - cols[0]) / (x[1] - x[0])
            coef = np.stack([np.zeros_like(slope), np.zeros_like(slope), slope, cols[0]])[:, None, :]
        else:
            from scipy.interpolate import CubicSpline
            coef = CubicSpline(x, cols, bc_type="not-a-knot").c          # (4, n - 1, 4) local polynomials
        object.__setattr__(self, "_x", x)
        object.__setattr__(self, "_coef", np.ascontiguousarray(coef))

    def at(self, x):
        """(z_left, z_right, y_left, y_right) at x [m]: the spline, 0 outside [x_m[0], x_m[-1]]."""
        x = np.asarray(x, float)
        xs, c = self._x, self._coef
        i = np.clip(np.searchsorted(xs, x, side="right") - 1, 0, xs.size - 2)
        u = (x - xs[i])[:, None]
        v = ((c[0, i] * u + c[1, i]) * u + c[2, i]) * u + c[3, i]
        v[(x < xs[0]) | (x > xs[-1])] = 0.0
        return v[:, 0], v[:, 1], v[:, 2], v[:, 3]


CSV_COLUMNS = "x_m, z_left_mm, z_right_mm, y_left_mm, y_right_mm"


def read_irregularity_csv(path: str | Path) -> MeasuredIrregularity:
    """Read a CSV of `x [m], left/right vertical [mm], left/right lateral [mm]` (header line optional)."""
    path = Path(path)
    if not path.is_file():
        raise IrregularityFileError(f"{path}: irregularity file not found (expected a CSV with columns {CSV_COLUMNS})")
    rows = []
    for lineno, line in enumerate(path.read_text().splitlines(), start=1):
        s = line.strip()
        if not s or s.startswith("#"):
            continue
        parts = [p.strip() for p in s.replace(";", ",").split(",")]
        try:
            vals = [float(p) for p in parts]
        except ValueError:
            if not rows:          # a header line
                continue
            raise IrregularityFileError(f"{path}:{lineno}: '{s}' is not numeric (expected {CSV_COLUMNS})") from None
        if len(vals) != 5 or not np.all(np.isfinite(vals)):
            raise IrregularityFileError(f"{path}:{lineno}: expected 5 finite values ({CSV_COLUMNS}), got '{s}'")
        rows.append(vals)
    if len(rows) < 2:
        raise IrregularityFileError(f"{path}: needs at least 2 data rows ({CSV_COLUMNS}), found {len(rows)}")
    a = np.array(rows)
    bad = np.nonzero(np.diff(a[:, 0]) <= 0)[0]
    if bad.size:
        raise IrregularityFileError(f"{path}: x must increase strictly; row {bad[0] + 2} has x = {a[bad[0] + 1, 0]} "
                                    f"after {a[bad[0], 0]}")
    return MeasuredIrregularity(a[:, 0], a[:, 1] / 1e3, a[:, 2] / 1e3, a[:, 3] / 1e3, a[:, 4] / 1e3)
