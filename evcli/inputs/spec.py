"""The vehicle spec: pydantic v2 models of a vehicle and its run settings, and ``load_spec``.

Every field carries its unit in its name and has bounds and a description. The components that
come in kinds (road load, transmission, motor, battery, driver) are discriminated unions on their
``kind:`` field (``KINDS``): another model (an efficiency-map motor, a coast-down road load, an
LQR driver) is one more member, and existing configs stay valid. A block without ``kind:`` takes
its section's first kind.
"""

from __future__ import annotations

import copy
import difflib
import hashlib
import json
import math
import re
import typing
import unicodedata
from collections.abc import Mapping
from pathlib import Path
from typing import Annotated, Any, ClassVar, Literal, Union

import yaml
from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Discriminator,
    Field,
    PrivateAttr,
    StrictBool,
    Tag,
    ValidationError,
    model_validator,
)

from evcli import units
from evcli.errors import ConfigError, SpecProblems
from evcli.inputs.motor_maps import read_map_file
from evcli.inputs.resources import CONTROL_CATEGORIES, read_text, short_repr


def _not_a_boolean(value: Any) -> Any:
    """A number field takes numbers: YAML's ``yes``/``true`` is not 1 (pydantic would take it)."""
    if isinstance(value, bool):
        raise ValueError("expected a number, not a true/false value")  # the message adds what it got
    return value


Number = Annotated[float, BeforeValidator(_not_a_boolean)]

MAX_NAME_CHARS = 200  # a name is a title in reports and figures, not a document


def _one_line_of_text(value: Any) -> Any:
    """A name is one line of printable text, at most MAX_NAME_CHARS long: no control or format
    characters (a newline would start a new markdown heading in the report, ESC a terminal
    escape, U+202E turn text around)."""
    if isinstance(value, str):
        if len(value) > MAX_NAME_CHARS:
            raise ValueError(f"a name is at most {MAX_NAME_CHARS} characters ({len(value):,} given)")
        for position, char in enumerate(value):
            if unicodedata.category(char) in CONTROL_CATEGORIES:
                raise ValueError(
                    f"a name is one line of printable text (U+{ord(char):04X} at character {position + 1})"
                )
    return value


NameText = Annotated[str, BeforeValidator(_one_line_of_text), Field(min_length=1)]
Positive = Annotated[Number, Field(gt=0)]
NonNegative = Annotated[Number, Field(ge=0)]
Percent = Annotated[Number, Field(ge=0, le=100)]
EfficiencyPct = Annotated[Number, Field(gt=0, le=100)]


def _is_number(value) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


class SpecModel(BaseModel):
    """Base of every spec model: frozen, unknown keys forbidden, and a copy with changes is
    validated like a config (pydantic's own ``model_copy`` would not check them)."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    def model_copy(self, *, update: dict[str, Any] | None = None, deep: bool = False):
        copied = super().model_copy(update=update, deep=deep)
        if not update:
            return copied
        try:
            return type(self).model_validate(copied.model_dump())
        except ValidationError as exc:
            raise ConfigError(_format_error(f"{type(self).__name__}.model_copy", exc.errors()[0])) from None


# Defaults for what is not the car (docs/config.md, "Defaults"): each a stated assumption, the same
# as the bundled configs assume, so that a config from a spec sheet gives only what the car says.
AIR_DENSITY_KG_M3 = 1.204  # dry air at 20 C and 101.325 kPa (ideal gas, 287.05 J/(kg K))


def air_density_at_kg_m3(ambient_c: float) -> float:
    """Dry air at 101.325 kPa and ``ambient_c``: the ideal gas's 1 / T from 1.204 kg/m^3 at 20 C."""
    return AIR_DENSITY_KG_M3 * 293.15 / (ambient_c + 273.15)

TYRE_DEFLECTION = 0.97  # rolling radius / unloaded radius under load (the bundled i3's 3 % assumption)
TRANSMISSION_EFFICIENCY_PCT = 97.0  # single-speed reduction with differential, 95-98 % typical
INVERTER_EFFICIENCY_PCT = 97.0  # a traction inverter's, 95-98 % typical
ROTOR_INERTIA_KG_M2 = 0.05  # the rotor of a 100-150 kW machine
WHEELS_INERTIA_KG_M2 = 3.0  # four passenger-car wheels with tyres, about 0.75 kg m^2 each
REGEN_FADE_KMH = (5.0, 15.0)  # no regeneration below 5 km/h, full above 15 km/h
BRAKE_DECELERATION_MPS2 = 8.0  # a full brake pedal, about 0.8 g on dry asphalt
AUX_POWER_W = 300.0  # lights, electronics, pumps; no HVAC (dynamometer test conditions)
MIN_CELL_VOLTAGE_FRAC = 0.72  # the minimum terminal voltage over V_oc: 2.7 V of a 3.75 V lithium-ion cell
PACK_SAG_AT_PEAK_FRAC = 0.10  # the pack's voltage drop at the motor's peak power, R = 0.1 V^2 / P_max
CHARGE_C_RATE_PER_H = 2.0  # charge acceptance (regeneration) as a C-rate: 2 C of the capacity, in kW
SOC_WINDOW_PCT = (5.0, 95.0)  # the usable window a BMS keeps; a drive starts at its top (a full charge)
PID_DEFAULTS = {"kind": "pid", "kp_per_mps": 0.5, "ki_per_m": 0.2, "kd_s_per_m": 0.02, "feedforward": True}
CHARGER_EFFICIENCY_PCT = 88.0  # wall to battery, Level 2 at home (VEIC 2014: 85-90 % in field studies)
TIME_STEP_S = 0.1  # the forward driver's step, stable for every bundled driver
AMBIENT_C = 20.0  # the weather of a drive: the air density's 20 C, a dynamometer test's 20-30 C
DEFAULT_TOP_SPEED_RPM = 16_000.0  # a FASTSim-curve motor's: above all production EV motors' but Tesla's 18,000
# A rated motor's losses (physics.rated_motor), shares of P_max at its base point: fitted once to the
# drives TripA01-A10 (but A03, A05, A06) of a BMW i3 (TU Munich; benchmarks/default_losses.py), the inverter
# at 97 % and the auxiliaries at 300 W; docs/validation.md, "The default loss model", reports them
# on drives and cars they were not fitted to.
RATED_COPPER_LOSS_PU = 0.0354  # copper loss at peak torque
RATED_IRON_LOSS_PU = 0.00023  # iron loss at the base speed
RATED_WINDAGE_LOSS_PU = 0.00106  # windage loss at the base speed (x (w / w_b)^3 above it)
RATED_DRIVE_ON_LOSS_W = 138.0  # the drive's standby draw beyond the 300 W of auxiliaries
DEFAULTS = [  # docs/config.md's "Defaults" (written from this list): (fields, or a whole section; value; why)
    (("road_load.air_density_kg_m3",), f"{AIR_DENSITY_KG_M3} x 293.15 K / (conditions.ambient_c + 273.15 K)",
     "dry air at the drive's ambient temperature and 101.325 kPa (ideal gas; 1.204 at 20 C)"),
    (("wheels.radius_m",), f"from wheels.tyre: its unloaded radius x {TYRE_DEFLECTION}",
     "an ISO size's unloaded radius (rim / 2 + width x aspect), 3 % deflected under load (the bundled i3's "
     "assumption)"),
    (("wheels.inertia_kg_m2",), f"{WHEELS_INERTIA_KG_M2}",
     "four passenger-car wheels with tyres, about 0.75 kg m^2 each"),
    (("transmission.efficiency_pct",), f"{TRANSMISSION_EFFICIENCY_PCT:g}",
     "a single-speed reduction with differential, 95-98 % typical"),
    (("motor.inverter_efficiency_pct",), f"{INVERTER_EFFICIENCY_PCT:g}", "a traction inverter's, 95-98 % typical"),
    (("motor.inertia_kg_m2",), f"{ROTOR_INERTIA_KG_M2}", "the rotor of a 100-150 kW machine"),
    (("motor.constant_loss_w",), "0", "no loss at zero torque and speed beyond eq. (7)'s terms"),
    (("motor.drive_on_loss_w",), f"0 (a rated motor: {RATED_DRIVE_ON_LOSS_W:g})",
     "a motor with loss data: no standby draw beyond its losses (give one if measured); a rated motor: fitted "
     "with its losses (docs/validation.md, \"The default loss model\")"),
    (("motor.copper_loss_pu", "motor.iron_loss_pu", "motor.windage_loss_pu"),
     f"{RATED_COPPER_LOSS_PU}, {RATED_IRON_LOSS_PU}, {RATED_WINDAGE_LOSS_PU} (a rated motor)",
     "eq. (7)'s losses as shares of P_max at the base point, fitted to a BMW i3's measured drives TripA01-A10 "
     "but A03, A05 and A06 (docs/validation.md, \"The default loss model\")"),
    (("motor.max_speed_rpm",), f"{DEFAULT_TOP_SPEED_RPM:,.0f} (a FASTSim-curve motor)",
     "above every production EV motor's top speed but a few (Tesla's 18,000)"),
    (("motor.loss_scale",), "1", "a map's, a rated or a FASTSim-curve motor's losses as given (a fit or a sweep "
     "varies it)"),
    (("regen.fade_zero_speed_kmh", "regen.fade_full_speed_kmh"), f"{REGEN_FADE_KMH[0]:g}, {REGEN_FADE_KMH[1]:g}",
     "no regeneration below 5 km/h, full above 15 km/h (every bundled config's assumption)"),
    (("brakes.max_deceleration_mps2",), f"{BRAKE_DECELERATION_MPS2:g}",
     "a full brake pedal, about 0.8 g on dry asphalt"),
    (("battery.open_circuit_voltage_v",), "battery.nominal_voltage_v",
     "the internal-resistance pack's V_oc is constant: its nominal voltage (give one of the two)"),
    (("battery.internal_resistance_ohm",), f"{PACK_SAG_AT_PEAK_FRAC:g} x V_oc^2 / P_max",
     "the pack's voltage sags by 10 % at the motor's peak power (the bundled i3's 0.1 ohm at 360 V, 125 kW)"),
    (("battery.min_voltage_v",), f"{MIN_CELL_VOLTAGE_FRAC} x V_oc", "2.7 V of a 3.75 V lithium-ion cell"),
    (("battery.max_charge_power_kw",), f"{CHARGE_C_RATE_PER_H:g} C (kW per kWh of capacity)",
     "a charge acceptance of 2 C, which bounds regeneration"),
    (("battery.soc_min_pct", "battery.soc_max_pct"), f"{SOC_WINDOW_PCT[0]:g}, {SOC_WINDOW_PCT[1]:g}",
     "the usable window a BMS keeps"),
    (("battery.initial_soc_pct",), "battery.soc_max_pct", "a drive starts from a full charge (as a range test does)"),
    (("auxiliaries.power_w",), f"{AUX_POWER_W:g}", "lights, electronics, pumps; no HVAC (dynamometer test conditions)"),
    (("driver",), "pid, kp 0.5, ki 0.2, kd 0.02, feed-forward", "the PID every bundled config drives with "
     "(docs/drive-quality.md)"),
    (("charger",), f"constant, {CHARGER_EFFICIENCY_PCT:g} %", "wall to battery, Level 2 at home: 85-90 % in field "
     "studies (VEIC 2014); `charger: null` for none"),
    (("simulation.time_step_s",), f"{TIME_STEP_S:g}", "the forward step every bundled driver is stable at"),
    (("conditions.ambient_c",), f"{AMBIENT_C:g}", "the air density default's 20 C, within a dynamometer test's "
     "20-30 C"),
    (("conditions.battery_start_c",), "conditions.ambient_c", "a pack soaked to the ambient (a car parked long "
     "enough)"),
    (("battery_thermal",), "none", "the pack at one temperature, its figures as configured (every config before "
     "battery temperatures)"),
    (("conditions.cabin_start_c",), "conditions.ambient_c", "a cabin soaked to the ambient"),
    (("cabin",), "none", "no cabin model: a steady hvac section, if any, is a constant load"),
]  # fmt: skip


