"""Ballastless slab track by finite elements: two Timoshenko rails, discrete fasteners, an elastic slab on a
distributed CA-mortar layer. A window of the (uniform, hence periodic) track is assembled once; it moves with
the train by whole blocks of stations (see ``SlabTrackWindow.shift``) and is stepped by prefactorised
implicit Newmark (trapezoidal rule) in independent banded systems.

Layout (REP 103; x along the track, y left, z up; heights above the CA base = the deck top or the ground):
  * stations (fasteners) at x_j = x_origin + j p, p = 0.65 m; rails with ``rail_elements_per_bay`` Timoshenko
    elements per bay (``rails``), the left rail at y = +b_r, the right at -b_r (b_r = 0.754 m, rail centre lines);
  * fastener per rail and station: vertical (kz, cz) between the rail axis and the slab at y = +-b_r, lateral
    (ky, cy) between the rail foot and the slab (at the rail base height), roll (k_rx, c_rx = kz, cz b_foot^2/12),
    pitch and yaw (kz, cz and ky, cy times l_pad^2 / 12: the pad's finite length) between rail and slab rotations;
  * slab: Timoshenko beam elements between stations (vertical and lateral bending, torsion; CRTS II: C55
    6.45 x 2.55 x 0.20 m, longitudinally connected, so continuous); the cross-section is rigid (roll, no plate
    bending across the width);
  * CA mortar: distributed Winkler springs and dashpots per unit area (kz, cz; ky, cy) under the slab, over its
    width: vertical k b, roll k b^3 / 12, lateral k_y b at the slab bottom (consistent element integrals);
  * off the bridge the CA base is rigid ground; on the bridge it is the deck (``track_bridge``: the window
    holds the track relative to the deck).

Symmetry: the track is symmetric about y = 0, so with s = (left + sigma right)/sqrt 2, a = (left - sigma right)/
sqrt 2 per rail DOF (sigma = +1 for w, theta; -1 for v, psi, phi: the mirror image of the DOF) the system falls
into independent parts: the symmetric vertical one (rails s-w, s-theta, slab w, theta), the gauge one (rails
s-v, s-psi, s-phi), and the antisymmetric one (rails a-w, a-theta, a-v, a-psi, a-phi, slab roll, v, psi; split in
two if the slab's roll-lateral lever arms are switched off). The split is found from the matrices, not assumed.

Newmark (gamma = 1/2, beta = 1/4, unconditionally stable, no numerical damping; it conserves
E = v^T M v / 2 + u^T K u / 2 exactly in undamped free vibration):
    (K + 4/h^2 M + 2/h C) u' = f' + M (4/h^2 u + 4/h v + a) + C (2/h u + v)
with f' the load at t_{k+1}.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from . import kernels as kn
from .rails import CHN60, RailSection, bending_matrices, shape_functions, shear_parameter, torsion_matrices

TYPES = ("w", "theta", "v", "psi", "phi")
MIRROR = np.array([1.0, 1.0, -1.0, -1.0, -1.0])     # sign of each DOF type under the mirror y -> -y
W, TH, V, PS, PH = range(5)


@dataclass(frozen=True)
class SlabTrackParameters:
    """Slab track data (SI). Defaults and sources: see docs/track.md, section 'Parameters'."""

    rail: RailSection = CHN60
    rail_half_spacing_m: float = 0.754        # rail centre lines: 1435 / 2 + 73 / 2 mm
    fastener_spacing_m: float = 0.65          # WJ-8 on CRTS II
    fastener_kz_npm: float = 60e6             # Hindawi Shock Vib. 2019, art. 1212069, Table 2
    fastener_cz_nspm: float = 47.7e3          # same
    fastener_ky_npm: float = 30e6             # Ye et al., Rail Eng. Sci. 30(1) 2022, Table 2
    fastener_cy_nspm: float = 50e3            # Huo & Dai, Shock Vib. 2019, art. 2015465, Table 2
    fastener_krx_nmprad: float | None = None  # None: kz b_foot^2 / 12 (pad spread over the foot)
    fastener_crx_nmsprad: float | None = None  # None: cz b_foot^2 / 12
    pad_thickness_m: float = 0.01
    pad_length_m: float = 0.16                # ASSUMED rail-pad length along the rail: pitch / yaw springs k l^2 / 12
    slab_width_m: float = 2.55                # CRTS II 6.45 x 2.55 x 0.20 m (track_bridge.md; Hindawi 2019)
    slab_thickness_m: float = 0.20
    slab_length_m: float = 6.45               # connected longitudinally (CRTS II): continuous slab beam
    slab_e_pa: float = 3.55e10                # C55 (GB 50010); the cited table uses 3.9e10
    slab_nu: float = 0.2
    slab_rho_kgm3: float = 2500.0
    ca_thickness_m: float = 0.03
    ca_kz_npm3: float = 9.0e8                 # Hindawi 2019 art. 1212069: 0.9e3 MN/m, read per m^2 of slab
    ca_cz_nspm3: float = 8.3e4                # same (83 kN s/m per m^2)
    ca_ky_npm3: float = 4.5e8                 # ASSUMED 0.5 x vertical (ratio 70 / 140 of Ye et al. 2022)
    ca_cy_nspm3: float = 2.1e4                # ASSUMED 0.25 x vertical (ratio 350 / 1400 of Ye et al. 2022)
    slab_roll_lateral_coupling: bool = True   # lateral forces at the slab top / bottom load its roll
    rail_elements_per_bay: int = 1
    rail_bubble: bool = True                  # quasi-static in-element rail deflection under the wheel
    lumped_mass: bool = True
    timoshenko: bool = True

    # --- derived geometry
    @property
    def slab_area_m2(self) -> float:
        return self.slab_width_m * self.slab_thickness_m

    @property
    def slab_iv_m4(self) -> float:
        return self.slab_width_m * self.slab_thickness_m ** 3 / 12

    @property
    def slab_il_m4(self) -> float:
        return self.slab_thickness_m * self.slab_width_m ** 3 / 12

    @property
    def slab_j_m4(self) -> float:
        """St Venant J of a rectangle (Roark): b t^3 (1/3 - 0.21 t/b (1 - t^4 / (12 b^4)))."""
        b, t = self.slab_width_m, self.slab_thickness_m
        return b * t ** 3 * (1 / 3 - 0.21 * t / b * (1 - t ** 4 / (12 * b ** 4)))

    @property
    def slab_g_pa(self) -> float:
        return self.slab_e_pa / (2 * (1 + self.slab_nu))

    @property
    def slab_centroid_height_m(self) -> float:
        return self.ca_thickness_m + self.slab_thickness_m / 2

    @property
    def rail_base_height_m(self) -> float:
        return self.ca_thickness_m + self.slab_thickness_m + self.pad_thickness_m

    @property
    def rail_shear_centre_height_m(self) -> float:
        return self.rail_base_height_m + self.rail.shear_centre_above_base_m

    @property
    def rail_head_height_m(self) -> float:
        """Rail top above the CA base (the deck top / the ground)."""
        return self.rail_base_height_m + self.rail.height_m

    @property
    def mass_per_length_kgm(self) -> float:
        """Mass of the modelled track per metre: two rails (rho A) + slab."""
        return 2 * self.rail.mu + self.slab_rho_kgm3 * self.slab_area_m2

    def krx(self) -> float:
        return self.fastener_kz_npm * self.rail.foot_width_m ** 2 / 12 if self.fastener_krx_nmprad is None \
            else self.fastener_krx_nmprad

    def crx(self) -> float:
        return self.fastener_cz_nspm * self.rail.foot_width_m ** 2 / 12 if self.fastener_crx_nmsprad is None \
            else self.fastener_crx_nmsprad

    def pitch_yaw(self) -> tuple[float, float, float, float]:
        """Pad pitch (about y) and yaw (about z) stiffness and damping: the vertical / lateral fastener spread over
        the pad length l: k l^2 / 12, c l^2 / 12."""
        f = self.pad_length_m ** 2 / 12
        return self.fastener_kz_npm * f, self.fastener_cz_nspm * f, self.fastener_ky_npm * f, self.fastener_cy_nspm * f

    def check(self) -> None:
        for k, v in asdict(self).items():
            if isinstance(v, (int, float)) and not isinstance(v, bool) and not (math.isfinite(v) and v >= 0):
                raise ValueError(f"SlabTrackParameters.{k} = {v!r}: expected a finite value >= 0")
        if self.rail_elements_per_bay < 1:
            raise ValueError("SlabTrackParameters.rail_elements_per_bay: expected an integer >= 1")
        if not self.fastener_spacing_m > 0:
            raise ValueError("SlabTrackParameters.fastener_spacing_m: expected > 0")


@dataclass
class Component:
    """One independent banded system of the window (DOF labels, size, per-bay block, bandwidths)."""

    labels: tuple
    offset: int
    n: int
    block: int
    kd: int


_GAUSS = np.polynomial.legendre.leggauss(4)


def _label_name(lab: int) -> str:
    return (f"rail_s_{TYPES[lab]}" if lab < 5 else f"rail_a_{TYPES[lab - 5]}" if lab < 10 else f"slab_{TYPES[lab - 10]}")


class SlabTrackWindow:
    """N stations of slab track, clamped one station beyond each end, in reduced (s / a) coordinates.

    Station i (0..N-1) of the window is the global station ``first_station + i`` at x = origin + (first + i) p.
    State ``u, v, a`` (concatenated components); ``shift(S)`` moves the window S stations forward.
    """

    def __init__(self, params: SlabTrackParameters, n_stations: int, dt: float, first_station: int = 0,
                 station_origin_m: float = 0.0, cell_stations: int = 5, parallel: bool = False):
        params.check()
        if n_stations < 4:
            raise ValueError("SlabTrackWindow: at least 4 stations")
        if not dt > 0:
            raise ValueError(f"SlabTrackWindow: dt = {dt}: expected > 0")
        self.params, self.n_stations, self.dt = params, int(n_stations), float(dt)
        self.parallel = bool(parallel)       # components' right-hand sides and solves in numba threads
        self.first_station, self.origin = int(first_station), float(station_origin_m)
        self.pitch = params.fastener_spacing_m
        self.n_e = int(params.rail_elements_per_bay)
        self.le = self.pitch / self.n_e
        self.n_rail_el = (self.n_stations + 1) * self.n_e              # rail elements from station -1 to N
        r = params.rail
        self.phi_v = shear_parameter(r.ei_vertical, r.kga_vertical, self.le, params.timoshenko)
        self.phi_l = shear_parameter(r.ei_lateral, r.kga_lateral, self.le, params.timoshenko)
        self.e_head = r.head_above_shear_centre_m
        self.y_rail = np.array([params.rail_half_spacing_m, -params.rail_half_spacing_m])
        self._assemble()
        self._reduce()
        self._factorise()
        self.cell_stations = int(cell_stations)
        if self.n_stations % self.cell_stations:
            raise ValueError(f"SlabTrackWindow: n_stations {n_stations} must be a multiple of cell_stations {cell_stations}")
        self._cells()
        r = params.rail
        t = params.timoshenko
        self._bubble_args = (r.ei_vertical, r.kga_vertical if t else 0.0, r.ei_lateral, r.kga_lateral if t else 0.0,
                             r.gj)
        self._set_rail_args()
        n = self.n
        self.u, self.v, self.a = np.zeros(n), np.zeros(n), np.zeros(n)
        self._rhs, self._w1, self._w2 = np.zeros(n), np.zeros(n), np.zeros(n)
        h = self.dt
        self.a0, self.a1, self.a2, self.a3 = 4.0 / h ** 2, 2.0 / h, 4.0 / h, 1.0

    # ------------------------------------------------------------------------------------------ geometry
    @property
    def x_rail0(self) -> float:
        """x of rail node 0 (the clamped station -1)."""
        return self.origin + (self.first_station - 1) * self.pitch

    def _set_rail_args(self) -> None:
        """The rail geometry arguments of the kernels (x of rail node 0, element length, count, shear parameters,
        head lever arm, mirror signs, DOF maps) for the current window position (``shift`` renews them)."""
        self._rail_args = (self.x_rail0, self.le, self.n_rail_el, self.phi_v, self.phi_l, self.e_head, MIRROR,
                           self.pos_s, self.pos_a)

    def station_x(self, i) -> np.ndarray:
        """x of window stations i."""
        return self.origin + (self.first_station + np.asarray(i)) * self.pitch

    @property
    def x_range(self) -> tuple[float, float]:
        """(x of the clamped rear station -1, x of the clamped front station N)."""
        return self.x_rail0, self.x_rail0 + (self.n_stations + 1) * self.pitch

    # ------------------------------------------------------------------------------------------ assembly
    def _rd(self, k, side, t):
        return (2 * k + side) * 5 + t

    def _sd(self, si, t):
        return self._n_rail_full + 5 * si + t

    def _assemble(self) -> None:
        """Full matrices (all rail and slab node DOFs, clamped ones included): K_int (beams + fasteners),
        K_ca (CA to the base), M, C (fasteners + CA)."""
        p, N, ne, le = self.params, self.n_stations, self.n_e, self.le
        r = p.rail
        n_rn = self.n_rail_el + 1
        self._n_rail_full = n_rn * 10
        n_full = self._n_rail_full + (N + 2) * 5
        self.n_full = n_full
        rows, cols, kv, mv, cv, cav = [], [], [], [], [], []

        def add(d, ke=None, me=None, ce=None, kca=None):
            d = np.asarray(d)
            nd = d.size
            rows.append(np.repeat(d, nd)), cols.append(np.tile(d, nd))
            z = np.zeros(nd * nd)
            kv.append(z if ke is None else np.asarray(ke).ravel())
            mv.append(z if me is None else np.asarray(me).ravel())
            cv.append(z if ce is None else np.asarray(ce).ravel())
            cav.append(z if kca is None else np.asarray(kca).ravel())

        lump = p.lumped_mass
        kv_r, mv_r = bending_matrices(r.ei_vertical, r.kga_vertical, r.mu, r.rho_kgm3 * r.i_vertical_m4, le,
                                      p.timoshenko, lumped=lump)
        kl_r, ml_r = bending_matrices(r.ei_lateral, r.kga_lateral, r.mu, r.rho_kgm3 * r.i_lateral_m4, le,
                                      p.timoshenko, lumped=lump)
        kt_r, mt_r = torsion_matrices(r.gj, r.rho_kgm3 * r.polar_inertia_m4, le, lumped=lump)
        for k in range(self.n_rail_el):
            for s in range(2):
                add([self._rd(k, s, W), self._rd(k, s, TH), self._rd(k + 1, s, W), self._rd(k + 1, s, TH)], kv_r, mv_r)
                add([self._rd(k, s, V), self._rd(k, s, PS), self._rd(k + 1, s, V), self._rd(k + 1, s, PS)], kl_r, ml_r)
                add([self._rd(k, s, PH), self._rd(k + 1, s, PH)], kt_r, mt_r)
        # slab beam elements between stations -1..N (slab node si = station + 1)
        ps_ = self.pitch
        g_s, rho_s = p.slab_g_pa, p.slab_rho_kgm3
        kga_s = 5 / 6 * g_s * p.slab_area_m2
        mu_s = rho_s * p.slab_area_m2
        ksv, msv = bending_matrices(p.slab_e_pa * p.slab_iv_m4, kga_s, mu_s, rho_s * p.slab_iv_m4, ps_, p.timoshenko,
                                    lumped=lump)
        ksl, msl = bending_matrices(p.slab_e_pa * p.slab_il_m4, kga_s, mu_s, rho_s * p.slab_il_m4, ps_, p.timoshenko,
                                    lumped=lump)
        kst, mst = torsion_matrices(g_s * p.slab_j_m4, rho_s * (p.slab_iv_m4 + p.slab_il_m4), ps_, lumped=lump)
        phi_sv = shear_parameter(p.slab_e_pa * p.slab_iv_m4, kga_s, ps_, p.timoshenko)
        phi_sl = shear_parameter(p.slab_e_pa * p.slab_il_m4, kga_s, ps_, p.timoshenko)
        self.phi_slab_v = phi_sv
        # CA element matrices by 4-point Gauss: deformation vectors over the 10 slab-element DOFs
        # order: (w1, th1, w2, th2, v1, ps1, v2, ps2, ph1, ph2)
        gx, gw = _GAUSS
        xi = 0.5 * (gx + 1.0)
        nvs = shape_functions(xi, ps_, phi_sv)
        nls = shape_functions(xi, ps_, phi_sl)
        b_s = p.slab_width_m
        e_b = p.slab_thickness_m / 2 if p.slab_roll_lateral_coupling else 0.0
        kca, cca = np.zeros((10, 10)), np.zeros((10, 10))
        for q in range(xi.size):
            gz = np.zeros(10)
            gz[:4] = nvs[:, q]
            gr = np.zeros(10)
            gr[8:] = (1 - xi[q], xi[q])
            gy = np.zeros(10)
            gy[4:8] = nls[:, q]
            gy[8:] += e_b * np.array([1 - xi[q], xi[q]])
            wq = 0.5 * gw[q] * ps_
            for g_, kk, cc in ((gz, p.ca_kz_npm3 * b_s, p.ca_cz_nspm3 * b_s),
                               (gr, p.ca_kz_npm3 * b_s ** 3 / 12, p.ca_cz_nspm3 * b_s ** 3 / 12),
                               (gy, p.ca_ky_npm3 * b_s, p.ca_cy_nspm3 * b_s)):
                kca += wq * kk * np.outer(g_, g_)
                cca += wq * cc * np.outer(g_, g_)
        for si in range(N + 1):
            d = [self._sd(si, t) for t in (W, TH)] + [self._sd(si + 1, t) for t in (W, TH)]
            add(d, ksv, msv)
            add([self._sd(si, t) for t in (V, PS)] + [self._sd(si + 1, t) for t in (V, PS)], ksl, msl)
            add([self._sd(si, PH), self._sd(si + 1, PH)], kst, mst)
            dca = d + [self._sd(si, V), self._sd(si, PS), self._sd(si + 1, V), self._sd(si + 1, PS),
                       self._sd(si, PH), self._sd(si + 1, PH)]
            add(dca, ce=cca, kca=kca)
        # fasteners at the stations (rail node (i + 1) ne, slab node i + 1), both rails
        e_f = r.shear_centre_above_base_m
        e_t = (p.slab_thickness_m / 2 + p.pad_thickness_m) if p.slab_roll_lateral_coupling else 0.0
        kp, cp, kyw, cyw = p.pitch_yaw()
        for st in range(-1, N + 1):
            k_r, si = (st + 1) * ne, st + 1
            for s in range(2):
                ys = self.y_rail[s]
                for g_, kk, cc in (({self._rd(k_r, s, W): 1.0, self._sd(si, W): -1.0, self._sd(si, PH): -ys},
                                    p.fastener_kz_npm, p.fastener_cz_nspm),
                                   ({self._rd(k_r, s, V): 1.0, self._rd(k_r, s, PH): e_f, self._sd(si, V): -1.0,
                                     self._sd(si, PH): e_t}, p.fastener_ky_npm, p.fastener_cy_nspm),
                                   ({self._rd(k_r, s, PH): 1.0, self._sd(si, PH): -1.0}, p.krx(), p.crx()),
                                   ({self._rd(k_r, s, TH): 1.0, self._sd(si, TH): -1.0}, kp, cp),
                                   ({self._rd(k_r, s, PS): 1.0, self._sd(si, PS): -1.0}, kyw, cyw)):
                    g_ = {k_: v_ for k_, v_ in g_.items() if v_ != 0.0}
                    d = list(g_)
                    gv = np.array([g_[k_] for k_ in d])
                    add(d, ke=kk * np.outer(gv, gv), ce=cc * np.outer(gv, gv))
        r_, c_ = np.concatenate(rows), np.concatenate(cols)
        mk = lambda vals: sp.coo_matrix((np.concatenate(vals), (r_, c_)), shape=(n_full, n_full)).tocsr()  # noqa: E731
        self.k_int_full, self.k_ca_full, self.m_full, self.c_full = mk(kv), mk(cav), mk(mv), mk(cv)
        fixed = [self._rd(k, s, t) for k in (0, self.n_rail_el) for s in range(2) for t in range(5)]
        fixed += [self._sd(si, t) for si in (0, N + 1) for t in range(5)]
        self.fixed_full = np.array(sorted(fixed))

    def _reduce(self) -> None:
        """s / a transformation, independent components, band matrices."""
        N, ne = self.n_stations, self.n_e
        n_rn = self.n_rail_el + 1
        x_rn = self.le * np.arange(n_rn) - self.pitch          # rail node x relative to station 0
        free_rail_nodes = np.arange(1, n_rn - 1)
        red_label, red_x, tr, tc, tv = [], [], [], [], []
        sq = math.sqrt(0.5)
        node_key = []                                           # (kind, node, type): kind 0 rail-s, 1 rail-a, 2 slab
        for k in free_rail_nodes:
            for t in range(5):
                for kind, sgn in ((0, 1.0), (1, -1.0)):
                    j = len(red_label)
                    red_label.append(5 * kind + t), red_x.append(x_rn[k]), node_key.append((kind, k, t))
                    tr += [self._rd(k, 0, t), self._rd(k, 1, t)]
                    tc += [j, j]
                    tv += [sq, sgn * MIRROR[t] * sq]
        for si in range(1, N + 1):
            for t in range(5):
                j = len(red_label)
                red_label.append(10 + t), red_x.append((si - 1) * self.pitch), node_key.append((2, si, t))
                tr.append(self._sd(si, t)), tc.append(j), tv.append(1.0)
        n_red = len(red_label)
        t_mat = sp.coo_matrix((tv, (tr, tc)), shape=(self.n_full, n_red)).tocsr()
        kr = (t_mat.T @ (self.k_int_full + self.k_ca_full) @ t_mat).tocsr()
        mr = (t_mat.T @ self.m_full @ t_mat).tocsr()
        cr = (t_mat.T @ self.c_full @ t_mat).tocsr()
        labels = np.array(red_label)
        pattern = (abs(kr) + abs(mr) + abs(cr)).tocoo()
        scale = pattern.data.max()
        sig = pattern.data > 1e-13 * scale
        # union-find over the 15 labels
        parent = list(range(15))

        def find(a):
            while parent[a] != a:
                parent[a] = parent[parent[a]]
                a = parent[a]
            return a

        present = sorted(set(labels.tolist()))
        for i, j in zip(labels[pattern.row[sig]], labels[pattern.col[sig]]):
            a, b = find(int(i)), find(int(j))
            if a != b:
                parent[max(a, b)] = min(a, b)
        groups: dict[int, list[int]] = {}
        for lab in present:
            groups.setdefault(find(lab), []).append(lab)
        comps, order_all = [], []
        offset = 0
        xr = np.array(red_x)
        for root in sorted(groups):
            labs = groups[root]
            idx = np.nonzero(np.isin(labels, labs))[0]
            idx = idx[np.lexsort((labels[idx], np.round(xr[idx] / self.le).astype(int)))]
            n_rl = sum(1 for lb in labs if lb < 10)
            n_sl = len(labs) - n_rl
            block = ne * n_rl + n_sl
            if idx.size != N * block + (ne - 1) * n_rl:
                raise AssertionError("slab track: non-uniform component layout")
            comps.append(Component(tuple(_label_name(lb) for lb in labs), offset, idx.size, block, 0))
            order_all.append(idx)
            offset += idx.size
        perm = np.concatenate(order_all)
        self.n = n_red
        self.t_mat = t_mat[:, perm].tocsr()                     # u_full = T u (clamped DOFs: zero rows)
        self.k_red = kr[perm][:, perm].tocsr()
        self.m_red = mr[perm][:, perm].tocsr()
        self.c_red = cr[perm][:, perm].tocsr()
        inv = np.empty(n_red, dtype=np.int64)
        inv[perm] = np.arange(n_red)
        # off-component coupling must vanish
        coo = (abs(self.k_red) + abs(self.m_red) + abs(self.c_red)).tocoo()
        comp_of = np.zeros(n_red, dtype=np.int64)
        for ci, c in enumerate(comps):
            comp_of[c.offset:c.offset + c.n] = ci
        bad = (comp_of[coo.row] != comp_of[coo.col]) & (coo.data > 1e-13 * scale)
        if np.any(bad):
            raise AssertionError("slab track: components are coupled")
        self.components = comps
        self.comp_off = np.array([c.offset for c in comps] + [n_red], dtype=np.int64)
        # position maps for the kernels
        self.pos_s = -np.ones((n_rn, 5), dtype=np.int64)
        self.pos_a = -np.ones((n_rn, 5), dtype=np.int64)
        self.pos_slab = -np.ones((N + 2, 5), dtype=np.int64)
        for j, (kind, node, t) in enumerate(node_key):
            (self.pos_s if kind == 0 else self.pos_a if kind == 1 else self.pos_slab)[node, t] = inv[j]
        self.red_x = xr[perm]
        self.red_label = labels[perm]

    def _bands(self, mat, kd_list=None):
        """Pack the components of a symmetric sparse matrix in band storage; returns (lb, kd per component)."""
        kds = []
        blocks = []
        for c in self.components:
            sub = mat[c.offset:c.offset + c.n][:, c.offset:c.offset + c.n].tocoo()
            low = sub.row >= sub.col
            kd = int((sub.row[low] - sub.col[low]).max(initial=0))
            kds.append(kd)
            blocks.append((sub.row[low], sub.col[low], sub.data[low]))
        kdmax = max(kds)
        lb = np.zeros((self.n, kdmax + 1))
        for c, (r_, c_, d_) in zip(self.components, blocks):
            np.add.at(lb, (c.offset + c_, r_ - c_), d_)
        return lb, np.array(kds, dtype=np.int64)

    def _cholesky(self, lb, kds) -> np.ndarray:
        """Band Cholesky of every component (scipy / LAPACK dpbtrf), reciprocal diagonal for ``band_solve``."""
        lt = np.zeros_like(lb)
        for c, kd in zip(self.components, kds):
            ab = np.ascontiguousarray(lb[c.offset:c.offset + c.n, :kd + 1].T)
            cl = sla.cholesky_banded(ab, lower=True)
            lt[c.offset:c.offset + c.n, :kd + 1] = cl.T
        lt[:, 0] = 1.0 / lt[:, 0]
        return lt

    def _factorise(self) -> None:
        h = self.dt
        self.lb_k, self.kd_k = self._bands(self.k_red)
        self.lb_m, self.kd_m = self._bands(self.m_red)
        self.lb_c, self.kd_c = self._bands(self.c_red)
        k_eff = (self.k_red + (4.0 / h ** 2) * self.m_red + (2.0 / h) * self.c_red).tocsr()
        self.lb_eff, self.kd_eff = self._bands(k_eff)
        for c, kd in zip(self.components, self.kd_eff):
            c.kd = int(kd)
        self.lt_eff = self._cholesky(self.lb_eff, self.kd_eff)
        self.ldl_eff, self.dinv_eff, self.kd_ldl = self._ldl_rows(self.lt_eff, self.kd_eff)
        self.lt_k = self._cholesky(self.lb_k, self.kd_k)
        self.lt_m = self._cholesky(self.lb_m, self.kd_m)
        mc, cc = self.m_red.tocsr(), self.c_red.tocsr()
        mc.eliminate_zeros(), cc.eliminate_zeros()
        csr = lambda a: (a.data.copy(), a.indices.astype(np.uint64), a.indptr.astype(np.uint64))  # noqa: E731
        self._m_csr, self._c_csr = csr(mc), csr(cc)
        diagonal = np.array_equal(mc.indices, np.arange(self.n)) and np.array_equal(mc.indptr, np.arange(self.n + 1))
        self._m_diag = mc.data.copy() if diagonal else np.zeros(0)         # lumped mass: rhs term without CSR
        self._rhs_ops = (self._m_diag, *self._m_csr, *self._c_csr)         # M, C for kn.newmark_rhs
        self._eff_ops = (self.ldl_eff, self.dinv_eff, self.kd_ldl, self.comp_off)

    def _ldl_rows(self, lt, kds):
        """A band Cholesky factor (``_cholesky``) as L D L^T with unit lower L stored by rows for ``kn.ldl_solve``:
        lrow[i, d] = L[i, i-d] / L[i-d, i-d], dinv = 1 / L_ii^2; the half-bandwidths are padded (zeros) up to
        ``kn.LDL_KD`` values, which the solve runs as compile-time constants."""
        kdp = np.array([kn.ldl_padded_kd(int(kd)) for kd in kds], dtype=np.int64)
        lrow = np.zeros((self.n, int(kdp.max()) + 1))
        for c, kd in zip(self.components, kds):
            o, n = c.offset, c.n
            for d in range(1, min(int(kd), n - 1) + 1):
                lrow[o + d:o + n, d] = lt[o:o + n - d, d] * lt[o:o + n - d, 0]
        return lrow, lt[:, 0] ** 2, kdp

    def _cells(self) -> None:
        """Coupling cells (``cell_stations`` stations each) and the rigid-following coefficients of every DOF:
        a deck motion (z, twist about x, y at the deck top) moves DOF i by cz z + ct twist + cy y."""
        p = self.params
        self.n_cells = self.n_stations // self.cell_stations
        cell_len = self.cell_stations * self.pitch
        self.dof_cell = np.clip(np.floor((self.red_x + 0.5 * self.le) / cell_len), 0, self.n_cells - 1).astype(np.int64)
        cz, ct, cy = np.zeros(self.n), np.zeros(self.n), np.zeros(self.n)
        sq2 = math.sqrt(2.0)
        h_r, h_s = p.rail_shear_centre_height_m, p.slab_centroid_height_m
        for i, lab in enumerate(self.red_label):
            if lab == 0:                          # rail s-w: (wL + wR)/sqrt2 -> sqrt2 z
                cz[i] = sq2
            elif lab == 5:                        # rail a-w: sqrt2 b_r twist
                ct[i] = sq2 * p.rail_half_spacing_m
            elif lab == 7:                        # rail a-v: sqrt2 (y - h twist)
                cy[i], ct[i] = sq2, -sq2 * h_r
            elif lab == 9:                        # rail a-phi: sqrt2 twist
                ct[i] = sq2
            elif lab == 10:
                cz[i] = 1.0
            elif lab == 12:
                cy[i], ct[i] = 1.0, -h_s
            elif lab == 14:
                ct[i] = 1.0
        self.cz, self.ct, self.cy = cz, ct, cy

    def coupling_operators(self, tol: float = 1e-13):
        """A (n x 3 n_cells, sparse): DOF i follows cell c's (z, twist, y) with (cz, ct, cy)_i; Z = K_eff^-1 M A
        (CSC, entries below tol x the column maximum dropped: the effective matrix is strongly diagonal, so each
        column lives within a few metres of its cell); H = A^T M Z (dense). All independent of the window
        position."""
        n, nc = self.n, self.n_cells
        rows = np.arange(n)
        a_mat = sp.csr_matrix((np.concatenate([self.cz, self.ct, self.cy]),
                               (np.concatenate([rows] * 3),
                                np.concatenate([3 * self.dof_cell, 3 * self.dof_cell + 1, 3 * self.dof_cell + 2]))),
                              shape=(n, 3 * nc))
        ma = (self.m_red @ a_mat).tocsc()
        data, ind, ptr = [], [], [0]
        col = np.zeros(n)
        for j in range(3 * nc):
            col[:] = 0.0
            lo, hi = ma.indptr[j], ma.indptr[j + 1]
            col[ma.indices[lo:hi]] = ma.data[lo:hi]
            if hi > lo:
                self.solve_effective(col)
            mx = np.abs(col).max()
            keep = np.nonzero(np.abs(col) > tol * mx)[0] if mx > 0 else np.zeros(0, dtype=np.int64)
            data.append(col[keep].copy()), ind.append(keep.astype(np.int64)), ptr.append(ptr[-1] + keep.size)
        z = sp.csc_matrix((np.concatenate(data), np.concatenate(ind), np.array(ptr)), shape=(n, 3 * nc))
        h = np.asarray((a_mat.T @ (self.m_red @ z)).todense())
        return a_mat, z, 0.5 * (h + h.T)

    def cell_x(self) -> np.ndarray:
        """x of every coupling cell's centre."""
        c = np.arange(self.n_cells)
        return self.station_x(c * self.cell_stations + (self.cell_stations - 1) / 2.0)

    # ------------------------------------------------------------------------------------------ loads / states
    def load_vector(self, x, side, fz, fy=None, mx=None, out=None) -> np.ndarray:
        """Reduced load vector of rail loads at x on rails ``side`` (0 left, 1 right): Fz, Fy at the rail head,
        Mx about the rail head point [N, N m]."""
        x = np.ascontiguousarray(x, float)
        z = np.zeros(x.size)
        f = np.zeros(self.n) if out is None else out
        kn.rail_loads(x, np.ascontiguousarray(side, np.int64), np.ascontiguousarray(fz, float),
                      z if fy is None else np.ascontiguousarray(fy, float), z if mx is None else np.ascontiguousarray(mx, float),
                      *self._rail_args, f)
        return f

    def rail_at(self, x, side, state="u") -> np.ndarray:
        """(n, 3): rail head z, y, roll at x on rails ``side`` from the displacement ('u'), velocity ('v') or
        acceleration ('a') state, or from a given vector of the window's DOFs."""
        x = np.ascontiguousarray(x, float)
        out = np.empty((x.size, 3))
        vec = getattr(self, state) if isinstance(state, str) else state
        kn.rail_values(x, np.ascontiguousarray(side, np.int64), *self._rail_args, vec, out)
        return out

    def bubbles(self, x) -> np.ndarray:
        """(n, 3) flexibilities of the loaded rail element clamped at its nodes, at x: vertical, lateral [m/N],
        torsion [rad/(N m)]. Added to the nodal interpolation they make the static rail deflection under a
        point load exact (the element between fasteners has no load of its own). Zero if rail_bubble is off."""
        x = np.ascontiguousarray(x, float)
        out = np.zeros((x.size, 3))
        self.bubbles_into(x, out)
        return out

    def bubbles_into(self, x: np.ndarray, out: np.ndarray) -> None:
        """As ``bubbles``, written to out (n, 3); x contiguous floats (the per-step path: no allocation)."""
        if self.params.rail_bubble:
            kn.bubbles(x, self.x_rail0, self.le, *self._bubble_args, out)
        else:
            out[:] = 0.0

    def bubble_displacements(self, x, fz, fy=None, mx=None) -> np.ndarray:
        """(n, 3) in-element rail head z, y, roll under rail loads Fz, Fy (head), Mx (about the head point)
        at x: z = g_v Fz, roll = g_t T, y = g_l Fy - e_head roll, T = Mx - e_head Fy."""
        b = self.bubbles(x)
        fz = np.asarray(fz, float)
        fy = np.zeros_like(fz) if fy is None else np.asarray(fy, float)
        mx = np.zeros_like(fz) if mx is None else np.asarray(mx, float)
        roll = b[:, 2] * (mx - self.e_head * fy)
        return np.column_stack((b[:, 0] * fz, b[:, 1] * fy - self.e_head * roll, roll))

    def slab_at(self, x: float, state: str = "u") -> tuple[float, float, float]:
        """Slab centroid z, y and roll at x (vertical: Timoshenko interpolation; lateral, roll: linear)."""
        out = np.empty(3)
        kn.slab_values(float(x), self.x_rail0, self.pitch, self.n_stations + 1, self.phi_slab_v, self.pos_slab,
                       getattr(self, state), out)
        return float(out[0]), float(out[1]), float(out[2])

    def head_states(self, x_ws, loads, out_d, out_v, bubble: bool | None = None) -> None:
        """Rail head displacement and rate under both wheels of every wheelset (kernel ``rail_head_states``);
        loads (3, n_wheels): the rail fz, fy, mx for the in-element bubble in the displacements (None: no bubble).
        The rates are those of the FE field: the quasi-static bubble has no rate (docs/track.md section 4)."""
        has = loads is not None
        lp = loads if has else np.zeros((3, out_d.shape[0]))
        bubble = (self.params.rail_bubble if bubble is None else bubble) and has
        kn.rail_head_states(np.ascontiguousarray(x_ws, float), *self._rail_args, self.u, self.v, *self._bubble_args,
                            bubble, lp[0], lp[1], lp[2], out_d, out_v)

    # ------------------------------------------------------------------------------------------ dynamics
    def step(self, f_next: np.ndarray) -> None:
        """One Newmark step t_k -> t_{k+1} with the load vector at t_{k+1}."""
        if self.parallel:
            self.step_finish(self.step_rhs(f_next))
            return
        lrow, dinv, kd, off = self._eff_ops
        kn.newmark_step(self.u, self.v, self.a, f_next, lrow, dinv, kd, off, *self._rhs_ops, self.a0, self.a1, self.a2,
                        self.a3, self.dt, self._rhs, self._w1, self._w2)

    def solve_effective(self, b: np.ndarray) -> None:
        """In place b <- K_eff^-1 b (the Newmark effective matrix, L D L^T)."""
        lrow, dinv, kd, off = self._eff_ops
        kn.ldl_solve_all(lrow, dinv, off, kd, b)

    def step_rhs(self, f_next: np.ndarray) -> np.ndarray:
        """First half of a Newmark step: y = K_eff^-1 (f' + M w1 + C w2) (returned; the state is unchanged)."""
        kn.newmark_predict(self.u, self.v, self.a, self.a0, self.a1, self.a2, self.a3, self._w1, self._w2)
        self.solve_rhs(f_next)
        return self._rhs

    def solve_rhs(self, f_next: np.ndarray) -> None:
        """_rhs = K_eff^-1 (f' + M w1 + C w2) with the predictor terms w1, w2 already set."""
        fn = kn.newmark_solve_parallel if self.parallel else kn.newmark_solve
        lrow, dinv, kd, off = self._eff_ops
        fn(f_next, self._w1, self._w2, *self._rhs_ops, lrow, dinv, kd, off, self._rhs)

    def step_finish(self, u_new: np.ndarray) -> None:
        """Second half: a', v' from u' (Newmark relations) and u = u'."""
        kn.newmark_finish(self.u, self.v, self.a, u_new, self.a0, self.a2, self.a3, self.dt)

    def unit_response_patches(self, dof_types, first_label: str, tol: float = 1e-12):
        """Unit responses K_eff^-1 e of a load on one DOF of a rail node (types ``dof_types``, s parts then a
        parts), at a node in the window middle, truncated below tol x their maximum (the effective matrix is
        strongly diagonal: about 4 m each way). The window is uniform, so they hold for every node away from its
        ends. Returns (pstart, plen, pval, bounds): patch i has pval[i, :plen[i]] at DOF offsets pstart[i] + 0..
        from the loaded DOF; bounds = the s and a components holding ``rail_s_<first_label>`` / ``rail_a_...``."""
        k0 = (self.n_stations // 2 + 1) * self.n_e
        starts, lens, vals = [], [], []
        for pos in (self.pos_s, self.pos_a):
            for t in dof_types:
                p = pos[k0, t]
                e = np.zeros(self.n)
                e[p] = 1.0
                self.solve_effective(e)
                nz = np.nonzero(np.abs(e) > tol * np.abs(e).max())[0]
                starts.append(nz.min() - p), lens.append(nz.max() - nz.min() + 1), vals.append(e[nz.min():nz.max() + 1])
        pv = np.zeros((len(vals), max(lens)))
        for i, v in enumerate(vals):
            pv[i, :v.size] = v
        cs = next(c for c in self.components if f"rail_s_{first_label}" in c.labels)
        ca = next(c for c in self.components if f"rail_a_{first_label}" in c.labels)
        return (np.array(starts, np.int64), np.array(lens, np.int64), pv,
                (cs.offset, cs.offset + cs.n, ca.offset, ca.offset + ca.n))

    def vertical_patches(self, tol: float = 1e-12) -> None:
        """Unit responses of vertical rail loads (w / theta; ``unit_response_patches``, ``add_vertical_response``)."""
        self._pstart, self._plen, self._pval, self._pbounds = self.unit_response_patches((W, TH), "w", tol)

    def add_vertical_response(self, x, side, dp, y: np.ndarray) -> None:
        """y += K_eff^-1 N dP for vertical rail loads dP at x on rails ``side`` (patches; see vertical_patches)."""
        if not hasattr(self, "_pval"):
            self.vertical_patches()
        kn.apply_vertical_patches(np.ascontiguousarray(x, float), np.ascontiguousarray(side, np.int64),
                                  np.ascontiguousarray(dp, float), self.x_rail0, self.le, self.n_rail_el, self.phi_v,
                                  self.pos_s, self.pos_a, self._pstart, self._plen, self._pval, *self._pbounds, y)

    def compliance_table(self, n: int = 65) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One-step point compliance of the rails, N^T K_eff^-1 N, for a vertical load on the left rail at
        xi = 0..1 of a bay in the window middle: (xi, g_same_rail, g_other_rail) [m/N]. The window matrices do
        not depend on its position, so the table holds everywhere away from the window ends."""
        xi = np.linspace(0.0, 1.0, n)
        g_s, g_o = np.zeros(n), np.zeros(n)
        x_mid = self.station_x(self.n_stations // 2)
        save = self.u.copy()
        try:
            for j, e in enumerate(xi):
                x = x_mid + e * self.pitch
                y = self.load_vector([x], [0], [1.0])
                self.solve_effective(y)
                self.u[:] = y
                r = self.rail_at([x, x], [0, 1])
                g_s[j], g_o[j] = r[0, 0], r[1, 0]
        finally:
            self.u[:] = save
        return xi, g_s, g_o

    def static(self, f: np.ndarray) -> np.ndarray:
        """u = K^-1 f."""
        u = np.array(f, float)
        kn.solve_all(self.lt_k, self.comp_off, self.kd_k, u)
        return u

    def matvec(self, which: str, x: np.ndarray) -> np.ndarray:
        """K x, M x or C x ('k', 'm', 'c')."""
        lb, kd = {"k": (self.lb_k, self.kd_k), "m": (self.lb_m, self.kd_m), "c": (self.lb_c, self.kd_c)}[which]
        y = np.zeros(self.n)
        kn.symv_all(lb, self.comp_off, kd, np.ascontiguousarray(x, float), y, 1.0)
        return y

    def set_static(self, f: np.ndarray) -> None:
        """State = static equilibrium under f (v = a = 0)."""
        self.u[:] = self.static(f)
        self.v[:] = 0.0
        self.a[:] = 0.0

    def set_acceleration(self, f: np.ndarray) -> None:
        """a = M^-1 (f - K u - C v) (consistent initial acceleration)."""
        r = np.array(f, float) - self.matvec("k", self.u) - self.matvec("c", self.v)
        kn.solve_all(self.lt_m, self.comp_off, self.kd_m, r)
        self.a[:] = r

    def energy(self) -> tuple[float, float]:
        """(kinetic v^T M v / 2, potential u^T K u / 2) [J]."""
        return 0.5 * float(self.v @ self.matvec("m", self.v)), 0.5 * float(self.u @ self.matvec("k", self.u))

    def shift(self, n_stations: int) -> float:
        """Move the window ``n_stations`` (a multiple of cell_stations) forward: the states of the stations that
        stay move with them, the new front stations start at rest, the dropped rear ones are discarded.
        Returns the largest |u| dropped (translations and rotations) -- the rear-boundary residual."""
        s = int(n_stations)
        if s <= 0:
            return 0.0
        if s % self.cell_stations or s >= self.n_stations:
            raise ValueError(f"shift {s}: expected a multiple of {self.cell_stations} below {self.n_stations}")
        dropped = 0.0
        for c in self.components:
            o, n, d = c.offset, c.n, s * c.block
            for vec in (self.u, self.v, self.a):
                seg = vec[o:o + n]
                if vec is self.u:
                    dropped = max(dropped, float(np.abs(seg[:d]).max()))
                seg[:n - d] = seg[d:].copy()
                seg[n - d:] = 0.0
        self.first_station += s
        self._set_rail_args()
        return dropped

    # ------------------------------------------------------------------------------------------ checks
    def full_displacements(self, u: np.ndarray | None = None) -> np.ndarray:
        """u_full = T u (every rail / slab node DOF, clamped ones zero)."""
        return self.t_mat @ (self.u if u is None else u)

    def rigid_vectors(self) -> dict:
        """Full-DOF rigid motions of the track cross-section: 'z' (vertical translation), 'y' (lateral) and 'rx'
        (rotation about the x axis at y = 0 on the CA base): DOF displacements of each motion."""
        p = self.params
        out = {k: np.zeros(self.n_full) for k in ("z", "y", "rx")}
        for k in range(self.n_rail_el + 1):
            for s in range(2):
                out["z"][self._rd(k, s, W)] = 1.0
                out["y"][self._rd(k, s, V)] = 1.0
                out["rx"][self._rd(k, s, W)] = self.y_rail[s]
                out["rx"][self._rd(k, s, V)] = -p.rail_shear_centre_height_m
                out["rx"][self._rd(k, s, PH)] = 1.0
        for si in range(self.n_stations + 2):
            out["z"][self._sd(si, W)] = 1.0
            out["y"][self._sd(si, V)] = 1.0
            out["rx"][self._sd(si, V)] = -p.slab_centroid_height_m
            out["rx"][self._sd(si, PH)] = 1.0
        return out

    def support_reactions(self, u: np.ndarray | None = None) -> dict:
        """Resultants of the support forces on the track for a state u: CA layer (to the base) plus the two
        clamped window ends, as the generalised forces of the rigid motions ('z', 'y', 'rx' about the base axis)."""
        uf = self.full_displacements(u)
        ca = self.k_ca_full @ uf
        ends = np.zeros(self.n_full)
        ends[self.fixed_full] = ((self.k_int_full + self.k_ca_full) @ uf)[self.fixed_full]
        return {k: float(e @ ca - e @ ends) for k, e in self.rigid_vectors().items()}

    def info(self) -> dict:
        return dict(n_stations=self.n_stations, n_dof=self.n, length_m=(self.n_stations + 1) * self.pitch,
                    components=[dict(labels=c.labels, n=c.n, block=c.block, kd=c.kd) for c in self.components],
                    cost_n_kd=int(sum(c.n * c.kd for c in self.components)))
