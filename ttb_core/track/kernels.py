"""numba kernels of the slab-track window and of the modal bridge coupling (per-step hot paths).

Band storage (all symmetric matrices): ``lb[i, d] = A[i + d, i]`` for d = 0..kd (the transpose of LAPACK's
lower band form, i.e. LAPACK's column-major lower storage read row-major). A Cholesky factor is stored the
same way with its diagonal replaced by the reciprocal. Several independent systems (components) are packed
one after the other: component c owns rows off[c] .. off[c + 1] - 1 and has its own half-bandwidth.
The per-step solves with the Newmark effective matrix use its L D L^T form stored by rows (``ldl_solve``).

Speed notes (these kernels run every step): index arrays of the sparse (CSR / CSC) operators are unsigned,
so that numba emits no negative-index wrap-around test per access; loops whose length is a small half-bandwidth
are compiled with it as a constant (``LDL_KD``), which lets LLVM unroll them.
"""
from __future__ import annotations

import math

import numba as nb
from numba import literal_unroll
import numpy as np

SQRT_HALF = 1.0 / math.sqrt(2.0)


@nb.njit(cache=True)
def element_at(x, x0, le, n_el):
    """(e, xi): the element of a uniform mesh (first node x0, length le, n_el elements) holding x, clamped to the
    mesh, and the local coordinate xi = (x - x0) / le - e (outside the mesh xi runs beyond [0, 1])."""
    r = (x - x0) / le
    e = int(math.floor(r))
    if e < 0:
        e = 0
    if e > n_el - 1:
        e = n_el - 1
    return e, r - e


@nb.njit(cache=True, fastmath=True)
def band_solve(lt, off, n, kd, b):
    """In place b[off:off+n] <- A^-1 b, A = L L^T with L in band storage (reciprocal diagonal)."""
    for j in range(n):
        bj = b[off + j] * lt[off + j, 0]
        b[off + j] = bj
        m = min(kd, n - 1 - j)
        for d in range(1, m + 1):
            b[off + j + d] -= lt[off + j, d] * bj
    for j in range(n - 1, -1, -1):
        s = b[off + j]
        m = min(kd, n - 1 - j)
        for d in range(1, m + 1):
            s -= lt[off + j, d] * b[off + j + d]
        b[off + j] = s * lt[off + j, 0]


@nb.njit(cache=True, fastmath=True)
def band_symv(lb, off, n, kd, x, y, alpha):
    """y[off:off+n] += alpha * A x[off:off+n] for symmetric A in band storage."""
    for i in range(n):
        xi = x[off + i]
        acc = lb[off + i, 0] * xi
        m = min(kd, n - 1 - i)
        for d in range(1, m + 1):
            c = lb[off + i, d]
            acc += c * x[off + i + d]
            y[off + i + d] += alpha * c * xi
        y[off + i] += alpha * acc


@nb.njit(cache=True)
def symv_all(lb, comp_off, comp_kd, x, y, alpha):
    """y += alpha A x over every component."""
    for c in range(comp_kd.size):
        band_symv(lb, comp_off[c], comp_off[c + 1] - comp_off[c], comp_kd[c], x, y, alpha)


@nb.njit(cache=True)
def solve_all(lt, comp_off, comp_kd, b):
    for c in range(comp_kd.size):
        band_solve(lt, comp_off[c], comp_off[c + 1] - comp_off[c], comp_kd[c], b)


LDL_KD = (2, 4, 6, 8, 10, 12, 14, 16)     # half-bandwidths compiled as constants (the factor is padded up to one)


def ldl_padded_kd(kd: int) -> int:
    """The half-bandwidth ``ldl_solve`` runs with for a factor of half-bandwidth kd (zero-padded up to LDL_KD)."""
    return next((k for k in LDL_KD if k >= kd), int(kd))


@nb.njit(cache=True, fastmath={"contract"})
def _ldl_solve_kd(lr, dinv, b, kd):
    """In place b <- A^-1 b for one component, A = L D L^T, L unit lower triangular of half-bandwidth kd stored by
    rows, lr[i, d] = L[i, i - d] (d = 1..kd), dinv = 1 / diag(D):
        z_i = b_i - sum_d L[i, i-d] z_{i-d},   w = D^-1 z,   x_j = w_j - sum_d L[j+d, j] x_{j+d}.
    The substitutions are latency-bound; the nearest term comes last, and called with a constant kd (``ldl_solve``)
    the inner loops are unrolled (about 3 x faster than with a run-time length)."""
    n = b.size
    for i in range(min(kd, n)):
        s = b[i]
        for d in range(i, 0, -1):
            s -= lr[i, d] * b[i - d]
        b[i] = s
    for i in range(kd, n):
        s = b[i]
        for d in range(kd, 0, -1):
            s -= lr[i, d] * b[i - d]
        b[i] = s
    for i in range(n):
        b[i] *= dinv[i]
    for j in range(n - 1, max(n - 1 - kd, -1), -1):
        s = b[j]
        for d in range(n - 1 - j, 0, -1):
            s -= lr[j + d, d] * b[j + d]
        b[j] = s
    for j in range(n - 1 - kd, -1, -1):
        s = b[j]
        for d in range(kd, 0, -1):
            s -= lr[j + d, d] * b[j + d]
        b[j] = s


@nb.njit(cache=True)
def ldl_solve(lrow, dinv, off, n, kd, b):
    """In place b[off:off+n] <- A^-1 b[off:off+n] (``_ldl_solve_kd``); kd one of LDL_KD runs as a constant.
    (``literal_unroll`` must be imported by name: numba does not unroll ``nb.literal_unroll``.)"""
    lr, dv, bb = lrow[off:off + n], dinv[off:off + n], b[off:off + n]
    done = False
    for k in literal_unroll(LDL_KD):
        if k == kd:
            _ldl_solve_kd(lr, dv, bb, k)
            done = True
    if not done:
        _ldl_solve_kd(lr, dv, bb, kd)


@nb.njit(cache=True)
def ldl_solve_all(lrow, dinv, comp_off, comp_kd, b):
    """b <- A^-1 b over every component (``ldl_solve``)."""
    for c in range(comp_kd.size):
        ldl_solve(lrow, dinv, comp_off[c], comp_off[c + 1] - comp_off[c], comp_kd[c], b)


