"""`evsim fit`: least squares over measured drives made by evsim itself from known parameters,
with noise of a stated size; what the data cannot tell apart; the refusals; the fitted config."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import evcli
from evcli.errors import ConfigError
from evcli.inputs.cycles import resolve_cycle
from evcli.inputs.spec import load_spec
from evcli.studies.fit import Target, band_times_s, drive_targets, fit, parse_free
from evcli.studies.run import run_vehicle
from tests.conftest import FOCUS_YAML, invoke

CYCLES = ["ece15", "eudc", "ftp75", "hwfet", "la92", "nedc", "nycc", "udds", "us06", "wltc_class1", "wltc_class2",
          "wltc_class3a", "wltc_class3b"]  # fmt: skip
NOISE = 0.01  # the relative noise put on each "measured" energy (1 sigma)
TRUTH = {"auxiliaries.power_w": 650.0, "road_load.drag_coefficient": 0.30}  # the Focus has 300 W and 0.26


def as_measured(cycle, energy_kwh: float, name: str):
    """A cycle with a measured terminal energy: a running energy ending at ``energy_kwh``."""
    return replace(cycle, name=name, measured={"measured_energy_j": np.linspace(0.0, energy_kwh * 3.6e6,
                                                                                 len(cycle.time_s))})  # fmt: skip


def write_measured_cycle(path, cycle, energy_j) -> None:
    """A cycle CSV with a measured running energy, as `evsim cycles import` writes a vehicle log."""
    columns = zip(cycle.time_s.tolist(), cycle.speed_mps.tolist(), np.asarray(energy_j).tolist(), strict=True)
    lines = ["time_s,speed_mps,measured_energy_j"] + [f"{t!r},{v!r},{e!r}" for t, v, e in columns]
    path.write_text("\n".join(lines) + "\n")


@pytest.fixture(scope="module")
def known_drives():
    """Each bundled cycle driven (backward) by the Focus with TRUTH's auxiliary load and drag, its
    terminal energy times (1 + NOISE x a standard normal draw, seed 7) as what was measured."""
    truth = load_spec(FOCUS_YAML).with_values(TRUTH)
    rng = np.random.default_rng(7)
    drives = []
    for name in CYCLES:
        cycle = resolve_cycle(name)
        energy = run_vehicle(truth, "truth", cycle, ("backward",)).summary("backward")["net_terminal_energy_kwh"]
        drives.append(as_measured(cycle, energy * (1.0 + NOISE * rng.standard_normal()), name))
    return drives


def test_a_fit_recovers_known_parameters_within_its_uncertainty(focus, known_drives):
    """Started from the Focus's own values, trained on 7 drives: each fitted value is within 3 of
    its reported standard uncertainties of the truth; the 6 drives held out then err by the noise
    (their RMS within a factor 1.6 of 1 %: for 6 draws the RMS's relative spread is about 0.3)."""
    free = [parse_free("auxiliaries.power_w=0:2000", focus), parse_free("road_load.drag_coefficient=0.15:0.45", focus)]
    result = fit(
        focus, free, drive_targets(known_drives[::2], "backward"), drive_targets(known_drives[1::2], "backward")
    )
    assert result.converged and result.trustworthy, result.warnings
    for parameter, value, std in zip(free, result.fitted, result.std, strict=True):
        assert abs(value - TRUTH[parameter.path]) < 3.0 * std, (parameter.path, value, std)
        assert std < 0.05 * TRUTH[parameter.path]  # and the uncertainty is a real one, not a shrug
    assert result.rms_pct("training", "before") > 5.0  # the start was far off
    assert NOISE * 100 / 1.6 < result.rms_pct("validation", "after") < NOISE * 100 * 1.6
    assert result.spec.auxiliaries.power_w == pytest.approx(result.fitted[0])


def test_parameters_that_trade_off_are_named(focus, known_drives):
    """A constant motor loss and the auxiliary load both draw a power that hardly depends on the
    drive: the fit says the data cannot tell them apart, and is not trustworthy."""
    free = [parse_free("auxiliaries.power_w=0:2000", focus), parse_free("motor.constant_loss_w=0:2000", focus)]
    result = fit(focus, free, drive_targets(known_drives, "backward"))
    assert not result.trustworthy
    assert any("auxiliaries.power_w" in w and "motor.constant_loss_w" in w for w in result.warnings), result.warnings


def test_a_parameter_at_its_bound_is_said(focus, known_drives):
    free = [parse_free("auxiliaries.power_w=0:400", focus)]  # the truth, 650 W, lies beyond
    result = fit(focus, free, drive_targets(known_drives, "backward"))
    assert result.fitted[0] == pytest.approx(400.0)
    assert any("ended at its upper bound 400" in w for w in result.warnings)


def test_fewer_targets_than_parameters_or_an_overlap_is_refused(focus, known_drives):
    free = [parse_free("auxiliaries.power_w=0:2000", focus), parse_free("road_load.drag_coefficient=0.15:0.45", focus)]
    with pytest.raises(ConfigError, match=r"1 target\(s\) for 2 free parameter\(s\): the fit is underdetermined"):
        fit(focus, free, drive_targets(known_drives[:1], "backward"))
    with pytest.raises(ConfigError, match="is also a training target"):
        fit(focus, free, drive_targets(known_drives[:4], "backward"), drive_targets(known_drives[3:5], "backward"))


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("body.mass_kgs", "--free body.mass_kgs: unknown field 'body.mass_kgs'; did you mean 'body.mass_kg'?"),
        ("name", "--free name: name is not a numeric field"),
        ("auxiliaries.power_w=500:900", "the config's value 300 is outside the bounds"),
        ("auxiliaries.power_w=900:500", "LOW < HIGH"),
        ("auxiliaries.power_w=0", "expected PATH or PATH=LOW:HIGH"),
    ],
)
def test_a_free_parameter_that_cannot_be_fitted_is_refused(focus, text, message):
    with pytest.raises(ConfigError, match=message.replace("(", r"\(").replace("?", r"\?")):
        parse_free(text, focus)


