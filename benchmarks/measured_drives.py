"""The bundled BMW i3 config over a folder of logged drives, beside what the car measured: prints
the table of docs/validation.md ("Measured drives"), the error's correlation with the mean speed,
and the times of the import and the batch. Asserts nothing.

    python benchmarks/measured_drives.py PATH/TO/bmw-i3-trips [CONFIG]

The folder is TU Munich's "Battery and Heating Data in Real Driving Cycles" (Steinstraeter,
Buberger, Trifonov, IEEE DataPort 2020), or any folder of vehicle logs `evsim cycles import`
reads. CONFIG (default configs/i3_2014.yaml) is run as it is.
"""

from __future__ import annotations

import csv
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
HOUR_COLUMNS = 48  # as many as the dataset's winter trips have


def an_hour_of_10_hz_log(path: Path) -> None:
    """A drive of an hour at 10 Hz in TU Munich's format (the channels evsim reads and padding
    columns it ignores), for the import's time."""
    time_s = np.round(np.arange(0.0, 3600.0 + 1e-9, 0.1), 6)
    speed_kmh = 50.0 + 40.0 * np.sin(time_s / 120.0)
    header = ["Time [s]", "Velocity [km/h]", "Elevation [m]", "Battery Voltage [V]", "Battery Current [A]",
              "SoC [%]", "Heating Power CAN [kW]", "AirCon Power [kW]", "Ambient Temperature [°C]",
              "Battery Temperature [°C]"]  # fmt: skip
    header += [f"Padding {i} [-]" for i in range(HOUR_COLUMNS - len(header))]
    lines = [";".join(header)]
    padding = ";0" * (HOUR_COLUMNS - 10)
    for t, v in zip(time_s, speed_kmh, strict=True):
        lines.append(f"{t:g};{v:.2f};{500 + 0.01 * t:.1f};380.2;{-20 - 0.4 * v:.2f};80;0.5;0.2;5.5;12{padding}")
    path.write_text("\n".join(lines) + "\n", encoding="latin-1")


def timed(command: list[str], cwd: Path) -> float:
    start = time.perf_counter()
    subprocess.run(command, cwd=cwd, check=True, capture_output=True)
    return time.perf_counter() - start


def main() -> None:
    if len(sys.argv) not in (2, 3):
        sys.exit(__doc__)
    trips = Path(sys.argv[1]).resolve()
    config = Path(sys.argv[2]).resolve() if len(sys.argv) == 3 else REPO / "configs" / "i3_2014.yaml"
    evsim = [sys.executable, "-m", "evcli"]
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        an_hour_of_10_hz_log(work / "hour.csv")
        imports = [timed([*evsim, "cycles", "import", "hour.csv", "--force", "-q"], work) for _ in range(3)]
        batch = [*evsim, "batch", str(config), "--drives", str(trips), "--out", "batch",
                 "--force", "--quiet", "--allow-invalid"]  # fmt: skip
        batch_s = timed(batch, work)
        with open(work / "batch" / "measured.csv", newline="") as file:
            rows = list(csv.DictReader(file))
        summary = (work / "batch" / "summary.md").read_text()
    print(f"import of an hour of a 10 Hz log ({HOUR_COLUMNS} columns), median of 3: {statistics.median(imports):.2f} s")
    print(f"evsim batch {config.name} --drives {trips.name}/: {len(rows)} drives, with figures, {batch_s:.1f} s")
    print()
    print(summary[summary.index("## Measured drives") :].strip())
    speed = np.array([float(r["mean_speed_kmh"]) for r in rows])
    for method in ("backward", "forward"):
        error = np.array([float(r[f"{method}_error_pct"]) for r in rows])
        r = np.corrcoef(speed, error)[0, 1]
        print(f"\n{method}: error against mean speed r = {r:.2f}; error {error.min():+.1f} to {error.max():+.1f} %, "
              f"median {np.median(error):+.1f} %")  # fmt: skip
        for category in sorted({row["category"] for row in rows}):
            inside = np.array([row["category"] == category for row in rows])
            r = np.corrcoef(speed[inside], error[inside])[0, 1]
            print(f"  {category}: r = {r:.2f} over {int(inside.sum())} drives")


if __name__ == "__main__":
    main()