@nb.njit(cache=True)
def newmark_step(u, v, a, f, lrow, dinv, kd_eff, comp_off, m_diag, m_data, m_ind, m_ptr, c_data, c_ind, c_ptr, a0, a1,
                 a2, a3, h, rhs, w1, w2):
    """Trapezoidal Newmark (gamma = 1/2, beta = 1/4) over every component, effective matrix prefactorised:
        (K + a0 M + a1 C) u' = f' + M (a0 u + a2 v + a3 a) + C (a1 u + v),
        a' = a0 (u' - u) - a2 v - a3 a,   v' = v + h/2 (a + a').      (u, v, a updated in place)
    M and C as for ``newmark_rhs``, the effective matrix as its L D L^T rows (``ldl_solve``)."""
    newmark_predict(u, v, a, a0, a1, a2, a3, w1, w2)
    newmark_solve(f, w1, w2, m_diag, m_data, m_ind, m_ptr, c_data, c_ind, c_ptr, lrow, dinv, kd_eff, comp_off, rhs)
    newmark_finish(u, v, a, rhs, a0, a2, a3, h)


@nb.njit(cache=True)
def bubble_flexibility(xi, le, ei, kga):
    """Deflection under a unit load at xi of a bending element clamped at both nodes (Timoshenko when kga > 0,
    Euler when kga = 0): the interior node of two exact sub-elements, K_a[2:, 2:] + K_b[:2, :2]."""
    a = xi * le
    b = le - a
    if a < 1e-9 * le or b < 1e-9 * le:
        return 0.0
    pa = 12.0 * ei / (kga * a * a) if kga > 0 else 0.0
    pb = 12.0 * ei / (kga * b * b) if kga > 0 else 0.0
    ca = ei / ((1.0 + pa) * a ** 3)
    cb = ei / ((1.0 + pb) * b ** 3)
    k11 = 12.0 * ca + 12.0 * cb
    k12 = -6.0 * a * ca + 6.0 * b * cb
    k22 = (4.0 + pa) * a * a * ca + (4.0 + pb) * b * b * cb
    return k22 / (k11 * k22 - k12 * k12)


@nb.njit(cache=True)
def bubbles(x, x0, le, ei_v, kga_v, ei_l, kga_l, gj, out):
    """Clamped-element flexibilities at x: out[:, 0] vertical, out[:, 1] lateral [m/N], out[:, 2] torsion
    a b / (G J L) [rad/(N m)]."""
    for j in range(x.size):
        r = (x[j] - x0) / le
        xi = r - math.floor(r)
        out[j, 0] = bubble_flexibility(xi, le, ei_v, kga_v)
        out[j, 1] = bubble_flexibility(xi, le, ei_l, kga_l)
        out[j, 2] = xi * (1.0 - xi) * le / gj


@nb.njit(cache=True)
def _tim_shapes(xi, le, phi, out):
    """Timoshenko displacement shape functions (w1, th1, w2, th2) at xi (see rails.shape_functions)."""
    mu = 1.0 / (1.0 + phi)
    x2 = xi * xi
    x3 = x2 * xi
    out[0] = mu * (2 * x3 - 3 * x2 - phi * xi + 1 + phi)
    out[1] = le * mu * (x3 - (2 + phi / 2) * x2 + (1 + phi / 2) * xi)
    out[2] = -mu * (2 * x3 - 3 * x2 - phi * xi)
    out[3] = le * mu * (x3 - (1 - phi / 2) * x2 - (phi / 2) * xi)


@nb.njit(cache=True)
def rail_loads(x, side, fz, fy, mx, x0, le, n_el, phi_v, phi_l, e_head, sigma, pos_s, pos_a, f):
    """Add the rail loads of every wheel (at x, on rail ``side``) to f (reduced coordinates), consistently with
    the element shape functions: Fz on (w, theta), Fy on (v, psi) at the head, Mx - e_head Fy on phi."""
    nv = np.empty(4)
    nl = np.empty(4)
    for j in range(x.size):
        e, xi = element_at(x[j], x0, le, n_el)
        _tim_shapes(xi, le, phi_v, nv)
        _tim_shapes(xi, le, phi_l, nl)
        tq = mx[j] - e_head * fy[j]
        for node in range(2):
            k = e + node
            vals = (nv[2 * node] * fz[j], nv[2 * node + 1] * fz[j], nl[2 * node] * fy[j], nl[2 * node + 1] * fy[j],
                    ((1.0 - xi) if node == 0 else xi) * tq)
            for t in range(5):
                val = vals[t] * SQRT_HALF
                ss = 1.0 if side[j] == 0 else sigma[t]
                ps, pa = pos_s[k, t], pos_a[k, t]
                if ps >= 0:
                    f[ps] += val * ss
                if pa >= 0:
                    f[pa] += val * (1.0 if side[j] == 0 else -sigma[t])


@nb.njit(cache=True)
def rail_values(x, side, x0, le, n_el, phi_v, phi_l, e_head, sigma, pos_s, pos_a, u, out):
    """Rail head displacements at x on rail ``side`` from the state vector u: out[:, 0] z (= w),
    out[:, 1] y (= v - e_head phi), out[:, 2] roll (= phi)."""
    nv = np.empty(4)
    nl = np.empty(4)
    val = np.empty(5)
    for j in range(x.size):
        e, xi = element_at(x[j], x0, le, n_el)
        _tim_shapes(xi, le, phi_v, nv)
        _tim_shapes(xi, le, phi_l, nl)
        w = 0.0
        vv = 0.0
        ph = 0.0
        for node in range(2):
            k = e + node
            for t in range(5):
                s_ = u[pos_s[k, t]] if pos_s[k, t] >= 0 else 0.0
                a_ = u[pos_a[k, t]] if pos_a[k, t] >= 0 else 0.0
                val[t] = (s_ + a_) * SQRT_HALF if side[j] == 0 else sigma[t] * (s_ - a_) * SQRT_HALF
            w += nv[2 * node] * val[0] + nv[2 * node + 1] * val[1]
            vv += nl[2 * node] * val[2] + nl[2 * node + 1] * val[3]
            ph += ((1.0 - xi) if node == 0 else xi) * val[4]
        out[j, 0] = w
        out[j, 1] = vv - e_head * ph
        out[j, 2] = ph


@nb.njit(cache=True)
def cell_field(acc_cells, dof_cell, cz, ct, cy, out):
    """Per-DOF rigid-following acceleration from the deck (z, twist, y) accelerations of each cell."""
    for i in range(out.size):
        c = dof_cell[i]
        out[i] = cz[i] * acc_cells[c, 0] + ct[i] * acc_cells[c, 1] + cy[i] * acc_cells[c, 2]


# ------------------------------------------------------------------------------------ deck-line fields
@nb.njit(cache=True)
def _segment_element(node_x, lo, hi, x):
    """The element (e, e + 1) of a segment's nodes lo..hi-1 (sorted) holding x >= node_x[lo]: the last node
    e <= hi - 2 with node_x[e] <= x (bisection)."""
    a, b = lo, hi - 2
    while a < b:
        mid = (a + b + 1) // 2
        if node_x[mid] <= x:
            a = mid
        else:
            b = mid - 1
    return a


