"""`evsim range`: the cycle repeated as one drive until the vehicle can go no further."""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest

from evcli.engine.assembly import assemble
from evcli.engine.drive_quality import epa_band_mps
from evcli.engine.simulation import cycle_grid, simulate
from evcli.engine.validity import EPA_TOLERATED_EXCURSION_S
from evcli.errors import CycleError, SimulationError
from evcli.inputs.cycles import DriveCycle, joined, resolve_cycle
from evcli.physics import battery
from evcli.studies.range import cycle_sequence, range_test
from evcli.studies.run import run_vehicle
from tests.conftest import FOCUS_YAML, constant_cycle, focus_with_soc_table, invoke, run_one, variant


@pytest.fixture(scope="module")
def focus_udds_range(focus):
    return range_test(focus, "focus", [resolve_cycle("udds")])


def test_range_is_the_usable_energy_over_one_runs_consumption(focus, focus_udds_range):
    """The must-show: the range of the depletion drive equals the usable energy (initial SOC to
    the floor) over the per-distance consumption of one `evsim run`, within one cycle's distance,
    in both engines; both end at the SOC floor (the paper's Focus follows UDDS at any SOC)."""
    udds = resolve_cycle("udds")
    run = run_vehicle(focus, "focus", udds)
    unit_km = udds.distance_m / 1000.0
    for method, e in focus_udds_range.engines.items():
        per_km = run.summary(method)["net_battery_energy_kwh"] / run.summary(method)["distance_km"]
        expected_km = e.usable_energy_kwh / per_km
        assert abs(e.range_km - expected_km) < unit_km, method
        assert e.end_reason == "soc_floor"
        # 13.96 kWh usable at ~1.53 kWh a UDDS: 9.1 repetitions, the tenth cut short
        assert e.repetitions_completed == math.floor(expected_km / unit_km) == len(e.repetitions) - 1
        assert sum(r.distance_km for r in e.repetitions) == pytest.approx(e.range_km, rel=1e-12)


def test_the_drive_ends_where_the_soc_crosses_the_floor(focus, focus_udds_range):
    floor = focus.battery.soc_min_pct
    for method, e in focus_udds_range.engines.items():
        assert e.soc_pct[-1] < floor <= e.soc_pct[-2], method
        # the energy used is the usable energy plus the last step's overshoot below the floor
        assert e.usable_energy_kwh <= e.net_battery_energy_kwh < e.usable_energy_kwh * 1.001


def test_each_repetition_of_the_constant_battery_costs_the_same(focus_udds_range):
    """Backward, the constant-V_oc battery of eq. (16) takes the same energy for every complete
    repetition (nothing in the backward step depends on the SOC but the SOC itself), equal to a
    single run's."""
    reps = [r for r in focus_udds_range.engines["backward"].repetitions if r.complete]
    first = reps[0].net_battery_energy_kwh
    for r in reps:
        assert r.net_battery_energy_kwh == pytest.approx(first, rel=1e-9)


def test_the_soc_table_battery_costs_more_as_it_empties(focus):
    """With an SOC table whose V_oc falls and R rises towards empty, the same wheel work takes
    more current, so more I^2 R, from each repetition to the next: consumption rises."""
    spec = focus_with_soc_table(focus)
    outcome = range_test(spec, "soc table", [resolve_cycle("udds")], methods=("backward",))
    per_100km = [r.consumption_kwh_per_100km for r in outcome.engines["backward"].repetitions if r.complete]
    assert len(per_100km) >= 5
    assert all(b > a for a, b in itertools.pairwise(per_100km)), per_100km


def test_a_vehicle_that_cannot_follow_ends_at_its_first_long_excursion(focus):
    """A 20 kW Focus on US06: forward, the drive ends where a single forward run first leaves
    the EPA band for 2 s or more; backward, at the first shortfall of 2 s or more."""
    weak = variant(focus, **{"motor.max_power_kw": 20.0})
    us06 = resolve_cycle("us06")
    outcome = range_test(weak, "weak", [us06])
    forward, backward = outcome.engines["forward"], outcome.engines["backward"]
    assert forward.end_reason == "left_band" and backward.end_reason == "shortfall"
    assert forward.repetitions_completed == 0 and backward.repetitions_completed == 0
    _, trace = run_one(weak, us06, "forward")
    _, _, dt = assemble([weak])
    grid = cycle_grid("forward", us06, dt)
    low, high = epa_band_mps(grid.speed_mps, grid.time_step_s)
    outside = (trace["speed_mps"] < low) | (trace["speed_mps"] > high)
    starts = [i for i in range(1, len(outside)) if outside[i] and not outside[i - 1]]
    first_long = next(i for i in starts if np.all(outside[i : i + round(EPA_TOLERATED_EXCURSION_S / dt)]))
    assert forward.end_time_s == pytest.approx(trace["time_s"][first_long])


