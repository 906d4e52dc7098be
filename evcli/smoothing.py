"""The centred moving average both a GPS track's heights (``inputs.tracks``) and SAE J2951's
speed traces (``engine.drive_quality``) are smoothed with: plain numpy from Python, and the same
source compiled by numba where a compiled loop calls it (J2951's ratings of a sweep's traces)."""

from __future__ import annotations

import numpy as np
from numba.extending import register_jitable


@register_jitable
def centred_mean(values, half_width):
    """Each sample's mean over its centred window of ``2 k + 1`` samples, ``k = half_width``
    narrowing symmetrically near the two ends (to 0 at the first and last sample, which keep
    their values); ``values`` a 1-D float array. A difference of running sums (loops: numba
    compiles them where a compiled loop calls this; from Python they cost a few ms a 10,000)."""
    n = values.shape[0]
    out = np.empty(n)
    if n == 0:
        return out
    half = min(half_width, (n - 1) // 2)
    total = np.empty(n + 1)  # total[i]: the sum of the first i values
    total[0] = 0.0
    for i in range(n):
        total[i + 1] = total[i] + values[i]
    width = 2 * half + 1
    for i in range(half, n - half):  # inside, the whole window
        out[i] = (total[i + half + 1] - total[i - half]) / width
    for i in range(half):  # near the ends, sample i's window of 2 i + 1
        out[i] = (total[2 * i + 1] - total[0]) / (2 * i + 1)
        out[n - 1 - i] = (total[n] - total[n - 1 - 2 * i]) / (2 * i + 1)
    return out