@nb.njit(cache=True, fastmath=True)
def line_rows(xq, node_x, seg_lo, seg_hi, w, sw, v, sv, tw, arm_y, arm_z, hermite_z, hermite_y, rz, rt, ry, row_on):
    """Deck-line fields of every mode at positions xq (rows, m columns), like ``LineShapes.at``:
        z = H(w, slope_w) + L(arm_y twist),  y = H(v, slope_v) - L(arm_z twist),  twist = L(twist)
    (H cubic Hermite or linear, L linear); zero outside every segment, a joint belongs to the next segment.
    row_on[q] (in / out): 1 if row q holds a deck row, 0 if it is zero (a zero row is not cleared again).
    Returns the number of rows on the deck."""
    m = w.shape[1]
    nseg = seg_lo.size
    n_on = 0
    for q in range(xq.size):
        x = xq[q]
        k = -1
        for s in range(nseg):
            if node_x[seg_lo[s]] <= x:
                k = s
        if k >= 0 and x > node_x[seg_hi[k] - 1]:
            k = -1
        if k < 0:
            if row_on[q]:
                for c in range(m):
                    rz[q, c] = 0.0
                    rt[q, c] = 0.0
                    ry[q, c] = 0.0
                row_on[q] = 0
            continue
        row_on[q] = 1
        n_on += 1
        lo, hi = seg_lo[k], seg_hi[k]
        rzq, rtq, ryq = rz[q], rt[q], ry[q]
        if hi - lo == 1:
            for c in range(m):
                rzq[c] = w[lo, c] + arm_y[lo] * tw[lo, c]
                ryq[c] = v[lo, c] - arm_z[lo] * tw[lo, c]
                rtq[c] = tw[lo, c]
            continue
        i = _segment_element(node_x, lo, hi, x)
        j = i + 1
        h = node_x[j] - node_x[i]
        xi = (x - node_x[i]) / h
        x2 = xi * xi
        x3 = x2 * xi
        h1, h2, h3, h4 = 1 - 3 * x2 + 2 * x3, h * (xi - 2 * x2 + x3), 3 * x2 - 2 * x3, h * (x3 - x2)
        l1, l2 = 1.0 - xi, xi
        ayi, ayj, azi, azj = l1 * arm_y[i], l2 * arm_y[j], l1 * arm_z[i], l2 * arm_z[j]
        wi, wj, swi, swj, vi, vj, svi, svj, ti_, tj_ = w[i], w[j], sw[i], sw[j], v[i], v[j], sv[i], sv[j], tw[i], tw[j]
        for c in range(m):
            ti, tj = ti_[c], tj_[c]
            if hermite_z:
                zz = h1 * wi[c] + h2 * swi[c] + h3 * wj[c] + h4 * swj[c]
            else:
                zz = l1 * wi[c] + l2 * wj[c]
            if hermite_y:
                yy = h1 * vi[c] + h2 * svi[c] + h3 * vj[c] + h4 * svj[c]
            else:
                yy = l1 * vi[c] + l2 * vj[c]
            rzq[c] = zz + ayi * ti + ayj * tj
            ryq[c] = yy - (azi * ti + azj * tj)
            rtq[c] = l1 * ti + l2 * tj
    return n_on


@nb.njit(cache=True)
def rail_head_states(x_ws, x0, le, n_el, phi_v, phi_l, e_head, sigma, pos_s, pos_a, u, v, ei_v, kga_v, ei_l, kga_l,
                     gj, bubble, pz, py, pm, out_d, out_v):
    """Rail head z, y, roll (out_d) and rates (out_v) under both wheels of every wheelset at x_ws, from the window
    state (u, v); the displacements include the in-element quasi-static bubble under the rail loads (pz, py, pm per
    wheel w = 2 i + s), the rates do not (the rate of g_b P would feed the contact-force derivative back
    explicitly: unstable with the creep damping, docs/track.md section 4)."""
    nv = np.empty(4)
    nl = np.empty(4)
    vu = np.empty(5)
    vv = np.empty(5)
    for i in range(x_ws.size):
        e, xi = element_at(x_ws[i], x0, le, n_el)
        _tim_shapes(xi, le, phi_v, nv)
        _tim_shapes(xi, le, phi_l, nl)
        if bubble:
            gv = bubble_flexibility(xi, le, ei_v, kga_v)
            gl = bubble_flexibility(xi, le, ei_l, kga_l)
            gt = xi * (1.0 - xi) * le / gj
        else:
            gv = gl = gt = 0.0
        for s in range(2):
            wd = yd = pd = wv = yv = pv = 0.0
            for node in range(2):
                k = e + node
                for t in range(5):
                    su = u[pos_s[k, t]] if pos_s[k, t] >= 0 else 0.0
                    au = u[pos_a[k, t]] if pos_a[k, t] >= 0 else 0.0
                    sv_ = v[pos_s[k, t]] if pos_s[k, t] >= 0 else 0.0
                    av_ = v[pos_a[k, t]] if pos_a[k, t] >= 0 else 0.0
                    if s == 0:
                        vu[t] = (su + au) * SQRT_HALF
                        vv[t] = (sv_ + av_) * SQRT_HALF
                    else:
                        vu[t] = sigma[t] * (su - au) * SQRT_HALF
                        vv[t] = sigma[t] * (sv_ - av_) * SQRT_HALF
                lin = (1.0 - xi) if node == 0 else xi
                wd += nv[2 * node] * vu[0] + nv[2 * node + 1] * vu[1]
                yd += nl[2 * node] * vu[2] + nl[2 * node + 1] * vu[3]
                pd += lin * vu[4]
                wv += nv[2 * node] * vv[0] + nv[2 * node + 1] * vv[1]
                yv += nl[2 * node] * vv[2] + nl[2 * node + 1] * vv[3]
                pv += lin * vv[4]
            w_ = 2 * i + s
            roll_b = gt * (pm[w_] - e_head * py[w_])
            b0, b1, b2 = gv * pz[w_], gl * py[w_] - e_head * roll_b, roll_b
            out_d[w_, 0] = wd + b0
            out_d[w_, 1] = yd - e_head * pd + b1
            out_d[w_, 2] = pd + b2
            out_v[w_, 0] = wv
            out_v[w_, 1] = yv - e_head * pv
            out_v[w_, 2] = pv


