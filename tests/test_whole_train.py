"""Issue 5's whole-train run: the 8-car CRH2C train (400 DOF, 64 wheels on KP + FASTSIM) at 350 km/h over German
low-disturbance irregularities on the compliant slab track, from the static start over plain track onto the
paper bridge, runs without numerical instability.

"Without instability" is checked on the wheel loads, where the first whole-train runs failed: no wheel load with
a step-rate second difference (|f(k+1) - 2 f(k) + f(k-1)| > 50 kN, ttb_core/analysis/health.py), every lateral
force within a band that the vehicle's flange contact explains, and every state finite. With the contact as it
was before node blending (zones interpolated between table nodes) this window has step-rate chatter
(docs/contact_kp.md, "Continuity on the table"), so the test can fail.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ttb_core.analysis.health import force_health
from ttb_core.cosim.model import build_model
from ttb_core.cosim.runner import T_FORCES, run_monolithic
from ttb_core.scenario import load_scenario, validate

WINDOW_S = 2.0          # the contact before node blending chatters first at 1.809 s (step 18088) here


def test_the_8_car_train_runs_at_350_kmh_over_irregularities_without_step_rate_oscillation():
    sc = load_scenario("paper-new")
    raw = dict(sc.data)
    raw["duration_s"] = WINDOW_S
    model = build_model(validate(raw, sc.source, Path(sc.source).parent))
    assert model.vehicle.n_wheelsets == 32 and abs(model.vehicle.speed_ms * 3.6 - 350.0) < 1e-9
    rec = run_monolithic(model)
    f = rec.arrays()[T_FORCES]
    n = f["step"].size
    assert n == model.n_steps
    fz, fy = f["fz"].reshape(n, 64), f["fy"].reshape(n, 64)
    assert np.all(np.isfinite(fz)) and np.all(np.isfinite(fy))
    assert np.all(np.isfinite(model.vehicle.q)) and np.all(np.isfinite(model.vehicle.v))
    h = force_health(fz)
    assert h["step_rate_oscillation_wheel_steps"] == 0, h
    assert np.abs(fy).max() < 20e3
    # the loads stay about the static ones: mean over the window within 3 % of P0 per wheel
    p0 = model.vehicle.static_wheel_loads()
    np.testing.assert_allclose(fz.mean(axis=0), p0, rtol=0.03)
