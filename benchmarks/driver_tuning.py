"""The trade-off behind the bundled configs' driver: for each PID setting (proportional gain, with
and without feed-forward) and each bundled config, over every bundled cycle, the largest
forward - backward difference of net battery energy and the largest J2951 EER and IWR, as
docs/drive-quality.md shows them.

    python benchmarks/driver_tuning.py
"""

from pathlib import Path

from tabulate import tabulate

from evcli.inputs.cycles import bundled_cycle_names, resolve_cycle
from evcli.inputs.spec import load_spec
from evcli.studies.run import run_vehicle

REPO = Path(__file__).resolve().parents[1]
SETTINGS = [(kp, ff) for ff in (False, True) for kp in (0.25, 0.5, 1.0, 2.0)]  # kp [pedal per m/s], feed-forward


def main() -> None:
    cycles = [resolve_cycle(name) for name in bundled_cycle_names()]
    rows = []
    for path in sorted((REPO / "configs").glob("*.yaml")):
        base = load_spec(path)
        for kp, ff in SETTINGS:
            spec = base.with_values({"driver.kp_per_mps": kp, "driver.feedforward": ff})
            gaps, eers, iwrs, invalid = [], [], [], []
            for cycle in cycles:
                outcome = run_vehicle(spec, path.stem, cycle)
                if not outcome.method_valid("forward") or not outcome.method_valid("backward"):
                    invalid.append(cycle.name)
                    continue
                f, b = outcome.summary("forward"), outcome.summary("backward")
                gaps.append((f["net_battery_energy_kwh"] / b["net_battery_energy_kwh"] - 1.0) * 100.0)
                j = outcome.j2951
                eers.append(j["eer_pct"])
                iwrs.append(j["iwr_pct"])
            followed = [c.name for c in cycles if c.name not in invalid]
            worst = max(range(len(gaps)), key=lambda i: abs(gaps[i]))
            rows.append([
                path.stem, f"{kp:g}", "on" if ff else "off", f"{gaps[worst]:+.2f} ({followed[worst]})",
                f"{max(eers, key=abs):+.2f}", f"{max(iwrs, key=abs):+.2f}", ", ".join(invalid) or "none",
            ])  # fmt: skip
    headers = ["config", "kp", "feed-forward", "worst fwd - bwd %", "worst EER %", "worst IWR %", "cannot follow"]
    print(tabulate(rows, headers=headers, tablefmt="github", disable_numparse=True))


if __name__ == "__main__":
    main()
