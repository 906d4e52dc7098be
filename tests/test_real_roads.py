"""Real roads: a hill start given by heights, logged heights, speed from sparse GPS fixes, a
range over a route that does not return to its start height, and what the track import accepts
and writes. One test per root cause; the shared hill track and i3 trips are driven by
benchmarks/real_roads.py, never here."""

from __future__ import annotations

import datetime

import gpxpy.gpx
import numpy as np
import pytest

from evcli import units
from evcli.engine.assembly import assemble
from evcli.engine.simulation import cycle_grid
from evcli.errors import CycleError
from evcli.inputs.cycles import DriveCycle, load_cycle_csv
from evcli.inputs.spec import load_spec
from evcli.inputs.tracks import MAX_SPAN_S, read_track, track_to_cycle
from evcli.studies.range import range_test
from tests.conftest import REPO, as_heights, invoke, run_one, variant
from tests.test_tracks import M_PER_DEG, gpx_track

BUNDLED = sorted((REPO / "configs").glob("*.yaml"))
HILL_GRADE = 0.06


def stop_on_a_hill() -> DriveCycle:
    """1 s rows: away from rest on the flat, onto a 6 % climb at 10 m/s, a stop on the climb
    (10 s standing), a hill start, over the top and to a stop on the flat: the grade given at
    each sample as a function of the distance driven."""
    speed_mps = np.concatenate(
        (
            np.linspace(0, 10, 11),
            np.full(20, 10.0),
            np.linspace(10, 0, 11)[1:],
            np.zeros(10),
            np.linspace(0, 10, 11)[1:],
            np.full(20, 10.0),
            np.linspace(10, 0, 11)[1:],
        )
    )
    time_s = np.arange(len(speed_mps), dtype=float)
    distance_m = np.concatenate(([0.0], np.cumsum(0.5 * (speed_mps[1:] + speed_mps[:-1]))))
    on_hill = (distance_m > 120.0) & (distance_m < distance_m[-1] - 120.0)
    return DriveCycle("hill-grade", time_s, speed_mps, np.where(on_hill, HILL_GRADE, 0.0))


def grade_work_bound_kwh(spec, cycle: DriveCycle, trace) -> float:
    """The forward engine's one-step bound on grade work (docs/routes.md): the longest step
    times the total change of sin(angle) along the road (as the schedule's steps meet it), m g."""
    _, _, dt_s = assemble([spec])
    grade = cycle_grid("forward", cycle, dt_s).step_grade_frac
    sine = grade / np.sqrt(1.0 + grade**2)
    longest_m = float(np.max(np.diff(trace["distance_m"])))
    change = float(np.abs(np.diff(sine)).sum()) + abs(float(sine[0]))
    return spec.body.mass_kg * units.GRAVITY_MPS2 * longest_m * change / units.J_PER_KWH


@pytest.mark.parametrize("config", BUNDLED, ids=lambda p: p.stem)
@pytest.mark.parametrize("time_step_s", [0.02, 0.1, 0.2])
def test_a_stop_on_a_hill_given_by_heights_drives_as_by_grade(config, time_step_s):
    """The hill start: heights are put on the grid by distance, so the first step after the stop
    meets the hill's 6 %, not ten times it (main read the height linearly in time and left the
    Bolt and the Leaf standing at full pedal). Backward: the same energy within the rounding of
    rounding (1e-9). Forward: every
    config drives the whole road, and its battery energy is within twice the one-step grade
    work bound of the grade cycle's (the battery pays for the grade work through a drivetrain
    better than 50 % efficient)."""
    spec = variant(load_spec(config), **{"simulation.time_step_s": time_step_s})
    by_grade, by_heights = stop_on_a_hill(), as_heights(stop_on_a_hill())
    for method in ("backward", "forward"):
        grade_summary, _ = run_one(spec, by_grade, method, keep_traces=False)
        height_summary, trace = run_one(spec, by_heights, method)
        grade_kwh, height_kwh = grade_summary["net_battery_energy_kwh"], height_summary["net_battery_energy_kwh"]
        if method == "backward":
            assert height_kwh == pytest.approx(grade_kwh, rel=1e-9)
            continue
        assert trace["distance_m"][-1] == pytest.approx(by_heights.distance_m, rel=1e-3)
        assert np.max(np.abs(trace["grade_pct"])) <= 100 * HILL_GRADE + 1e-9  # never more than the road's grade
        assert abs(height_kwh - grade_kwh) <= 2.0 * grade_work_bound_kwh(spec, by_heights, trace)


