"""Logged drives of a real car beside the simulation: the vehicle-log reader (TU Munich's format and
plain CSV, gzip, the current's sign), the measured energy, the comparison by speed band, and a
simulated drive fed back as a measured one. Every log here is written by the test itself."""

from __future__ import annotations

import gzip
import json

import numpy as np
import pytest

from evcli.errors import CycleError
from evcli.inputs.cycles import load_cycle_csv
from evcli.inputs.drive_logs import drive_to_cycle, import_log, parse_choice, read_drive_log
from evcli.studies.measured import SPEED_BANDS_KMH, band_of_intervals
from evcli.studies.run import run_vehicle
from tests.conftest import FOCUS_YAML, invoke

# TU Munich's header as the dataset spells it: stray spaces, a mismatched bracket, degree signs
TUM_HEADER = ("Time [s];Velocity [km/h];Elevation [m];Throttle [%];Regenerative Braking Signal ;Battery Voltage [V];"
              "Battery Current [A];Battery Temperature [°C];max. Battery Temperature [°C];SoC [%];displayed SoC [%];"
              "max. SoC [%);Heating Power CAN [kW];AirCon Power [kW];Ambient Temperature [°C]")  # fmt: skip


def speed_profile_kmh(time_s: np.ndarray) -> np.ndarray:
    """Rest, a climb to 100 km/h through every band, a cruise, a stop, rest: whole km/h at 1 s."""
    v = np.interp(time_s, [0, 10, 60, 110, 150, 160], [0, 0, 100, 100, 0, 0])
    return np.where(v < 4.0, 0.0, v)  # no creep below the import's stop speed (3.6 km/h)


def tum_log(path, rate_hz: float = 10.0, duration_s: float = 160.0, discharge_negative: bool = True,
            heater_kw: float = 1.5, gz: bool = False) -> None:  # fmt: skip
    """A drive in TU Munich's format (Latin-1, ';'), the current counted as the dataset counts it
    (discharge negative) or the other way round; the last two rows with empty trailing fields."""
    time_s = np.round(np.arange(0.0, duration_s + 1e-9, 1.0 / rate_hz), 6)
    speed_kmh = speed_profile_kmh(time_s)
    acceleration = np.gradient(speed_kmh / 3.6, time_s)
    current_a = 15.0 + 150.0 * np.maximum(acceleration, 0.0) + 0.5 * speed_kmh  # discharge positive
    current_a = -current_a if discharge_negative else current_a
    rows = []
    for i, t in enumerate(time_s):
        soc = 80.0 - 0.01 * t
        rows.append(f"{t:g};{speed_kmh[i]:g};500;0;0;380.5;{current_a[i]:.4f};21;22;{soc:.3f};90;92;{heater_kw:g};"
                    "0.25;-2.5")  # fmt: skip
    rows[-2] = f"{time_s[-1] + 0.1:g};;;;;;;;;;;;;;"  # a row at the end without a time or a speed
    rows[-1] = ";;;;;;;;;;;;;;"
    data = ("\n".join([TUM_HEADER, *rows]) + "\n").encode("latin-1")
    path.write_bytes(gzip.compress(data) if gz else data)


def test_a_tu_munich_log_is_read_by_name_in_latin_1(tmp_path):
    """Columns are found by name whatever the spaces and brackets; the current is turned to
    discharge positive, decided from the drive; the ends without a time or a speed are trimmed."""
    log_path = tmp_path / "TripX01.csv"
    tum_log(log_path)
    log = read_drive_log(log_path)
    assert log.columns == {
        "time": "Time [s]", "speed": "Velocity [km/h]", "height": "Elevation [m]", "voltage": "Battery Voltage [V]",
        "current": "Battery Current [A]", "battery_temperature": "Battery Temperature [°C]", "soc": "SoC [%]",
        "heater": "Heating Power CAN [kW]", "aircon": "AirCon Power [kW]", "ambient": "Ambient Temperature [°C]",
    }  # fmt: skip
    assert "discharge negative in the log (decided: the median current while accelerating" in log.sign_rule
    assert np.all(log.channels["current"] > 0)  # every sample of this drive discharges
    assert log.channels["heater"][0] == 1500.0 and log.channels["ambient"][0] == -2.5
    assert len(log.time_s) == 1599  # 1,601 rows of 0.1 s, the last two without a time or a speed
    assert any("2 row(s) at the ends without a time or a speed trimmed" in note for note in log.notes)
    assert any("5 column(s) of no channel evsim reads ignored" in note for note in log.notes)