class BodySpec(SpecModel):
    mass_kg: Positive = Field(ge=1.0, le=100_000, description="Vehicle test mass (paper Table 1: m)")


class PhysicalRoadLoadSpec(SpecModel):
    """Road load from the physical coefficients, paper eqs. (18)-(20)."""

    kind: Literal["physical"] = "physical"
    drag_coefficient: Positive = Field(le=2.0, description="Aerodynamic drag coefficient C_d (Table 1)")
    frontal_area_m2: Positive = Field(le=30.0, description="Frontal area A_f (Table 1)")
    rolling_resistance_coefficient: NonNegative = Field(le=0.1, description="Rolling resistance C_r (Table 1)")
    air_density_kg_m3: Positive = Field(
        default=AIR_DENSITY_KG_M3,
        le=2.0,
        description="Air density rho (not in the paper; default: dry air at 20 C, 101.325 kPa)",
    )

    # what the trace's aero and rolling columns (and the ledger's work rows) hold for this kind
    TRACE_TERMS: ClassVar[tuple[str, str]] = ("aerodynamic drag", "rolling resistance")
    # whether the road load already holds the motor's loss at zero torque (physics.powertrain)
    HOLDS_SPIN_LOSS: ClassVar[bool] = False

    def report_rows(self, records) -> list[tuple[str, str]]:
        """The report's rows of this road load (``records``: its SI record, ``physics.components``)."""
        return [
            ("C_d x A", f"{self.drag_coefficient:g} x {self.frontal_area_m2:g} m^2"),
            ("Rolling resistance C_r", f"{self.rolling_resistance_coefficient:g}"),
        ]


COASTDOWN_SETS = {  # the coefficients of a coast-down road load, in SI or in the documents' units
    "SI": ("a_n", "b_n_per_mps", "c_n_per_mps2"),
    "lbf": ("a_lbf", "b_lbf_per_mph", "c_lbf_per_mph2"),
}
COASTDOWN_CHECK_TOP_MPS = 70.0  # the road load must resist motion up to 250 km/h
OptionalNumber = Annotated[float | None, BeforeValidator(_not_a_boolean)]


class CoastdownRoadLoadSpec(SpecModel):
    """Road load from coast-down coefficients, F = A + B v + C v^2, at the test mass
    (`body.mass_kg`; the grade force follows from it as before): in SI (`a_n`, `b_n_per_mps`,
    `c_n_per_mps2`) or in the units of EPA and dynamometer documents (`a_lbf`, `b_lbf_per_mph`,
    `c_lbf_per_mph2`), one set whole. The coefficients are measured with the drivetrain turning, so
    they hold the motor's loss at zero torque: the battery then pays only the motor's loss above
    it (and the fixed-ratio transmission charges no drag of its own)."""

    kind: Literal["coastdown"]
    a_n: OptionalNumber = Field(default=None, ge=0, le=5_000, description="Coast-down A [N]")
    b_n_per_mps: OptionalNumber = Field(default=None, ge=-100, le=100, description="Coast-down B [N/(m/s)]")
    c_n_per_mps2: OptionalNumber = Field(default=None, gt=0, le=10, description="Coast-down C [N/(m/s)^2]")
    a_lbf: OptionalNumber = Field(default=None, ge=0, le=1_000, description="Coast-down A [lbf], as EPA lists it")
    b_lbf_per_mph: OptionalNumber = Field(default=None, ge=-10, le=10, description="Coast-down B [lbf/mph]")
    c_lbf_per_mph2: OptionalNumber = Field(default=None, gt=0, le=1, description="Coast-down C [lbf/mph^2]")

    TRACE_TERMS: ClassVar[tuple[str, str]] = ("coast-down C v^2", "coast-down A + B v")
    HOLDS_SPIN_LOSS: ClassVar[bool] = True  # measured with the drivetrain turning (physics.powertrain)

    def report_rows(self, records) -> list[tuple[str, str]]:
        """The report's row of this road load, in SI whichever units the config gave (``records``)."""
        return [
            (
                "Road load (coast-down)",
                f"A = {records.a_n[0]:.4g} N, B = {records.b_n_per_mps[0]:.4g} N/(m/s), "
                f"C = {records.c_n_per_mps2[0]:.4g} N/(m/s)^2; it holds the drivetrain's drag at zero torque, so the "
                "motor's loss counts above its zero-torque loss",
            )
        ]

    @model_validator(mode="after")
    def _one_set(self):
        given = {unit: [getattr(self, f) is not None for f in fields] for unit, fields in COASTDOWN_SETS.items()}
        whole = [unit for unit, present in given.items() if all(present)]
        if len(whole) != 1 or any(any(present) for unit, present in given.items() if unit not in whole):
            expected = " or ".join(", ".join(fields) for fields in COASTDOWN_SETS.values())
            raise ValueError(f"give one whole set of coefficients: {expected}")
        a, b, c = (getattr(self, f) for f in COASTDOWN_SETS[whole[0]])
        top = COASTDOWN_CHECK_TOP_MPS * (1.0 if whole[0] == "SI" else units.MPH_PER_MPS)
        vertex = -b / (2 * c)  # where A + B v + C v^2 is least
        least = a + b * min(max(vertex, 0.0), top) + c * min(max(vertex, 0.0), top) ** 2
        if least < 0:
            raise ValueError(f"A + B v + C v^2 falls below 0 ({least:.3g}) at a speed under 250 km/h")
        return self


_TYRE = re.compile(r"^\s*(\d{3})\s*/\s*(\d{2})\s*Z?R\s*(\d{2}(?:\.\d)?)\s*$", re.IGNORECASE)


def tyre_radius_m(tyre: str) -> float:
    """The rolling radius of an ISO metric tyre size (``215/55R17``: width [mm] / aspect ratio [%]
    R rim diameter [in]): the unloaded radius, rim / 2 + width x aspect, times TYRE_DEFLECTION  [m]."""
    match = _TYRE.match(tyre)
    if match is None:
        raise ValueError(f"tyre {tyre!r}: expected an ISO metric size such as 215/55R17 (width/aspect R rim)")
    width_mm, aspect_pct, rim_in = float(match.group(1)), float(match.group(2)), float(match.group(3))
    unloaded_m = (rim_in * 25.4 / 2.0 + width_mm * aspect_pct / 100.0) / 1000.0
    return unloaded_m * TYRE_DEFLECTION


class WheelSpec(SpecModel):
    radius_m: Positive = Field(ge=0.01, le=2.0, description="Dynamic tyre radius r_d (Table 1); or give tyre")
    tyre: str | None = Field(
        default=None, description="ISO metric tyre size (215/55R17): the radius is its unloaded radius x 0.97"
    )
    inertia_kg_m2: NonNegative = Field(
        default=WHEELS_INERTIA_KG_M2, le=100.0,
        description="Rotational inertia of all wheels together (not in the paper; default: 4 x 0.75)",
    )  # fmt: skip

    @model_validator(mode="before")
    @classmethod
    def _radius_of_the_tyre(cls, data):
        if not isinstance(data, dict) or not isinstance(data.get("tyre"), str):
            return data
        radius_m = tyre_radius_m(data["tyre"])
        given = data.get("radius_m")
        if given is not None and not (isinstance(given, int | float) and math.isclose(given, radius_m, rel_tol=1e-9)):
            raise ValueError(f"give tyre or radius_m, not both (tyre {data['tyre']} has a radius of {radius_m:.4f} m)")
        return {**data, "radius_m": radius_m}