def test_a_published_target_the_config_cannot_produce_is_refused(focus, known_drives):
    free = [parse_free("auxiliaries.power_w=0:2000", focus)]
    target = Target("udds wall", resolve_cycle("udds"), "backward", "no_such_figure", 200.0)
    with pytest.raises(ConfigError, match="'no_such_figure' is not a figure evsim reports"):
        fit(focus, free, [target])
    no_charger = focus.with_values({"charger": None})
    wall = Target("udds wall", resolve_cycle("udds"), "backward", "wall_consumption_wh_per_mi", 200.0)
    with pytest.raises(ConfigError, match="the config gives no wall_consumption_wh_per_mi"):
        fit(no_charger, [parse_free("auxiliaries.power_w=0:2000", no_charger)], [wall])


def test_the_cli_fits_to_published_figures_and_writes_a_config_that_holds_them(tmp_path, focus):
    """Two published figures, made by a Focus with 650 W of auxiliaries: the fit finds 650 W, and
    the fitted YAML is the config's text with that one line changed and commented so."""
    truth = focus.with_values({"auxiliaries.power_w": 650.0})
    rows = ["cycle,method,quantity,value"]
    for name in ("udds", "hwfet"):
        wh_per_mi = run_vehicle(truth, "t", resolve_cycle(name), ("backward",)).summary("backward")[
            "wall_consumption_wh_per_mi"]  # fmt: skip
        rows.append(f"{name},backward,wall_consumption_wh_per_mi,{wh_per_mi!r}")
    (tmp_path / "targets.csv").write_text("\n".join(rows) + "\n")
    out = tmp_path / "fit"
    result = invoke("fit", FOCUS_YAML, "--free", "auxiliaries.power_w=0:2000", "--targets", tmp_path / "targets.csv",
                    "--out", out, "--no-plots")  # fmt: skip
    assert result.exit_code == 0, result.stderr
    fitted = load_spec(out / "focus-fitted.yaml")
    assert fitted.auxiliaries.power_w == pytest.approx(650.0, rel=1e-5)
    original = FOCUS_YAML.read_text().splitlines()
    written = (out / "focus-fitted.yaml").read_text().splitlines()
    changed = [line for line in written[1:] if line not in original]
    assert changed[0] == "name: Ford Focus Electric 2013 (calibrated)" and len(changed) == 2
    assert changed[1].startswith("  power_w: 650  # fitted to targets.csv, validated on nothing, 20")
    assert "auxiliaries.power_w" in (out / "fit.md").read_text()


def test_the_python_api_fits_and_cross_validates(focus, known_drives):
    result = evcli.fit(focus, {"auxiliaries.power_w": (0, 2000)}, drives=known_drives[:6], folds=3)
    table = result.to_pandas()
    assert table.loc["auxiliaries.power_w", "start"] == 300.0
    assert len(result.folds) == 3 and all(len(f["held_out"]) == 2 for f in result.folds)
    spread = np.std([f["fitted"][0] for f in result.folds])
    # a fold fits 4 of the 6 drives: its uncertainty is about sqrt(6 / 4) times the whole fit's, and
    # the folds' values spread within 3 of those
    assert spread < 3.0 * np.sqrt(6 / 4) * result.std[0]


