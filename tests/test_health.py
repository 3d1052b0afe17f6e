"""The numerical-health indicators of a run (ttb_core.analysis.health) on signals with known second differences."""
from __future__ import annotations

import numpy as np

from ttb_core.analysis.health import STEP_RATE_THRESHOLD_N, force_health, second_differences

H = 1e-4


def test_second_difference_of_a_harmonic_is_4_sin2_half_omega_h_times_amplitude():
    k = np.arange(4000)
    for f_hz, amp in ((50.0, 8e4), (1000.0, 1.25e5), (2500.0, 3e4)):
        d2 = second_differences(amp * np.cos(2 * np.pi * f_hz * k * H))     # a sample on every crest
        np.testing.assert_allclose(d2.max(), 4 * np.sin(np.pi * f_hz * H) ** 2 * amp, rtol=1e-3)


def test_step_rate_alternation_is_flagged_and_a_resolved_1_khz_oscillation_is_not():
    k = np.arange(2000)
    smooth = 7e4 + 1.2e5 * np.sin(2 * np.pi * 1000.0 * k * H)          # 47.7 kN second differences
    chatter = smooth.copy()
    chatter[1000:1010] += 3e4 * (-1.0) ** np.arange(10)                # +-30 kN alternating over 10 steps
    fz = np.column_stack([smooth, chatter])
    h = force_health(fz)
    assert h["step_rate_oscillation_wheel_steps"] > 0
    assert force_health(smooth)["step_rate_oscillation_wheel_steps"] == 0
    assert h["wheel_load_second_difference_max_kn"] > STEP_RATE_THRESHOLD_N / 1e3
    assert h["wheel_steps"] == 4000


def test_loss_of_contact_counts_and_longest_run():
    fz = np.full((100, 3), 7e4)
    fz[10:15, 0] = 0.0
    fz[40:48, 2] = 0.0
    fz[60, 2] = 0.0
    h = force_health(fz)
    assert h["loss_of_contact_wheel_steps"] == 5 + 8 + 1
    assert h["loss_of_contact_longest_steps"] == 8
