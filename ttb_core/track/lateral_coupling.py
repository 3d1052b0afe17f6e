"""Lateral interface Jacobian of the track window: the creep damping of the wheel on the light rail, implicit.

Why. The lateral creep force on the rail depends on the rail head's lateral velocity, F_y,rail = c (v_ws - v_rail)
+ ..., with the creep damping c = f22 / V (f22 = G a b C22, Kalker's linear theory; FASTSIM has the same initial
slope). Exchanged explicitly and extrapolated, P~ = 2 P_k - P_{k-1} (docs/architecture.md), the error of the rail
velocity grows by the roots of z^2 + 2 L z - L = 0, L = c (2 / h) g_y, g_y = N_y^T K_eff^-1 N_y the rail head's
one-step lateral compliance: stable only for L < 1/3. The CHN60 rail head on its fasteners has g_y = 2.0-2.6e-10 m/N
at h = 1e-4 s (an effective one-step mass h^2 / (4 g_y) of 10-12 kg), so L = 0.3 already at the static wheel load
(c = 7e4 N s/m at 350 km/h) and about 0.5 at twice the load: bursts of saturated lateral creep forces.

What. The track subsystem applies the linearised creep law after its own step, as it does for the vertical
contact stiffness (``contact_jacobian``): with v0 the rail head lateral velocities of the finished step (track
part, at the wheels at t_{k+1}; on the bridge after the deck's inertial coupling) and v_pred = 2 v_k - v_{k-1} their extrapolation (consistent with P~),
    dF = -c (v - v_pred),  v = v0 + (2 / h) G dF   ->   (I + c (2 / h) G) dF = -c (v0 - v_pred)
per wheelset, G = [[g_same, g_other], [g_other, g_same]](xi) tabulated over a bay once; dF enters the rails
through precomputed local unit responses ("patches") of K_eff^-1 to lateral head loads (the window is uniform).
c per wheel from the static patch (f22 at the static load, supplied by the model builder) scaled with the
track's current vertical load estimate, f22 ~ (a b) ~ N^(2/3), and the wheelset speed. Rest is a fixed point
(v0 = v_pred = 0); the real contact force replaces the estimate at the next step. The bridge receives the
extrapolated lateral loads only (its lateral response to the correction within one step is negligible).
"""
from __future__ import annotations

import math

import numba as nb
import numpy as np

from .kernels import _tim_shapes, element_at
from .slab_track import MIRROR, PH, PS, V

SQRT_HALF = math.sqrt(0.5)
LATERAL_TYPES = (V, PS, PH)


@nb.njit(cache=True)
def head_lateral_values(x, side, x0, le, n_el, phi_l, e_head, sigma, pos_s, pos_a, u, out):
    """Rail head lateral value y = v - e_head phi at x on rails ``side`` from the window vector u (any of u, v, a)."""
    nl = np.empty(4)
    for j in range(x.size):
        e, xi = element_at(x[j], x0, le, n_el)
        _tim_shapes(xi, le, phi_l, nl)
        acc = 0.0
        for node in range(2):
            k = e + node
            lin = (1.0 - xi) if node == 0 else xi
            for t in range(2, 5):
                s_ = u[pos_s[k, t]] if pos_s[k, t] >= 0 else 0.0
                a_ = u[pos_a[k, t]] if pos_a[k, t] >= 0 else 0.0
                val = (s_ + a_) * SQRT_HALF if side[j] == 0 else sigma[t] * (s_ - a_) * SQRT_HALF
                if t == 2:
                    acc += nl[2 * node] * val
                elif t == 3:
                    acc += nl[2 * node + 1] * val
                else:
                    acc -= e_head * lin * val
        out[j] = acc


@nb.njit(cache=True)
def apply_lateral_patches(x, side, df, x0, le, n_el, phi_l, e_head, sigma, pos_s, pos_a, pstart, plen, pval, lo_s,
                          hi_s, lo_a, hi_a, y):
    """y += K_eff^-1 N_y dF for lateral rail head loads dF at x (rails ``side``), from the unit responses of a load
    on a rail node's v / psi / phi in the s (patches 0-2) and a (3-5) components."""
    nl = np.empty(4)
    for j in range(x.size):
        e, xi = element_at(x[j], x0, le, n_el)
        _tim_shapes(xi, le, phi_l, nl)
        for node in range(2):
            k = e + node
            lin = (1.0 - xi) if node == 0 else xi
            for t in range(2, 5):
                if t == 2:
                    g = nl[2 * node]
                elif t == 3:
                    g = nl[2 * node + 1]
                else:
                    g = -e_head * lin
                load = g * df[j] * SQRT_HALF
                for kind in range(2):
                    p = pos_s[k, t] if kind == 0 else pos_a[k, t]
                    if p < 0:
                        continue
                    if side[j] == 0:
                        val = load
                    else:
                        val = sigma[t] * load if kind == 0 else -sigma[t] * load
                    i = 3 * kind + (t - 2)
                    lo = lo_s if kind == 0 else lo_a
                    hi = hi_s if kind == 0 else hi_a
                    q0 = p + pstart[i]
                    m0 = max(0, lo - q0)
                    m1 = min(plen[i], hi - q0)
                    for m in range(m0, m1):
                        y[q0 + m] += val * pval[i, m]