@nb.njit(cache=True)
def slab_values(x, x0, pitch, n_slab_el, phi_v, pos_slab, u, out):
    """Slab centroid z (Timoshenko interpolation), y, roll (linear) at x from the state u."""
    nv = np.empty(4)
    e, xi = element_at(x, x0, pitch, n_slab_el)
    _tim_shapes(xi, pitch, phi_v, nv)
    val = np.zeros((2, 5))
    for node in range(2):
        for t in range(5):
            p = pos_slab[e + node, t]
            if p >= 0:
                val[node, t] = u[p]
    out[0] = nv[0] * val[0, 0] + nv[1] * val[0, 1] + nv[2] * val[1, 0] + nv[3] * val[1, 1]
    out[1] = (1.0 - xi) * val[0, 2] + xi * val[1, 2]
    out[2] = (1.0 - xi) * val[0, 4] + xi * val[1, 4]


@nb.njit(cache=True)
def wheel0_track(x, side, x0, le, n_el, phi_v, phi_l, e_head, sigma, pos_s, pos_a, pitch, n_slab_el, phi_slab, pos_slab,
                 a, u, out):
    """Track channels of the monitor under wheel 0 (at x[0] on rail side[0]): out[0] the rail head z acceleration
    (``rail_values`` of the acceleration state a), out[1], out[2] the slab centroid z, y (``slab_values`` of u)."""
    r = np.empty((1, 3))
    rail_values(x[:1], side[:1], x0, le, n_el, phi_v, phi_l, e_head, sigma, pos_s, pos_a, a, r)
    sl = np.empty(3)
    slab_values(x[0], x0, pitch, n_slab_el, phi_slab, pos_slab, u, sl)
    out[0], out[1], out[2] = r[0, 0], sl[0], sl[1]


@nb.njit(cache=True, fastmath=True)
def _row_dot(r, q):
    """r . q (a deck row times modal coordinates)."""
    s = 0.0
    for c in range(q.size):
        s += r[c] * q[c]
    return s


@nb.njit(cache=True)
def add_deck(disp, vel, rz, rt, ry, row_on, q, qd, y_side, h_head):
    """Add the deck's rigid following (z + y_s twist, y - H twist, twist) of every wheel to disp and vel (wheelsets
    with row_on = 0 are off the deck: zero rows, skipped)."""
    for i in range(rz.shape[0]):
        if not row_on[i]:
            continue
        zd, td, yd = _row_dot(rz[i], q), _row_dot(rt[i], q), _row_dot(ry[i], q)
        zv, tv, yv = _row_dot(rz[i], qd), _row_dot(rt[i], qd), _row_dot(ry[i], qd)
        for s in range(2):
            w = 2 * i + s
            disp[w, 0] += zd + y_side[w] * td
            disp[w, 1] += yd - h_head * td
            disp[w, 2] += td
            vel[w, 0] += zv + y_side[w] * tv
            vel[w, 1] += yv - h_head * tv
            vel[w, 2] += tv


@nb.njit(cache=True)
def deck_heights(rz, rt, row_on, q, y_side, out):
    """Deck part of the rail heights at every wheel: out[2 i + s] = rz_i q + y_s rt_i q."""
    for i in range(rz.shape[0]):
        zd = td = 0.0
        if row_on[i]:
            zd, td = _row_dot(rz[i], q), _row_dot(rt[i], q)
        for s in range(2):
            out[2 * i + s] = zd + y_side[2 * i + s] * td


@nb.njit(cache=True, fastmath=True)
def modal_wheel_force(rz, rt, ry, row_on, pz, py, pm, y_side, h_head, out):
    """out = sum over wheelsets i and sides s of rz_i Fz + rt_i (y_s Fz + Mx - H Fy) + ry_i Fy (rail loads);
    wheelsets with row_on = 0 (off the deck) contribute nothing."""
    m = out.size
    for c in range(m):
        out[c] = 0.0
    for i in range(rz.shape[0]):
        if not row_on[i]:
            continue
        sz = pz[2 * i] + pz[2 * i + 1]
        sy = py[2 * i] + py[2 * i + 1]
        st = y_side[2 * i] * pz[2 * i] + y_side[2 * i + 1] * pz[2 * i + 1] + pm[2 * i] + pm[2 * i + 1] - h_head * sy
        rzi, rti, ryi = rz[i], rt[i], ry[i]
        for c in range(m):
            out[c] += rzi[c] * sz + rti[c] * st + ryi[c] * sy


@nb.njit(cache=True, fastmath=True)
def cells_apply(gz, gt, gy, on, q, acc):
    """acc[c] = (gz_c q, gt_c q, gy_c q) for the cells on the bridge."""
    m = q.size
    for k in range(on.size):
        c = on[k]
        a0 = a1 = a2 = 0.0
        for j in range(m):
            a0 += gz[c, j] * q[j]
            a1 += gt[c, j] * q[j]
            a2 += gy[c, j] * q[j]
        acc[c, 0], acc[c, 1], acc[c, 2] = a0, a1, a2


@nb.njit(cache=True)
def hold_step(q, qd, f, fp, p11, p12, p21, p22, g01, g02, g11, g12, omega, zeta, qdd_next):
    """Exact modal step with the extrapolated hold (``ttb_core.lti.hold_modal``); qdd_next = the modal
    acceleration at t_{k+1} under the extrapolated force 2 f - fp."""
    for c in range(q.size):
        df = f[c] - fp[c]
        qn = p11[c] * q[c] + p12[c] * qd[c] + g01[c] * f[c] + g11[c] * df
        vn = p21[c] * q[c] + p22[c] * qd[c] + g02[c] * f[c] + g12[c] * df
        q[c], qd[c] = qn, vn
        qdd_next[c] = f[c] + df - 2.0 * zeta[c] * omega[c] * vn - omega[c] * omega[c] * qn


@nb.njit(cache=True)
def bridge_predict(q, qd, qdd, f_next, omega, zeta, a0, a1, a2, a3, w1q, rq):
    """Trapezoidal predictor of the bridge (unit modal masses): w1q = a0 q + a2 q' + a3 q'' (inertia term),
    rq = f' + w1q + 2 zeta omega (a1 q + q') (the modal right-hand side at t_{k+1})."""
    for c in range(q.size):
        w1 = a0 * q[c] + a2 * qd[c] + a3 * qdd[c]
        w1q[c] = w1
        rq[c] = f_next[c] + w1 + 2.0 * zeta[c] * omega[c] * (a1 * q[c] + qd[c])


@nb.njit(cache=True)
def bridge_acceleration(f, q, qd, omega, zeta, out):
    """out = f - 2 zeta omega q' - omega^2 q (modal acceleration without the track's relative inertia)."""
    for c in range(q.size):
        out[c] = f[c] - 2.0 * zeta[c] * omega[c] * qd[c] - omega[c] * omega[c] * q[c]