def test_the_grid_reads_a_height_by_distance_within_an_interval():
    """From a stop at constant acceleration the distance grows as t^2: on a 0.1 s grid the height
    of a 1 s interval climbing 0.06 m over its 1 m is at (k / 10)^2 of that climb at row k."""
    cycle = DriveCycle("ramp", np.array([0.0, 1.0]), np.array([0.0, 2.0]), np.zeros(2), elevation_m=np.array([0, 0.06]))
    grid = cycle.on_grid(0.1)
    np.testing.assert_allclose(grid.elevation_m, 0.06 * (np.arange(11) / 10.0) ** 2, atol=1e-15)
    sine = 0.06
    np.testing.assert_allclose(grid.step_grade_frac, sine / np.sqrt(1 - sine**2), rtol=1e-12)


def barometric_log(path, positions: bool = False) -> None:
    """A 10 Hz log of time, speed and a barometric height in 0.01 m steps: 58 s standing with the
    height wandering by centimetres, then 60 s at 10 m/s up a 3 % road, rounded to whole metres
    (a logger's resolution); optionally with positions due north."""
    time_s = np.round(np.arange(0.0, 120.0, 0.1), 1)
    speed_mps = np.clip((time_s - 58.0) * 5.0, 0.0, 10.0)
    distance_m = np.concatenate(([0.0], np.cumsum(0.5 * (speed_mps[1:] + speed_mps[:-1]) * 0.1)))
    standing = 0.01 * np.round(3 * np.sin(time_s))
    height_m = np.where(speed_mps > 0, np.round(500.0 + 0.03 * distance_m), 500.0 + standing)
    header = "time_s,speed_kmh,elevation_m" + (",latitude_deg,longitude_deg" if positions else "")
    rows = [
        f"{t:.1f},{v * 3.6:.3f},{h:.2f}" + (f",{45 + d / M_PER_DEG:.9f},14" if positions else "")
        for t, v, h, d in zip(time_s, speed_mps, height_m, distance_m, strict=True)
    ]
    path.write_text(header + "\n" + "\n".join(rows) + "\n")


@pytest.mark.parametrize("positions", [False, True], ids=["speed and height", "with positions"])
def test_a_logged_height_imports_along_the_road(tmp_path, monkeypatch, focus, positions):
    """A log's height noise at a standstill and its 1 m steps: the cycle loader refuses them,
    naming the import command; `evsim cycles import` (a log without positions too) carries the
    height along the distance driven and smooths it: no climb while standing, the climb as
    logged before and after smoothing reported, and the backward grade work m g times the
    smoothed rise, which is the road's 3 % over the distance within a metre."""
    monkeypatch.chdir(tmp_path)
    log = tmp_path / "log.csv"
    barometric_log(log, positions)
    if not positions:
        with pytest.raises(CycleError, match=r"evsim cycles import log\.csv"):
            load_cycle_csv(log)
    result = invoke("cycles", "import", log)
    assert result.exit_code == 0, result.output
    assert "climb, descent (as logged)" in result.stdout and "smoothed over 100 m" in result.stdout
    cycle = load_cycle_csv(tmp_path / "log-cycle.csv")
    standing = cycle.speed_mps == 0
    assert np.ptp(cycle.elevation_m[: int(np.argmax(~standing))]) == 0.0
    rise_m = cycle.elevation_m[-1] - cycle.elevation_m[0]
    assert rise_m == pytest.approx(0.03 * cycle.distance_m, abs=1.0)
    summary, _ = run_one(focus, cycle, "backward", keep_traces=False)
    assert summary["grade_work_kwh"] == pytest.approx(focus.body.mass_kg * units.GRAVITY_MPS2 * rise_m / 3.6e6)