class FixedRatioTransmissionSpec(SpecModel):
    """Single fixed reduction, paper eqs. (11)-(13)."""

    kind: Literal["fixed_ratio"] = "fixed_ratio"
    gear_ratio: Positive = Field(le=50.0, description="Overall ratio G, motor to wheel (Table 1)")
    efficiency_pct: EfficiencyPct = Field(
        default=TRANSMISSION_EFFICIENCY_PCT, description="Transmission efficiency eta_g (not in the paper; default 97)"
    )


class LossConstantsMotorSpec(SpecModel):
    """Motor with the loss-constants model, paper eqs. (6)-(10)."""

    kind: Literal["loss_constants"] = "loss_constants"
    max_torque_nm: Positive = Field(le=10_000, description="Peak torque T_max (Table 1)")
    max_power_kw: Positive = Field(le=2_000, description="Peak power P_max (Table 1)")
    copper_loss_coeff_w_per_nm2: NonNegative = Field(le=10.0, description="k_c of eq. (7) [W/(N m)^2] (Table 1)")
    iron_loss_coeff_w_per_rad_s: NonNegative = Field(le=100.0, description="k_i of eq. (7) [W/(rad/s)] (Table 1)")
    windage_loss_coeff_w_per_rad3_s3: NonNegative = Field(le=1.0, description="k_w of eq. (7) [W/(rad/s)^3] (Table 1)")
    constant_loss_w: NonNegative = Field(default=0.0, le=10_000, description="C of eq. (7) (not in the paper)")
    inverter_efficiency_pct: EfficiencyPct = Field(
        default=INVERTER_EFFICIENCY_PCT, description="Inverter efficiency, constant (not in the paper; default 97)"
    )
    inertia_kg_m2: NonNegative = Field(
        default=ROTOR_INERTIA_KG_M2, le=10.0, description="Rotor inertia (not in the paper; default 0.05)"
    )
    drive_on_loss_w: NonNegative = Field(
        default=0.0, le=10_000,
        description="Drawn while the drive is energised, moving or not (the inverter's and its electronics' standby, "
        "pumps); a coast-down road load does not hold it",
    )  # fmt: skip


class RatedMotorSpec(SpecModel):
    """A motor known only by its ratings: eq. (7)'s losses from shares of the peak power at its
    base point (``physics.rated_motor.loss_coefficients_from_ratings``), by default those fitted to a
    BMW i3's measured drives (docs/validation.md, "The default loss model")."""

    kind: Literal["rated"]
    max_torque_nm: Positive = Field(le=10_000, description="Peak torque T_max")
    max_power_kw: Positive = Field(le=2_000, description="Peak power P_max")
    copper_loss_pu: NonNegative = Field(
        default=RATED_COPPER_LOSS_PU, le=1.0,
        description=f"Copper loss at peak torque over P_max (default {RATED_COPPER_LOSS_PU}, fitted)",
    )
    iron_loss_pu: NonNegative = Field(
        default=RATED_IRON_LOSS_PU, le=1.0,
        description=f"Iron loss at the base speed P_max / T_max over P_max (default {RATED_IRON_LOSS_PU}, fitted)",
    )
    windage_loss_pu: NonNegative = Field(
        default=RATED_WINDAGE_LOSS_PU, le=1.0,
        description=f"Windage loss at the base speed over P_max (default {RATED_WINDAGE_LOSS_PU}, fitted)",
    )
    loss_scale: Positive = Field(
        default=1.0, le=100.0, description="Factor on the three losses (what a fit or a sweep varies)"
    )
    inverter_efficiency_pct: EfficiencyPct = Field(
        default=INVERTER_EFFICIENCY_PCT, description="Inverter efficiency, constant (default 97)"
    )
    inertia_kg_m2: NonNegative = Field(default=ROTOR_INERTIA_KG_M2, le=10.0, description="Rotor inertia (default 0.05)")
    drive_on_loss_w: NonNegative = Field(
        default=RATED_DRIVE_ON_LOSS_W, le=10_000,
        description="Drawn while the drive is energised, moving or not (the inverter's and its electronics' standby, "
        f"pumps); a coast-down road load does not hold it (default {RATED_DRIVE_ON_LOSS_W:g}, fitted)",
    )  # fmt: skip


class FastsimCurveMotorSpec(SpecModel):
    """A motor known only by its ratings, motor and inverter at the efficiency of FASTSim 3.1.0's
    default BEV curve over the share of peak power (``physics.fastsim_curve``; docs/model.md)."""

    kind: Literal["fastsim_curve"]
    max_torque_nm: Positive = Field(le=10_000, description="Peak torque")
    max_power_kw: Positive = Field(le=2_000, description="Peak power")
    max_speed_rpm: Positive = Field(
        default=DEFAULT_TOP_SPEED_RPM, le=50_000, description="Top speed of the motor (default 16,000 rpm)"
    )
    loss_scale: Positive = Field(
        default=1.0, le=100.0, description="Factor on the curve's losses (what a fit or a sweep varies)"
    )
    inertia_kg_m2: NonNegative = Field(default=ROTOR_INERTIA_KG_M2, le=10.0, description="Rotor inertia (default 0.05)")
    drive_on_loss_w: NonNegative = Field(
        default=0.0, le=10_000,
        description="Drawn while the drive is energised, moving or not (the inverter's and its electronics' standby, "
        "pumps); a coast-down road load does not hold it",
    )  # fmt: skip


MAX_TABLE_POINTS = 200  # points on one axis of a motor map; measured maps have tens
TablePoint = Annotated[Number, Field(ge=0, allow_inf_nan=False)]


def _rising(name: str, values: list[float]) -> None:
    """A table's axis rises from point to point."""
    for i in range(1, len(values)):
        if not values[i] > values[i - 1]:
            raise ValueError(
                f"{name} must rise from point to point ({name}[{i}] = {values[i]:g} after {values[i - 1]:g})"
            )


def _ascending_from_zero(name: str, values: list[float]) -> None:
    if values[0] != 0:
        raise ValueError(f"{name} must start at 0 (got {values[0]:g})")
    _rising(name, values)


def _one_per(name: str, values: list, axis_name: str, axis: list) -> None:
    """A table has a value (or a row) per point of its axis."""
    if len(values) != len(axis):
        what = "rows" if values and isinstance(values[0], list) else "values"
        raise ValueError(f"{name} has {len(values)} {what}; it needs one per {axis_name} ({len(axis)})")


class _MotorMap(SpecModel):
    """What both motor-map kinds share: the axes, the torque envelope over the speeds, a factor on
    the losses, the inverter and the rotor, and the checks of the map's shape. A kind names its
    map's two fields, motoring and generating, in ``MAP_FIELDS`` (a map file fills them)."""

    MAP_FIELDS: ClassVar[tuple[str, str]]

    speed_rpm: list[TablePoint] = Field(
        min_length=2, max_length=MAX_TABLE_POINTS, description="Speeds of the map, rising from 0 to the top speed [rpm]"
    )
    max_torque_nm: list[TablePoint] = Field(
        min_length=2, max_length=MAX_TABLE_POINTS, description="Torque envelope at each of speed_rpm, each >= 0 [N m]"
    )
    torque_nm: list[TablePoint] = Field(
        min_length=2,
        max_length=MAX_TABLE_POINTS,
        description="Torques of the map, rising from 0 to at least the envelope [N m]",
    )
    loss_scale: Positive = Field(
        default=1.0, le=100.0, description="Factor on every loss of the map (a sweep varies a map by it)"
    )
    inverter_in_map: StrictBool = Field(
        description="Whether the map was measured at the inverter's DC input (true: its losses hold the "
        "inverter's, and inverter_efficiency_pct is not given) or at the motor's terminals (false)"
    )
    inverter_efficiency_pct: EfficiencyPct | None = Field(
        default=None, description="Inverter efficiency, constant; only for a map without the inverter in it"
    )
    inertia_kg_m2: NonNegative = Field(le=10.0, description="Rotor inertia")
    drive_on_loss_w: NonNegative = Field(
        default=0.0, le=10_000,
        description="Drawn while the drive is energised, moving or not (the inverter's and its electronics' standby, "
        "pumps); a coast-down road load does not hold it",
    )  # fmt: skip
    map_file: str | None = Field(
        default=None,
        max_length=1000,
        description="CSV file of the map, a row a point (path from the config's folder; docs/model.md): "
        "read when the config is loaded, it gives speed_rpm, torque_nm and the map, which are then not written",
    )

    @model_validator(mode="after")
    def _map_shape(self):
        _check_map(self)
        return self


class LossMapMotorSpec(_MotorMap):
    """Motor given by its measured loss over speed x torque (a loss map) and its torque envelope.
    Both axes rise from 0; `loss_w` has a row per speed and a value per torque; the torques reach
    the envelope. Between the points the loss is bilinear and the envelope linear; above the last
    speed (the motor's top speed) the motor gives no torque. Eq. (8) holds: P_elec = T w + loss.
    Generating has a map of its own where `generating_loss_w` is given (the same at zero torque)."""

    kind: Literal["loss_map"]
    loss_w: list[list[TablePoint]] = Field(
        min_length=2,
        max_length=MAX_TABLE_POINTS,
        description="Motor loss >= 0 when motoring, a row per speed_rpm, a value per torque_nm [W]",
    )
    generating_loss_w: list[list[TablePoint]] | None = Field(
        default=None,
        max_length=MAX_TABLE_POINTS,
        description="Motor loss when generating, as loss_w; left out: generating costs what motoring does [W]",
    )

    MAP_FIELDS = ("loss_w", "generating_loss_w")

    @model_validator(mode="after")
    def _same_at_zero_torque(self):
        if self.generating_loss_w is not None:
            for i, (motoring, generating) in enumerate(zip(self.loss_w, self.generating_loss_w, strict=True)):
                if motoring[0] != generating[0]:
                    raise ValueError(
                        f"at zero torque the motor loses the same motoring or generating: generating_loss_w[{i}][0] "
                        f"({generating[0]:g}) differs from loss_w[{i}][0] ({motoring[0]:g})"
                    )
        return self


