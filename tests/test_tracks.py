"""GPS tracks as cycles (`evsim cycles import`), and cycles given by their elevation: the
potential energy of a route is booked as m g times the height gained, in both engines."""

from __future__ import annotations

import json

import gpxpy
import gpxpy.gpx
import numpy as np
import pytest

from evcli import units
from evcli.engine.assembly import assemble
from evcli.engine.simulation import cycle_grid
from evcli.errors import CycleError
from evcli.inputs.cycles import load_cycle_csv
from evcli.inputs.tracks import EARTH_RADIUS_M, read_track, track_to_cycle
from tests.conftest import FOCUS_YAML, REPO, invoke, run_one

FIXTURE = REPO / "tests" / "fixtures" / "gpx" / "around-visnjan-with-car.gpx"
G_MPS2 = 9.80665
M_PER_DEG = EARTH_RADIUS_M * np.pi / 180.0  # along a meridian


def gpx_track(path, north_m, elevation_m, time_s) -> None:
    """A GPX file of points ``north_m`` north of (45 N, 14 E), at ``elevation_m``, ``time_s``."""
    import datetime

    start = datetime.datetime(2026, 1, 1, tzinfo=datetime.UTC)
    segment = gpxpy.gpx.GPXTrackSegment()
    for north, height, t in zip(north_m, elevation_m, time_s, strict=True):
        point = gpxpy.gpx.GPXTrackPoint(
            45.0 + north / M_PER_DEG, 14.0, elevation=height, time=start + datetime.timedelta(seconds=float(t))
        )
        segment.points.append(point)
    gpx = gpxpy.gpx.GPX()
    track = gpxpy.gpx.GPXTrack()
    track.segments.append(segment)
    gpx.tracks.append(track)
    path.write_text(gpx.to_xml())


def climb_of_100_m():
    """10 m/s due north for 3 km: flat 500 m, 100 m up over 2 km (5 %), flat 500 m."""
    time_s = np.arange(0.0, 301.0)
    north_m = 10.0 * time_s
    elevation_m = 200.0 + np.clip((north_m - 500.0) / 2000.0, 0.0, 1.0) * 100.0
    return north_m, elevation_m, time_s


def round_trip():
    """1 km north over a 30 m hill, a 20 s stop, and back: starts and ends at 200 m; the heights
    carry a deterministic scatter of +-3 m (as GPS heights do) but the first and last points."""
    out_s = np.arange(0.0, 101.0)
    north_out = 10.0 * out_s
    hill = 200.0 + 30.0 * np.sin(np.pi * north_out / 1000.0) ** 2
    north_m = np.concatenate((north_out, np.full(20, 1000.0), north_out[::-1][1:]))
    elevation_m = np.concatenate((hill, np.full(20, hill[-1]), hill[::-1][1:]))
    scatter = 3.0 * np.sin(np.arange(len(elevation_m)) * 2.1)
    scatter[0] = scatter[-1] = 0.0
    time_s = np.arange(len(north_m), dtype=float)
    return north_m, elevation_m + scatter, time_s


def grade_work_bound_kwh(spec, cycle, trace) -> float:
    """How far the forward engine's grade work may be from m g dh: it reads the grade where each
    step starts, so a step that crosses from one stretch of road to the next books at most its
    distance times the change of sin(angle) there; over the drive, at most the longest step times
    the total change of sin(angle) along the road, times m g."""
    _, _, dt_s = assemble([spec])
    grade = cycle_grid("forward", cycle, dt_s).step_grade_frac
    sine = grade / np.sqrt(1.0 + grade**2)
    longest_step_m = float(np.max(np.diff(trace["distance_m"])))
    return spec.body.mass_kg * G_MPS2 * longest_step_m * float(np.abs(np.diff(sine)).sum()) / 3.6e6


