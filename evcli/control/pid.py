"""PID driver, paper eq. (1): u = ff + k_p e + k_i integral(e) + k_d de/dt, clipped to [-1, 1].

u > 0 is the accelerator, u < 0 the brake. Anti-windup by conditional integration: the integral
only takes a step when the pedal is not saturated (clamping). ``ff`` is the feed-forward pedal of
the cycle's own demand (zero when the config turns feed-forward off). State arrays have shape (N,)
so that one call advances a whole batch.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class PidDriver:
    """Gains as (N,) arrays [pedal per m/s, pedal per m, pedal per m/s^2] and the loop's state."""

    kp_per_mps: np.ndarray
    ki_per_m: np.ndarray
    kd_s_per_m: np.ndarray
    time_step_s: float
    integral_m: np.ndarray
    previous_error_mps: np.ndarray

    @classmethod
    def start(cls, kp_per_mps, ki_per_m, kd_s_per_m, time_step_s: float) -> PidDriver:
        """A driver at rest: zero integral and zero previous error."""
        zeros = np.zeros_like(np.asarray(kp_per_mps, dtype=float))
        return cls(kp_per_mps, ki_per_m, kd_s_per_m, time_step_s, zeros.copy(), zeros.copy())

    def __post_init__(self) -> None:
        # loop constants as (N,) arrays (array-array ufuncs are numpy's cheapest operations), with
        # eq. (1) regrouped: u = ff + (k_p + k_i dt + k_d/dt) e + k_i I - (k_d/dt) e_prev
        shape = np.shape(self.integral_m)
        self._dt_s = np.full(shape, self.time_step_s)
        self._kd_per_step = self.kd_s_per_m / self.time_step_s
        self._error_gain = self.kp_per_mps + self.ki_per_m * self.time_step_s + self._kd_per_step
        self._low = np.full(shape, -1.0)
        self._high = np.full(shape, 1.0)

    def pedal(self, error_mps: np.ndarray, feedforward_frac) -> np.ndarray:
        """Advance one step and return the pedal command in [-1, 1]  [-]; ``feedforward_frac`` may
        be None (no feed-forward)."""
        raw = (
            self._error_gain * error_mps + self.ki_per_m * self.integral_m - self._kd_per_step * self.previous_error_mps
        )
        if feedforward_frac is not None:
            raw = raw + feedforward_frac
        command = np.minimum(np.maximum(raw, self._low), self._high)
        # anti-windup: the integral takes its step only where the pedal is not saturated
        self.integral_m = self.integral_m + error_mps * self._dt_s * (command == raw)
        self.previous_error_mps = error_mps
        return command