def test_the_cli_fits_to_a_folder_of_drives_and_reports_on_another(tmp_path, focus):
    """Imported drives (cycle CSVs with their measured energy) in two folders: the fit to one finds
    the 650 W they were made with, reports on the other, draws its figure; a free path that is no
    field is one line, exit 2."""
    truth = focus.with_values({"auxiliaries.power_w": 650.0})
    for folder, names in (("train", ("ece15", "eudc")), ("check", ("nycc",))):
        (tmp_path / folder).mkdir()
        for name in names:
            cycle = resolve_cycle(name)
            energy_kwh = run_vehicle(truth, "t", cycle, ("backward",)).summary("backward")["net_terminal_energy_kwh"]
            ramp_j = np.linspace(0.0, energy_kwh * 3.6e6, len(cycle.time_s))
            write_measured_cycle(tmp_path / folder / f"{name}-cycle.csv", cycle, ramp_j)
    out = tmp_path / "fit"
    result = invoke("fit", FOCUS_YAML, "--free", "auxiliaries.power_w=0:2000", "--drives", tmp_path / "train",
                    "--validate", tmp_path / "check", "--out", out)  # fmt: skip
    assert result.exit_code == 0, result.stderr
    assert load_spec(out / "focus-fitted.yaml").auxiliaries.power_w == pytest.approx(650.0, rel=1e-5)
    report = (out / "fit.md").read_text()
    assert "validated on nycc-cycle (1 targets)" in report and "](fit_errors.png)" in report
    assert (out / "fit_errors.png").stat().st_size > 10_000
    bad = invoke("fit", FOCUS_YAML, "--free", "body.mass", "--drives", tmp_path / "train", "--out", tmp_path / "x")
    assert bad.exit_code == 2 and bad.stderr.strip().splitlines()[-1].startswith("evsim: error: --free body.mass:")
    assert not (tmp_path / "x").exists()


def test_a_fit_that_does_not_converge_is_written_and_marked(tmp_path, focus, known_drives, monkeypatch):
    """Allowed a single evaluation, least squares stops short: the fit says so (exit 1) and still
    writes what it found, marked as not to trust."""
    import json

    import evcli.studies.fit as fitting

    monkeypatch.setattr(fitting, "MAX_EVALUATIONS", 1)
    free = [parse_free("auxiliaries.power_w=0:2000", focus), parse_free("road_load.drag_coefficient=0.15:0.45", focus)]
    result = fit(focus, free, drive_targets(known_drives, "backward"))
    assert not result.converged and not result.trustworthy
    drives = tmp_path / "drives"
    drives.mkdir()
    for cycle in known_drives[:3]:
        write_measured_cycle(drives / f"{cycle.name}-cycle.csv", cycle, cycle.measured["measured_energy_j"])
    out = tmp_path / "fit"
    run = invoke("fit", FOCUS_YAML, "--free", "auxiliaries.power_w=0:2000", "--drives", drives, "--out", out,
                 "--no-plots")  # fmt: skip
    assert run.exit_code == 1 and "fit not to trust as it is: did not converge" in run.stderr
    document = json.loads((out / "fit.json").read_text())
    assert document["converged"] is False and document["trustworthy"] is False
    assert "**Not a fit to trust as it is.**" in (out / "fit.md").read_text()


def test_a_fit_to_each_speed_band_of_real_drives_recovers_them(focus):
    """Drives whose measured running energy is the truth's own trace (no noise): fitted band by
    band (a target for each band a drive has time in, its error relative to the drive's whole
    energy), the auxiliary load and the drag come back to 1e-5."""
    from evcli.studies.measured import simulated_running_j

    truth = focus.with_values(TRUTH)
    drives = []
    for name in ("udds", "hwfet", "us06"):
        cycle = resolve_cycle(name)
        trace = run_vehicle(truth, "truth", cycle, ("backward",)).trace("backward")
        drives.append(replace(cycle, name=name, measured={"measured_energy_j": simulated_running_j(cycle, trace)}))
    targets = drive_targets(drives, "backward", "bands")
    expected = [f"{d.name} {band}" for d in drives for band, seconds in band_times_s(d).items() if seconds > 0]
    assert [t.name for t in targets] == expected and len(expected) >= 9  # 3 drives, up to 4 bands each
    for drive in drives:  # each drive's bands sum to its whole energy
        mine = [t.value for t in targets if t.cycle is drive]
        assert sum(mine) == pytest.approx(drive.measured["measured_energy_j"][-1] / 3.6e6, rel=1e-12)
    free = [parse_free("auxiliaries.power_w=0:2000", focus), parse_free("road_load.drag_coefficient=0.15:0.45", focus)]
    result = fit(focus, free, targets)
    for parameter, value in zip(free, result.fitted, strict=True):
        assert value == pytest.approx(TRUTH[parameter.path], rel=1e-5)
    assert result.rms_pct("training", "after") < 1e-4


def test_a_fit_over_several_vehicles_finds_the_value_they_share(focus):
    """The Focus and the Leaf, each with 650 W of auxiliaries, each a published figure on two cycles
    (made by evsim): one free auxiliary load shared by both targets' vehicles comes back as 650 W."""
    leaf = load_spec(FOCUS_YAML.parent / "leaf2013.yaml")
    targets = []
    for spec in (focus, leaf):
        truth = spec.with_values({"auxiliaries.power_w": 650.0})
        for name in ("udds", "hwfet"):
            value = run_vehicle(truth, "t", resolve_cycle(name), ("backward",)).summary("backward")[
                "net_terminal_energy_kwh"]  # fmt: skip
            targets.append(Target(f"{spec.name} {name}", resolve_cycle(name), "backward", "net_terminal_energy_kwh",
                                  value, spec=spec))  # fmt: skip
    result = fit(focus, [parse_free("auxiliaries.power_w=0:2000", focus)], targets)
    assert result.fitted[0] == pytest.approx(650.0, rel=1e-6)
