"""Shared helpers: the bundled focus spec, spec variants, small cycles written on the fly."""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from evcli import units
from evcli.cli import INTERNAL_ERROR, run_cli
from evcli.engine.assembly import assemble
from evcli.engine.simulation import cycle_grid, simulate
from evcli.inputs.cycles import DriveCycle, step_distances_m
from evcli.inputs.spec import KINDS, VehicleSpec, load_spec, spec_from_mapping
from evcli.physics import motor

REPO = Path(__file__).resolve().parents[1]
FOCUS_YAML = REPO / "configs" / "focus.yaml"
runner = CliRunner()


@dataclass
class Invoked:
    """What a command line did: its exit code and what it printed."""

    exit_code: int
    stdout: str
    stderr: str

    @property
    def output(self) -> str:
        return self.stdout + self.stderr


def invoke_raw(*args) -> Invoked:
    """The command line ``args`` in-process, exactly as the console script runs it."""
    with runner.isolation() as (stdout, stderr, _):
        code = run_cli([str(a) for a in args])
        sys.stdout.flush()
        sys.stderr.flush()
        return Invoked(code, stdout.getvalue().decode(), stderr.getvalue().decode())


def invoke(*args) -> Invoked:
    """The CLI in-process; figures off unless a test asks for them (they cost ~1 s a run). No
    input of the suite may reach an internal error (a bug: exit 3)."""
    argv = [str(a) for a in args]
    if argv[0] in ("run", "batch", "sweep", "range") and "--plots" not in argv:
        argv.append("--no-plots")
    result = invoke_raw(*[a for a in argv if a != "--plots"])
    assert result.exit_code != INTERNAL_ERROR, f"evsim {' '.join(argv)}: {result.stderr}"
    return result


def focus_sweep(*varies: str, cycle: str = "ece15", method: str | None = "backward") -> list:
    """`evsim sweep` arguments for the Focus over ``cycle``, one --vary per item of ``varies``
    (``method`` None: both methods)."""
    args = ["sweep", FOCUS_YAML, "--cycle", cycle, *(["--method", method] if method else [])]
    return args + [x for vary in varies for x in ("--vary", vary)]


@pytest.fixture(scope="session")
def focus() -> VehicleSpec:
    return load_spec(FOCUS_YAML)


def variant(spec: VehicleSpec, **changes) -> VehicleSpec:
    """A copy of ``spec`` with dotted-path changes, e.g. variant(s, **{"body.mass_kg": 1500})."""
    data = spec.model_dump()
    for path, value in changes.items():
        node = data
        *parents, leaf = path.split(".")
        for key in parents:
            node = node[key]
        node[leaf] = value
    return VehicleSpec.model_validate(data)


def constant_cycle(speed_mps: float, duration_s: float, grade_frac: float = 0.0, name: str = "constant") -> DriveCycle:
    time_s = np.arange(0.0, duration_s + 0.5, 1.0)
    return DriveCycle(name, time_s, np.full_like(time_s, speed_mps), np.full_like(time_s, grade_frac))


def hilly_cycle(time_step_s: float = 1.0) -> DriveCycle:
    """Up and down a 6 % hill at a changing speed, stopping in the valley."""
    time_s = np.arange(0.0, 601.0, time_step_s)
    speed_mps = np.clip(14.0 * np.sin(np.pi * time_s / 300.0) ** 2 + 2.0 * np.sin(time_s / 17.0), 0.0, None)
    grade_frac = 0.06 * np.sin(2.0 * np.pi * time_s / 400.0)
    return DriveCycle("hilly", time_s, speed_mps, grade_frac)


def run_one(spec: VehicleSpec, cycle: DriveCycle, method: str, keep_traces: bool = True, executor: str = "compiled"):
    """(summary dict, trace columns or None) of one vehicle."""
    vehicle, driver, time_step_s = assemble([spec])
    result = simulate(method, vehicle, driver, cycle_grid(method, cycle, time_step_s), keep_traces, executor)
    return result.summary_of(0), (result.trace_of(0) if keep_traces else None)


def focus_run_for_golden(spec: VehicleSpec, cycle: DriveCycle, method: str):
    """(summary, trace) of one vehicle as the goldens were frozen (``tests/goldens/freeze.py``):
    with the paper's PID alone, the Focus's driver when they were frozen."""
    return run_one(paper_driver(spec), cycle, method)


def paper_driver(spec: VehicleSpec) -> VehicleSpec:
    """``spec`` driven by its PID alone (the paper's eq. (1)), without the feed-forward."""
    return variant(spec, **{"driver.feedforward": False})