def _check_map(motor: _MotorMap) -> None:
    """A motor map's axes rise from 0, its envelope has a value per speed, its torques cover the
    envelope, its tables have a row per speed and a value per torque; the inverter is in the map
    or has its efficiency, not both."""
    if motor.inverter_in_map and motor.inverter_efficiency_pct is not None:
        raise ValueError(
            "inverter_in_map is true: the map holds the inverter's losses, so inverter_efficiency_pct is not given"
        )
    if not motor.inverter_in_map and motor.inverter_efficiency_pct is None:
        raise ValueError("inverter_in_map is false: inverter_efficiency_pct is needed (the inverter outside the map)")
    in_file = f" in {motor.map_file}" if motor.map_file else ""
    _ascending_from_zero("speed_rpm", motor.speed_rpm)
    _ascending_from_zero("torque_nm", motor.torque_nm)
    _one_per("max_torque_nm", motor.max_torque_nm, "speed_rpm", motor.speed_rpm)
    for i, (rpm, envelope_nm) in enumerate(zip(motor.speed_rpm, motor.max_torque_nm, strict=True)):
        if envelope_nm > motor.torque_nm[-1]:
            raise ValueError(
                f"max_torque_nm[{i}] = {envelope_nm:g} N m at {rpm:g} rpm lies beyond the map's last torque{in_file}, "
                f"{motor.torque_nm[-1]:g} N m: the map must cover the envelope"
            )
    for name in motor.MAP_FIELDS:
        table = getattr(motor, name)
        if table is None:  # a generating map left out
            continue
        _one_per(name, table, "speed_rpm", motor.speed_rpm)
        for i, row in enumerate(table):
            _one_per(f"{name} row {i}", row, "torque_nm", motor.torque_nm)


MapEfficiencyPct = Annotated[Number, Field(gt=0, le=100)]


class EfficiencyMapMotorSpec(_MotorMap):
    """Motor given by its efficiency map over speed x torque and its torque envelope, as published
    maps are: converted at load to the loss at each point (motoring P (1/eta - 1), generating
    P (1 - eta), P = T w) and run as a loss map. Where a point has no power (zero speed or zero
    torque) its efficiency says nothing, and is not read: the loss there is that of the nearest
    point with power (the next torque, then the next speed), the same motoring and generating."""

    kind: Literal["efficiency_map"]
    efficiency_pct: list[list[MapEfficiencyPct]] = Field(
        min_length=2, max_length=MAX_TABLE_POINTS, description="Motoring efficiency, a row per speed_rpm [%]"
    )
    generating_efficiency_pct: list[list[MapEfficiencyPct]] | None = Field(
        default=None,
        max_length=MAX_TABLE_POINTS,
        description="Generating efficiency, as efficiency_pct; left out: the motoring map's [%]",
    )

    MAP_FIELDS = ("efficiency_pct", "generating_efficiency_pct")


class RegenSpec(SpecModel):
    """Regenerative braking: motor envelope, low-speed fade, battery acceptance (paper eqs. 2-4)."""

    fade_zero_speed_kmh: NonNegative = Field(
        default=REGEN_FADE_KMH[0], le=100, description="Below this speed no regeneration (not in the paper)"
    )
    fade_full_speed_kmh: NonNegative = Field(
        default=REGEN_FADE_KMH[1], le=100, description="Above this speed full regeneration (not in the paper)"
    )

    @model_validator(mode="after")
    def _fade_order(self):
        if self.fade_full_speed_kmh < self.fade_zero_speed_kmh:
            raise ValueError(
                f"fade_full_speed_kmh ({self.fade_full_speed_kmh}) must be >= "
                f"fade_zero_speed_kmh ({self.fade_zero_speed_kmh})"
            )
        return self


class BrakeSpec(SpecModel):
    max_deceleration_mps2: Positive = Field(
        default=BRAKE_DECELERATION_MPS2, le=15.0, description="Deceleration of a full brake pedal (not in the paper)"
    )


def _check_soc_window(battery) -> None:
    if not battery.soc_min_pct < battery.soc_max_pct:
        raise ValueError(f"soc_min_pct ({battery.soc_min_pct}) must be < soc_max_pct ({battery.soc_max_pct})")
    if not battery.soc_min_pct <= battery.initial_soc_pct <= battery.soc_max_pct:
        raise ValueError(
            f"initial_soc_pct ({battery.initial_soc_pct}) must lie in the SOC window "
            f"[{battery.soc_min_pct}, {battery.soc_max_pct}]"
        )


class InternalResistanceBatterySpec(SpecModel):
    """Open-circuit voltage behind an internal resistance, paper eqs. (15)-(17)."""

    kind: Literal["internal_resistance"] = "internal_resistance"
    capacity_kwh: Positive = Field(ge=0.001, le=1_000, description="Energy capacity E (Table 1), at V_oc")
    open_circuit_voltage_v: Positive = Field(
        ge=1.0, le=2_000, description="Open-circuit voltage V_oc (Table 1), constant"
    )
    internal_resistance_ohm: Positive = Field(ge=1e-5, le=10.0, description="Internal resistance R_int (Table 1)")
    min_voltage_v: Positive = Field(
        description="Minimum terminal voltage V_ve of eq. (15) (not in the paper; default 0.72 x V_oc)"
    )
    max_charge_power_kw: Positive = Field(
        le=2_000, description="Largest charging power at the terminals (not in the paper; default 2 C)"
    )
    initial_soc_pct: Percent = Field(
        default=SOC_WINDOW_PCT[1], description="SOC at the start of the cycle (Table 1; default the window's top)"
    )
    soc_min_pct: Percent = Field(
        default=SOC_WINDOW_PCT[0], description="Bottom of the usable SOC window (paper: kept above 20 %; default 5)"
    )
    soc_max_pct: Percent = Field(
        default=SOC_WINDOW_PCT[1], description="Top of the usable SOC window; no charging above it (default 95)"
    )

    def report_text(self) -> str:
        """The report's line of this battery."""
        return f"{self.capacity_kwh:g} kWh, {self.open_circuit_voltage_v:g} V, {self.internal_resistance_ohm:g} ohm"

    @model_validator(mode="before")
    @classmethod
    def _pack_defaults(cls, data):
        """A pack given by its nominal voltage (the constant V_oc of this kind); the minimum voltage
        and the charge acceptance from the pack when not given (MIN_CELL_VOLTAGE_FRAC,
        CHARGE_C_RATE_PER_H)."""
        if not isinstance(data, dict):
            return data
        data = dict(data)
        if "nominal_voltage_v" in data:
            if "open_circuit_voltage_v" in data:
                raise ValueError("give nominal_voltage_v or open_circuit_voltage_v, not both (this kind's V_oc is "
                                 "constant: its nominal voltage)")  # fmt: skip
            data["open_circuit_voltage_v"] = data.pop("nominal_voltage_v")
        voltage, capacity = data.get("open_circuit_voltage_v"), data.get("capacity_kwh")
        if "min_voltage_v" not in data and _is_number(voltage):
            data["min_voltage_v"] = MIN_CELL_VOLTAGE_FRAC * voltage
        if "max_charge_power_kw" not in data and _is_number(capacity):
            data["max_charge_power_kw"] = min(CHARGE_C_RATE_PER_H * capacity, 2_000.0)
        if "initial_soc_pct" not in data:  # a drive starts full: at the window's top, as given or by default
            data["initial_soc_pct"] = data.get("soc_max_pct", SOC_WINDOW_PCT[1])
        return data

    @model_validator(mode="after")
    def _window(self):
        _check_soc_window(self)
        if not self.open_circuit_voltage_v / 2 <= self.min_voltage_v < self.open_circuit_voltage_v:
            raise ValueError(
                f"min_voltage_v ({self.min_voltage_v}) must lie in [V_oc/2, V_oc) = "
                f"[{self.open_circuit_voltage_v / 2}, {self.open_circuit_voltage_v}) so that eq. (16) stays real"
            )
        return self


class SocTableBatterySpec(SpecModel):
    """Open-circuit voltage and resistance that depend on SOC (eqs. 15-17 at each step's SOC): tables
    over `soc_pct` from 0 to 100, linear between the points; the resistance may differ when
    charging. The power limit of eq. (15) follows the tables."""

    kind: Literal["soc_table"]
    capacity_ah: Positive = Field(ge=0.001, le=10_000, description="Charge capacity, 0 to 100 % SOC [A h]")
    soc_pct: list[Annotated[Number, Field(ge=0, le=100)]] = Field(
        min_length=2, max_length=MAX_TABLE_POINTS, description="SOC points of the tables, rising from 0 to 100 [%]"
    )
    open_circuit_voltage_v: list[Annotated[Number, Field(gt=0, le=2_000)]] = Field(
        min_length=2, max_length=MAX_TABLE_POINTS, description="Open-circuit voltage at each of soc_pct [V]"
    )
    discharge_resistance_ohm: list[Annotated[Number, Field(ge=1e-5, le=10.0)]] = Field(
        min_length=2, max_length=MAX_TABLE_POINTS, description="Resistance when discharging, at each of soc_pct [ohm]"
    )
    charge_resistance_ohm: list[Annotated[Number, Field(ge=1e-5, le=10.0)]] = Field(
        min_length=2, max_length=MAX_TABLE_POINTS, description="Resistance when charging, at each of soc_pct [ohm]"
    )
    resistance_scale: Positive = Field(
        default=1.0, le=100.0, description="Factor on both resistance tables (a sweep varies the tables by it)"
    )
    min_voltage_v: Positive = Field(description="Minimum terminal voltage of eq. (15)")
    max_charge_power_kw: Positive = Field(le=2_000, description="Largest charging power at the terminals")
    initial_soc_pct: Percent = Field(description="SOC at the start of the cycle")
    soc_min_pct: Percent = Field(description="Bottom of the usable SOC window")
    soc_max_pct: Percent = Field(description="Top of the usable SOC window; no charging above it")

    def report_text(self) -> str:
        """The report's line of this battery: its tables' ranges."""
        voc, discharging, charging = (
            self.open_circuit_voltage_v,
            self.discharge_resistance_ohm,
            self.charge_resistance_ohm,
        )
        return (
            f"{self.capacity_ah:g} A h; V_oc {min(voc):g}-{max(voc):g} V, R {min(discharging):g}-{max(discharging):g} "
            f"ohm discharging, {min(charging):g}-{max(charging):g} ohm charging, over SOC ({self.kind})"
        )

    @model_validator(mode="after")
    def _tables(self):
        if self.soc_pct[0] != 0 or self.soc_pct[-1] != 100:
            raise ValueError(f"soc_pct must run from 0 to 100 (got {self.soc_pct[0]:g} to {self.soc_pct[-1]:g})")
        _rising("soc_pct", self.soc_pct)
        for name in ("open_circuit_voltage_v", "discharge_resistance_ohm", "charge_resistance_ohm"):
            _one_per(name, getattr(self, name), "soc_pct", self.soc_pct)
        _check_soc_window(self)
        for soc, voc in zip(self.soc_pct, self.open_circuit_voltage_v, strict=True):
            if not voc / 2 <= self.min_voltage_v < voc:
                raise ValueError(
                    f"min_voltage_v ({self.min_voltage_v}) must lie in [V_oc/2, V_oc) at every SOC so that eq. (16) "
                    f"stays real; at {soc:g} % V_oc is {voc:g} V"
                )
        return self