@pytest.mark.parametrize("given", ["auto", "positive"])
def test_the_current_sign_is_decided_or_given(tmp_path, given):
    """A log counting discharge positive is read as it is, whether decided or given; given
    wrong, every sample of the drive reads as a charge."""
    log_path = tmp_path / "trip.csv"
    tum_log(log_path, discharge_negative=False)
    assert np.all(read_drive_log(log_path, discharge_current=given).channels["current"] > 0)
    assert np.all(read_drive_log(log_path, discharge_current="negative").channels["current"] < 0)


def test_a_gzipped_log_reads_as_the_same_drive(tmp_path):
    tum_log(tmp_path / "a.csv")
    tum_log(tmp_path / "b.csv.gz", gz=True)
    plain, zipped = import_log(tmp_path / "a.csv", "a"), import_log(tmp_path / "b.csv.gz", "a")
    assert plain.cycle.content_hash() == zipped.cycle.content_hash()


def test_a_plain_csv_with_its_columns_named_by_options(tmp_path, monkeypatch):
    """A logger's own names, mapped by options with their units; the cycle written carries the
    measurements and the choices in its header."""
    monkeypatch.chdir(tmp_path)
    time_s = np.arange(0.0, 61.0)
    speed_mps = np.interp(time_s, [0, 5, 30, 55, 60], [0, 0, 20, 0, 0])
    lines = ["t,v,U,I,q,pump"] + [
        f"{t:g},{v:g},400,{-20 - v:g},{70 - t / 100:g},0.3" for t, v in zip(time_s, speed_mps, strict=True)
    ]
    (tmp_path / "logger.csv").write_text("\n".join(lines) + "\n")
    result = invoke("cycles", "import", "logger.csv", "--time", "t:s", "--speed", "v:m/s", "--voltage", "U:V",
                    "--current", "I:A", "--soc", "q:%", "--aux", "pump:kW")  # fmt: skip
    assert result.exit_code == 0, result.stderr
    cycle = load_cycle_csv(tmp_path / "logger-cycle.csv")
    assert np.allclose(cycle.aux_power_w, 300.0)
    assert cycle.measured["measured_current_a"] == pytest.approx(20.0 + speed_mps, abs=1e-9)  # discharge positive
    text = (tmp_path / "logger-cycle.csv").read_text()
    assert "# aux_power_w: aux_1 (pump)" in text and "# battery current: discharge negative in the log" in text


def test_the_measured_energy_is_the_integral_of_v_i(tmp_path):
    """10 kW for 100 s at 10 Hz (400 V, 25 A) is 1 MJ, 0.2778 kWh; the cycle's running energy at
    each second is the integral up to it."""
    time_s = np.round(np.arange(0.0, 100.0 + 1e-9, 0.1), 6)
    lines = ["time_s,speed_kmh,battery_voltage_v,battery_current_a"]
    lines += [f"{t:g},{50 if 5 <= t <= 95 else 0},400,25" for t in time_s]
    (tmp_path / "log.csv").write_text("\n".join(lines) + "\n")
    drive = import_log(tmp_path / "log.csv", "log", discharge_current="positive")
    energy_j = drive.cycle.measured["measured_energy_j"]
    assert energy_j[-1] == pytest.approx(1.0e6, rel=1e-12)
    assert energy_j[-1] / 3.6e6 == pytest.approx(0.2778, abs=5e-5)
    assert np.diff(energy_j) == pytest.approx(np.full(100, 1.0e4), rel=1e-9)  # 10 kW over each second