def focus_as_loss_map(spec: VehicleSpec, speeds: int = 21, torques: int = 21, top_rpm: float = 10_000.0):
    """``spec`` (the Focus) with its loss-constants motor given instead as a loss map: eq. (7)
    sampled on a grid of ``speeds`` x ``torques`` points from 0 to ``top_rpm`` and T_max, and the
    envelope min(T_max, P_max / w) at the grid's speeds."""
    m = spec.motor
    rpm = np.linspace(0.0, top_rpm, speeds)
    w = rpm / units.RPM_PER_RAD_S
    torque_nm = np.linspace(0.0, m.max_torque_nm, torques)
    loss_w = motor.loss_power_w(
        torque_nm[None, :],
        w[:, None],
        m.copper_loss_coeff_w_per_nm2,
        m.iron_loss_coeff_w_per_rad_s,
        m.windage_loss_coeff_w_per_rad3_s3,
        m.constant_loss_w,
    )
    data = spec.model_dump()
    data["motor"] = {
        "kind": "loss_map",
        "speed_rpm": rpm.tolist(),
        "max_torque_nm": motor.torque_limit_nm(w, m.max_torque_nm, m.max_power_kw * units.W_PER_KW).tolist(),
        "torque_nm": torque_nm.tolist(),
        "loss_w": loss_w.tolist(),
        "inverter_in_map": False,
        "inverter_efficiency_pct": m.inverter_efficiency_pct,
        "inertia_kg_m2": m.inertia_kg_m2,
    }
    return spec_from_mapping(data, "focus as a loss map")


# the 2013 Ford Focus Electric in the EPA's test car list (target coefficients, test weight 3875 lb)
FOCUS_EPA_COASTDOWN = {"a_lbf": 23.05, "b_lbf_per_mph": 0.3647, "c_lbf_per_mph2": 0.01897}


def focus_on_its_coastdown(spec: VehicleSpec, **coefficients) -> VehicleSpec:
    """``spec`` (the Focus) with a coast-down road load: the EPA's target coefficients of the 2013
    Focus Electric, or ``coefficients``."""
    data = spec.model_dump()
    data["road_load"] = {"kind": "coastdown", **(coefficients or FOCUS_EPA_COASTDOWN)}
    return spec_from_mapping(data, "focus on its coast-down")


# an example SOC table for the contract tests (not a measured pack): the open-circuit voltage
# rising from 300 V empty to 400 V full, the resistance falling from 0.16 ohm to 0.10 ohm, and
# charging 10 % dearer
EXAMPLE_SOC_TABLE = {
    "soc_pct": [0.0, 10.0, 30.0, 50.0, 70.0, 90.0, 100.0],
    "open_circuit_voltage_v": [300.0, 330.0, 345.0, 355.0, 368.0, 390.0, 400.0],
    "discharge_resistance_ohm": [0.16, 0.13, 0.11, 0.10, 0.10, 0.10, 0.10],
    "charge_resistance_ohm": [0.176, 0.143, 0.121, 0.11, 0.11, 0.11, 0.11],
}


def focus_with_soc_table(spec: VehicleSpec, **tables) -> VehicleSpec:
    """``spec`` (the Focus) with a battery of kind soc_table: its own charge capacity, window and
    limits, and the tables ``tables`` (EXAMPLE_SOC_TABLE's where not given)."""
    b = spec.battery
    data = spec.model_dump()
    data["battery"] = {
        "kind": "soc_table",
        "capacity_ah": b.capacity_kwh * 1000.0 / b.open_circuit_voltage_v,
        **{**EXAMPLE_SOC_TABLE, **tables},
        "min_voltage_v": b.min_voltage_v,
        "max_charge_power_kw": b.max_charge_power_kw,
        "initial_soc_pct": b.initial_soc_pct,
        "soc_min_pct": b.soc_min_pct,
        "soc_max_pct": b.soc_max_pct,
    }
    return spec_from_mapping(data, "focus with a SOC table")


def assert_executors_agree(spec: VehicleSpec, cycle: DriveCycle, method: str) -> None:
    """The compiled executor gives what the numpy executor gives, rtol 1e-12, every summary figure
    and trace column (tests/test_executors.py holds the bundled configs to the same)."""
    summary, trace = run_one(spec, cycle, method, executor="compiled")
    expected_summary, expected_trace = run_one(spec, cycle, method, executor="numpy")
    for name, expected in expected_summary.items():
        np.testing.assert_allclose(summary[name], expected, rtol=1e-12, atol=1e-12, equal_nan=True, err_msg=name)
    for column, expected in expected_trace.items():
        np.testing.assert_allclose(trace[column], expected, rtol=1e-12, atol=1e-9, err_msg=column)


