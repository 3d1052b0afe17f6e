"""The lateral interface Jacobian (creep damping on the rail head) and the train on slab track with KP contact."""
import numpy as np
import pytest

from conftest import scenario_from
from ttb_core.cosim.model import build_model
from ttb_core.cosim.runner import run_monolithic
from ttb_core.track.lateral_coupling import LateralJacobian
from ttb_core.track.track_bridge import SlabTrackBridge


@pytest.fixture(scope="module")
def window():
    return SlabTrackBridge(None, None, np.array([0.0]), 1e-4).win


def test_patches_equal_a_full_solve_of_a_lateral_head_load(window):
    w = window
    lj = LateralJacobian(w, np.full(2, 1e7), np.full(2, 65e3))
    x = w.station_x(w.n_stations // 2) + 0.31
    for side in (0, 1):
        full = w.load_vector([x], [side], [0.0], [1.0], [0.0])
        w.solve_effective(full)
        y = np.zeros(w.n)
        lj.apply([x], [side], [1.0], y)
        assert np.abs(full - y).max() < 1e-9 * np.abs(full).max()


def test_the_correction_satisfies_the_linearised_creep_law_exactly(window):
    """After correct(): dF = -c (v - v_pred) with v the head lateral velocity of the corrected state, and the
    correction is a Newmark-consistent change of the step: du = K_eff^-1 N_y dF, dv = (2/h) du, da = (4/h^2) du."""
    w = window
    rng = np.random.default_rng(3)
    f22, p0 = np.array([1.0e7, 1.1e7]), np.array([6.5e4, 6.6e4])
    lj = LateralJacobian(w, f22, p0)
    x = np.full(2, w.station_x(w.n_stations // 2) + 0.2)
    side = np.array([0, 1])
    u0, v0, a0 = 1e-6 * rng.standard_normal(w.n), 1e-3 * rng.standard_normal(w.n), rng.standard_normal(w.n)
    u, v, a = u0.copy(), v0.copy(), a0.copy()
    v_pred, load, speed = np.array([0.01, -0.02]), np.array([7e4, 5e4]), np.array([97.2])
    df = lj.correct(u, v, a, x, side, v_pred, load, speed).copy()
    v_head = lj.head_lateral(x, side, v)
    c = f22 * np.cbrt((load / p0) ** 2) / 97.2
    np.testing.assert_allclose(df, -c * (v_head - v_pred), rtol=1e-4)     # G tabulated at 33 points per bay
    assert np.all(np.abs(df) > 1.0)                       # a real correction, not a no-op
    du = np.zeros(w.n)
    for j in range(2):
        e = w.load_vector([x[j]], [side[j]], [0.0], [df[j]], [0.0])
        w.solve_effective(e)
        du += e
    h = w.dt
    np.testing.assert_allclose(u - u0, du, atol=1e-9 * np.abs(du).max())
    np.testing.assert_allclose(v - v0, 2 / h * du, atol=1e-9 * 2 / h * np.abs(du).max())
    np.testing.assert_allclose(a - a0, 4 / h ** 2 * du, atol=1e-9 * 4 / h ** 2 * np.abs(du).max())


def train_raw(track_model: str) -> dict:
    """Two cars (T+M) at 350 km/h over German low irregularities, KP + FASTSIM, 0.3 s."""
    return {"dt_s": 1e-4, "duration_s": 0.3,
            "vehicle": {"model": "multibody-50dof", "composition": "TM", "front_x_m": -5.0},
            "track_bridge": {"model": track_model, "irregularity": {"kind": "german-low", "seed": 1,
                                                                   "start_x_m": -4.0, "length_m": 100.0}},
            "contact": {"model": "kik-piotrowski"}}


def test_lateral_forces_on_slab_track_stay_in_the_range_of_rigid_rails():
    """Without the Jacobian the creep damping on the light rail head went unstable at high wheel loads: bursts of
    saturated lateral forces (about 30 kN, mu N) within 0.15 s on this run. With it, the lateral forces stay of
    the order of those on rigid rails (published range: the paper's maximum is 9.84 kN), Q/P far below 0.8."""
    out = {}
    for model in ("rigid", "slab-track"):
        m = build_model(scenario_from(train_raw(model)))
        rec = run_monolithic(m).arrays()["/ttb/contact_forces"]
        out[model] = (np.abs(rec["fy"]).max(), (np.abs(rec["fy"]) / np.maximum(rec["fz"], 1e3)).max())
    rigid_fy, slab_fy = out["rigid"][0], out["slab-track"][0]
    assert slab_fy < 1.5 * rigid_fy and slab_fy < 15e3
    assert out["slab-track"][1] < 0.5


def test_on_a_bridge_the_lateral_correction_leaves_no_bias():
    """On the bridge (inertial coupling) the correction must act on the finished step: applied to the track solve
    before the deck's inertial part it built a lateral bias that pushed the train into the flanges within 0.4 s
    of entering the bridge (wheelset shift -9 mm). Here: two cars over a 32 m span for 0.4 s."""
    raw = train_raw("slab-track")
    raw["duration_s"] = 0.4
    raw["track_bridge"]["bridge"] = {"kind": "span", "span_m": 32.0, "start_x_m": -3.0}
    m = build_model(scenario_from(raw))
    assert m.track_bridge.inertial_coupling and m.track_bridge._lat is not None
    rec = run_monolithic(m).arrays()
    y = rec["/ttb/wheelsets"]["y"].reshape(m.n_steps, -1)
    fy = rec["/ttb/contact_forces"]["fy"]
    assert np.abs(y).max() < 3e-3 and np.abs(fy).max() < 15e3