def sparse_fixes(path, every_s: float) -> None:
    """A gentle drive sampled by GPS fixes ``every_s`` apart: 1 m/s^2 from rest to 15 m/s, 60 s at
    15 m/s, 1 m/s^2 to rest, due north, flat."""
    fine_s = np.arange(0.0, 91.0, 0.01)
    speed_mps = np.minimum(np.minimum(fine_s, 15.0), np.maximum(90.0 - fine_s, 0.0))
    north_m = np.concatenate(([0.0], np.cumsum(0.5 * (speed_mps[1:] + speed_mps[:-1]) * 0.01)))
    at = np.arange(0.0, 91.0, every_s)
    gpx_track(path, np.interp(at, fine_s, north_m), np.full(at.shape, 300.0), at)


def test_speed_from_sparse_fixes_is_smooth(tmp_path, focus):
    """Fixes 5 s apart of a 1 m/s^2 drive: main held each interval's mean speed for 5 s and
    jumped to the next in 1 s, 5 m/s a jump (the means of neighbouring intervals 5 m/s apart).
    Now the speed is the monotone cubic's derivative: it changes by less than half that in any
    second (the cubic's derivative at a fix is the harmonic mean of the two intervals' means, so
    it still lags an acceleration from rest), the top speed is within 5 % of 15 m/s, the
    distance within 0.5 % of the drive's, and the backward run has no shortfall."""
    sparse_fixes(tmp_path / "sparse.gpx", 5.0)
    imported = track_to_cycle(read_track(tmp_path / "sparse.gpx"), "sparse")
    cycle = imported.cycle
    assert np.max(np.abs(np.diff(cycle.speed_mps))) < 0.5 * 5.0
    assert cycle.speed_mps.max() == pytest.approx(15.0, rel=0.05)
    assert cycle.distance_m == pytest.approx(0.5 * 15 * 15 * 2 + 15 * 60, rel=0.005)
    rows = dict(imported.summary_rows())
    assert rows["fix interval (median, longest)"] == "5 s, 5 s"
    assert "monotone cubic" in rows["speed"]
    summary, _ = run_one(focus, cycle, "backward", keep_traces=False)
    assert summary["shortfall_time_s"] == 0.0


def test_smoothing_the_speed_is_an_option(tmp_path):
    """--smooth-s: a centred moving average of the speed; it keeps the distance (within 1 %) and
    lowers the peak acceleration."""
    sparse_fixes(tmp_path / "sparse.gpx", 5.0)
    points = read_track(tmp_path / "sparse.gpx")
    plain, smooth = track_to_cycle(points, "a").cycle, track_to_cycle(points, "a", smooth_s=9.0).cycle
    assert smooth.distance_m == pytest.approx(plain.distance_m, rel=0.01)
    assert np.max(np.abs(np.diff(smooth.speed_mps))) < np.max(np.abs(np.diff(plain.speed_mps)))


def test_a_range_over_a_route_that_ends_below_its_start_is_refused(tmp_path, focus):
    """A route that descends 47 m a repetition: stacked over a range test, it would be 11 km of
    free descent (main: 573 km for the Focus, exit 0). Refused, naming the height and what it
    is worth; a round trip is driven, and says nothing of its height."""
    time_s = np.arange(0.0, 201.0)
    speed_mps = np.clip(np.minimum(time_s, 200.0 - time_s), 0.0, 15.0)
    distance_m = np.concatenate(([0.0], np.cumsum(0.5 * (speed_mps[1:] + speed_mps[:-1]))))
    down = -47.0 * distance_m / distance_m[-1]
    rows = "\n".join(f"{t:g},{v:g},{h:.4f}" for t, v, h in zip(time_s, speed_mps, down, strict=True))
    (tmp_path / "down.csv").write_text("time_s,speed_mps,elevation_m\n" + rows + "\n")
    with pytest.raises(CycleError, match=r"ends 47\.0 m below where it starts.*returns to its start height"):
        range_test(focus, "focus", [load_cycle_csv(tmp_path / "down.csv")], methods=("backward",))
    result = invoke("range", "focus", "--cycle", tmp_path / "down.csv", "-o", tmp_path / "r")
    errors = [line for line in result.stderr.splitlines() if not line.startswith("evsim: note:")]
    assert result.exit_code == 2 and len(errors) == 1 and not (tmp_path / "r").exists()
    up = "\n".join(f"{t:g},{v:g},{h:.4f}" for t, v, h in zip(time_s, speed_mps, down[::-1], strict=True))
    (tmp_path / "up.csv").write_text("time_s,speed_mps,elevation_m\n" + up + "\n")
    round_trip = [load_cycle_csv(tmp_path / "down.csv"), load_cycle_csv(tmp_path / "up.csv")]
    outcome = range_test(focus, "focus", round_trip, methods=("backward",))
    assert outcome.height_change_m == pytest.approx(0.0, abs=1e-9) and outcome.height_note is None


