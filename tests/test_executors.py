"""The two executors of the one drive loop give the same numbers: every bundled config over
every bundled cycle with both methods, and vehicles that reach every limit, rtol 1e-12."""

from __future__ import annotations

import numpy as np
import pytest

from evcli.engine.assembly import assemble, kind_groups
from evcli.engine.simulation import cycle_grid, simulate
from evcli.inputs.cycles import bundled_cycle_names, resolve_cycle
from evcli.inputs.spec import load_spec
from tests.conftest import REPO, constant_cycle, hilly_cycle, variant

CONFIGS = sorted((REPO / "configs").glob("*.yaml"))
RTOL = 1e-12

# each variant of the Focus reaches the limit it is named after (checked below)
STRESSED = {
    "as configured": {},
    "SOC floor": {"battery.capacity_kwh": 1.2, "battery.initial_soc_pct": 24.0},
    "SOC ceiling": {"battery.initial_soc_pct": 94.9},
    "battery power (eq. 15)": {"battery.min_voltage_v": 340.0, "battery.internal_resistance_ohm": 0.4},
    "traction (motor shortfall)": {"motor.max_power_kw": 18.0, "motor.max_torque_nm": 90.0},
    "regen fade": {"regen.fade_zero_speed_kmh": 30.0, "regen.fade_full_speed_kmh": 60.0},
    "PID driver alone (no feed-forward)": {"driver.feedforward": False},
    "motor without copper loss": {"motor.copper_loss_coeff_w_per_nm2": 0.0, "motor.constant_loss_w": 150.0},
}


def _both(specs, cycle, method, keep_traces=False):
    vehicle, driver, time_step_s = assemble(specs)
    grid = cycle_grid(method, cycle, time_step_s)
    return [simulate(method, vehicle, driver, grid, keep_traces, executor) for executor in ("numpy", "compiled")]


def _assert_same(reference, compiled, count):
    assert list(compiled.summary) == list(reference.summary)
    for name, expected in reference.summary.items():
        np.testing.assert_allclose(
            compiled.summary[name], expected, rtol=RTOL, atol=1e-12, equal_nan=True, err_msg=name
        )
    if reference.trace is not None:
        for index in range(count):
            expected_trace, got_trace = reference.trace_of(index), compiled.trace_of(index)
            for column, expected in expected_trace.items():
                np.testing.assert_allclose(got_trace[column], expected, rtol=RTOL, atol=1e-9, err_msg=column)


@pytest.mark.parametrize("method", ["backward", "forward"])
@pytest.mark.parametrize("cycle_name", bundled_cycle_names())
def test_executors_agree_on_every_bundled_config_and_cycle(cycle_name, method):
    specs = [load_spec(path) for path in CONFIGS]
    for group in kind_groups(specs):  # the configs of one set of kinds are one batch
        reference, compiled = _both([specs[i] for i in group], resolve_cycle(cycle_name), method)
        _assert_same(reference, compiled, len(group))


def _stressed_cycle(name):
    if name == "hilly":
        return hilly_cycle()
    if name == "downhill":  # 20 m/s down 5 %: regeneration until the ceiling, then friction
        return constant_cycle(20.0, 600.0, grade_frac=-0.05)
    if name == "steep":  # a 15 % climb at 15 m/s
        return constant_cycle(15.0, 300.0, grade_frac=0.15)
    return resolve_cycle(name)


@pytest.mark.parametrize("method", ["backward", "forward"])
@pytest.mark.parametrize("cycle_name", ["udds", "us06", "hilly", "downhill", "steep"])
def test_executors_agree_on_vehicles_at_every_limit(focus, cycle_name, method):
    specs = [variant(focus, **changes) for changes in STRESSED.values()]
    reference, compiled = _both(specs, _stressed_cycle(cycle_name), method, keep_traces=True)
    _assert_same(reference, compiled, len(specs))


def test_the_stressed_vehicles_reach_their_limits(focus):
    """The variants above do what their names say (else the agreement proves less than it claims)."""
    specs = [variant(focus, **changes) for changes in STRESSED.values()]
    names = list(STRESSED)
    _, us06 = _both(specs, resolve_cycle("us06"), "forward", keep_traces=True)
    s = us06.summary
    assert np.isfinite(s["soc_floor_time_s"][names.index("SOC floor")])
    assert s["battery_power_limited_s"][names.index("battery power (eq. 15)")] > 0
    assert s["epa_band_outside_s"][names.index("traction (motor shortfall)")] > 10  # it falls behind
    _, back = _both(specs, resolve_cycle("us06"), "backward")
    assert back.summary["shortfall_time_s"][names.index("traction (motor shortfall)")] > 10
    _, downhill = _both(specs, _stressed_cycle("downhill"), "backward", keep_traces=True)
    ceiling = downhill.trace_of(names.index("SOC ceiling"))
    assert ceiling["soc_pct"].max() == pytest.approx(95.0, abs=1e-9) and ceiling["friction_brake_power_w"][-1] > 0
    fade = us06.trace_of(names.index("regen fade"))
    # the forward step reads its limits at the step's start speed: below 30 km/h nothing is regenerated
    slow_braking = (fade["speed_mps"][:-1] < 30 / 3.6) & (fade["pedal_command_frac"][1:] < 0)
    assert slow_braking.any() and np.all(fade["regen_power_w"][1:][slow_braking] == 0.0)
    _, steep = _both(specs, _stressed_cycle("steep"), "backward")
    assert steep.summary["shortfall_time_s"][names.index("traction (motor shortfall)")] > 0
