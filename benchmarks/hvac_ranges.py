"""The paper's Focus on UDDS with the hvac block of docs/routes.md, at four outside temperatures:
the range of the depletion drive (backward, from the initial SOC), as docs/routes.md shows it.

    python benchmarks/hvac_ranges.py
"""

from pathlib import Path

from evcli.inputs.cycles import resolve_cycle
from evcli.inputs.spec import load_spec
from evcli.studies.range import range_test

REPO = Path(__file__).resolve().parents[1]
CABIN = {  # docs/routes.md's example block
    "cabin_setpoint_c": 21.0,
    "cabin_heat_loss_w_per_k": 100.0,
    "solar_gain_w": 400.0,
    "heating_cop": 1.0,
    "cooling_cop": 2.5,
    "max_power_w": 6000.0,
}


def main() -> None:
    focus = load_spec(REPO / "configs" / "focus.yaml")
    udds = [resolve_cycle("udds")]
    none_km = range_test(focus, "focus", udds, methods=("backward",)).engines["backward"].range_km
    print(f"no HVAC load: {none_km:.1f} km")
    for ambient_c in (-7.0, 10.0, 21.0, 35.0):
        data = focus.model_dump()
        data["hvac"] = {**CABIN, "ambient_temp_c": ambient_c}
        spec = type(focus).model_validate(data)
        km = range_test(spec, "focus", udds, methods=("backward",)).engines["backward"].range_km
        print(f"{ambient_c:+5.0f} C: {km:.1f} km ({(km / none_km - 1) * 100:+.1f} %)")


if __name__ == "__main__":
    main()