@nb.njit(cache=True, fastmath=True)
def bridge_monitor(phi_mon, q, qdd, rz, rt, ry, on, y_s, h_slab, out):
    """Bridge channels of the monitor: out[:n] = Phi_mon q, out[n:2n] = Phi_mon q'' (n monitor points); returns the
    deck's part of the rail acceleration, slab z and slab y under the wheel with rows rz, rt, ry (zero unless on):
    (rz + y_s rt) q'', rz q, ry q - h_slab rt q."""
    n = phi_mon.shape[0]
    for i in range(n):
        out[i] = _row_dot(phi_mon[i], q)
        out[n + i] = _row_dot(phi_mon[i], qdd)
    if not on:
        return 0.0, 0.0, 0.0
    acc = _row_dot(rz, qdd) + y_s * _row_dot(rt, qdd)
    return acc, _row_dot(rz, q), _row_dot(ry, q) - h_slab * _row_dot(rt, q)


@nb.njit(cache=True)
def min_max(x):
    """(min, max) of x."""
    lo = hi = x[0]
    for i in range(1, x.size):
        lo = min(lo, x[i])
        hi = max(hi, x[i])
    return lo, hi


@nb.njit(cache=True)
def step_inputs(x, vx, dt, pk, p_prev, z_tr, z_prev, x_next, xw, pe, z_pred):
    """Extrapolations of one step: x' = x + vx dt per wheelset (xw per wheel), rail loads P~ = 2 P_k - P_{k-1}
    (3, n_wheels), rail heights z~ = 2 z_k - z_{k-1}. Returns max x'."""
    x_max = -np.inf
    for i in range(x.size):
        xn = x[i] + vx[i] * dt
        x_next[i] = xn
        xw[2 * i] = xn
        xw[2 * i + 1] = xn
        x_max = max(x_max, xn)
    for r in range(3):
        for w in range(pk.shape[1]):
            pe[r, w] = 2.0 * pk[r, w] - p_prev[r, w]
    for w in range(z_tr.size):
        z_pred[w] = 2.0 * z_tr[w] - z_prev[w]
    return x_max


@nb.njit(cache=True)
def apply_correction(y, corr, q_new, q_corr, pt, p_pred, dp):
    """The interface-Jacobian increment on the step: y += corr (then corr = 0, ready for the next step),
    q' += q'_corr, and the track's own estimate of the vertical rail loads pt = P~ + dP."""
    for i in range(y.size):
        y[i] += corr[i]
        corr[i] = 0.0
    for c in range(q_new.size):
        q_new[c] += q_corr[c]
    for w in range(pt.size):
        pt[w] = p_pred[w] + dp[w]


@nb.njit(cache=True)
def rail_outputs(disp, vel, z_ref, out):
    """The RailStates arrays (rows of out): y, z, roll, vy, vz, roll_rate per wheel from the rail head states
    (disp, vel: z, y, roll) and the reference heights; rows 6, 7 hold the irregularities y, z (added)."""
    for w in range(z_ref.size):
        out[0, w] = disp[w, 1] + out[6, w]
        out[1, w] = disp[w, 0] - z_ref[w] + out[7, w]
        out[2, w] = disp[w, 2]
        out[3, w] = vel[w, 1]
        out[4, w] = vel[w, 0]
        out[5, w] = vel[w, 2]


@nb.njit(cache=True)
def newmark_predict(u, v, a, a0, a1, a2, a3, w1, w2):
    """w1 = a0 u + a2 v + a3 a (mass term), w2 = a1 u + v (damping term) of the trapezoidal rule."""
    for i in range(u.size):
        w1[i] = a0 * u[i] + a2 * v[i] + a3 * a[i]
        w2[i] = a1 * u[i] + v[i]


@nb.njit(cache=True, fastmath=True)
def newmark_rhs(f, w1, w2, m_diag, m_data, m_ind, m_ptr, c_data, c_ind, c_ptr, rhs, lo, hi):
    """rhs_i = f_i + (M w1)_i + (C w2)_i for rows lo..hi-1: C in CSR form (unsigned indices), M diagonal m_diag if
    it is given (size > 0; a lumped mass), else CSR."""
    diag = m_diag.size > 0
    for i in range(lo, hi):
        acc = f[i]
        if diag:
            acc += m_diag[i] * w1[i]
        else:
            for p in range(m_ptr[i], m_ptr[i + 1]):
                acc += m_data[p] * w1[m_ind[p]]
        for p in range(c_ptr[i], c_ptr[i + 1]):
            acc += c_data[p] * w2[c_ind[p]]
        rhs[i] = acc


@nb.njit(cache=True)
def newmark_solve(f, w1, w2, m_diag, m_data, m_ind, m_ptr, c_data, c_ind, c_ptr, lrow, dinv, kd_eff, comp_off, rhs):
    """rhs = K_eff^-1 (f + M w1 + C w2)."""
    newmark_rhs(f, w1, w2, m_diag, m_data, m_ind, m_ptr, c_data, c_ind, c_ptr, rhs, 0, f.size)
    ldl_solve_all(lrow, dinv, comp_off, kd_eff, rhs)


@nb.njit(cache=True)
def newmark_finish(u, v, a, u_new, a0, a2, a3, h):
    """a' = a0 (u' - u) - a2 v - a3 a, v' = v + h/2 (a + a'), u = u'."""
    for i in range(u.size):
        an = a0 * (u_new[i] - u[i]) - a2 * v[i] - a3 * a[i]
        v[i] += 0.5 * h * (a[i] + an)
        a[i] = an
        u[i] = u_new[i]


# ------------------------------------------------------------------------------- track-bridge mass coupling
# Operators of the cells on the bridge (k of them, 3 k components z, twist, y; per window position):
#   R = A_on^T M (CSR, 3 k x n): the rigid-following resultants of a track inertia M a,
#   P = G_on (dense, 3 k x m): the deck rows of those cells,
#   Z_on = K_eff^-1 M A_on (n x 3 k; each column one dense run of rows, ``column_runs_axpy``),
# and either the Cholesky factor of S = D_b - a0^2 P^T H_on P (m x m) or, when 3 k is small against m, its
# Woodbury form S^-1 = D_b^-1 + D_b^-1 P^T E P D_b^-1 with W = P D_b^-1 P^T, E = C (I - W C)^-1, C = a0^2 H_on.
@nb.njit(cache=True, fastmath=True)
def csr_mv(data, ind, ptr, x, out):
    """out = A x for A in CSR form (unsigned indices)."""
    for i in range(ptr.size - 1):
        acc = 0.0
        for p in range(ptr[i], ptr[i + 1]):
            acc += data[p] * x[ind[p]]
        out[i] = acc


