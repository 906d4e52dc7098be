"""The BMW i3's cabin from its winter drives: a lumped cabin's heat capacity and conductance fitted
to some of TU Munich's winter trips and checked on the others. Prints figures, asserts nothing.

    python benchmarks/i3_cabin.py PATH/TO/bmw-i3-trips

Fit. Over a drive the heater's electrical energy (its high-voltage heater's voltage x current: a
resistive coolant heater, COP 1) went into warming the cabin and out through its shell:
E = C (T_end - T_start) + UA int (T - T_amb) dt, with the cabin sensor's T and the logged
ambient, linear in C and UA: least squares over the training drives TripB02-B16 (the first seven),
the spread over 400 resamplings of them as the uncertainty.

Check, on the other six (TripB17-B22): (a) the same balance's heater energy; (b) the closed loop,
configs/i3_2014_winter.yaml (the i3 with this cabin) over each drive imported without its heater
channel, from the drive's own start cabin and pack temperatures, in its logged outside air step by
step (the import's ambient_c; the conditions' ambient, its mean, where the log has none): the heater energy its
proportional controller draws, and the terminal energy, against the measured.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import evcli
from evcli.inputs.drive_logs import drive_to_cycle, read_drive_log

REPO = Path(__file__).resolve().parents[1]
TRAINING = ("TripB02", "TripB03", "TripB05", "TripB06", "TripB11", "TripB13", "TripB16")
RESAMPLINGS = 400


def column(frame: pd.DataFrame, prefix: str) -> np.ndarray:
    names = [c for c in frame.columns if c.strip().lower().startswith(prefix.lower())]
    return frame[names[0]].to_numpy(float)


def heat_balance(path: Path) -> dict:
    """A drive's heater energy [J], cabin rise [K], int (T - T_amb) dt [K s], start and ambient [C]."""
    frame = pd.read_csv(path, sep=";", encoding="latin-1")
    time_s = column(frame, "time")
    cabin_c, ambient_c = column(frame, "cabin temperature"), column(frame, "ambient temperature")
    heater_w = column(frame, "heater voltage") * column(frame, "heater current")
    pack_c = column(frame, "battery temperature")
    ok = ~(np.isnan(cabin_c) | np.isnan(ambient_c) | np.isnan(heater_w) | np.isnan(time_s))
    time_s, cabin_c, ambient_c, heater_w = time_s[ok], cabin_c[ok], ambient_c[ok], heater_w[ok]
    dt_s = np.gradient(time_s)
    return {"heater_j": float((heater_w * dt_s).sum()), "rise_k": float(cabin_c[-10:].mean() - cabin_c[:10].mean()),
            "exposure_k_s": float(((cabin_c - ambient_c) * dt_s).sum()), "start_c": float(cabin_c[:10].mean()),
            "ambient_c": float(ambient_c.mean()),
            "pack_start_c": float(pack_c[np.isfinite(pack_c)][:10].mean())}  # fmt: skip


def fit(balances: list[dict]) -> np.ndarray:
    rows = np.array([[b["rise_k"], b["exposure_k_s"]] for b in balances])
    return np.linalg.lstsq(rows, np.array([b["heater_j"] for b in balances]), rcond=None)[0]


def main() -> None:
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    folder = Path(sys.argv[1])
    paths = {p.stem: p for p in sorted(folder.glob("TripB*.csv"))}
    balances = {name: heat_balance(path) for name, path in paths.items()}
    training = [balances[n] for n in TRAINING]
    capacity_j_per_k, ua_w_per_k = fit(training)
    rng = np.random.default_rng(2026)
    spread = np.std([fit([training[i] for i in rng.integers(0, len(training), len(training))])
                     for _ in range(RESAMPLINGS)], axis=0)  # fmt: skip
    print(f"fitted on {', '.join(TRAINING)}: C {capacity_j_per_k / 1e3:.0f} +- {spread[0] / 1e3:.0f} kJ/K, "
          f"UA {ua_w_per_k:.1f} +- {spread[1]:.1f} W/K")  # fmt: skip
    winter = evcli.load_spec(REPO / "configs" / "i3_2014_winter.yaml")
    cabin = winter.cabin
    print(f"configs/i3_2014_winter.yaml: C {cabin.heat_capacity_j_per_k / 1e3:g} kJ/K, "
          f"UA {cabin.heat_loss_w_per_k:g} W/K, set-point {cabin.setpoint_c:g} C, gain {cabin.gain_w_per_k:g} W/K, "
          f"up to {cabin.max_power_w:g} W")  # fmt: skip
    print("\nheld out: heater energy kWh (measured; the balance; the closed loop) and terminal energy kWh")
    sums = np.zeros(5)
    for name in (n for n in paths if n not in TRAINING):
        b = balances[name]
        balance_kwh = (capacity_j_per_k * b["rise_k"] + ua_w_per_k * b["exposure_k_s"]) / 3.6e6
        cycle = drive_to_cycle(read_drive_log(paths[name]), name, leave_out=("heater",)).cycle
        spec = winter.with_values({"conditions.ambient_c": round(b["ambient_c"], 2),
                                   "conditions.cabin_start_c": round(b["start_c"], 2),
                                   "conditions.battery_start_c": round(b["pack_start_c"], 2)})  # fmt: skip
        summary = evcli.simulate(spec, cycle, method="backward").summary("backward")
        measured_heater_kwh, measured_kwh = b["heater_j"] / 3.6e6, summary["measured_terminal_energy_kwh"]
        row = (measured_heater_kwh, balance_kwh, summary["hvac_energy_kwh"], measured_kwh,
               summary["net_terminal_energy_kwh"])  # fmt: skip
        sums += row
        print(f"  {name}  ambient {b['ambient_c']:4.1f} C  heater {row[0]:.3f}; {row[1]:.3f} "
              f"({(row[1] / row[0] - 1) * 100:+.0f} %); {row[2]:.3f} ({(row[2] / row[0] - 1) * 100:+.0f} %)   "
              f"terminal {row[3]:.3f}, simulated {row[4]:.3f} ({(row[4] / row[3] - 1) * 100:+.1f} %)")  # fmt: skip
    print(f"  total    heater {sums[0]:.3f}; {sums[1]:.3f} ({(sums[1] / sums[0] - 1) * 100:+.1f} %); {sums[2]:.3f} "
          f"({(sums[2] / sums[0] - 1) * 100:+.1f} %)   terminal {sums[3]:.3f}, simulated {sums[4]:.3f} "
          f"({(sums[4] / sums[3] - 1) * 100:+.1f} %)")  # fmt: skip


if __name__ == "__main__":
    main()
