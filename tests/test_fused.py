"""The fused sweep kernels give every summary figure of the numpy engines (`evsim run`'s), rtol 1e-9,
on vehicles that reach each limit: SOC floor and ceiling, battery power, motor shortfall, grade,
feed-forward, a motor without copper loss."""

from __future__ import annotations

import numpy as np
import pytest

from evcli.cycles import resolve_cycle
from evcli.engine.fused import BLOCK, fused_summary
from evcli.engine.params import vehicle_params
from evcli.engine.run import cycle_grid, simulate
from tests.conftest import hilly_cycle, variant

STRESSED = {
    "as configured": {},
    "empties its battery (SOC floor latched)": {"battery.capacity_kwh": 1.2, "battery.initial_soc_pct": 24.0},
    "starts at its SOC ceiling (charge refused)": {"battery.initial_soc_pct": 94.9},
    "battery-limited (eq. 15 binds)": {"battery.min_voltage_v": 340.0, "battery.internal_resistance_ohm": 0.4},
    "cannot keep up (motor shortfall)": {"motor.max_power_kw": 18.0, "motor.max_torque_nm": 90.0},
    "driver with feed-forward": {"driver.feedforward": True},
    "motor without copper loss": {"motor.copper_loss_coeff_w_per_nm2": 0.0, "motor.constant_loss_w": 150.0},
}


def _assert_fused_equals_engines(method, vehicle, grid):
    """Every summary figure of the fused kernel equals the numpy engine's, rtol 1e-9."""
    reference = simulate(method, vehicle, grid, keep_traces=False).summary
    fused = fused_summary(method, vehicle, grid)
    assert list(fused) == list(reference)
    for name, expected in reference.items():
        np.testing.assert_allclose(fused[name], expected, rtol=1e-9, atol=1e-9, equal_nan=True, err_msg=name)


@pytest.mark.parametrize("method", ["backward", "forward"])
@pytest.mark.parametrize("cycle_name", ["udds", "us06", "hilly"])
def test_fused_kernels_equal_the_engines(focus, method, cycle_name):
    specs = [variant(focus, **changes) for changes in STRESSED.values()]
    cycle = hilly_cycle() if cycle_name == "hilly" else resolve_cycle(cycle_name)
    vehicle = vehicle_params(specs)
    grid = cycle_grid(method, cycle, focus.simulation.time_step_s)
    _assert_fused_equals_engines(method, vehicle, grid)


@pytest.mark.parametrize("method", ["backward", "forward"])
def test_fused_kernels_over_several_blocks(focus, method):
    """The kernels take vehicles in blocks (SIMD lanes) and pad the last one: more vehicles than a
    block, each stressed variant in several lanes and blocks, give each the engines' figures."""
    specs = [variant(focus, **changes) for changes in STRESSED.values()] * (BLOCK // len(STRESSED) + 2)
    assert len(specs) > BLOCK and len(specs) % BLOCK
    vehicle = vehicle_params(specs)
    grid = cycle_grid(method, resolve_cycle("udds"), focus.simulation.time_step_s)
    _assert_fused_equals_engines(method, vehicle, grid)


def test_the_stressed_vehicles_reach_their_limits(focus):
    """The variants above do what their names say (else the comparison proves less than it claims)."""
    specs = [variant(focus, **changes) for changes in STRESSED.values()]
    vehicle, us06 = vehicle_params(specs), resolve_cycle("us06")
    s = fused_summary("forward", vehicle, cycle_grid("forward", us06, focus.simulation.time_step_s))
    names = list(STRESSED)
    assert np.isfinite(s["soc_floor_time_s"][names.index("empties its battery (SOC floor latched)")])
    ceiling = names.index("starts at its SOC ceiling (charge refused)")
    assert s["final_soc_pct"][ceiling] <= 95.0 + 1e-9 and s["regen_energy_kwh"][ceiling] > 0
    assert s["battery_power_limited_s"][names.index("battery-limited (eq. 15 binds)")] > 0
    weak = names.index("cannot keep up (motor shortfall)")
    assert s["epa_band_outside_s"][weak] > 10  # forward: it falls behind
    backward = fused_summary("backward", vehicle, cycle_grid("backward", us06, focus.simulation.time_step_s))
    assert backward["shortfall_time_s"][weak] > 10  # backward: the demand exceeds its limits
