"""GPS tracks as drive cycles (``evsim cycles import``): a GPX track (read by gpxpy) or a CSV
log of time, latitude and longitude (optionally speed and elevation), made into a cycle of
speed and elevation against time at 1 s.

How a track becomes a cycle, step by step (docs/routes.md says why):

1. **Points.** Every point of every segment of every track, in order, with its time; points
   that repeat the time before them are dropped; a point earlier than the one before it is an
   error.
2. **Distance.** Between neighbouring points, the great-circle distance on a sphere of the
   Earth's mean radius (haversine); summed, the distance along the track at each point.
3. **Onto 1 s.** The distance is interpolated linearly in time onto a 1 s grid from the first
   point: across a gap in the logging (points more than ``GAP_S`` apart) the vehicle moves at
   the gap's mean speed, and the gap is reported.
4. **Speed.** The logged speed where every point has one, else the distance's central
   difference on the grid; a speed below ``STOP_SPEED_MPS`` is a stop (GPS drift while parked
   is not driving): set to 0, and the stops are reported.
5. **Elevation.** The logged elevations, read at each second, as a function of the distance
   the cycle's speed has covered (so that the height cannot change where the cycle stands: a
   stop keeps the height it began at, and a GPS height drifting while parked is dropped),
   smoothed by a centred moving average over ``smooth_m`` of road (raw GPS heights scatter by
   metres from point to point, and each metre of false climb costs m g of energy), the window
   narrowing symmetrically near the ends so that the start and end heights are kept. A track
   without elevations gives a flat cycle, and says so.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from evcli import units
from evcli.errors import CycleError
from evcli.inputs.cycles import SPEED_COLUMNS, DriveCycle, sample_grade_frac, step_distances_m
from evcli.inputs.resources import csv_number, csv_rows, read_text
from evcli.smoothing import centred_mean

EARTH_RADIUS_M = 6_371_008.8  # the IUGG mean radius: great circles on it are within 0.5 % of the ellipsoid's
GRID_S = 1.0  # the cycle's sample step, as the standard cycles'
GAP_S = 10.0  # points further apart than this are a gap in the logging, reported
STOP_SPEED_MPS = (
    1.0  # slower than this (3.6 km/h) is a stop: GPS drift while parked, or a creep too slow to carry energy
)
SMOOTH_M = 100.0  # default window of the elevation's moving average, along the road
PROFILE_STEP_M = 1.0  # spacing of the distance grid the elevation is smoothed on
MAX_TRACK_BYTES = 256_000_000
LOG_COLUMNS = ["time_s", "latitude_deg", "longitude_deg", "elevation_m", *SPEED_COLUMNS]


@dataclass(frozen=True)
class TrackPoints:
    """A track's points: time from the first [s], latitude and longitude [deg], and the logged
    speed [m/s] and elevation [m] where every point has one (else None)."""

    source: str
    time_s: np.ndarray
    latitude_deg: np.ndarray
    longitude_deg: np.ndarray
    speed_mps: np.ndarray | None
    elevation_m: np.ndarray | None
    notes: tuple[str, ...]


@dataclass(frozen=True)
class ImportedTrack:
    """The cycle made of a track, and what was found on the way."""

    cycle: DriveCycle
    points: int
    track_distance_m: float  # along the points
    gaps: int
    longest_gap_s: float
    stops: int
    stopped_s: float
    notes: tuple[str, ...]

    def summary_rows(self) -> list[tuple[str, str]]:
        """The cycle's statistics, a (what, value) row each."""
        c = self.cycle
        km = c.distance_m / units.M_PER_KM
        rows = [
            ("points read", f"{self.points}"),
            ("duration", f"{c.duration_s:g} s"),
            ("distance (track, cycle)", f"{self.track_distance_m / units.M_PER_KM:.3f} km, {km:.3f} km"),
            ("mean speed", f"{km / c.duration_s * units.S_PER_H:.1f} km/h" if c.duration_s > 0 else "n/a"),
            ("top speed", f"{c.speed_mps.max() * units.KMH_PER_MPS:.1f} km/h"),
            ("stops", f"{self.stops} ({self.stopped_s:g} s in all)"),
            ("gaps in the logging", f"{self.gaps}" + (f" (longest {self.longest_gap_s:g} s)" if self.gaps else "")),
        ]
        if c.elevation_m is not None:
            rise = np.diff(c.elevation_m)
            rows += [
                ("elevation start, end", f"{c.elevation_m[0]:.1f} m, {c.elevation_m[-1]:.1f} m"),
                ("elevation lowest, highest", f"{c.elevation_m.min():.1f} m, {c.elevation_m.max():.1f} m"),
                ("climb, descent (smoothed)", f"{rise[rise > 0].sum():.1f} m, {-rise[rise < 0].sum():.1f} m"),
            ]
        return rows


