"""The i3's range on repeated UDDS on a cold morning against a mild day, the cold's two effects
taken apart as Steinstraeter, Heinrich and Lienkamp (World Electric Vehicle Journal 12(3), 115,
2021) take them apart: the heating, and the recuperation a cold pack refuses. Prints figures,
asserts nothing.

    python benchmarks/cold_range.py [CONFIG] [CYCLE]   # default configs/i3_2014_winter.yaml, udds

Each ambient soaks the pack and the cabin to it (`evsim range`, the temperatures carried from
repetition to repetition, backward and forward). At the cold ambient four runs: the config; its
cabin unheated (cabin kind none); its pack accepting its rated charge power at every temperature
(charge_limit_pct 100 everywhere); both. Then, as shares of the range of the run without it:
heating = 1 - range(config) / range(unheated), limited recuperation = 1 - range(config) /
range(rated acceptance), together = 1 - range(config) / range(both); and the bound, a pack that
accepts no charge at all: 1 - range(none accepted) / range(rated acceptance).
"""

from __future__ import annotations

import sys
from pathlib import Path

import yaml

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from evcli.inputs.cycles import resolve_cycle
from evcli.inputs.spec import load_spec, spec_from_mapping
from evcli.studies.range import range_test

REPO = Path(__file__).resolve().parents[1]
COLD_C, MILD_C = -7.0, 23.0
METHODS = ("backward", "forward")


def ranges_km(spec, label, cycle) -> dict[str, float]:
    outcome = range_test(spec, label, [cycle], methods=METHODS)
    return {m: outcome.engines[m].range_km for m in METHODS}


def main() -> None:
    config = Path(sys.argv[1]) if len(sys.argv) > 1 else REPO / "configs" / "i3_2014_winter.yaml"
    cycle = resolve_cycle(sys.argv[2] if len(sys.argv) > 2 else "udds")
    spec = load_spec(config)
    points = len(spec.battery_thermal.temperature_c)
    rated = {"battery_thermal.charge_limit_pct": [100.0] * points}
    unheated = yaml.safe_load(config.read_text())  # the config as written: its defaults follow the ambient
    unheated["cabin"] = {"kind": "none"}
    no_cabin = spec_from_mapping(unheated, config.name)
    runs = {
        f"{MILD_C:g} C, the config": spec.with_values({"conditions.ambient_c": MILD_C}),
        f"{COLD_C:g} C, the config": spec.with_values({"conditions.ambient_c": COLD_C}),
        f"{COLD_C:g} C, cabin unheated": no_cabin.with_values({"conditions.ambient_c": COLD_C}),
        f"{COLD_C:g} C, rated charge acceptance": spec.with_values({"conditions.ambient_c": COLD_C, **rated}),
        f"{COLD_C:g} C, both": no_cabin.with_values({"conditions.ambient_c": COLD_C, **rated}),
        f"{COLD_C:g} C, no charge accepted (the bound)": spec.with_values(
            {"conditions.ambient_c": COLD_C, "battery_thermal.charge_limit_pct": [0.0] * points}
        ),
    }
    print(f"{spec.name}: range on {cycle.name} repeated, pack and cabin soaked to the outside air")
    print(f"{'':42s} {'backward':>10s} {'forward':>10s}")
    found = {}
    for label, variant in runs.items():
        found[label] = ranges_km(variant, config.stem, cycle)
        print(f"{label:42s} " + " ".join(f"{found[label][m]:8.1f} km" for m in METHODS))
    cold = found[f"{COLD_C:g} C, the config"]
    rated_cold = found[f"{COLD_C:g} C, rated charge acceptance"]
    shares = {
        "range lost to heating": (cold, found[f"{COLD_C:g} C, cabin unheated"]),
        "range lost to limited recuperation": (cold, rated_cold),
        "range lost to both together": (cold, found[f"{COLD_C:g} C, both"]),
        "range lost to no recuperation at all": (found[f"{COLD_C:g} C, no charge accepted (the bound)"], rated_cold),
        f"range at {COLD_C:g} C against {MILD_C:g} C (lost)": (cold, found[f"{MILD_C:g} C, the config"]),
    }
    for label, (with_km, without_km) in shares.items():
        print(f"{label:42s} " + " ".join(f"{100 * (1 - with_km[m] / without_km[m]):8.1f} % " for m in METHODS))


if __name__ == "__main__":
    main()