class AuxiliarySpec(SpecModel):
    power_w: NonNegative = Field(
        default=AUX_POWER_W, le=50_000, description="Constant auxiliary electrical load (not in the paper; default 300)"
    )


class HvacSpec(SpecModel):
    """The cabin's heating and cooling, a load that depends on the outside temperature
    (``physics.hvac``; not in the paper): every figure a stated assumption of the config."""

    ambient_temp_c: Number = Field(ge=-50, le=60, description="Outside air temperature of the drive")
    cabin_setpoint_c: Number = Field(ge=10, le=35, description="Temperature the cabin is held at")
    cabin_heat_loss_w_per_k: Positive = Field(
        le=1000, description="Cabin shell conductance UA: heat lost per kelvin of cabin-outside difference"
    )
    solar_gain_w: NonNegative = Field(le=5000, description="Heat the sun puts into the cabin")
    heating_cop: Positive = Field(le=6, description="Heat delivered per watt drawn when heating (1: resistive)")
    cooling_cop: Positive = Field(le=8, description="Heat removed per watt drawn when cooling")
    max_power_w: Positive = Field(le=15_000, description="Largest electrical power the HVAC draws")


def _feedforward_text(driver) -> str:
    return f"feed-forward {'on' if driver.feedforward else 'off'}"


class PidDriverSpec(SpecModel):
    """PID on the speed error to one pedal command in [-1, 1], paper eq. (1), with anti-windup."""

    kind: Literal["pid"] = "pid"
    kp_per_mps: NonNegative = Field(le=100, description="Proportional gain [pedal per m/s of speed error]")
    ki_per_m: NonNegative = Field(le=100, description="Integral gain [pedal per m of integrated speed error]")
    kd_s_per_m: NonNegative = Field(le=100, description="Derivative gain [pedal per m/s^2 of error rate]")
    feedforward: StrictBool = Field(description="Add the pedal that the cycle's own demand needs (anticipation)")

    def report_text(self, gains) -> str:
        """The report's line of this driver (``gains``: its record, the PID's gains as given)."""
        return f"PID kp {self.kp_per_mps:g}, ki {self.ki_per_m:g}, kd {self.kd_s_per_m:g}, {_feedforward_text(self)}"


class LqrDriverSpec(SpecModel):
    """A linear-quadratic regulator on the speed error and its integral (the paper's alternative
    to its PID, section 2.2.2): its gains are designed for the vehicle it drives by the Riccati
    equation from these weights (``control.lqr``), then applied with the PID's pedal limits and
    anti-windup (a PI law: no derivative)."""

    kind: Literal["lqr"]
    error_weight_per_mps2: Positive = Field(le=1e6, description="Q on the squared speed error [1/(m/s)^2]")
    integral_weight_per_m2: NonNegative = Field(le=1e6, description="Q on the squared integrated error [1/m^2]")
    pedal_weight_per_frac2: Positive = Field(
        le=1e6, description="R on the squared pedal command [1/(pedal fraction)^2]"
    )
    feedforward: StrictBool = Field(description="Add the pedal that the cycle's own demand needs (anticipation)")

    def report_text(self, gains) -> str:
        """The report's line of this driver: its weights and the gains designed from them (``gains``:
        the driver's record)."""
        return (
            f"LQR (Q error {self.error_weight_per_mps2:g}, Q integral {self.integral_weight_per_m2:g}, "
            f"R {self.pedal_weight_per_frac2:g}): kp {float(gains.kp_per_mps[0]):.4g}, "
            f"ki {float(gains.ki_per_m[0]):.4g}, {_feedforward_text(self)}"
        )


class ConstantChargerSpec(SpecModel):
    """The charger between the wall and the battery, of one efficiency (not in the paper)."""

    kind: Literal["constant"] = "constant"
    efficiency_pct: EfficiencyPct = Field(
        description="Wall-to-battery efficiency of a recharge, the battery's own charging loss included"
    )


class PowerTableChargerSpec(SpecModel):
    """The charger between the wall and the battery, its efficiency over charging power (linear
    between the points, held beyond them), read at the power the battery is recharged at."""

    kind: Literal["power_table"]
    power_kw: list[TablePoint] = Field(
        min_length=2, max_length=MAX_TABLE_POINTS, description="Charging powers, rising [kW]"
    )
    efficiency_pct: list[Annotated[Number, Field(gt=0, le=100)]] = Field(
        min_length=2, max_length=MAX_TABLE_POINTS, description="Wall-to-battery efficiency at each of power_kw [%]"
    )
    charging_power_kw: Positive = Field(le=1_000, description="The power a recharge is taken at [kW]")

    @model_validator(mode="after")
    def _table(self):
        _one_per("efficiency_pct", self.efficiency_pct, "power_kw", self.power_kw)
        _rising("power_kw", self.power_kw)
        return self


class ConditionsSpec(SpecModel):
    """The weather of a drive (not in the paper): what the pack exchanges heat with, and the
    pack's temperature at the start."""

    ambient_c: float = Field(default=AMBIENT_C, ge=-50.0, le=60.0, description="Outside air temperature [C]")
    battery_start_c: float | None = Field(
        default=None, ge=-50.0, le=80.0, description="The pack's temperature at the start (default: the ambient)"
    )
    cabin_start_c: float | None = Field(
        default=None, ge=-50.0, le=80.0, description="The cabin's temperature at the start (default: the ambient)"
    )

    @model_validator(mode="before")
    @classmethod
    def _soaked(cls, data):
        """A pack and a cabin soaked to the ambient when no start temperature is given."""
        if not isinstance(data, dict):
            return data
        ambient_c = data.get("ambient_c", AMBIENT_C)
        return {**data, **{k: ambient_c for k in ("battery_start_c", "cabin_start_c") if data.get(k) is None}}


class NoBatteryThermalSpec(SpecModel):
    """The pack at one temperature (the start's), its figures as configured (``physics.battery_thermal``)."""

    kind: Literal["none"] = "none"
    SUMMARY_ROWS: ClassVar[tuple] = ()  # (summary key, label, unit, decimals) the report adds: none
    HAS_TEMPERATURE: ClassVar[bool] = False  # whether a run draws its temperature (figures.temperatures.png)

    def report_text(self, conditions) -> str:
        return f"none: the pack at {conditions.battery_start_c:g} C, its figures as configured"


