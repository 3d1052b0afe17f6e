"""Numerical health of a run: step-rate oscillation and loss of contact in the wheel-rail forces.

A force history that the model resolves varies smoothly from step to step. Its second difference over three
consecutive steps, d2_k = f_{k+1} - 2 f_k + f_{k-1}, is (2 pi f h)^2 A for a harmonic of frequency f and amplitude
A: at h = 1e-4 s a 1 kHz oscillation of 125 kN amplitude gives 50 kN, while an oscillation at the step rate
(period 2 h) gives 4 A. ``STEP_RATE_THRESHOLD_N`` = 50 kN therefore flags step-rate content (the explicit
coupling or a discontinuous force law oscillating), not physics: over the contact resonances of the track (up to
about 1 kHz) the wheel loads vary by far less than 125 kN.
"""
from __future__ import annotations

import numpy as np

STEP_RATE_THRESHOLD_N = 50e3


def second_differences(f) -> np.ndarray:
    """|f[k+1] - 2 f[k] + f[k-1]| along axis 0 (steps), for every column (wheel)."""
    f = np.asarray(f, float)
    if f.ndim == 1:
        f = f[:, None]
    if f.shape[0] < 3:
        return np.zeros((0, f.shape[1]))
    return np.abs(f[2:] - 2.0 * f[1:-1] + f[:-2])


def force_health(fz, threshold_n: float = STEP_RATE_THRESHOLD_N) -> dict:
    """Per run: step-rate oscillation of the wheel loads fz (steps x wheels) and loss of contact.

    ``step_rate_oscillation_wheel_steps``: (step, wheel) pairs with a second difference above threshold_n;
    ``wheel_load_second_difference_max_kn``: the largest second difference; ``loss_of_contact_wheel_steps``:
    pairs with fz = 0 (no KP patch), and the longest such run in steps."""
    fz = np.asarray(fz, float)
    if fz.ndim == 1:
        fz = fz[:, None]
    d2 = second_differences(fz)
    lost = fz <= 0.0
    longest = 0
    for w in range(fz.shape[1]):
        idx = np.flatnonzero(lost[:, w])
        if idx.size:
            breaks = np.flatnonzero(np.diff(idx) > 1)
            runs = np.diff(np.concatenate([[-1], breaks, [idx.size - 1]]))
            longest = max(longest, int(runs.max()))
    return {
        "step_rate_oscillation_wheel_steps": int((d2 > threshold_n).sum()),
        "step_rate_threshold_kn": threshold_n / 1e3,
        "wheel_load_second_difference_max_kn": float(d2.max() / 1e3) if d2.size else 0.0,
        "loss_of_contact_wheel_steps": int(lost.sum()),
        "loss_of_contact_longest_steps": longest,
        "wheel_steps": int(fz.size),
    }
