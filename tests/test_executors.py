"""The two executors of the one drive loop give the same numbers, rtol 1e-12: on a short cycle
built to take every branch of the step rules (``conftest.branch_cycle``), for vehicles of every
kind the contract tests know and vehicles that reach every limit, both methods, the road given by
its grade (and, for the vehicles at their limits, by its heights). The numpy executor pays its
per-call overhead on every operation of a step (a forward UDDS takes it seconds a batch), so the
bundled configs over every bundled cycle run on the compiled executor alone, held to what a batch
must give: each vehicle's own result, a ledger that closes and a SOC within its window."""

from __future__ import annotations

import numpy as np
import pytest

from evcli.engine.assembly import assemble, kind_groups, spec_kinds
from evcli.engine.simulation import cycle_grid, simulate
from evcli.inputs.cycles import bundled_cycle_names, resolve_cycle
from evcli.inputs.spec import load_spec
from tests.conftest import BRANCH_KNOTS, FOCUS_YAML, KIND_EXAMPLES, REPO, branch_cycle, variant

CONFIGS = sorted((REPO / "configs").glob("*.yaml"))
RTOL = 1e-12

# each variant of the Focus reaches the limit it is named after on the branch cycle (checked below)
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


def _stressed(focus):
    return [variant(focus, **changes) for changes in STRESSED.values()]


# the example of every kind that is not the Focus's own (those are the Focus: "as configured" above)
OTHER_KINDS = {
    f"{section}:{kind}": example
    for (section, kind), example in KIND_EXAMPLES.items()
    if spec_kinds(example()) != spec_kinds(load_spec(FOCUS_YAML))
}


def _run(specs, cycle, method, executor, keep_traces=True):
    vehicle, driver, time_step_s = assemble(specs)
    return simulate(method, vehicle, driver, cycle_grid(method, cycle, time_step_s), keep_traces, executor)


def _assert_same(reference, compiled, count):
    assert list(compiled.summary) == list(reference.summary)
    for name, expected in reference.summary.items():
        np.testing.assert_allclose(
            compiled.summary[name], expected, rtol=RTOL, atol=1e-12, equal_nan=True, err_msg=name
        )
    for index in range(count):
        expected_trace, got_trace = reference.trace_of(index), compiled.trace_of(index)
        assert list(got_trace) == list(expected_trace)
        for column, expected in expected_trace.items():
            np.testing.assert_allclose(got_trace[column], expected, rtol=RTOL, atol=1e-9, err_msg=column)


@pytest.mark.parametrize("method", ["backward", "forward"])
def test_executors_agree_on_every_branch_at_every_limit(focus, method):
    specs = _stressed(focus)
    reference, compiled = (_run(specs, branch_cycle(), method, ex) for ex in ("numpy", "compiled"))
    _assert_same(reference, compiled, len(specs))


@pytest.mark.parametrize("method", ["backward", "forward"])
@pytest.mark.parametrize("kind", OTHER_KINDS)
def test_executors_agree_on_every_branch_for_every_kind(kind, method):
    example = OTHER_KINDS[kind]()
    reference, compiled = (_run([example], branch_cycle(), method, ex) for ex in ("numpy", "compiled"))
    _assert_same(reference, compiled, 1)


@pytest.mark.parametrize("method", ["backward", "forward"])
def test_executors_agree_on_a_road_given_by_its_heights(focus, method):
    """The course of heights (a grade held over each step's stretch) is the schedule's, whatever
    the kinds: the vehicles at their limits stand for all."""
    specs = _stressed(focus)
    reference, compiled = (_run(specs, branch_cycle(heights=True), method, ex) for ex in ("numpy", "compiled"))
    _assert_same(reference, compiled, len(specs))


def _step_rows(trace, start_s, end_s):
    """The rows of the steps that end within (start_s, end_s]."""
    return (trace["time_s"] > start_s) & (trace["time_s"] <= end_s)


