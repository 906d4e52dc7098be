"""Validation figures of configs/focus.yaml on every bundled cycle, as the README shows them.

python benchmarks/validation_table.py
"""

from pathlib import Path

from tabulate import tabulate

from evcli.inputs.cycles import bundled_cycle_names, resolve_cycle
from evcli.inputs.spec import load_spec
from evcli.studies.run import run_vehicle

REPO = Path(__file__).resolve().parents[1]


def main() -> None:
    spec = load_spec(REPO / "configs" / "focus.yaml")
    rows = []
    for name in bundled_cycle_names():
        outcome = run_vehicle(spec, "configs/focus.yaml", resolve_cycle(name))
        b, f = outcome.summary("backward"), outcome.summary("forward")
        diff = (f["net_battery_energy_kwh"] / b["net_battery_energy_kwh"] - 1) * 100
        residual = max(abs(b["ledger_residual_pct"]), abs(f["ledger_residual_pct"]))
        rows.append(
            [
                name,
                f"{b['consumption_kwh_per_100km']:.2f}",
                f"{f['consumption_kwh_per_100km']:.2f}",
                f"{diff:+.2f}",
                f"{f['epa_band_inside_pct']:.2f}",
                f"{f['speed_rms_error_kmh']:.2f}",
                f"{b['regen_efficiency_pct']:.1f}",
                f"{residual:.1e}",
                "yes" if outcome.valid else "no: " + "; ".join(p.split(":")[0] for p in outcome.problems),
            ]
        )
    headers = [
        "cycle",
        "backward kWh/100 km",
        "forward kWh/100 km",
        "fwd-bwd net energy %",
        "EPA band %",
        "RMS error km/h",
        "regen eff. % (bwd)",
        "max ledger residual %",
        "valid",
    ]
    print(tabulate(rows, headers=headers, tablefmt="github", disable_numparse=True))


if __name__ == "__main__":
    main()