def read_track(path: Path) -> TrackPoints:
    """The points of a GPX file or a CSV log (by the file's suffix)."""
    if path.suffix.lower() == ".gpx":
        return _read_gpx(path)
    if path.suffix.lower() == ".csv":
        return _read_log(path)
    raise CycleError(f"{path}: expected a GPX track (.gpx) or a CSV log (.csv)")


def _read_gpx(path: Path) -> TrackPoints:
    import gpxpy  # imported here: only an import of a track pays for it
    import gpxpy.gpx

    text = read_text(path, MAX_TRACK_BYTES, "GPX track", CycleError)
    try:
        gpx = gpxpy.parse(text)
    except gpxpy.gpx.GPXException as exc:
        first_line = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise CycleError(f"{path}: not a readable GPX file ({first_line})") from None
    points = [p for track in gpx.tracks for segment in track.segments for p in segment.points]
    if not points:
        routes = sum(len(r.points) for r in gpx.routes)
        what = f"it holds a route of {routes} points, with no times" if routes else "it holds no track points"
        raise CycleError(f"{path}: expected a track (<trk>) with timed points; {what}")
    untimed = next((i for i, p in enumerate(points) if p.time is None), None)
    if untimed is not None:
        raise CycleError(f"{path}: track point {untimed + 1} has no <time>; a cycle needs the time of every point")
    times = [p.time for p in points]
    if any(t.tzinfo is None for t in times) and any(t.tzinfo is not None for t in times):
        raise CycleError(f"{path}: the track mixes times with and without a time zone")
    time_s = np.array([(t - times[0]).total_seconds() for t in times])
    speeds = [p.speed for p in points]
    elevations = [p.elevation for p in points]
    notes = []
    if any(e is None for e in elevations) and not all(e is None for e in elevations):
        notes.append(f"{path}: {sum(e is None for e in elevations)} point(s) without an elevation")
    return _points(
        str(path),
        time_s,
        np.array([p.latitude for p in points]),
        np.array([p.longitude for p in points]),
        np.array(speeds, dtype=float) if all(v is not None for v in speeds) else None,
        np.array(elevations, dtype=float) if all(e is not None for e in elevations) else None,
        notes,
        lambda i: f"track point {i + 1}",
    )


def _read_log(path: Path) -> TrackPoints:
    text = read_text(path, MAX_TRACK_BYTES, "CSV log", CycleError, encoding="utf-8-sig")
    rows = csv_rows(path, text, CycleError)
    if len(rows) < 3:
        raise CycleError(f"{path}: expected a header and at least two rows of time_s, latitude_deg, longitude_deg")
    header_line, header = rows[0]
    columns = [cell.strip() for cell in header]
    unknown = [c for c in columns if c not in LOG_COLUMNS]
    if unknown:
        raise CycleError(
            f"{path}: row {header_line}: unknown column '{unknown[0]}' (expected time_s, latitude_deg, "
            f"longitude_deg, optional elevation_m and one of {', '.join(SPEED_COLUMNS)})"
        )
    for needed in ("time_s", "latitude_deg", "longitude_deg"):
        if needed not in columns:
            raise CycleError(f"{path}: row {header_line}: missing column '{needed}'")
    speeds = [c for c in columns if c in SPEED_COLUMNS]
    if len(speeds) > 1:
        raise CycleError(f"{path}: row {header_line}: more than one speed column ({', '.join(speeds)})")
    data = {c: np.empty(len(rows) - 1) for c in columns}
    lines = []
    for i, (line, row) in enumerate(rows[1:]):
        if len(row) != len(columns):
            raise CycleError(f"{path}: row {line}: expected {len(columns)} values, got {len(row)}")
        for j, column in enumerate(columns):
            data[column][i] = csv_number(path, line, column, row[j], CycleError)
        lines.append(line)
    speed = SPEED_COLUMNS[speeds[0]](data[speeds[0]]) if speeds else None
    return _points(
        str(path),
        data["time_s"] - data["time_s"][0],
        data["latitude_deg"],
        data["longitude_deg"],
        None if speed is None else np.asarray(speed, dtype=float),
        data.get("elevation_m"),
        [],
        lambda i: f"row {lines[i]}",
    )