def gpx_text(points: str, version: str = "1.1") -> str:
    return f'<?xml version="1.0"?><gpx version="{version}" creator="t"><trk><trkseg>{points}</trkseg></trk></gpx>'


def trkpt(lat, lon, t: int, extra: str = "") -> str:
    return f'<trkpt lat="{lat}" lon="{lon}">{extra}<time>2026-01-01T00:00:{t:02d}Z</time></trkpt>'


@pytest.mark.parametrize(
    ("points", "message"),
    [
        (trkpt(45, 14, 0) + trkpt("nan", 14, 1) + trkpt(45.001, 14, 2), "track point 2: latitude is nan"),
        (trkpt(45, 14, 0, "<ele>nan</ele>") + trkpt(45.001, 14, 1, "<ele>3</ele>"), "track point 1: elevation is nan"),
        (trkpt(45, 14, 0, "<ele>1</ele>") + trkpt(45.001, 14, 1, "<ele>inf</ele>"), "track point 2: elevation is inf"),
    ],
)
def test_a_point_that_is_not_finite_is_refused(tmp_path, points, message):
    """Main wrote 295 lines of nan (exit 0): a value that is not a finite number is one line
    naming the point, and nothing is written."""
    (tmp_path / "t.gpx").write_text(gpx_text(points))
    result = invoke("cycles", "import", tmp_path / "t.gpx", "-o", tmp_path / "t.csv")
    assert result.exit_code == 2 and message in result.stderr and result.stderr.count("\n") == 1
    assert not (tmp_path / "t.csv").exists()


@pytest.mark.parametrize(("speed", "message"), [("nan", "speed is nan"), ("inf", "speed is inf"),
                                                ("1e308", r"speed 1e\+308 m/s; expected 0 to 138\.9 m/s")])  # fmt: skip
def test_a_gpx_1_0_speed_that_is_not_a_speed_is_refused(tmp_path, speed, message):
    points = trkpt(45, 14, 0, "<speed>1</speed>") + trkpt(45.0001, 14, 1, f"<speed>{speed}</speed>")
    (tmp_path / "t.gpx").write_text(gpx_text(points, "1.0"))
    with pytest.raises(CycleError, match=f"track point 2: {message}"):
        read_track(tmp_path / "t.gpx")


def test_a_csv_log_speed_beyond_any_vehicle_is_refused(tmp_path):
    (tmp_path / "log.csv").write_text("time_s,speed_kmh\n0,0\n1,1e6\n2,0\n")
    with pytest.raises(CycleError, match=r"row 3: speed 277778 m/s; expected 0 to 138\.9 m/s \(500 km/h\)"):
        read_track(tmp_path / "log.csv")


def straight_track(path, count: int = 60, jump_at: int | None = None, jump_m: float = 0.0, spike_at=None):
    """10 m/s due north for ``count`` s at 300 m; optionally one fix ``jump_m`` east, or one
    height of 10,100 m."""
    north_m = 10.0 * np.arange(count, dtype=float)
    heights = np.full(count, 300.0)
    if spike_at is not None:
        heights[spike_at] = 10_100.0
    gpx_track(path, north_m, heights, np.arange(count, dtype=float))
    if jump_at is not None:
        gpx = gpxpy.parse(path.read_text())
        gpx.tracks[0].segments[0].points[jump_at].longitude += jump_m / (M_PER_DEG * np.cos(np.radians(45.0)))
        path.write_text(gpx.to_xml())