def focus_as_efficiency_map(spec: VehicleSpec, speeds: int = 21, torques: int = 21, top_rpm: float = 10_000.0):
    """``spec`` (the Focus) with its motor as an efficiency map: eq. (7)'s motoring efficiency
    T w / (T w + loss) at the points of :func:`focus_as_loss_map`'s grid (50 % where T w = 0,
    where an efficiency map's value is not read), the same map for generating."""
    mapped = focus_as_loss_map(spec, speeds, torques, top_rpm).motor
    w = np.asarray(mapped.speed_rpm)[:, None] / units.RPM_PER_RAD_S
    power_w = w * np.asarray(mapped.torque_nm)[None, :]
    loss_w = np.asarray(mapped.loss_w)
    with np.errstate(invalid="ignore"):
        efficiency_pct = np.where(power_w > 0, 100.0 * power_w / (power_w + loss_w), 50.0)
    data = spec.model_dump()
    data["motor"] = {
        "kind": "efficiency_map",
        "speed_rpm": mapped.speed_rpm,
        "max_torque_nm": mapped.max_torque_nm,
        "torque_nm": mapped.torque_nm,
        "efficiency_pct": efficiency_pct.tolist(),
        "inverter_in_map": False,
        "inverter_efficiency_pct": mapped.inverter_efficiency_pct,
        "inertia_kg_m2": mapped.inertia_kg_m2,
    }
    return spec_from_mapping(data, "focus as an efficiency map")


# an example spec of each kind of each section: the Focus carries the first kind of each; the
# loss-map motor is the Focus's own motor sampled as a map (above). tests/test_contracts.py holds
# each kind to its invariants; tests/test_executors.py drives them all with both executors.
KIND_EXAMPLES = {
    (section, kind): lambda: load_spec(FOCUS_YAML) for section, members in KINDS.items() for kind in members
}
KIND_EXAMPLES["motor", "loss_map"] = lambda: focus_as_loss_map(load_spec(FOCUS_YAML))
KIND_EXAMPLES["motor", "efficiency_map"] = lambda: focus_as_efficiency_map(load_spec(FOCUS_YAML))
FASTSIM_CURVE_FOCUS_MOTOR = {
    "kind": "fastsim_curve",
    "max_torque_nm": 250.0,
    "max_power_kw": 107.0,
    "max_speed_rpm": 12000.0,
    "drive_on_loss_w": 150.0,
}  # fmt: skip  (a drive-on loss too: both executors take it)
KIND_EXAMPLES["motor", "fastsim_curve"] = lambda: variant(load_spec(FOCUS_YAML), motor=FASTSIM_CURVE_FOCUS_MOTOR)
RATED_FOCUS_MOTOR = {"kind": "rated", "max_torque_nm": 250.0, "max_power_kw": 107.0}  # the default losses
KIND_EXAMPLES["motor", "rated"] = lambda: variant(load_spec(FOCUS_YAML), motor=RATED_FOCUS_MOTOR)
# a pack of about 300 kg (c about 1 kJ/(kg K)) on a cold morning, resistance and charge acceptance
# over temperature by illustrative tables (no default: physics.battery_thermal)
LUMPED_PACK = {"kind": "lumped", "heat_capacity_j_per_k": 3.0e5, "conductance_w_per_k": 20.0,
               "temperature_c": [-20.0, 0.0, 25.0, 45.0], "resistance_scale": [4.0, 2.0, 1.0, 0.9],
               "charge_limit_pct": [10.0, 40.0, 100.0, 100.0]}  # fmt: skip
# its acceptance over temperature, and falling above 80 % SOC as a full pack's does (illustrative)
BY_SOC = {
    "charge_limit_soc_pct": [0.0, 80.0, 100.0],
    "charge_limit_pct": [[10.0, 10.0, 5.0], [40.0, 40.0, 20.0], [100.0, 100.0, 50.0], [100.0, 100.0, 50.0]],
}
# ... with a 1.5 kW pack heater on below 5 C (illustrative)
KIND_EXAMPLES["battery_thermal", "lumped"] = lambda: variant(
    load_spec(FOCUS_YAML), battery_thermal={**LUMPED_PACK, **BY_SOC, "heater_power_w": 1500.0, "heater_below_c": 5.0},
    conditions={"ambient_c": -10.0},
)
# a compact car's cabin: about 150 kJ/K of air and interior, UA 50 W/K (shell and ventilation), a
# 5 kW resistive heater and a 2.5-COP A/C, held toward 21 C (illustrative: physics.cabin)
LUMPED_CABIN = {"kind": "lumped", "heat_capacity_j_per_k": 1.5e5, "heat_loss_w_per_k": 50.0, "solar_gain_w": 0.0,
                "setpoint_c": 21.0, "gain_w_per_k": 1000.0, "heating_cop": 1.0, "cooling_cop": 2.5,
                "max_power_w": 5000.0}  # fmt: skip