def _points(source, time_s, latitude_deg, longitude_deg, speed_mps, elevation_m, notes, where) -> TrackPoints:
    """The points checked: coordinates on the globe, times in order (repeats dropped)."""
    bad = np.flatnonzero((np.abs(latitude_deg) > 90.0) | (np.abs(longitude_deg) > 180.0))
    if bad.size:
        i = int(bad[0])
        raise CycleError(f"{source}: {where(i)}: latitude {latitude_deg[i]:g}, longitude {longitude_deg[i]:g} "
                         "are not on the globe (expected |latitude| <= 90, |longitude| <= 180)")  # fmt: skip
    back = np.flatnonzero(np.diff(time_s) < 0)
    if back.size:
        i = int(back[0]) + 1
        raise CycleError(f"{source}: {where(i)}: its time is {-np.diff(time_s)[i - 1]:g} s before the point before it")
    if speed_mps is not None and np.any(speed_mps < 0):
        raise CycleError(f"{source}: {where(int(np.argmax(speed_mps < 0)))}: a negative speed")
    keep = np.concatenate(([True], np.diff(time_s) > 0))
    if not keep.all():
        notes = [*notes, f"{source}: {int((~keep).sum())} point(s) repeating the time before them dropped"]
    if keep.sum() < 2:
        raise CycleError(f"{source}: fewer than two points at distinct times: no cycle to make")

    def kept(values):
        return None if values is None else values[keep]

    return TrackPoints(
        source, time_s[keep], latitude_deg[keep], longitude_deg[keep], kept(speed_mps), kept(elevation_m), tuple(notes)
    )


def haversine_m(lat1_deg, lon1_deg, lat2_deg, lon2_deg) -> np.ndarray:
    """Great-circle distance between points on a sphere of EARTH_RADIUS_M  [m]."""
    lat1, lon1, lat2, lon2 = (np.radians(a) for a in (lat1_deg, lon1_deg, lat2_deg, lon2_deg))
    h = np.sin((lat2 - lat1) / 2.0) ** 2 + np.cos(lat1) * np.cos(lat2) * np.sin((lon2 - lon1) / 2.0) ** 2
    return 2.0 * EARTH_RADIUS_M * np.arcsin(np.sqrt(np.minimum(h, 1.0)))


def smoothed_profile_m(distance_m: np.ndarray, elevation_m: np.ndarray, smooth_m: float) -> tuple:
    """(distance grid [m], smoothed elevation there [m]): the elevation as a function of the
    distance (the first height where several share one), on a grid of PROFILE_STEP_M, averaged over a centred window of
    ``smooth_m`` that narrows symmetrically near the ends (the end heights are kept)."""
    unique_m, first = np.unique(distance_m, return_index=True)  # a point where the vehicle stood: its first height
    grid_m = np.linspace(0.0, unique_m[-1], max(math.ceil(unique_m[-1] / PROFILE_STEP_M), 1) + 1)
    height_m = np.interp(grid_m, unique_m, elevation_m[first])
    half = max(round(0.5 * smooth_m / (grid_m[1] - grid_m[0] if len(grid_m) > 1 else 1.0)), 0)
    return grid_m, centred_mean(height_m, half)