def test_a_sequence_repeats_as_one_unit(focus):
    sequence = cycle_sequence("udds, hwfet")
    unit = joined(sequence, "udds+hwfet")
    assert unit.duration_s == pytest.approx(1369 + 765)
    assert unit.distance_m == pytest.approx(sum(c.distance_m for c in sequence))
    outcome = range_test(focus, "focus", sequence, methods=("backward",))
    assert outcome.unit.name == "udds+hwfet"
    e = outcome.engines["backward"]
    assert e.repetitions[0].distance_km == pytest.approx(unit.distance_m / 1000.0, rel=1e-9)


def test_a_cycle_that_does_not_start_at_a_standstill_is_refused(focus):
    with pytest.raises(CycleError, match="must start and end at a standstill"):
        range_test(focus, "focus", [constant_cycle(10.0, 60.0)])


def test_a_drive_that_charges_the_battery_is_refused(focus):
    """Down a 10 % grade the Focus regenerates more than it uses: it would never run empty."""
    time_s = np.arange(0.0, 301.0)
    speed = np.clip(np.minimum(time_s, 300.0 - time_s), 0.0, 10.0)
    downhill = DriveCycle("downhill", time_s, speed, np.full_like(time_s, -0.10))
    with pytest.raises(SimulationError, match="would never run empty"):
        range_test(focus, "focus", [downhill])


def test_range_command_writes_its_folder(tmp_path):
    result = invoke("range", FOCUS_YAML, "--cycle", "udds", "-o", tmp_path / "r")
    assert result.exit_code == 0, result.output
    assert "soc_floor" in result.stdout
    document = json.loads((tmp_path / "r" / "range.json").read_text())
    assert document["schema"] == "evsim.range/1"
    forward = document["methods"]["forward"]
    assert forward["range_mi"] == pytest.approx(forward["range_km"] / 1.609344)
    assert "## Each repetition, forward" in (tmp_path / "r" / "range.md").read_text()


def test_range_command_bad_cycle_is_one_line(tmp_path):
    result = invoke("range", FOCUS_YAML, "--cycle", "udds,", "-o", tmp_path / "r")
    assert result.exit_code == 2
    assert result.stderr.count("\n") == 1 and "empty name" in result.stderr


def test_usable_energy_is_the_window_below_the_initial_soc(focus, focus_udds_range):
    vehicle, _, _ = assemble([focus])
    b = vehicle.battery
    expected = float(battery.energy_between_kwh(b, b.soc_min_frac, b.initial_soc_frac)[0])
    # the constant battery: capacity x (initial - floor)
    assert expected == pytest.approx(
        focus.battery.capacity_kwh * (focus.battery.initial_soc_pct - focus.battery.soc_min_pct) / 100.0
    )
    assert focus_udds_range.engines["forward"].usable_energy_kwh == pytest.approx(expected)


def test_simulate_is_used_once_per_engine(monkeypatch, focus):
    """The repetitions are one drive: one engine call per method (and one backward repetition for
    the estimate), not one per repetition."""
    import evcli.studies.range as range_module

    calls = []

    def counting(method, *args, **kwargs):
        calls.append(method)
        return simulate(method, *args, **kwargs)

    monkeypatch.setattr(range_module, "simulate", counting)
    range_module.range_test(focus, "focus", [resolve_cycle("udds")])
    assert calls == ["backward", "backward", "forward"]


def test_full_starts_at_the_top_of_the_window(tmp_path, focus):
    """--full: the drive starts from a full charge, so the usable energy is the whole window,
    capacity x (soc_max - soc_min) for the constant battery."""
    result = invoke("range", FOCUS_YAML, "--full", "--method", "backward", "-o", tmp_path / "r")
    assert result.exit_code == 0, result.output
    backward = json.loads((tmp_path / "r" / "range.json").read_text())["methods"]["backward"]
    b = focus.battery
    assert backward["usable_energy_kwh"] == pytest.approx(b.capacity_kwh * (b.soc_max_pct - b.soc_min_pct) / 100.0)
    assert backward["repetitions"][0]["start_soc_pct"] == pytest.approx(b.soc_max_pct)