@pytest.mark.parametrize("method", ["backward", "forward"])
def test_the_branch_cycle_takes_every_branch(focus, method):
    """The Focus on the branch cycle takes each branch its comment names (else the agreement above
    proves less than it claims): a standstill to 5 s, the launch to 11 s, the descent 14-72 s,
    hard braking 75-83 s, gentle braking 98-113 s onto the climb (102-150 s), standing 113-120 s,
    the start up the climb from 120 s."""
    assert BRANCH_KNOTS[:3] == ((0, 0), (5, 0), (11, 24)) and BRANCH_KNOTS[4:9:4] == ((80, 4), (113, 0))
    trace = _run([focus], branch_cycle(), method, "compiled").trace_of(0)
    standing = trace["speed_mps"] == 0.0
    assert np.all(standing[_step_rows(trace, 0.0, 4.9)])
    launch = _step_rows(trace, 5.0, 11.0)
    assert np.any(np.isclose(trace["motor_torque_nm"][launch], focus.motor.max_torque_nm, rtol=1e-12))
    accept_w = focus.battery.max_charge_power_kw * 1000.0
    descent = _step_rows(trace, 20.0, 70.0)
    assert np.all(np.isclose(trace["grade_pct"][descent], -8.0, rtol=1e-9))
    within = trace["regen_power_w"][descent] > 0
    assert np.all(within) and np.all(trace["battery_power_w"][descent] > -accept_w)
    assert np.all(trace["friction_brake_power_w"][descent] == 0)  # all regenerated, within the battery's limit
    hard = _step_rows(trace, 75.0, 83.0)
    at_acceptance = np.isclose(trace["battery_power_w"], -accept_w, rtol=1e-9)
    assert np.any(at_acceptance[hard]) and np.any(trace["friction_brake_power_w"][hard & at_acceptance] > 0)
    on_climb = np.isclose(trace["grade_pct"], 6.0, rtol=1e-9)
    assert np.any(standing & on_climb & _step_rows(trace, 113.0, 120.0))  # a stop on the climb ...
    assert np.any(_step_rows(trace, 120.0, 130.0) & on_climb & (trace["speed_mps"] > 0))  # ... and the start up it


def test_the_stressed_vehicles_reach_their_limits(focus):
    """The variants above do what their names say on the branch cycle (compiled executor)."""
    names = list(STRESSED)
    forward = _run(_stressed(focus), branch_cycle(), "forward", "compiled")
    backward = _run(_stressed(focus), branch_cycle(), "backward", "compiled")
    s = forward.summary
    assert np.isfinite(s["soc_floor_time_s"][names.index("SOC floor")])
    assert np.isfinite(backward.summary["soc_floor_time_s"][names.index("SOC floor")])
    assert s["battery_power_limited_s"][names.index("battery power (eq. 15)")] > 0
    assert s["epa_band_outside_s"][names.index("traction (motor shortfall)")] > 10  # it falls behind
    assert backward.summary["shortfall_time_s"][names.index("traction (motor shortfall)")] > 10
    for result in (forward, backward):
        ceiling = result.trace_of(names.index("SOC ceiling"))
        assert ceiling["soc_pct"].max() == pytest.approx(95.0, abs=1e-9)  # charged to the ceiling, not past it
        assert np.any((ceiling["soc_pct"] >= 95.0 - 1e-9) & (ceiling["friction_brake_power_w"] > 0))
    fade = forward.trace_of(names.index("regen fade"))
    # the forward step reads its limits at the step's start speed: below 30 km/h nothing is regenerated
    slow_braking = (fade["speed_mps"][:-1] < 30 / 3.6) & (fade["pedal_command_frac"][1:] < 0)
    assert slow_braking.any() and np.all(fade["regen_power_w"][1:][slow_braking] == 0.0)


@pytest.mark.parametrize("method", ["backward", "forward"])
@pytest.mark.parametrize("cycle_name", bundled_cycle_names())
def test_every_bundled_config_over_every_bundled_cycle_in_one_batch(cycle_name, method):
    """Compiled: each config in a batch of all (a batch a set of kinds) gets what it gets alone,
    bit for bit; its ledger closes and its SOC stays within its window."""
    specs = [load_spec(path) for path in CONFIGS]
    cycle = resolve_cycle(cycle_name)
    for group in kind_groups(specs):
        batch = [specs[i] for i in group]
        together = _run(batch, cycle, method, "compiled", keep_traces=False).summary
        for j, spec in enumerate(batch):
            alone = _run([spec], cycle, method, "compiled", keep_traces=False).summary
            for name, value in alone.items():
                assert np.array_equal(together[name][j : j + 1], value, equal_nan=True), (spec.name, name)
            assert abs(alone["ledger_residual_pct"][0]) < 0.1, spec.name
            low, high = spec.battery.soc_min_pct, spec.battery.soc_max_pct
            assert low <= alone["final_soc_pct"][0] <= high, spec.name