@pytest.mark.parametrize("method", ["backward", "forward"])
def test_a_climb_of_100_m_books_m_g_100_m(tmp_path, focus, method):
    """The must-show: a straight climb of 100 m at a constant 10 m/s books m g 100 m of grade
    work: backward exactly (each step's grade is its rise over its distance), forward within the
    bound of grade_work_bound_kwh."""
    gpx_track(tmp_path / "climb.gpx", *climb_of_100_m())
    cycle = track_to_cycle(read_track(tmp_path / "climb.gpx"), "climb").cycle
    assert cycle.elevation_m[0] == pytest.approx(200.0) and cycle.elevation_m[-1] == pytest.approx(300.0)
    summary, trace = run_one(focus, cycle, method)
    expected_kwh = focus.body.mass_kg * G_MPS2 * 100.0 / 3.6e6
    if method == "backward":
        assert summary["grade_work_kwh"] == pytest.approx(expected_kwh, rel=1e-9)
    else:
        assert abs(summary["grade_work_kwh"] - expected_kwh) <= grade_work_bound_kwh(focus, cycle, trace)
        # 1 m steps over a road whose sin(angle) rises by 0.05 and falls by 0.05: m g 0.1 m, 0.1 %
        assert grade_work_bound_kwh(focus, cycle, trace) < 1.1e-3 * expected_kwh


@pytest.mark.parametrize("method", ["backward", "forward"])
def test_a_round_trip_nets_no_potential_energy(tmp_path, focus, method):
    """Out over a hill and back to the start's height: the net grade work is zero, to rounding
    backward, within the step bound forward; and the climb (the work against the grade going up)
    is not zero: the hill was booked, then given back."""
    gpx_track(tmp_path / "trip.gpx", *round_trip())
    imported = track_to_cycle(read_track(tmp_path / "trip.gpx"), "trip")
    cycle = imported.cycle
    assert cycle.elevation_m[-1] == pytest.approx(cycle.elevation_m[0], abs=1e-9)
    assert imported.stops == 1
    summary, trace = run_one(focus, cycle, method)
    hill_kwh = focus.body.mass_kg * G_MPS2 * 30.0 / 3.6e6
    if method == "backward":
        assert abs(summary["grade_work_kwh"]) < 1e-9 * hill_kwh
    else:
        assert abs(summary["grade_work_kwh"]) <= grade_work_bound_kwh(focus, cycle, trace)
    up = trace["grade_force_n"] > 0
    climb_kwh = float(np.sum(trace["grade_force_n"][up] * np.gradient(trace["distance_m"])[up])) / 3.6e6
    assert climb_kwh > 0.5 * hill_kwh


def test_a_csv_log_gives_the_cycle_the_gpx_gives(tmp_path):
    north_m, elevation_m, time_s = climb_of_100_m()
    gpx_track(tmp_path / "climb.gpx", north_m, elevation_m, time_s)
    rows = [
        f"{t:g},{45.0 + n / M_PER_DEG:.10f},14.0,{h:g}" for n, h, t in zip(north_m, elevation_m, time_s, strict=True)
    ]
    (tmp_path / "climb.csv").write_text("time_s,latitude_deg,longitude_deg,elevation_m\n" + "\n".join(rows) + "\n")
    from_gpx = track_to_cycle(read_track(tmp_path / "climb.gpx"), "a").cycle
    from_csv = track_to_cycle(read_track(tmp_path / "climb.csv"), "a").cycle
    np.testing.assert_allclose(from_csv.speed_mps, from_gpx.speed_mps, rtol=1e-6)
    # the two files round the positions differently (by less than a millimetre)
    np.testing.assert_allclose(from_csv.elevation_m, from_gpx.elevation_m, atol=1e-3)
    np.testing.assert_allclose(from_gpx.speed_mps, 10.0, rtol=1e-6)  # 10 m/s by the positions