class LumpedBatteryThermalSpec(SpecModel):
    """The pack as one heat capacity heated by its own I^2 R, exchanging heat with the ambient
    through a conductance; its resistance and charge acceptance over temperature by tables
    (``physics.battery_thermal``). Every figure the config's: no default stands for every pack."""

    kind: Literal["lumped"]
    HAS_TEMPERATURE: ClassVar[bool] = True
    SUMMARY_ROWS: ClassVar[tuple] = (  # (summary key, label, unit, decimals) the report adds
        ("battery_start_c", "Battery temperature at the start", "C", 2),
        ("battery_end_c", "Battery temperature at the end", "C", 2),
        ("battery_max_c", "Battery temperature, highest", "C", 2),
        ("battery_heat_stored_kwh", "Battery heat stored (C x its rise)", "kWh", 4),
        ("battery_heat_to_ambient_kwh", "Battery heat given to the ambient", "kWh", 4),
        ("battery_management_energy_kwh", "Pack heater and chiller, drawn (in the auxiliaries)", "kWh", 4),
        ("battery_management_heat_kwh", "Pack heater and chiller, heat into the pack (< 0: taken)", "kWh", 4),
        ("regen_available_kwh", "Regeneration at the rated charge acceptance (a twin run)", "kWh", 4),
        ("regen_refused_kwh", "Regeneration refused by the charge-acceptance map", "kWh", 4),
        ("regen_refused_pct", "Regeneration refused, share of that available", "%", 1),
    )
    heat_capacity_j_per_k: Positive = Field(le=1e8, description="m c of the pack [J/K]")
    conductance_w_per_k: NonNegative = Field(le=1e5, description="To the ambient, G of C dT/dt = Q - G (T - T_amb)")
    temperature_c: list[Annotated[Number, Field(ge=-60, le=100)]] = Field(
        min_length=2, max_length=MAX_TABLE_POINTS, description="The tables' temperatures, rising [C]"
    )
    resistance_scale: list[Annotated[Number, Field(gt=0, le=100)]] = Field(
        min_length=2, max_length=MAX_TABLE_POINTS,
        description="The pack's resistance over the configured one, at each of temperature_c [-]",
    )  # fmt: skip
    charge_limit_pct: list[Percent] | list[list[Percent]] = Field(
        min_length=2, max_length=MAX_TABLE_POINTS,
        description="The charge acceptance as a share of battery.max_charge_power_kw, at each of temperature_c "
        "(with charge_limit_soc_pct: a row per temperature, a value per SOC)",
    )  # fmt: skip
    charge_limit_soc_pct: list[Percent] | None = Field(
        default=None, min_length=2, max_length=MAX_TABLE_POINTS,
        description="The SOCs of charge_limit_pct's rows, rising (none: the acceptance does not change with SOC)",
    )  # fmt: skip
    heater_power_w: NonNegative = Field(
        default=0.0, le=20_000, description="The pack heater's rating, resistive (0: no heater), drawn from the pack"
    )
    heater_below_c: OptionalNumber = Field(
        default=None, ge=-40, le=60, description="The heater heats below this pack temperature (full power 2 K below)"
    )
    chiller_power_w: NonNegative = Field(
        default=0.0, le=20_000, description="The pack chiller's electrical rating (0: no chiller), drawn from the pack"
    )
    chiller_above_c: OptionalNumber = Field(
        default=None, ge=-40, le=80, description="The chiller cools above this pack temperature (full power 2 K above)"
    )
    chiller_cop: OptionalNumber = Field(default=None, gt=0, le=8, description="Heat the chiller takes per watt drawn")

    @model_validator(mode="after")
    def _tables(self):
        _rising("temperature_c", self.temperature_c)
        for name in ("resistance_scale", "charge_limit_pct"):
            _one_per(name, getattr(self, name), "temperature_c", self.temperature_c)
        by_soc = isinstance(self.charge_limit_pct[0], list)
        if self.charge_limit_soc_pct is None:
            if by_soc:
                raise ValueError("charge_limit_pct has a row per temperature: give charge_limit_soc_pct, their SOCs")
        else:
            _rising("charge_limit_soc_pct", self.charge_limit_soc_pct)
            if not by_soc:
                raise ValueError(
                    "with charge_limit_soc_pct, charge_limit_pct needs a row per temperature_c, a value per SOC"
                )
            for i, row in enumerate(self.charge_limit_pct):
                _one_per(f"charge_limit_pct[{i}]", row, "charge_limit_soc_pct", self.charge_limit_soc_pct)
        needed = {"heater_power_w": ("heater_below_c",), "chiller_power_w": ("chiller_above_c", "chiller_cop")}
        for power, needs in needed.items():
            missing = [name for name in needs if getattr(self, name) is None]
            if getattr(self, power) > 0 and missing:
                raise ValueError(f"{power} = {getattr(self, power):g} W needs {' and '.join(missing)}")
        if self.heater_power_w > 0 and self.chiller_power_w > 0 and not self.chiller_above_c > self.heater_below_c:
            raise ValueError(
                f"chiller_above_c ({self.chiller_above_c:g} C) must be above heater_below_c ({self.heater_below_c:g} C)"
            )
        return self

    def report_text(self, conditions) -> str:
        # a value per temperature, or a row of values per temperature
        values = [v for entry in self.charge_limit_pct for v in (entry if isinstance(entry, list) else [entry])]
        socs = self.charge_limit_soc_pct
        by_soc = "" if socs is None else f" and {socs[0]:g} to {socs[-1]:g} % SOC"
        managed = "".join(
            [f"; heater {self.heater_power_w:g} W below {self.heater_below_c:g} C" if self.heater_power_w > 0 else "",
             f"; chiller {self.chiller_power_w:g} W (COP {self.chiller_cop:g}) above {self.chiller_above_c:g} C"
             if self.chiller_power_w > 0 else ""]
        )  # fmt: skip
        return (
            f"lumped: {self.heat_capacity_j_per_k / 1000:g} kJ/K, {self.conductance_w_per_k:g} W/K to "
            f"{conditions.ambient_c:g} C, from {conditions.battery_start_c:g} C; resistance x "
            f"{min(self.resistance_scale):g}-{max(self.resistance_scale):g}, charge acceptance "
            f"{min(values):g}-{max(values):g} % over "
            f"{self.temperature_c[0]:g} to {self.temperature_c[-1]:g} C{by_soc}{managed}"
        )


class NoCabinSpec(SpecModel):
    """No cabin model (the default): a steady `hvac` section, if any, is a constant load."""

    kind: Literal["none"] = "none"
    SUMMARY_ROWS: ClassVar[tuple] = ()
    HAS_TEMPERATURE: ClassVar[bool] = False

    def report_text(self, conditions) -> str:
        return "none (a steady hvac section, if any, is drawn with the auxiliaries)"


class LumpedCabinSpec(SpecModel):
    """A cabin that warms up: one heat capacity, losing heat to the outside through its shell and
    ventilation and gaining the sun's, held toward its set-point by a proportional controller
    within the HVAC's electrical rating (``physics.cabin``). Every figure the config's."""

    kind: Literal["lumped"]
    HAS_TEMPERATURE: ClassVar[bool] = True
    SUMMARY_ROWS: ClassVar[tuple] = (  # (summary key, label, unit, decimals) the report adds
        ("cabin_start_c", "Cabin temperature at the start", "C", 2),
        ("cabin_end_c", "Cabin temperature at the end", "C", 2),
        ("hvac_energy_kwh", "Cabin heating and cooling (in the auxiliaries)", "kWh", 4),
    )
    heat_capacity_j_per_k: Positive = Field(le=1e7, description="The cabin air's and interior's, C [J/K]")
    heat_loss_w_per_k: Positive = Field(le=1000, description="UA of the shell and the ventilation, to the outside")
    solar_gain_w: NonNegative = Field(default=0.0, le=5000, description="Heat the sun puts into the cabin")
    setpoint_c: Number = Field(ge=10, le=35, description="Temperature the controller holds the cabin toward")
    gain_w_per_k: Positive = Field(le=1e5, description="Heat the controller asks per kelvin below the set-point")
    heating_cop: Positive = Field(
        le=6, description="Heat delivered per watt drawn when heating, with 0 C outside (1: resistive)"
    )
    heating_cop_per_k: NonNegative = Field(
        default=0.0, le=0.5, description="The heating COP's rise per kelvin of outside air (a heat pump's, fitted by a "
        "line: lower in the cold; never below 1); 0: the same COP in any weather",
    )  # fmt: skip
    cooling_cop: Positive = Field(le=8, description="Heat removed per watt drawn when cooling")
    max_power_w: Positive = Field(le=15_000, description="Largest electrical power the heating or cooling draws")

    def report_text(self, conditions) -> str:
        return (
            f"lumped: {self.heat_capacity_j_per_k / 1000:g} kJ/K, UA {self.heat_loss_w_per_k:g} W/K, set-point "
            f"{self.setpoint_c:g} C (proportional, {self.gain_w_per_k:g} W/K, up to {self.max_power_w:g} W), from "
            f"{conditions.cabin_start_c:g} C in {conditions.ambient_c:g} C air; heating COP {self.heating_cop:g}"
            + (f" at 0 C, {self.heating_cop_per_k:+g} a kelvin (at least 1)" if self.heating_cop_per_k else "")
        )


class SimulationSpec(SpecModel):
    time_step_s: Positive = Field(
        default=TIME_STEP_S, le=1.0, description="The forward engine's step (backward runs on the cycle's own samples)"
    )


# the members of each section that comes in kinds, by kind; the first is the default kind
KINDS: dict[str, dict[str, type[SpecModel]]] = {
    "road_load": {"physical": PhysicalRoadLoadSpec, "coastdown": CoastdownRoadLoadSpec},
    "transmission": {"fixed_ratio": FixedRatioTransmissionSpec},
    "motor": {
        "loss_constants": LossConstantsMotorSpec,
        "loss_map": LossMapMotorSpec,
        "efficiency_map": EfficiencyMapMotorSpec,
        "rated": RatedMotorSpec,
        "fastsim_curve": FastsimCurveMotorSpec,
    },
    "battery": {"internal_resistance": InternalResistanceBatterySpec, "soc_table": SocTableBatterySpec},
    "battery_thermal": {"none": NoBatteryThermalSpec, "lumped": LumpedBatteryThermalSpec},
    "cabin": {"none": NoCabinSpec, "lumped": LumpedCabinSpec},
    "driver": {"pid": PidDriverSpec, "lqr": LqrDriverSpec},
    "charger": {"constant": ConstantChargerSpec, "power_table": PowerTableChargerSpec},
}
KIND_SECTIONS = tuple(KINDS)


def _kind_union(section: str):
    """The annotation of a section with kinds: a union of its members, discriminated by ``kind``."""
    members = KINDS[section]
    default = next(iter(members))

    def kind_of(value: Any) -> str:
        return value.get("kind", default) if isinstance(value, dict) else getattr(value, "kind", default)

    tagged = tuple(Annotated[model, Tag(kind)] for kind, model in members.items())
    return Annotated[Union[tagged], Discriminator(kind_of)]  # noqa: UP007 (a tuple of members needs Union[...])