@nb.njit(cache=True)
def lateral_increments(x_w, x0, pitch, g_xi, g_same, g_other, c, two_over_h, v0, v_pred, df):
    """Per wheelset (wheels 2 i, 2 i + 1): (I + c (2/h) G(xi)) dF = -c (v0 - v_pred)."""
    for i in range(x_w.size // 2):
        r = (x_w[2 * i] - x0) / pitch
        xi = r - math.floor(r)
        gs = np.interp(xi, g_xi, g_same) * two_over_h
        go = np.interp(xi, g_xi, g_other) * two_over_h
        wl, wr = 2 * i, 2 * i + 1
        cl, cr = c[wl], c[wr]
        a11, a12, a21, a22 = 1.0 + cl * gs, cl * go, cr * go, 1.0 + cr * gs
        bl, br = -cl * (v0[wl] - v_pred[wl]), -cr * (v0[wr] - v_pred[wr])
        det = a11 * a22 - a12 * a21
        df[wl] = (a22 * bl - a12 * br) / det
        df[wr] = (a11 * br - a21 * bl) / det


class LateralJacobian:
    """The lateral creep-damping Jacobian of one SlabTrackWindow (module docstring).

    creep_coefficient_n: f22 per wheel [N] at the static loads static_loads_n (> 0) [N]."""

    def __init__(self, win, creep_coefficient_n, static_loads_n, tol: float = 1e-12):
        self.win = win
        self.f22 = np.ascontiguousarray(creep_coefficient_n, float)
        self.p0 = np.ascontiguousarray(static_loads_n, float)
        if self.f22.shape != self.p0.shape or np.any(self.f22 < 0) or np.any(self.p0 <= 0):
            raise ValueError("LateralJacobian: creep coefficients >= 0 and static loads > 0, one per wheel")
        self.two_over_h = 2.0 / win.dt
        self._patches(tol)
        self.g_xi, self.g_same, self.g_other = self._compliance_table()
        n = self.f22.size
        self.c, self.v0, self.df = np.zeros(n), np.zeros(n), np.zeros(n)
        self._dv = np.zeros(win.n)

    def _args(self):
        w = self.win
        return (w.x_rail0, w.le, w.n_rail_el, w.phi_l, w.e_head, MIRROR, w.pos_s, w.pos_a)

    def _patches(self, tol: float) -> None:
        """Unit responses K_eff^-1 e of a load on a rail node's v / psi / phi (s and a parts), window middle."""
        self.pstart, self.plen, self.pval, self.bounds = self.win.unit_response_patches(LATERAL_TYPES, "v", tol)

    def apply(self, x, side, df, y) -> None:
        """y += K_eff^-1 N_y dF (patches)."""
        apply_lateral_patches(np.ascontiguousarray(x, float), np.ascontiguousarray(side, np.int64),
                              np.ascontiguousarray(df, float), *self._args(), self.pstart, self.plen, self.pval,
                              *self.bounds, y)

    def head_lateral(self, x, side, vec) -> np.ndarray:
        out = np.empty(np.size(x))
        head_lateral_values(np.ascontiguousarray(x, float), np.ascontiguousarray(side, np.int64), *self._args(),
                            vec, out)
        return out

    def _compliance_table(self, n: int = 33):
        """N_y^T K_eff^-1 N_y for a lateral head load on the left rail at xi = 0..1 of a bay: same / other rail."""
        w = self.win
        xi = np.linspace(0.0, 1.0, n)
        g_s, g_o = np.zeros(n), np.zeros(n)
        x_mid = w.station_x(w.n_stations // 2)
        for j, e in enumerate(xi):
            x = x_mid + e * w.pitch
            y = w.load_vector([x], [0], [0.0], [1.0], [0.0])
            w.solve_effective(y)
            g_s[j], g_o[j] = self.head_lateral([x, x], [0, 1], y)
        return xi, g_s, g_o

    def damping(self, vertical_load_n, speed_ms) -> np.ndarray:
        """c = f22 (N / N0)^(2/3) / V per wheel [N s/m] (N the current vertical load estimate, >= 0)."""
        n = np.maximum(np.asarray(vertical_load_n, float), 0.0) / self.p0
        np.multiply(self.f22, np.cbrt(n * n), out=self.c)
        self.c /= np.maximum(np.repeat(np.asarray(speed_ms, float), 2), 1e-3)
        return self.c

    def correct(self, u, v, a, x_w, side, v_pred, vertical_load_n, speed_ms) -> np.ndarray:
        """Correct the finished Newmark state (u, v, a at t_{k+1}, in place) for the increments dF; returns dF.
        The increment of the loads at t_{k+1} changes the step by du = K_eff^-1 N_y dF, dv = (2/h) du,
        da = (4/h^2) du (Newmark trapezoidal relations)."""
        w = self.win
        head_lateral_values(x_w, side, *self._args(), v, self.v0)
        c = self.damping(vertical_load_n, speed_ms)
        lateral_increments(x_w, w.x_rail0, w.pitch, self.g_xi, self.g_same, self.g_other, c, self.two_over_h,
                           self.v0, v_pred, self.df)
        du = self._dv
        du[:] = 0.0
        self.apply(x_w, side, self.df, du)
        u += du
        v += self.two_over_h * du
        a += (self.two_over_h * self.two_over_h) * du
        return self.df
