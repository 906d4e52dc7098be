"""Real roads, as docs/routes.md reports them: a GPS track with a stop on a climb, imported and
driven by every bundled config; and logged drives (TU Munich's BMW i3 trips: time, speed and
barometric height, 10 Hz) imported as cycles over their own heights and driven by the bundled
i3 in both engines. Takes the files' paths; reads nothing else outside the repository.

    python benchmarks/real_roads.py --track HILL.gpx --trips FOLDER_OF_TRIPS

A trip file is the dataset's own (semicolon-separated, Latin-1, units in brackets): this script
takes its time, speed and height by name into the plain log `evsim cycles import` reads
(time_s, speed_kmh, elevation_m) and imports that, as a user would.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

from evcli import units
from evcli.engine.assembly import assemble
from evcli.engine.simulation import cycle_grid, simulate
from evcli.engine.validity import SHORTFALL_TOLERATED_S
from evcli.inputs.cycles import load_cycle_csv
from evcli.inputs.spec import load_spec
from evcli.inputs.tracks import cycle_csv, read_track, track_to_cycle

REPO = Path(__file__).resolve().parents[1]
TRIP_COLUMNS = {"time_s": "Time [s]", "speed_kmh": "Velocity [km/h]", "elevation_m": "Elevation [m]"}


def drive(spec, cycle) -> dict:
    """Both engines over ``cycle``: (battery energy [kWh], valid, its problems) each."""
    vehicle, driver, dt_s = assemble([spec])
    out = {}
    for method in ("backward", "forward"):
        result = simulate(method, vehicle, driver, cycle_grid(method, cycle, dt_s), False)
        summary = result.summary_of(0)
        out[method] = summary
    return out


def imported_cycle(track: Path, target: Path):
    """(what `evsim cycles import TRACK -o TARGET` found, the cycle it wrote, read back)."""
    imported = track_to_cycle(read_track(track), target.stem)
    target.write_text(cycle_csv(imported, track.name, target))
    return imported, load_cycle_csv(target)


def hill(track: Path) -> None:
    with tempfile.TemporaryDirectory() as scratch:
        imported, cycle = imported_cycle(track, Path(scratch) / f"{track.stem}-cycle.csv")
    rows = dict(imported.summary_rows())
    print(f"{track.name}: {cycle.distance_m / 1000:.3f} km, climb {rows[next(k for k in rows if 'smoothed' in k)]}")
    print("| config | backward kWh | forward kWh | forward - backward | shortfall s (bwd) | forward distance short m |")
    print("|---|---|---|---|---|---|")
    for config in sorted((REPO / "configs").glob("*.yaml")):
        spec = load_spec(config)
        out = drive(spec, cycle)
        b, f = out["backward"], out["forward"]
        short_m = cycle.distance_m - f["distance_km"] * units.M_PER_KM
        diff_pct = (f["net_battery_energy_kwh"] / b["net_battery_energy_kwh"] - 1) * 100
        print(f"| {config.stem} | {b['net_battery_energy_kwh']:.4f} | {f['net_battery_energy_kwh']:.4f} | "
              f"{diff_pct:+.2f} % | {b['shortfall_time_s']:g} | {short_m:.1f} |")  # fmt: skip


def trip_log(trip: Path, folder: Path) -> Path:
    """The trip's time, speed and height as a plain CSV log in ``folder``."""
    import pandas as pd

    table = pd.read_csv(trip, sep=";", encoding="latin-1")
    table.columns = [c.strip() for c in table.columns]
    table = table[list(TRIP_COLUMNS.values())].dropna()
    table.columns = list(TRIP_COLUMNS)
    log = folder / f"{trip.stem}.csv"
    table.to_csv(log, index=False)
    return log


def trips(folder: Path) -> None:
    i3 = load_spec(REPO / "configs" / "i3_2014.yaml")
    print("| trip | km | min | climb as logged m | climb smoothed m | backward shortfall s | forward short m | "
          "forward - backward |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as scratch:
        for trip in sorted(folder.glob("Trip*.csv")):
            imported, cycle = imported_cycle(trip_log(trip, Path(scratch)), Path(scratch) / f"{trip.stem}-cycle.csv")
            rise = np.diff(cycle.elevation_m)
            out = drive(i3, cycle)
            b, f = out["backward"], out["forward"]
            short_m = cycle.distance_m - f["distance_km"] * units.M_PER_KM
            diff_pct = (f["net_battery_energy_kwh"] / b["net_battery_energy_kwh"] - 1) * 100
            print(f"| {trip.stem} | {cycle.distance_m / 1000:.2f} | {cycle.duration_s / 60:.1f} | "
                  f"{imported.logged_climb_m[0]:.0f} | {rise[rise > 0].sum():.0f} | {b['shortfall_time_s']:g} | "
                  f"{short_m:.1f} | {diff_pct:+.2f} % |")  # fmt: skip
    print(f"(a shortfall of up to {SHORTFALL_TOLERATED_S:g} s at a stretch is tolerated for validity)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--track", type=Path, help="a GPX track to drive with every bundled config")
    parser.add_argument("--trips", type=Path, help="a folder of TU Munich BMW i3 trips (TripA01.csv ...)")
    args = parser.parse_args()
    if args.track:
        hill(args.track)
    if args.trips:
        trips(args.trips)


if __name__ == "__main__":
    main()