def test_a_logged_speed_is_used_and_a_gap_is_reported(tmp_path):
    time_s = np.concatenate((np.arange(0.0, 50.0), np.arange(70.0, 120.0)))  # 49 s, then 70 s: 21 s apart
    rows = [f"{t:g},{45.0 + 8.0 * t / M_PER_DEG:.10f},14.0,28.8" for t in time_s]
    (tmp_path / "log.csv").write_text("time_s,latitude_deg,longitude_deg,speed_kmh\n" + "\n".join(rows) + "\n")
    imported = track_to_cycle(read_track(tmp_path / "log.csv"), "log")
    np.testing.assert_allclose(imported.cycle.speed_mps, 8.0)  # the logged 28.8 km/h, not the positions'
    assert imported.gaps == 1 and imported.longest_gap_s == 21.0
    assert imported.cycle.elevation_m is None and any("flat" in n for n in imported.notes)


def test_the_real_track_imports_and_runs(tmp_path):
    """The real fixture: imported with its summary (its length within 0.5 % of gpxpy's own
    measure of it), written as a cycle CSV, and driven by `evsim run`; the backward grade work
    is m g times the height between its start and end, read back from the CSV."""
    out = tmp_path / "visnjan.csv"
    result = invoke("cycles", "import", FIXTURE, "-o", out)
    assert result.exit_code == 0, result.output
    assert "points read" in result.stdout and "104" in result.stdout
    imported = track_to_cycle(read_track(FIXTURE), "visnjan")
    gpx_m = gpxpy.parse(FIXTURE.read_text()).length_2d()
    assert imported.track_distance_m == pytest.approx(gpx_m, rel=5e-3)
    assert imported.gaps > 0 and imported.stops > 0
    run = invoke("run", FOCUS_YAML, "--cycle", out, "-o", tmp_path / "run", "--allow-invalid")
    assert run.exit_code == 0, run.output
    cycle = load_cycle_csv(out)
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())["methods"]["backward"]
    mass_kg = 1700.0  # configs/focus.yaml
    expected_kwh = mass_kg * G_MPS2 * (cycle.elevation_m[-1] - cycle.elevation_m[0]) / 3.6e6
    assert summary["grade_work_kwh"] == pytest.approx(expected_kwh, rel=1e-6)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("<gpx", "not a readable GPX file"),
        (
            '<?xml version="1.0"?><gpx version="1.1" creator="t"><trk><trkseg><trkpt lat="45" lon="14"></trkpt>'
            '<trkpt lat="45.001" lon="14"></trkpt></trkseg></trk></gpx>',
            "track point 1 has no <time>",
        ),
        ('<?xml version="1.0"?><gpx version="1.1" creator="t"><rte><rtept lat="45" lon="14"/></rte></gpx>', "a route"),
    ],
)
def test_a_bad_gpx_is_one_line_naming_it(tmp_path, text, message):
    (tmp_path / "bad.gpx").write_text(text)
    result = invoke("cycles", "import", tmp_path / "bad.gpx", "-o", tmp_path / "x.csv")
    assert result.exit_code == 2
    assert result.stderr.count("\n") == 1 and "bad.gpx" in result.stderr and message in result.stderr
    assert not (tmp_path / "x.csv").exists()


@pytest.mark.parametrize(
    ("body", "message"),
    [
        ("time_s,latitude_deg,longitude_deg\n0,45,14\n1,95,14\n", "row 3: latitude 95"),
        ("time_s,latitude_deg,longitude_deg\n0,45,14\n5,45.001,14\n3,45.002,14\n", "row 4: its time is"),
        ("time_s,lat,longitude_deg\n0,45,14\n1,45,14\n", "unknown column 'lat'"),
        ("time_s,longitude_deg\n0,14\n1,14\n", "missing column 'latitude_deg'"),
    ],
)
def test_a_bad_log_is_one_line_naming_the_row(tmp_path, body, message):
    (tmp_path / "log.csv").write_text(body)
    with pytest.raises(CycleError, match=message):
        read_track(tmp_path / "log.csv")