def test_an_empty_cell_inside_is_read_between_and_a_bad_one_refused(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    lines = ["time_s,speed_kmh,battery_voltage_v,battery_current_a,soc_pct"]
    lines += [f"{t},{20 if 3 <= t <= 17 else 0},400,{30 if 3 <= t <= 17 else 2},{80 - t * 0.1:g}" for t in range(21)]
    lines[6] = "5,20,400,30,"  # an SOC missing
    (tmp_path / "log.csv").write_text("\n".join(lines) + "\n")
    drive = import_log(tmp_path / "log.csv", "log")
    assert drive.cycle.measured["measured_soc_pct"][5] == pytest.approx(79.5)
    assert any("'soc_pct' is empty in 1 row(s) (the first: row 7)" in note for note in drive.cycle.notes)
    lines[6] = "5,20,400,thirty,79.5"
    (tmp_path / "log.csv").write_text("\n".join(lines) + "\n")
    result = invoke("cycles", "import", "log.csv")
    assert result.exit_code == 2 and "Traceback" not in result.stderr
    assert result.stderr.strip().splitlines()[-1] == ("evsim: error: log.csv: row 7: battery_current_a: expected a "
                                                      "finite number (got 'thirty')")  # fmt: skip
    lines.insert(3, "# a comment: rows are named by their line in the file")
    (tmp_path / "log.csv").write_text("\n".join(lines) + "\n")
    assert "log.csv: row 8: battery_current_a" in invoke("cycles", "import", "log.csv").stderr
    (tmp_path / "broken.csv.gz").write_bytes(b"\x1f\x8b\x08\x00not gzip at all")
    result = invoke("cycles", "import", "broken.csv.gz")
    assert result.exit_code == 2 and "broken.csv.gz: not a readable gzip file" in result.stderr
    (tmp_path / "nospeed.csv").write_text("time_s,battery_voltage_v\n0,400\n1,400\n2,400\n")
    result = invoke("cycles", "import", "nospeed.csv")
    assert result.exit_code == 2 and "no speed column found" in result.stderr


def test_a_load_reading_more_than_the_battery_at_rest_is_left_out(tmp_path):
    """A heater channel reading 5 kW while the car stands and the battery delivers 6 kW less
    than that is faulty: left out, and said; one it can hold stays in."""
    tum_log(tmp_path / "faulty.csv", heater_kw=15.0)  # at rest the battery delivers 380.5 V x 15 A = 5.7 kW
    tum_log(tmp_path / "fine.csv", heater_kw=1.5)
    faulty, fine = import_log(tmp_path / "faulty.csv", "f"), import_log(tmp_path / "fine.csv", "g")
    assert faulty.aux_from == ("aircon",) and faulty.left_out == ("heater",)
    assert any("a faulty channel, left out of aux_power_w" in note for note in faulty.cycle.notes)
    assert fine.aux_from == ("heater", "aircon")
    assert fine.cycle.aux_power_w == pytest.approx(np.full(len(fine.cycle.time_s), 1750.0))


def test_each_interval_is_in_the_band_of_its_mean_speed():
    speed_kmh = np.array([0.0, 0.0, 40.0, 60.0, 100.0, 100.0, 80.0, 0.0])
    names = [SPEED_BANDS_KMH[b][0] for b in band_of_intervals(speed_kmh)]
    assert names == ["standstill", "below 50 km/h", "50-90 km/h", "50-90 km/h", "above 90 km/h", "above 90 km/h",
                     "below 50 km/h"]  # fmt: skip


def self_measured_log(tmp_path, focus):
    """The Focus's backward run over a cycle written out as a vehicle log of its own trace (its
    speed, terminal voltage and current, SOC): (the original cycle, the log's path)."""
    time_s = np.arange(0.0, 161.0)
    lines = ["time_s,speed_kmh"] + [f"{t:g},{v:g}" for t, v in zip(time_s, speed_profile_kmh(time_s), strict=True)]
    (tmp_path / "cycle.csv").write_text("\n".join(lines) + "\n")
    cycle = load_cycle_csv(tmp_path / "cycle.csv")
    trace = run_vehicle(focus, "focus", cycle, ("backward",)).trace("backward")
    rows = ["time_s,speed_kmh,battery_voltage_v,battery_current_a,soc_pct"]
    rows += [",".join(repr(float(x)) for x in (t, v * 3.6, u, i, q)) for t, v, u, i, q in zip(
        trace["time_s"], trace["speed_mps"], trace["battery_voltage_v"], trace["battery_current_a"], trace["soc_pct"],
        strict=True)]  # fmt: skip
    (tmp_path / "self.csv").write_text("\n".join(rows) + "\n")
    return cycle, tmp_path / "self.csv"


def test_a_simulated_drive_fed_back_as_measured_compares_to_itself(tmp_path, focus):
    """Within 1e-9: the terminal energy, over the whole drive and in every band; the SOC drop;
    the terminal voltage. The bands sum to the whole, measured and simulated."""
    cycle, log_path = self_measured_log(tmp_path, focus)
    result = invoke(
        "cycles", "import", log_path, "--discharge-current", "positive", "--out", tmp_path / "self-cycle.csv"
    )
    assert result.exit_code == 0, result.stderr
    imported = load_cycle_csv(tmp_path / "self-cycle.csv")
    assert np.array_equal(imported.speed_mps, cycle.speed_mps)  # the same cycle, number for number
    outcome = run_vehicle(focus, "focus", imported)
    c = outcome.measured
    assert c.simulated_kwh["backward"] == pytest.approx(c.measured_kwh, rel=1e-9)
    assert c.simulated_kwh["backward"] == pytest.approx(outcome.summary("backward")["net_terminal_energy_kwh"],
                                                        rel=1e-9)  # fmt: skip
    for band in c.bands:
        assert band["backward_kwh"] == pytest.approx(band["measured_kwh"], rel=1e-9, abs=1e-12)
    for key in ("measured_kwh", "backward_kwh", "forward_kwh"):
        whole = c.measured_kwh if key == "measured_kwh" else c.simulated_kwh[key.removesuffix("_kwh")]
        assert sum(b[key] for b in c.bands) == pytest.approx(whole, rel=1e-12)
    assert c.soc_drop_pct["backward"] == pytest.approx(c.soc_drop_pct["measured"], rel=1e-9)
    assert c.voltage_rms_error_v["backward"] < 1e-9
    assert {b["band"] for b in c.bands if b["time_s"] > 0} == {name for name, _ in SPEED_BANDS_KMH}


def test_run_and_batch_show_the_measurement(tmp_path, monkeypatch):
    """`evsim run` over an imported drive writes the measured section in report.md and
    summary.json; `evsim batch --drives DIR` imports each log of the folder (a file that is no
    vehicle log skipped, said) and writes a row per drive in measured.csv and summary.md."""
    monkeypatch.chdir(tmp_path)
    drives = tmp_path / "drives"
    drives.mkdir()
    tum_log(drives / "TripX01.csv")
    tum_log(drives / "TripX02.csv.gz", gz=True, heater_kw=0.5)
    (drives / "overview.csv").write_text("Trip,Date\nTripX01,2019-06-25\n")
    assert invoke("cycles", "import", drives / "TripX01.csv").exit_code == 0
    result = invoke("run", FOCUS_YAML, "--cycle", "TripX01-cycle.csv", "--out", "run")
    assert result.exit_code == 0, result.stderr
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert (
        summary["measured"]["terminal_energy_kwh"] > 0
        and "## Measured drive" in (tmp_path / "run/report.md").read_text()
    )
    result = invoke("batch", FOCUS_YAML, "--drives", drives, "--out", "batch")
    assert result.exit_code == 0, result.stderr
    assert "overview.csv: no battery voltage or current column: not a logged drive, skipped" in result.stderr
    measured = (tmp_path / "batch" / "measured.csv").read_text().splitlines()
    assert len(measured) == 3 and measured[1].split(",")[2] == "TripX01"
    run_summary = json.loads((tmp_path / "batch" / "focus-TripX01" / "summary.json").read_text())
    assert run_summary["measured"] == summary["measured"]  # the batch imports a drive as the command does
    assert "TripX (2 drives)" in (tmp_path / "batch" / "summary.md").read_text()


def test_a_run_over_a_measured_drive_draws_its_two_figures(tmp_path):
    """The running energy and the power, measured beside simulated, drawn and embedded; a run
    without a measurement draws neither (tests/test_plots.py: the eight of every run)."""
    from evcli.outputs.figures import MEASURED_FIGURES
    from tests.test_plots import _check_png

    tum_log(tmp_path / "TripX01.csv")
    cycle = tmp_path / "TripX01-cycle.csv"
    assert invoke("cycles", "import", tmp_path / "TripX01.csv", "--out", cycle).exit_code == 0
    assert invoke("run", FOCUS_YAML, "--cycle", cycle, "--out", tmp_path / "run", "--plots").exit_code == 0
    report = (tmp_path / "run" / "report.md").read_text()
    for name, caption in MEASURED_FIGURES.items():
        _check_png(tmp_path / "run" / name)
        assert f"![{caption}]({name})" in report


def test_an_option_naming_no_column_is_refused(tmp_path):
    tum_log(tmp_path / "trip.csv")
    with pytest.raises(CycleError, match=r"--speed 'v': no such column"):
        read_drive_log(tmp_path / "trip.csv", [parse_choice("speed", "v:km/h")])
    log = read_drive_log(tmp_path / "trip.csv")
    assert drive_to_cycle(log, "trip", leave_out=("heater",)).left_out == ("heater",)


def test_the_python_api_loads_a_drive_and_shows_the_measurement(tmp_path):
    """`evcli.load_drive` gives the cycle the import writes; the result's measured table holds
    each band and the whole drive, whose measured energy is the summary's."""
    import evcli

    tum_log(tmp_path / "TripX01.csv")
    cycle = evcli.load_drive(tmp_path / "TripX01.csv")
    result = evcli.simulate("focus", cycle, method="backward")
    table = result.measured
    assert list(table.index) == [*(name for name, _ in SPEED_BANDS_KMH), "whole drive"]
    whole = result.summary_of_measured()
    assert table.loc["whole drive", "measured_kwh"] == pytest.approx(whole["terminal_energy_kwh"], rel=1e-12)
    assert table.loc["whole drive", "backward_kwh"] == pytest.approx(
        whole["methods"]["backward"]["terminal_energy_kwh"], rel=1e-12
    )
    figures = result.summary("backward")
    assert figures["measured_difference_kwh"] == pytest.approx(
        figures["net_terminal_energy_kwh"] - figures["measured_terminal_energy_kwh"], rel=1e-12
    )
    plain = evcli.simulate("focus", "ece15", method="backward")
    assert plain.measured is None and not any(key.startswith("measured_") for key in plain.summary("backward"))


def test_a_logs_measured_ambient_is_the_cycles_own_outside_air(tmp_path, focus):
    """The log's ambient (-2.5 C throughout) becomes the imported cycle's ambient_c, the column the
    thermal kinds take (written to the CSV and read back the same), beside its measured_ambient_c;
    so a lumped pack over the drive gets the temperatures the conditions' -2.5 C give it."""
    from dataclasses import replace

    import evcli
    from tests.conftest import LUMPED_PACK, run_one, variant

    log_path = tmp_path / "TripX02.csv"
    tum_log(log_path)
    cycle = evcli.load_drive(log_path)
    assert np.all(cycle.ambient_c == -2.5) and np.all(cycle.measured["measured_ambient_c"] == -2.5)
    pack = variant(focus, battery_thermal=LUMPED_PACK, conditions={"ambient_c": 20.0, "battery_start_c": -2.5})
    cold = variant(pack, conditions={"ambient_c": -2.5, "battery_start_c": -2.5})
    by_log, _ = run_one(pack, cycle, "backward", keep_traces=False)
    by_conditions, _ = run_one(cold, replace(cycle, ambient_c=None), "backward", keep_traces=False)
    assert by_log["battery_end_c"] == pytest.approx(by_conditions["battery_end_c"], rel=1e-12)