@nb.njit(cache=True)
def csr_tmv(data, ind, ptr, x, y, alpha):
    """y += alpha A^T x for A in CSR form (or y += alpha A x for A in CSC form)."""
    for i in range(ptr.size - 1):
        c = alpha * x[i]
        if c == 0.0:
            continue
        for p in range(ptr[i], ptr[i + 1]):
            y[ind[p]] += data[p] * c


@nb.njit(cache=True, fastmath=True)
def dense_mv(a, x, out):
    """out = A x (dense, by rows)."""
    for i in range(a.shape[0]):
        out[i] = _row_dot(a[i], x)


@nb.njit(cache=True, fastmath=True)
def dense_tmv(a, x, y, alpha):
    """y += alpha A^T x (dense, by rows)."""
    for i in range(a.shape[0]):
        _axpy(alpha * x[i], a[i], y)


@nb.njit(cache=True)
def column_runs_axpy(start, length, off, vals, coef, y, alpha):
    """y += alpha sum_j Z[:, j] coef[j] for Z stored as one dense run per column: rows start[j] .. start[j] +
    length[j] - 1 hold vals[off[j]:off[j] + length[j]] (Z = K_eff^-1 M A is local: a few metres per column)."""
    for j in range(start.size):
        c = alpha * coef[j]
        if c != 0.0:
            o, s0, n = off[j], start[j], length[j]
            _axpy(c, vals[o:o + n], y[s0:s0 + n])


@nb.njit(cache=True)
def relative_inertia(r_data, r_ind, r_ptr, p_mat, vec, res, out, alpha):
    """out += alpha G^T A^T M vec = alpha P^T (R vec): the generalised bridge force of the track inertia M vec through
    the rigid following of the cells on the bridge (res: the resultants R vec, 3 k)."""
    csr_mv(r_data, r_ind, r_ptr, vec, res)
    dense_tmv(p_mat, res, out, alpha)


@nb.njit(cache=True)
def predictor_coupling(r_data, r_ind, r_ptr, p_mat, w1q, w1, f, rq, acc, res):
    """The mass-coupling terms of the Newmark predictor: f += M A G w1q = R^T (P w1q) on the track, and
    rq += G^T A^T M w1 = P^T (R w1) on the bridge (w1q, w1: the inertia terms of bridge and track)."""
    dense_mv(p_mat, w1q, acc)
    csr_tmv(r_data, r_ind, r_ptr, acc, f, 1.0)
    relative_inertia(r_data, r_ind, r_ptr, p_mat, w1, res, rq, 1.0)


@nb.njit(cache=True)
def schur_solve(y, r_q, a0, r_data, r_ind, r_ptr, p_mat, z_start, z_len, z_off, z_vals, s_chol, res, acc, r_tmp,
                q_new):
    """Modal part of the coupled effective system [[K_eff, a0 M A G], [a0 G^T A^T M, D_b]] [u'; q'] = [r_u; r_q]
    given y = K_eff^-1 r_u:  S q' = r_q - a0 P^T R y (S = L L^T),  u' = y - a0 Z_on P q'.
    y becomes u' in place, q' is written to q_new; res, acc (3 k) and r_tmp (m) are work arrays."""
    r_tmp[:] = r_q
    relative_inertia(r_data, r_ind, r_ptr, p_mat, y, res, r_tmp, -a0)
    chol_solve(s_chol, r_tmp, q_new)
    dense_mv(p_mat, q_new, acc)
    column_runs_axpy(z_start, z_len, z_off, z_vals, acc, y, -a0)


@nb.njit(cache=True)
def schur_solve_lowrank(y, r_q, a0, r_data, r_ind, r_ptr, p_mat, z_start, z_len, z_off, z_vals, dinv_b, w_mat, e_mat,
                        res, acc, g, eg, r_tmp, q_new):
    """As ``schur_solve`` with S^-1 in Woodbury form (W, E: 3 k x 3 k): with res = R y and r' = r_q - a0 P^T res,
        g = P D^-1 r' = P D^-1 r_q - a0 W res,   q' = D^-1 (r_q + P^T (E g - a0 res)),   P q' = g + W E g."""
    csr_mv(r_data, r_ind, r_ptr, y, res)
    for c in range(r_q.size):
        r_tmp[c] = dinv_b[c] * r_q[c]
    dense_mv(p_mat, r_tmp, g)
    dense_tmv(w_mat, res, g, -a0)                         # W symmetric: W^T res = W res
    dense_mv(e_mat, g, eg)
    acc[:] = g
    dense_tmv(w_mat, eg, acc, 1.0)
    for i in range(res.size):
        eg[i] -= a0 * res[i]
    r_tmp[:] = r_q
    dense_tmv(p_mat, eg, r_tmp, 1.0)
    for c in range(r_q.size):
        q_new[c] = dinv_b[c] * r_tmp[c]
    column_runs_axpy(z_start, z_len, z_off, z_vals, acc, y, -a0)


@nb.njit(cache=True, fastmath=True)
def schur_matrix(db, g_on, h_on, a0sq, s):
    """S = diag(db) - a0^2 G^T H G: the modal Schur complement of the coupled effective system (G: the deck rows
    of the cells on the bridge, 3 per cell; H: their block of A^T M Z). Single-threaded (no BLAS threads: the
    subsystem runs beside others), once per window shift."""
    k, m = g_on.shape
    hg = np.zeros((k, m))
    for i in range(k):
        for l in range(k):
            _axpy(h_on[i, l], g_on[l], hg[i])
    for a in range(m):
        for b in range(m):
            s[a, b] = 0.0
        s[a, a] = db[a]
    for l in range(k):
        for a in range(m):
            _axpy(-a0sq * g_on[l, a], hg[l], s[a])


@nb.njit(cache=True, fastmath=True)
def lowrank_schur(dinv_b, g_on, h_on, a0sq, w_mat, e_mat):
    """The Woodbury form of S^-1 (``schur_solve_lowrank``): W = G D^-1 G^T, E = (I - C W)^-1 C with C = a0^2 H
    (= C (I - W C)^-1, symmetric), by Gauss elimination with partial pivoting; once per window shift."""
    k, m = g_on.shape
    tmp = np.empty(m)
    for i in range(k):
        for c in range(m):
            tmp[c] = dinv_b[c] * g_on[i, c]
        for j in range(k):
            w_mat[i, j] = _row_dot(g_on[j], tmp)
    a = np.empty((k, k))
    for i in range(k):
        for j in range(k):
            s = 0.0
            for l in range(k):
                s += h_on[i, l] * w_mat[l, j]
            a[i, j] = (1.0 if i == j else 0.0) - a0sq * s
            e_mat[i, j] = a0sq * h_on[i, j]
    for col in range(k):                                  # forward elimination, rows swapped in a and e
        piv = col
        for r in range(col + 1, k):
            if abs(a[r, col]) > abs(a[piv, col]):
                piv = r
        if a[piv, col] == 0.0:
            raise ValueError("lowrank_schur: singular capacitance matrix")
        if piv != col:
            for j in range(k):
                a[col, j], a[piv, j] = a[piv, j], a[col, j]
                e_mat[col, j], e_mat[piv, j] = e_mat[piv, j], e_mat[col, j]
        for r in range(col + 1, k):
            f = a[r, col] / a[col, col]
            if f != 0.0:
                _axpy(-f, a[col, col:], a[r, col:])
                _axpy(-f, e_mat[col], e_mat[r])
    for col in range(k - 1, -1, -1):                      # back substitution
        for r in range(col + 1, k):
            _axpy(-a[col, r], e_mat[r], e_mat[col])
        inv = 1.0 / a[col, col]
        for j in range(k):
            e_mat[col, j] *= inv