def test_a_gps_jump_is_dropped_and_reported(tmp_path):
    """One fix 22 km off the track (main: top speed 40,070 km/h): dropped, said in a note and the
    statistics, and the cycle is the track's 10 m/s."""
    straight_track(tmp_path / "t.gpx", jump_at=30, jump_m=22_000.0)
    imported = track_to_cycle(read_track(tmp_path / "t.gpx"), "t")
    assert imported.dropped_fixes == 1 and any("dropped as jumps" in n for n in imported.notes)
    assert imported.cycle.speed_mps.max() == pytest.approx(10.0, rel=1e-3)


def test_a_track_that_jumps_and_stays_away_is_refused(tmp_path):
    straight_track(tmp_path / "t.gpx")
    gpx = gpxpy.parse((tmp_path / "t.gpx").read_text())
    for point in gpx.tracks[0].segments[0].points[30:]:
        point.longitude += 1.0
    (tmp_path / "t.gpx").write_text(gpx.to_xml())
    with pytest.raises(CycleError, match="track point 31: a fix out of reach of track point 30"):
        read_track(tmp_path / "t.gpx")


def test_a_height_spike_is_dropped_and_reported(tmp_path):
    """One height of 10,100 m in a flat track (main: a climb of 2,202.6 m): dropped, and the
    cycle is flat."""
    straight_track(tmp_path / "t.gpx", spike_at=30)
    imported = track_to_cycle(read_track(tmp_path / "t.gpx"), "t")
    assert imported.dropped_heights == 1
    np.testing.assert_allclose(imported.cycle.elevation_m, 300.0)


def test_a_span_beyond_the_bound_is_refused_before_anything_is_allocated(tmp_path):
    """Points in the years 1 and 9999 (main: 2.30 TiB asked for, exit 3): refused, naming the
    bound; a CSV log whose times are 1e7 times too large likewise."""
    segment = gpxpy.gpx.GPXTrackSegment()
    for year in (1, 9999):
        time = datetime.datetime(year, 1, 1, tzinfo=datetime.UTC)
        segment.points.append(gpxpy.gpx.GPXTrackPoint(45.0, 14.0, time=time))
    gpx = gpxpy.gpx.GPX()
    gpx.tracks.append(gpxpy.gpx.GPXTrack())
    gpx.tracks[0].segments.append(segment)
    (tmp_path / "t.gpx").write_text(gpx.to_xml())
    result = invoke("cycles", "import", tmp_path / "t.gpx", "-o", tmp_path / "t.csv")
    assert result.exit_code == 2 and f"at most {MAX_SPAN_S:,.0f} s" in result.stderr
    (tmp_path / "log.csv").write_text("time_s,speed_kmh\n0,10\n1e7,10\n2e7,0\n")
    with pytest.raises(CycleError, match="row 4: 2e"):
        read_track(tmp_path / "log.csv")


def test_the_import_never_writes_over_its_input(tmp_path, monkeypatch):
    """`evsim cycles import drive.csv` writes drive-cycle.csv (main: it defaulted to drive.csv
    itself, and with --force replaced the user's log); an output that is the input is refused
    even with --force, and so is one that is not a regular file."""
    monkeypatch.chdir(tmp_path)
    barometric_log(tmp_path / "drive.csv")
    raw = (tmp_path / "drive.csv").read_text()
    assert invoke("cycles", "import", "drive.csv").exit_code == 0
    assert (tmp_path / "drive-cycle.csv").is_file()
    refused = invoke("cycles", "import", "drive.csv", "-o", "./drive.csv", "--force")
    assert refused.exit_code == 2 and "is the input itself" in refused.stderr
    assert (tmp_path / "drive.csv").read_text() == raw
    (tmp_path / "folder.csv").mkdir()
    refused = invoke("cycles", "import", "drive.csv", "-o", "folder.csv", "--force")
    assert refused.exit_code == 2 and "not a regular file" in refused.stderr