def test_import_does_not_replace_a_file_without_force(tmp_path):
    gpx_track(tmp_path / "climb.gpx", *climb_of_100_m())
    (tmp_path / "climb.csv").write_text("mine\n")
    result = invoke("cycles", "import", tmp_path / "climb.gpx", "-o", tmp_path / "climb.csv")
    assert result.exit_code == 2 and "--force" in result.stderr
    assert (tmp_path / "climb.csv").read_text() == "mine\n"
    assert invoke("cycles", "import", tmp_path / "climb.gpx", "-o", tmp_path / "climb.csv", "--force").exit_code == 0
    assert load_cycle_csv(tmp_path / "climb.csv").elevation_m[-1] == pytest.approx(300.0)


def test_an_elevation_cycle_csv(tmp_path, focus):
    """A cycle CSV with elevation_m: the grade follows, and the backward grade work is m g dh;
    grade_pct and elevation_m together are refused, as is a height that changes at a standstill."""
    (tmp_path / "c.csv").write_text("time_s,speed_mps,elevation_m\n0,10,0\n1,10,1\n2,10,2\n3,10,1.5\n")
    cycle = load_cycle_csv(tmp_path / "c.csv")
    summary, _ = run_one(focus, cycle, "backward")
    assert summary["grade_work_kwh"] == pytest.approx(focus.body.mass_kg * G_MPS2 * 1.5 / 3.6e6, rel=1e-9)
    (tmp_path / "both.csv").write_text("time_s,speed_mps,grade_pct,elevation_m\n0,10,0,0\n1,10,0,0\n")
    with pytest.raises(CycleError, match="not both"):
        load_cycle_csv(tmp_path / "both.csv")
    (tmp_path / "still.csv").write_text("time_s,speed_mps,elevation_m\n0,0,0\n1,0,2\n")
    with pytest.raises(CycleError, match=r"row 3: elevation_m changes by 2 m over 0 m of road"):
        load_cycle_csv(tmp_path / "still.csv")


def test_an_aux_power_column_adds_to_the_configs(tmp_path, focus):
    """aux_power_w in the cycle: the auxiliaries' energy is the config's constant over the
    drive plus the column's trapezoidal integral, in both engines."""
    (tmp_path / "a.csv").write_text("time_s,speed_mps,aux_power_w\n0,0,0\n100,10,1000\n200,10,3000\n300,0,0\n")
    cycle = load_cycle_csv(tmp_path / "a.csv")
    column_j = float(np.trapezoid(cycle.aux_power_w, cycle.time_s))
    for method in ("backward", "forward"):
        summary, _ = run_one(focus, cycle, method)
        expected_kwh = (focus.auxiliaries.power_w * 300.0 + column_j) / 3.6e6
        assert summary["aux_energy_kwh"] == pytest.approx(expected_kwh, rel=1e-9), method
        assert abs(summary["ledger_residual_pct"]) < 1e-6


def test_units_of_the_import_summary():
    imported = track_to_cycle(read_track(FIXTURE), "visnjan")
    rows = dict(imported.summary_rows())
    assert rows["duration"] == "514 s"
    km = imported.cycle.distance_m / units.M_PER_KM
    assert f"{km:.3f} km" in rows["distance (track, cycle)"]


def test_a_track_that_never_moves_is_a_standstill_cycle(tmp_path):
    """A log of a parked car: GPS drift below the stop speed, heights wandering: the cycle stands
    still at its first height (no climb at a standstill), and runs."""
    time_s = np.arange(0.0, 60.0)
    rows = [f"{t:g},{45.0 + 0.2 * np.sin(t) / M_PER_DEG:.10f},14.0,{300.0 + 2.0 * np.sin(t / 3.0):.3f}" for t in time_s]
    (tmp_path / "parked.csv").write_text("time_s,latitude_deg,longitude_deg,elevation_m\n" + "\n".join(rows) + "\n")
    imported = track_to_cycle(read_track(tmp_path / "parked.csv"), "parked")
    assert np.all(imported.cycle.speed_mps == 0.0)
    assert np.all(imported.cycle.elevation_m == 300.0)
    assert imported.stops == 1
