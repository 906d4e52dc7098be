"""The centred moving average both a GPS track's heights (``inputs.tracks``) and SAE J2951's
speed traces (``engine.drive_quality``) are smoothed with."""

from __future__ import annotations

import numpy as np


def centred_mean(values: np.ndarray, half_width: int) -> np.ndarray:
    """Each sample's mean over its centred window of ``2 k + 1`` samples, ``k = half_width``
    narrowing symmetrically near the two ends (to 0 at the first and last sample, which keep
    their values)."""
    values = np.asarray(values, dtype=float)
    n = len(values)
    i = np.arange(n)
    k = np.minimum(np.minimum(half_width, i), n - 1 - i)
    total = np.concatenate(([0.0], np.cumsum(values)))
    return (total[i + k + 1] - total[i - k]) / (2 * k + 1)