class VehicleSpec(SpecModel):
    """A whole vehicle and its run settings, as written in a config YAML."""

    _written: dict | None = PrivateAttr(default=None)  # the mapping it was validated from

    name: NameText = Field(description="Vehicle name shown in reports and figures")
    description: str = Field(default="", description="Free text")
    body: BodySpec
    road_load: _kind_union("road_load")
    wheels: WheelSpec
    transmission: _kind_union("transmission")
    motor: _kind_union("motor")
    regen: RegenSpec = Field(default_factory=RegenSpec)
    brakes: BrakeSpec = Field(default_factory=BrakeSpec)
    battery: _kind_union("battery")
    battery_thermal: _kind_union("battery_thermal") = Field(default_factory=NoBatteryThermalSpec)
    cabin: _kind_union("cabin") = Field(default_factory=NoCabinSpec)
    conditions: ConditionsSpec = Field(default_factory=ConditionsSpec)
    auxiliaries: AuxiliarySpec = Field(default_factory=AuxiliarySpec)
    hvac: HvacSpec | None = Field(
        default=None, description="Cabin heating and cooling, drawn with the auxiliaries; none without it"
    )
    driver: _kind_union("driver") = Field(default_factory=lambda: PidDriverSpec(**PID_DEFAULTS))
    charger: _kind_union("charger") | None = Field(
        default_factory=lambda: ConstantChargerSpec(efficiency_pct=CHARGER_EFFICIENCY_PCT),
        description="Wall to battery (default: constant 88 %); `charger: null` gives no figure from the wall",
    )
    simulation: SimulationSpec = Field(default_factory=SimulationSpec)

    @model_validator(mode="before")
    @classmethod
    def _air_at_the_ambient(cls, data):
        """A physical road load's air density when not given: dry air at the conditions' ambient
        temperature and 101.325 kPa, the ideal gas's rho ~ 1 / T from 1.204 at 20 C."""
        road_load = data.get("road_load") if isinstance(data, dict) else None
        if not isinstance(road_load, dict) or road_load.get("kind", "physical") != "physical":
            return data
        if "air_density_kg_m3" in road_load:
            return data
        conditions = data.get("conditions") if isinstance(data.get("conditions"), dict) else {}
        ambient_c = conditions.get("ambient_c", AMBIENT_C)
        if not _is_number(ambient_c) or not -50.0 <= ambient_c <= 60.0:
            return data  # the conditions' own check names the value
        return {**data, "road_load": {**road_load, "air_density_kg_m3": air_density_at_kg_m3(ambient_c)}}

    @model_validator(mode="before")
    @classmethod
    def _pack_resistance(cls, data):
        """A pack's internal resistance when not given: the one that sags its voltage by
        PACK_SAG_AT_PEAK_FRAC at the motor's peak power, R = 0.1 V^2 / P_max."""
        battery, motor = (data.get("battery"), data.get("motor")) if isinstance(data, dict) else (None, None)
        if not (isinstance(battery, dict) and isinstance(motor, dict)):
            return data
        if battery.get("kind", "internal_resistance") != "internal_resistance" or "internal_resistance_ohm" in battery:
            return data
        voltage = battery.get("open_circuit_voltage_v", battery.get("nominal_voltage_v"))
        power_kw = motor.get("max_power_kw")
        if not (_is_number(voltage) and _is_number(power_kw) and power_kw > 0):
            return data
        resistance = PACK_SAG_AT_PEAK_FRAC * voltage**2 / (power_kw * 1000.0)
        return {**data, "battery": {**battery, "internal_resistance_ohm": resistance}}

    def with_values(self, changes: dict[str, Any]) -> VehicleSpec:
        """A copy with dotted-path changes (``{"body.mass_kg": 1800}``), validated like a
        config: a bad path or value is a one-line ``ConfigError``. The copy is the config as it
        was written with the changes made, so a default that follows another value follows the
        change too (the air density the ambient, the pack's start temperature the ambient, its
        resistance its voltage)."""
        if not isinstance(changes, Mapping):
            raise ConfigError(f"with_values: {short_repr(changes)}: expected a mapping of dotted paths to values")
        resolved = self.model_dump()
        data = copy.deepcopy(self._written) if self._written is not None else resolved
        for path, value in changes.items():
            if not isinstance(path, str):
                raise ConfigError(f"with_values: {short_repr(path)}: expected a dotted path such as 'body.mass_kg'")
            node, written = resolved, data
            *parents, leaf = path.split(".")
            for key in parents:
                if not isinstance(node.get(key), dict):
                    raise ConfigError(f"with_values: {path}: unknown field")
                node = node[key]
                if not isinstance(written.get(key), dict):
                    written[key] = {"kind": node["kind"]} if "kind" in node else {}
                written = written[key]
            if leaf not in node:
                close = difflib.get_close_matches(path, list(flatten_spec(self)), n=1)
                hint = f"; did you mean '{close[0]}'?" if close else ""
                raise ConfigError(f"with_values: {path}: unknown field{hint}")
            written[leaf] = value
            alias = GIVEN_AS.get(path)  # the same value given the other way (a tyre size, a nominal voltage)
            if alias is not None:
                written.pop(alias.rsplit(".", 1)[1], None)
        return spec_from_mapping(data, "with_values")

    def content_hash(self) -> str:
        """SHA-256 of the resolved spec (comments and layout of the YAML do not count)."""
        canonical = json.dumps(self.model_dump(mode="json"), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(canonical.encode()).hexdigest()


def section_model(section: str, kind: str | None = None) -> type[BaseModel]:
    """The spec model of a section (of the given kind, for a section with kinds)."""
    if section in KINDS:
        members = KINDS[section]
        return members[kind] if kind in members else next(iter(members.values()))
    annotation = VehicleSpec.model_fields[section].annotation
    return next((a for a in typing.get_args(annotation) if a is not type(None)), annotation)  # an optional one's model


def _strip_kind_tags(loc: tuple) -> tuple:
    """A pydantic error location without the union tags it puts after a section with kinds
    (``motor.loss_constants.max_torque_nm`` -> ``motor.max_torque_nm``); the kind, if any,
    follows as a second value."""
    if len(loc) >= 2 and loc[0] in KINDS and loc[1] in KINDS[loc[0]]:
        return (loc[0], *loc[2:]), loc[1]
    return loc, None


def _model_at(path: tuple, kind: str | None = None) -> type[BaseModel] | None:
    """The spec model that holds the field at a (tag-free) error location, for "did you mean"."""
    if not path:
        return VehicleSpec
    if not isinstance(path[0], str) or path[0] not in VehicleSpec.model_fields:
        return None
    model = section_model(path[0], kind)
    for key in path[1:]:
        field = model.model_fields.get(key) if isinstance(key, str) else None
        annotation = getattr(field, "annotation", None)
        if isinstance(annotation, type) and issubclass(annotation, BaseModel):
            model = annotation
        else:
            return None
    return model if isinstance(model, type) and issubclass(model, BaseModel) else None


def _format_error(source: str, error: dict) -> str:
    loc, kind = _strip_kind_tags(tuple(error["loc"]))
    where = ".".join(str(part) for part in loc) or "(top level)"
    if error["type"] == "union_tag_invalid":
        kinds = list(KINDS.get(loc[-1], {})) if loc else []
        close = difflib.get_close_matches(str(error["ctx"]["tag"]), kinds, n=1)
        hint = f"did you mean '{close[0]}'?" if close else f"expected one of {', '.join(kinds)}"
        return f"{source}: {where}.kind: unknown kind '{error['ctx']['tag']}'; {hint}"
    if error["type"] == "model_type" and kind is not None:
        return f"{source}: {where}: expected a mapping of fields (got {short_repr(error.get('input'))})"
    if error["type"] == "extra_forbidden":
        parent = _model_at(loc[:-1], kind)
        hint = ""
        if parent is not None:
            close = difflib.get_close_matches(str(loc[-1]), list(parent.model_fields), n=1)
            hint = f"; did you mean '{close[0]}'?" if close else f"; expected one of {', '.join(parent.model_fields)}"
        return f"{source}: {where}: unknown key{hint}"
    if error["type"] == "missing":
        return f"{source}: {where}: required field is missing"
    ctx = error.get("ctx") or {}
    bounds = {"greater_than": "gt", "greater_than_equal": "ge", "less_than": "lt", "less_than_equal": "le"}
    symbols = {"gt": ">", "ge": ">=", "lt": "<", "le": "<="}
    if error["type"] in bounds:
        key = bounds[error["type"]]
        message = f"must be {symbols[key]} {ctx[key]}"
    elif error["type"] in ("float_parsing", "float_type", "int_parsing", "int_type"):
        message = "expected a number"
    else:
        message = error["msg"].removeprefix("Value error, ")
    got = error.get("input")
    shown = "" if isinstance(got, dict) or "(got " in message else f" (got {short_repr(got)})"
    return f"{source}: {where}: {message}{shown}"


def spec_from_mapping(data: Any, source: str) -> VehicleSpec:
    """Validate an already-parsed mapping; errors name ``source`` and the field path."""
    if not isinstance(data, dict):
        raise ConfigError(
            f"{source}: expected a mapping of vehicle fields at the top level (got {type(data).__name__})"
        )
    try:
        spec = VehicleSpec.model_validate(data)
    except ValidationError as exc:
        errors = sorted(exc.errors(), key=lambda e: e["type"] != "extra_forbidden")  # typos first
        raise SpecProblems([_format_error(source, error) for error in errors]) from None
    spec._written = copy.deepcopy(data)  # what with_values changes (the defaults then follow)
    return spec


# values that validate but are probably slips: (dotted path, test, what it looks like)
LOOKS_LIKE_A_FRACTION = "looks like a fraction typed for a percent (97 % is written 97)"


def _largest(table: list) -> float:
    """The largest number of a table (a list of numbers, or of lists of them)."""
    return max(_largest(item) if isinstance(item, list) else item for item in table)


def plausibility_warnings(spec: VehicleSpec, source: str) -> list[str]:
    """Values inside their bounds that are probably mistakes, one line each: warned about (on
    stderr and in the report's notes), never refused."""
    flat = flatten_spec(spec)
    warnings = []
    for path, value in flat.items():
        if not path.endswith("efficiency_pct"):
            continue
        if isinstance(
            value, list
        ):  # a table: a map may well fall below 50 % at light load, but not all of it below 1 %
            if _largest(value) <= 1.0:
                warnings.append(f"{source}: {path}: every value is <= 1 %: {LOOKS_LIKE_A_FRACTION}")
        elif value < 50:
            warnings.append(f"{source}: {path}: {value:g} {LOOKS_LIKE_A_FRACTION}")
    soc_paths = ("battery.initial_soc_pct", "battery.soc_min_pct", "battery.soc_max_pct")
    if all(flat[p] <= 1.0 for p in soc_paths):
        warnings.append(f"{source}: battery SOC fields are all <= 1 %: {LOOKS_LIKE_A_FRACTION}")
    if spec.body.mass_kg < 300:
        warnings.append(f"{source}: body.mass_kg: {spec.body.mass_kg:g} kg is lighter than any road car (in tonnes?)")
    if spec.wheels.radius_m > 0.6:
        warnings.append(
            f"{source}: wheels.radius_m: {spec.wheels.radius_m:g} m is larger than a car's tyre (a diameter?)"
        )
    if spec.hvac is not None and spec.hvac.ambient_temp_c != spec.conditions.ambient_c:
        warnings.append(
            f"{source}: hvac.ambient_temp_c ({spec.hvac.ambient_temp_c:g} C) differs from conditions.ambient_c "
            f"({spec.conditions.ambient_c:g} C), the air the pack and the air density take: both are the drive's "
            "outside air"
        )
    constant_loss_w = getattr(spec.motor, "constant_loss_w", 0.0)
    if spec.road_load.HOLDS_SPIN_LOSS and constant_loss_w > 0:
        warnings.append(
            f"{source}: motor.constant_loss_w: {constant_loss_w:g} W cannot act: a {spec.road_load.kind} road load "
            "already holds the motor's loss at zero torque, of which it is part (docs/model.md), so the battery "
            "never pays it; a draw of the drive that the coast-down does not hold is motor.drive_on_loss_w"
        )
    gains = ("driver.kp_per_mps", "driver.ki_per_m", "driver.kd_s_per_m")
    if all(flat.get(p, 1.0) == 0 for p in gains) and not spec.driver.feedforward:
        warnings.append(f"{source}: driver: every gain is 0 and feed-forward is off: the forward vehicle will not move")
    return warnings


MAX_CONFIG_BYTES = 1_000_000  # a vehicle spec or a sweep is a few kB; anything this large is neither
MAX_YAML_ALIASES = 100  # anchors and aliases are allowed, an alias bomb is not
MAX_YAML_VALUES = 100_000  # values in the document with every alias expanded (a config has ~60)


class _UniqueKeyLoader(yaml.SafeLoader):
    """Safe YAML loader (no tag constructs an object) that rejects duplicate keys instead of
    keeping the last one, and refuses more than MAX_YAML_ALIASES aliases (a 'billion laughs'
    document would otherwise blow up when it is validated and reported)."""

    def compose_node(self, parent, index):
        if self.check_event(yaml.events.AliasEvent):
            self._aliases = getattr(self, "_aliases", 0) + 1
            if self._aliases > MAX_YAML_ALIASES:
                event = self.peek_event()
                raise yaml.composer.ComposerError(
                    None, None, f"more than {MAX_YAML_ALIASES} aliases (an alias bomb?)", event.start_mark
                )
        return super().compose_node(parent, index)

    def compose_document(self):
        document = super().compose_document()
        if document is not None and _expanded_values(document, {}) > MAX_YAML_VALUES:
            raise yaml.composer.ComposerError(
                None,
                None,
                f"its aliases expand to more than {MAX_YAML_VALUES:,} values (an alias chain?)",
                document.start_mark,
            )
        return document


def _expanded_values(node, counted: dict) -> int:
    """Values in a composed YAML node with its aliases expanded (each node counted once: an alias
    is the same node object, so a chain of 48 doublings is counted in 48 steps, not 2**48)."""
    if id(node) not in counted:
        counted[id(node)] = 0  # a node that holds itself (a recursive alias) counts once
        if isinstance(node, yaml.SequenceNode):
            counted[id(node)] = 1 + sum(_expanded_values(item, counted) for item in node.value)
        elif isinstance(node, yaml.MappingNode):
            counted[id(node)] = 1 + sum(
                _expanded_values(key, counted) + _expanded_values(value, counted) for key, value in node.value
            )
        else:
            counted[id(node)] = 1
    return counted[id(node)]


def _construct_mapping(loader, node, deep=False):
    seen = set()
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=deep)
        if key in seen:
            raise yaml.constructor.ConstructorError(None, None, f"duplicate key '{key}'", key_node.start_mark)
        seen.add(key)
    return yaml.SafeLoader.construct_mapping(loader, node, deep=deep)


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def load_spec(path: Path | str) -> VehicleSpec:
    """Read and validate a vehicle config YAML (and a motor map file it names); every problem is a
    one-line ``ConfigError``."""
    data = read_yaml(path)
    motor = data.get("motor") if isinstance(data, dict) else None
    if isinstance(motor, dict) and isinstance(motor.get("map_file"), str):
        model = KINDS["motor"].get(motor.get("kind"))
        if model is not None and issubclass(model, _MotorMap):  # another kind: its validation refuses map_file
            data = {**data, "motor": read_map_file(Path(path), motor, *model.MAP_FIELDS)}
    return spec_from_mapping(data, str(Path(path)))