KIND_EXAMPLES["cabin", "lumped"] = lambda: variant(
    load_spec(FOCUS_YAML), cabin=LUMPED_CABIN, conditions={"ambient_c": -7.0}
)
KIND_EXAMPLES["road_load", "coastdown"] = lambda: focus_on_its_coastdown(load_spec(FOCUS_YAML))
KIND_EXAMPLES["battery", "soc_table"] = lambda: focus_with_soc_table(load_spec(FOCUS_YAML))
KIND_EXAMPLES["charger", "power_table"] = lambda: variant(
    load_spec(FOCUS_YAML),
    charger={"kind": "power_table", "power_kw": [3.3, 6.6], "efficiency_pct": [85.0, 90.0], "charging_power_kw": 6.6},
)
KIND_EXAMPLES["driver", "lqr"] = lambda: variant(
    load_spec(FOCUS_YAML),
    driver={"kind": "lqr", "error_weight_per_mps2": 0.25, "integral_weight_per_m2": 0.04,
            "pedal_weight_per_frac2": 1.0, "feedforward": False},
)  # fmt: skip

# A short cycle that takes every branch of the step rules, as (time [s], speed [m/s]) knots and
# the grade over stretches of time, sampled at 1 s (160 s, 1,600 forward steps at 0.1 s). For the
# Focus (250 N m through 7.82:1 on 0.321 m wheels: 5.9 kN at the wheels, 3.4 m/s^2; 107 kW;
# 50 kW of charge acceptance): a standstill; a launch asking 4 m/s^2 (beyond the torque limit,
# then beyond P_max); 24 m/s down an 8 % descent (about 21 kW regenerated, within the battery's
# limit, for long enough to charge 94.9 % to the 95 % ceiling); braking at 4 m/s^2 from 24 m/s
# (163 kW, beyond the battery's 50 kW: the friction brakes take the rest) down through the
# regeneration fade to a stop; braking at 1 m/s^2 from 15 m/s onto a 6 % climb, a stop on it and
# the start up it.
BRANCH_KNOTS = ((0, 0), (5, 0), (11, 24), (75, 24), (80, 4), (83, 0), (88, 0), (98, 15), (113, 0), (120, 0),
                (130, 12), (150, 12), (155, 0), (160, 0))  # fmt: skip
BRANCH_GRADES = ((14, 72, -0.08), (102, 150, 0.06))  # (from [s], to [s], grade [-])


def branch_cycle(heights: bool = False) -> DriveCycle:
    """The cycle of BRANCH_KNOTS and BRANCH_GRADES, its road given by its grade or (``heights``)
    by the heights that grade climbs (:func:`as_heights`)."""
    knot_s, knot_mps = np.array(BRANCH_KNOTS, dtype=float).T
    time_s = np.arange(0.0, knot_s[-1] + 0.5, 1.0)
    grade_frac = np.zeros_like(time_s)
    for start_s, end_s, grade in BRANCH_GRADES:
        grade_frac[(time_s >= start_s) & (time_s <= end_s)] = grade
    cycle = DriveCycle("branches", time_s, np.interp(time_s, knot_s, knot_mps), grade_frac)
    return as_heights(cycle) if heights else cycle


def as_heights(cycle: DriveCycle) -> DriveCycle:
    """The same road given by its heights: each interval rises by its distance times the sine of
    the grade the engines give it from the grade cycle (the mean of its two ends' grade)."""
    grade = 0.5 * (cycle.grade_frac[1:] + cycle.grade_frac[:-1])
    rise_m = step_distances_m(cycle.time_s, cycle.speed_mps) * grade / np.sqrt(1.0 + grade**2)
    heights_m = np.concatenate(([0.0], np.cumsum(rise_m)))
    return DriveCycle(f"{cycle.name}-heights", cycle.time_s, cycle.speed_mps, cycle.grade_frac, elevation_m=heights_m)