@nb.njit(cache=True, fastmath=True)
def cholesky_lower(a, l):
    """L L^T = A for a dense symmetric positive definite A (its two triangles averaged), L lower triangular
    (Cholesky-Banachiewicz, by rows; single-threaded)."""
    n = a.shape[0]
    for i in range(n):
        li = l[i]
        for j in range(i + 1):
            lj = l[j]
            s = 0.5 * (a[i, j] + a[j, i])
            for k in range(j):
                s -= li[k] * lj[k]
            if i == j:
                if not s > 0.0:
                    raise ValueError("cholesky_lower: matrix not positive definite")
                li[j] = math.sqrt(s)
            else:
                li[j] = s / lj[j]
        for j in range(i + 1, n):
            li[j] = 0.0


@nb.njit(cache=True, fastmath=True)
def chol_solve(l, b, x):
    """x = (L L^T)^-1 b for a dense lower-triangular Cholesky factor L (single thread, no BLAS): L y = b by rows,
    L^T x = y by columns of L^T (= rows of L), so both sweeps read L row by row (contiguous, vectorised)."""
    n = b.size
    for i in range(n):
        li = l[i]
        s = b[i]
        for j in range(i):
            s -= li[j] * x[j]
        x[i] = s / li[i]
    for i in range(n - 1, -1, -1):
        li = l[i]
        xi = x[i] / li[i]
        x[i] = xi
        for j in range(i):
            x[j] -= li[j] * xi


@nb.njit(cache=True, fastmath=True)
def _axpy(alpha, x, y):
    """y += alpha x (views: no index arithmetic, vectorised)."""
    for i in range(x.size):
        y[i] += alpha * x[i]


@nb.njit(cache=True, fastmath=True)
def apply_vertical_patches(x, side, dp, x0, le, n_el, phi_v, pos_s, pos_a, pstart, plen, pval, lo_s, hi_s, lo_a, hi_a,
                           y):
    """y += K_eff^-1 N dP for vertical rail loads dP at x (rails ``side``), with the precomputed unit responses
    (patches) of a load on a rail node's w / theta in the s and a components: patch i = 0 s-w, 1 s-theta,
    2 a-w, 3 a-theta, entries pval[i, :plen[i]] at DOF offsets pstart[i] + 0.. from the loaded DOF. Loads come in
    pairs (the two wheels of a wheelset, j = 2 i, 2 i + 1): at the same x they share one pass over the patches."""
    nv = np.empty(4)
    j = 0
    while j < x.size:
        pair = j + 1 < x.size and x[j + 1] == x[j]
        e, xi = element_at(x[j], x0, le, n_el)
        _tim_shapes(xi, le, phi_v, nv)
        ds = dp[j]                                              # s part: the sum of the loads on both rails,
        da = dp[j] if side[j] == 0 else -dp[j]                  # a part: left minus right
        if pair:
            ds += dp[j + 1]
            da += dp[j + 1] if side[j + 1] == 0 else -dp[j + 1]
        for node in range(2):
            k = e + node
            for t in range(2):
                c = nv[2 * node + t] * SQRT_HALF
                for kind in range(2):
                    p = pos_s[k, t] if kind == 0 else pos_a[k, t]
                    if p < 0:
                        continue
                    val = c * (ds if kind == 0 else da)
                    i = 2 * kind + t
                    lo = lo_s if kind == 0 else lo_a
                    hi = hi_s if kind == 0 else hi_a
                    q0 = p + pstart[i]
                    m0 = max(0, lo - q0)
                    m1 = min(plen[i], hi - q0)
                    _axpy(val, pval[i, m0:m1], y[q0 + m0:q0 + m1])
        j += 2 if pair else 1


@nb.njit(cache=True)
def interp_table(x, xp, fp):
    """np.interp(x, xp, fp) for a sorted table (clamped at its ends), by bisection."""
    n = xp.size
    if x <= xp[0]:
        return fp[0]
    if x >= xp[n - 1]:
        return fp[n - 1]
    a, b = 0, n - 1
    while b - a > 1:
        mid = (a + b) // 2
        if xp[mid] <= x:
            a = mid
        else:
            b = mid
    return fp[a] + (fp[b] - fp[a]) / (xp[b] - xp[a]) * (x - xp[a])


@nb.njit(cache=True, parallel=True)
def newmark_solve_parallel(f, w1, w2, m_diag, m_data, m_ind, m_ptr, c_data, c_ind, c_ptr, lrow, dinv, kd_eff, comp_off,
                           rhs):
    """As ``newmark_solve``, the components' right-hand sides and banded solves in parallel threads."""
    nc = kd_eff.size
    for c in nb.prange(nc):
        lo, hi = comp_off[c], comp_off[c + 1]
        newmark_rhs(f, w1, w2, m_diag, m_data, m_ind, m_ptr, c_data, c_ind, c_ptr, rhs, lo, hi)
        ldl_solve(lrow, dinv, lo, hi - lo, kd_eff[c], rhs)


