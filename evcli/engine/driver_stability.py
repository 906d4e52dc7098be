"""Whether a driver's closed loop is stable at the time step it runs at: a forward run at a step
too coarse for its driver oscillates and its energy is wrong (the Focus's PID at 1 s: four times
the energy of 0.1 s), so such a step is refused before anything runs.

The loop, linearised about a steady speed: the driver's discrete PID of ``control.pid`` on the
speed error, the vehicle answering its pedal with an acceleration ``b`` per unit of pedal (the
traction force at full pedal over the equivalent mass, ``b_drive``, or the full-brake force,
``b_brake``; the road loads and the feed-forward do not change the loop's stability). With the
state (speed error, its integral, the error of the step before), one step is the matrix

    [[1 - dt b (k_p + k_i dt + k_d/dt),  -dt b k_i,  b k_d],
     [dt,                                 1,          0   ],
     [1,                                  0,          0   ]]

and the loop is stable when no eigenvalue lies outside the unit circle, for the accelerator's
``b`` and the brake's (the integral's row is left out when k_i = 0: it then feeds nothing back).
The largest stable step is the first step, from a millisecond up, at which an eigenvalue
reaches the circle.
"""

from __future__ import annotations

import numpy as np

from evcli.engine.records import Vehicle
from evcli.physics import powertrain

SMALLEST_STEP_S = 1e-3
LARGEST_STEP_S = 10.0
SCAN_STEPS = 200  # geometric from SMALLEST_STEP_S to LARGEST_STEP_S, then bisection
BISECTIONS = 40


def pedal_authority_mps2(vehicle: Vehicle) -> tuple[np.ndarray, np.ndarray]:
    """(accelerator, brake): the acceleration a full pedal gives at low speed, per vehicle: the
    motor's envelope torque at standstill through the transmission, and the full-brake force,
    each over the equivalent mass  [m/s^2]."""
    t, m_eq = vehicle.transmission, vehicle.body.equivalent_mass_kg
    torque_nm = powertrain.motor_torque_limit_nm(vehicle.motor, np.zeros_like(m_eq))
    drive_n = torque_nm * t.gear_ratio * t.efficiency / vehicle.wheels.radius_m
    return drive_n / m_eq, vehicle.brakes.max_force_n / m_eq


def spectral_radius(driver, authority_mps2: np.ndarray, time_step_s: np.ndarray) -> np.ndarray:
    """The largest eigenvalue magnitude of the linearised loop's step matrix, per vehicle  [-]."""
    dt, b, kp, ki, kd = np.broadcast_arrays(
        *(np.asarray(x, dtype=float) for x in (time_step_s, authority_mps2, *driver[:3]))
    )
    step = np.zeros((*dt.shape, 3, 3))
    with np.errstate(over="ignore", invalid="ignore"):  # gains beyond a float: see `beyond`
        step[..., 0, 0] = 1.0 - dt * b * (kp + ki * dt + kd / dt)
        step[..., 0, 1] = -dt * b * ki
        step[..., 0, 2] = b * kd
    feeds_back = ki != 0.0  # an integral that does not feed back (k_i = 0) is no state of the loop
    step[..., 1, 0] = np.where(feeds_back, dt, 0.0)
    step[..., 1, 1] = np.where(feeds_back, 1.0, 0.0)
    step[..., 2, 0] = 1.0
    beyond = ~np.isfinite(step).all(axis=(-2, -1))  # gains beyond a float: no loop to speak of
    step[beyond] = 0.0
    return np.where(beyond, np.inf, np.abs(np.linalg.eigvals(step)).max(axis=-1))


MARGINAL = 1e-9  # an eigenvalue of magnitude 1 (a loop with no gain: it never moves) does not grow


def _stable(driver, authorities, time_step_s) -> np.ndarray:
    return np.logical_and.reduce([spectral_radius(driver, b, time_step_s) <= 1.0 + MARGINAL for b in authorities])


def largest_stable_step_s(vehicle: Vehicle, driver) -> np.ndarray:
    """Per vehicle, the largest time step below which the driver's loop is stable at every step
    (0 where it is unstable even at SMALLEST_STEP_S; LARGEST_STEP_S where stable to there)  [s]."""
    authorities = pedal_authority_mps2(vehicle)
    n = len(authorities[0])
    steps = np.geomspace(SMALLEST_STEP_S, LARGEST_STEP_S, SCAN_STEPS)
    stable = np.stack([_stable(driver, authorities, np.full(n, dt)) for dt in steps])  # (steps, n)
    first_unstable = np.where(stable.all(axis=0), SCAN_STEPS, np.argmin(stable, axis=0))
    low = np.where(first_unstable > 0, steps[np.maximum(first_unstable - 1, 0)], 0.0)
    high = np.where(first_unstable < SCAN_STEPS, steps[np.minimum(first_unstable, SCAN_STEPS - 1)], LARGEST_STEP_S)
    bisect = (first_unstable > 0) & (first_unstable < SCAN_STEPS)
    for _ in range(BISECTIONS):
        middle = 0.5 * (low + high)
        ok = _stable(driver, authorities, np.where(bisect, middle, SMALLEST_STEP_S))
        low, high = np.where(bisect & ok, middle, low), np.where(bisect & ~ok, middle, high)
    return np.where(first_unstable == SCAN_STEPS, LARGEST_STEP_S, low)


def unstable_step_problems(vehicle: Vehicle, driver, time_step_s: np.ndarray) -> list[str | None]:
    """Per vehicle, why its forward run cannot be trusted at its step (None: it can)."""
    authorities = pedal_authority_mps2(vehicle)
    time_step_s = np.broadcast_to(np.asarray(time_step_s, dtype=float), authorities[0].shape)
    stable = _stable(driver, authorities, time_step_s)
    if stable.all():
        return [None] * len(stable)
    limit_s = largest_stable_step_s(vehicle, driver)
    gains = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in driver[:3]), time_step_s)[:3]
    return [
        None
        if ok
        else (
            f"simulation.time_step_s: {dt:g} s is beyond the largest step at which the driver's closed loop is "
            f"stable on this vehicle ({limit:.3g} s); give a step below it, or lower the driver's gains"
            if limit > 0
            else "driver: the driver's closed loop is unstable on this vehicle at every step down to "
            f"{SMALLEST_STEP_S * 1000:g} ms: its gains (k_p {kp:.3g}, k_i {ki:.3g}, k_d {kd:.3g}) are too large for "
            "its pedal authority; lower them (a PID's gains, or an LQR's error weights against its pedal weight)"
        )
        for ok, dt, limit, kp, ki, kd in zip(stable, time_step_s, limit_s, *gains, strict=True)
    ]
