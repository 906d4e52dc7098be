"""The paper's Focus forward over every bundled cycle, its PID with and without feed-forward: the
SAE J2951 ratings and the forward - backward difference of net battery energy, as
docs/drive-quality.md shows them.

    python benchmarks/drive_quality_table.py
"""

from pathlib import Path

from tabulate import tabulate

from evcli.inputs.cycles import bundled_cycle_names, resolve_cycle
from evcli.inputs.spec import load_spec
from evcli.studies.run import run_vehicle

REPO = Path(__file__).resolve().parents[1]


def main() -> None:
    focus = load_spec(REPO / "configs" / "focus.yaml")
    drivers = {
        "PID": focus.with_values({"driver.feedforward": False}),
        "PID + feed-forward": focus.with_values({"driver.feedforward": True}),
    }
    rows = []
    for name in bundled_cycle_names():
        cycle = resolve_cycle(name)
        for label, spec in drivers.items():
            outcome = run_vehicle(spec, "focus", cycle)
            j = outcome.j2951
            f, b = outcome.summary("forward"), outcome.summary("backward")
            gap = (f["net_battery_energy_kwh"] / b["net_battery_energy_kwh"] - 1.0) * 100.0
            rows.append(
                [name, label, *(f"{j[k]:+.2f}" for k in ("er_pct", "eer_pct", "ascr_pct", "iwr_pct")),
                 f"{j['rmsse_kmh']:.2f}", f"{gap:+.2f}", "yes" if outcome.valid else "no"]
            )  # fmt: skip
    headers = ["cycle", "driver", "ER %", "EER %", "ASCR %", "IWR %", "RMSSE km/h", "fwd - bwd %", "valid"]
    print(tabulate(rows, headers=headers, tablefmt="github", disable_numparse=True))


if __name__ == "__main__":
    main()