def read_yaml(path: Path | str) -> Any:
    """Parse a YAML file evsim reads (a config or a sweep) with the guarded safe loader: size limit,
    no object-constructing tags, duplicate keys and alias bombs refused; errors are one line."""
    path = Path(path)
    return read_yaml_text(read_text(path, MAX_CONFIG_BYTES, "YAML", ConfigError), path)


def read_yaml_text(text: str, path: Path | str) -> Any:
    """:func:`read_yaml` of text already read (``path`` names it in the errors)."""
    try:
        return yaml.load(text, Loader=_UniqueKeyLoader)  # a SafeLoader subclass: no tag constructs an object
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
        kind = (
            "YAML error"
            if isinstance(exc, yaml.constructor.ConstructorError | yaml.composer.ComposerError)
            else "YAML syntax error"
        )
        raise ConfigError(f"{path}: {where}{kind}: {exc.problem or exc.context}") from None
    except yaml.YAMLError as exc:  # e.g. a reader error (a control character): one line all the same
        raise ConfigError(f"{path}: YAML error: {' '.join(str(exc).split())}") from None
    except RecursionError:
        raise ConfigError(f"{path}: YAML nested too deep for a config") from None
    except TypeError as exc:  # a mapping key that is itself a list or a mapping
        raise ConfigError(f"{path}: YAML error: a key that is not a plain value ({exc})") from None
    except ValueError as exc:  # an integer of more than 4300 digits, say
        reason = " ".join(str(exc).split()[:8])
        raise ConfigError(f"{path}: YAML error: a value evsim cannot read ({reason} ...)") from None


# a resolved field a config may give by another name: its path -> the path it was given as
GIVEN_AS = {"battery.open_circuit_voltage_v": "battery.nominal_voltage_v", "wheels.radius_m": "wheels.tyre"}


def defaulted_paths(spec: VehicleSpec, data: Any) -> set[str]:
    """The resolved spec's paths that the config ``data`` (its parsed YAML) did not give: each is a
    default of docs/config.md ("Defaults"), or worked out from what was given."""

    def given(node: Any, prefix: str = "") -> set[str]:
        if not isinstance(node, dict):
            return {prefix[:-1]} if prefix else set()
        return {p for key, value in node.items() for p in given(value, f"{prefix}{key}.")} | (
            {prefix[:-1]} if prefix else set()
        )

    written = given(data)
    return {path for path in flatten_spec(spec)
            if path not in written and GIVEN_AS.get(path) not in written
            and not path.endswith(".kind")}  # fmt: skip


def _charge_power_kw(capacity_kwh):
    """The default charge acceptance of each pack's capacity (the model validator's rule, on columns)."""
    import numpy as np  # on first use: the spec module stays free of numpy for the CLI's start

    return np.minimum(CHARGE_C_RATE_PER_H * np.asarray(capacity_kwh, dtype=float), 2_000.0)


# a default worked out from other fields: (its path, the paths it follows, the rule on their values,
# numpy-able): the rules of the model validators that fill them in
FOLLOWING_DEFAULTS = (
    ("conditions.battery_start_c", ("conditions.ambient_c",), lambda ambient_c: ambient_c),
    ("conditions.cabin_start_c", ("conditions.ambient_c",), lambda ambient_c: ambient_c),
    ("road_load.air_density_kg_m3", ("conditions.ambient_c",), air_density_at_kg_m3),
    ("battery.internal_resistance_ohm", ("battery.open_circuit_voltage_v", "motor.max_power_kw"),
     lambda voltage_v, power_kw: PACK_SAG_AT_PEAK_FRAC * voltage_v**2 / (power_kw * 1000.0)),
    ("battery.min_voltage_v", ("battery.open_circuit_voltage_v",), lambda voltage_v: MIN_CELL_VOLTAGE_FRAC * voltage_v),
    ("battery.max_charge_power_kw", ("battery.capacity_kwh",), _charge_power_kw),
    ("battery.initial_soc_pct", ("battery.soc_max_pct",), lambda soc_max_pct: soc_max_pct),
)  # fmt: skip


def following_defaults(spec: VehicleSpec) -> list[tuple[str, tuple[str, ...], Any]]:
    """The spec's defaults that follow other fields (FOLLOWING_DEFAULTS it left to them): what a
    sweep that varies a followed field works out again for each variant."""
    if spec._written is None:
        return []
    left = defaulted_paths(spec, spec._written)
    return [(path, sources, rule) for path, sources, rule in FOLLOWING_DEFAULTS if path in left]


def flatten_spec(spec: VehicleSpec) -> dict[str, Any]:
    """Dotted-path view of the resolved spec, as ``evsim validate`` prints it (a field left out,
    an optional one such as the coast-down coefficients in the other units, is not in it)."""
    flat: dict[str, Any] = {}

    def walk(prefix: str, value: Any) -> None:
        if isinstance(value, dict):
            for key, item in value.items():
                walk(f"{prefix}.{key}" if prefix else key, item)
        else:
            flat[prefix] = value

    walk("", spec.model_dump(mode="json", exclude_none=True))
    return flat