@nb.njit(cache=True)
def contact_jacobian(y, x_w, side, x0, le, n_el, phi_v, phi_l, e_head, sigma, pos_s, pos_a, deck_z, p_pred, g_b, z_pred,
                     g_xi, g_same, g_other, kc, pitch, pstart, plen, pval, lo_s, hi_s, lo_a, hi_a, target, dp):
    """Interface-Jacobian increment for every wheelset. With the track solved for the extrapolated loads p_pred
    (state y), the rail heights s0 = N^T y + deck_z + g_b p_pred deviate by d0 = s0 - z_pred from their
    extrapolation; the contact law P = p_pred - kc (z - z_pred) then gives
        (I + kc (G + g_b)) dP = -kc d0,   G = [[g_same, g_other], [g_other, g_same]](xi)  (table),
    and target += K_eff^-1 N dP (patches). Per wheel w = 2 i + s: deck_z, p_pred, g_b, z_pred, kc, dp."""
    out = np.empty((x_w.size, 3))
    rail_values(x_w, side, x0, le, n_el, phi_v, phi_l, e_head, sigma, pos_s, pos_a, y, out)
    for i in range(x_w.size // 2):
        r = (x_w[2 * i] - x0) / pitch
        xi = r - math.floor(r)
        gs = interp_table(xi, g_xi, g_same)
        go = interp_table(xi, g_xi, g_other)
        wl, wr = 2 * i, 2 * i + 1
        dl = out[wl, 0] + deck_z[wl] + g_b[wl] * p_pred[wl] - z_pred[wl]
        dr = out[wr, 0] + deck_z[wr] + g_b[wr] * p_pred[wr] - z_pred[wr]
        kl, kr = kc[wl], kc[wr]
        a11, a12 = 1.0 + kl * (gs + g_b[wl]), kl * go
        a21, a22 = kr * go, 1.0 + kr * (gs + g_b[wr])
        det = a11 * a22 - a12 * a21
        bl, br = -kl * dl, -kr * dr
        dp[wl] = (a22 * bl - a12 * br) / det
        dp[wr] = (a11 * br - a21 * bl) / det
    apply_vertical_patches(x_w, side, dp, x0, le, n_el, phi_v, pos_s, pos_a, pstart, plen, pval, lo_s, hi_s, lo_a, hi_a,
                           target)


# ---------------------------------------------------------------------------- the coupled step (two calls)
@nb.njit(cache=True)
def modal_solve(y, r_q, q_out, a0, lowrank, r_data, r_ind, r_ptr, p_mat, z_start, z_len, z_off, z_vals, s_chol, db,
                dinv_b, w_mat, e_mat, res, acc, g, eg, r_tmp):
    """The modal part of the coupled effective system given y = K_eff^-1 r_u (``schur_solve`` or, ``lowrank``,
    ``schur_solve_lowrank``; without cells on the bridge q' = r_q / D_b)."""
    if p_mat.shape[0] == 0:
        for c in range(r_q.size):
            q_out[c] = r_q[c] / db[c]
    elif lowrank:
        schur_solve_lowrank(y, r_q, a0, r_data, r_ind, r_ptr, p_mat, z_start, z_len, z_off, z_vals, dinv_b, w_mat,
                            e_mat, res, acc, g, eg, r_tmp, q_out)
    else:
        schur_solve(y, r_q, a0, r_data, r_ind, r_ptr, p_mat, z_start, z_len, z_off, z_vals, s_chol, res, acc, r_tmp,
                    q_out)


@nb.njit(cache=True)
def coupled_predict(x_next, node_x, seg_lo, seg_hi, lw, lsw, lv, lsv, ltw, arm_y, arm_z, hermite_z, hermite_y, rz, rt,
                    ry, row_on, pe, y_side, h_head, f_next, u, v, a, a0, a1, a2, a3, w1, w2, q, qd, qdd, omega, zeta,
                    w1q, rq, r_data, r_ind, r_ptr, p_mat, f, acc, res):
    """First part of the coupled trapezoidal step (``SlabTrackBridge._coupled_step``): the deck rows at t_{k+1}
    (``line_rows``), the modal force of the extrapolated loads pe there, the track and bridge predictors
    (``newmark_predict``, ``bridge_predict``) and their mass coupling (``predictor_coupling``: f and rq)."""
    line_rows(x_next, node_x, seg_lo, seg_hi, lw, lsw, lv, lsv, ltw, arm_y, arm_z, hermite_z, hermite_y, rz, rt, ry,
              row_on)
    modal_wheel_force(rz, rt, ry, row_on, pe[0], pe[1], pe[2], y_side, h_head, f_next)
    newmark_predict(u, v, a, a0, a1, a2, a3, w1, w2)
    bridge_predict(q, qd, qdd, f_next, omega, zeta, a0, a1, a2, a3, w1q, rq)
    if p_mat.shape[0] > 0:
        predictor_coupling(r_data, r_ind, r_ptr, p_mat, w1q, w1, f, rq, acc, res)


@nb.njit(cache=True)
def coupled_correct(y, rq, q_new, a0, lowrank, r_data, r_ind, r_ptr, p_mat, z_start, z_len, z_off, z_vals, s_chol, db,
                    dinv_b, w_mat, e_mat, res, acc, g, eg, r_tmp,
                    jacobian, x_w, side, x0, le, n_el, phi_v, phi_l, e_head, sigma, pos_s, pos_a, deck_z, p_pred, g_b,
                    z_pred, g_xi, g_same, g_other, kc, pitch, pstart, plen, pval, lo_s, hi_s, lo_a, hi_a, corr, dp,
                    rz, rt, ry, row_on, y_side, h_head, zeros_w, fq, q_corr, pt,
                    u, v, a, a2, a3, h, q, qd, qdd):
    """Second part of the coupled step, after the track solve y = K_eff^-1 r_u: the modal Schur solve
    (``modal_solve``: q' and u' in y), then with the interface Jacobian the increment dP on the total rail heights
    (``deck_heights``, ``contact_jacobian``) applied to the rails (patches, in corr) and to the bridge (its modal
    force, a second ``modal_solve``; ``apply_correction``), else pt = P~; finally the Newmark updates of track
    and bridge (both ``newmark_finish``: the same trapezoidal relations)."""
    modal_solve(y, rq, q_new, a0, lowrank, r_data, r_ind, r_ptr, p_mat, z_start, z_len, z_off, z_vals, s_chol, db,
                dinv_b, w_mat, e_mat, res, acc, g, eg, r_tmp)
    if jacobian:
        deck_heights(rz, rt, row_on, q_new, y_side, deck_z)
        contact_jacobian(y, x_w, side, x0, le, n_el, phi_v, phi_l, e_head, sigma, pos_s, pos_a, deck_z, p_pred, g_b,
                         z_pred, g_xi, g_same, g_other, kc, pitch, pstart, plen, pval, lo_s, hi_s, lo_a, hi_a, corr, dp)
        modal_wheel_force(rz, rt, ry, row_on, dp, zeros_w, zeros_w, y_side, h_head, fq)
        modal_solve(corr, fq, q_corr, a0, lowrank, r_data, r_ind, r_ptr, p_mat, z_start, z_len, z_off, z_vals, s_chol,
                    db, dinv_b, w_mat, e_mat, res, acc, g, eg, r_tmp)
        apply_correction(y, corr, q_new, q_corr, pt, p_pred, dp)
    else:
        pt[:] = p_pred
    newmark_finish(u, v, a, y, a0, a2, a3, h)
    newmark_finish(q, qd, qdd, q_new, a0, a2, a3, h)