def track_to_cycle(points: TrackPoints, name: str, smooth_m: float = SMOOTH_M) -> ImportedTrack:
    """A track's points as a cycle at 1 s (the steps of the module docstring)."""
    step_m = haversine_m(points.latitude_deg[:-1], points.longitude_deg[:-1], points.latitude_deg[1:],
                         points.longitude_deg[1:])  # fmt: skip
    along_m = np.concatenate(([0.0], np.cumsum(step_m)))
    intervals = np.diff(points.time_s)
    gaps = intervals > GAP_S
    time_s = np.arange(0.0, points.time_s[-1] + 1e-9, GRID_S)
    if time_s[-1] < points.time_s[-1]:  # the last point off the grid: one more second reaches it
        time_s = np.append(time_s, time_s[-1] + GRID_S)
    distance_m = np.interp(time_s, points.time_s, along_m)
    if points.speed_mps is not None:
        speed_mps = np.interp(time_s, points.time_s, points.speed_mps)
    else:
        speed_mps = np.gradient(distance_m, time_s) if len(time_s) > 1 else np.zeros_like(time_s)
    speed_mps = np.maximum(speed_mps, 0.0)
    stopped = speed_mps < STOP_SPEED_MPS
    speed_mps = np.where(stopped, 0.0, speed_mps)
    stop_starts = np.flatnonzero(np.diff(np.concatenate(([0], stopped.astype(np.int8)))) == 1)
    notes = list(points.notes)
    elevation_m = None
    if points.elevation_m is not None:
        covered_m = np.concatenate(([0.0], np.cumsum(step_distances_m(time_s, speed_mps))))
        logged_m = np.interp(time_s, points.time_s, points.elevation_m)
        if covered_m[-1] > 0.0:
            grid_m, profile_m = smoothed_profile_m(covered_m, logged_m, smooth_m)
            elevation_m = np.interp(covered_m, grid_m, profile_m)
        else:  # a track that never moves stays at the height it starts at
            elevation_m = np.full_like(time_s, logged_m[0])
    else:
        notes.append(f"{points.source}: no elevation in the track: the cycle is flat")
    if gaps.any():
        longest = int(np.argmax(intervals))
        notes.append(
            f"{points.source}: {int(gaps.sum())} gap(s) in the logging of more than {GAP_S:g} s, the longest "
            f"{intervals[longest]:g} s after t = {points.time_s[longest]:g} s: driven across at the gap's mean speed"
        )
    grade_frac = np.zeros_like(time_s) if elevation_m is None else sample_grade_frac(time_s, speed_mps, elevation_m)
    cycle = DriveCycle(name, time_s, speed_mps, grade_frac, tuple(notes), elevation_m=elevation_m)
    return ImportedTrack(
        cycle=cycle,
        points=len(points.time_s),
        track_distance_m=float(along_m[-1]),
        gaps=int(gaps.sum()),
        longest_gap_s=float(intervals.max()) if gaps.any() else 0.0,
        stops=len(stop_starts),
        stopped_s=float(stopped.sum() * GRID_S),
        notes=tuple(notes),
    )


def cycle_csv(imported: ImportedTrack, source: str) -> str:
    """The cycle as a cycle CSV (``time_s,speed_kmh[,elevation_m]``), its provenance in comments."""
    c = imported.cycle
    lines = [f"# drive cycle imported by evsim from {source}"]
    lines += [f"# {what}: {value}" for what, value in imported.summary_rows()]
    lines += [f"# note: {note}" for note in imported.notes]
    speed_kmh = c.speed_mps * units.KMH_PER_MPS
    if c.elevation_m is None:
        lines.append("time_s,speed_kmh")
        lines += [f"{t:g},{v:.4f}" for t, v in zip(c.time_s, speed_kmh, strict=True)]
    else:
        lines.append("time_s,speed_kmh,elevation_m")
        lines += [f"{t:g},{v:.4f},{h:.3f}" for t, v, h in zip(c.time_s, speed_kmh, c.elevation_m, strict=True)]
    return "\n".join(lines) + "\n"
