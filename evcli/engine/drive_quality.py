"""How well a driven speed trace follows its schedule: the EPA speed band (40 CFR 86.115).

At each time the driven speed must lie within [lowest schedule speed within t +/- 1 s - 2 mph,
highest schedule speed within t +/- 1 s + 2 mph]. See docs/drive-quality.md.
"""

from __future__ import annotations

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

from evcli import units

EPA_TOLERANCE_MPS = units.mph_to_mps(2.0)
EPA_WINDOW_S = 1.0


def epa_band_mps(schedule_speed_mps: np.ndarray, time_step_s: float) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) EPA speed band on a uniform grid of the schedule  [m/s], shape like the input."""
    # a window wider than the schedule covers all of it: no need to pad further (a 1e-9 s step
    # would otherwise ask for a pad of a billion samples)
    half = min(max(round(EPA_WINDOW_S / time_step_s), 0), len(schedule_speed_mps))
    padded = np.pad(schedule_speed_mps, half, mode="edge")
    windows = sliding_window_view(padded, 2 * half + 1)
    lower = np.maximum(windows.min(axis=1) - EPA_TOLERANCE_MPS, 0.0)
    upper = windows.max(axis=1) + EPA_TOLERANCE_MPS
    return lower, upper
