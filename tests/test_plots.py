"""Figures: every expected PNG is there and sensible, and drawing them changes no number."""

from __future__ import annotations

import struct

import pytest

from evcli.outputs import figures as plots
from evcli.outputs.figures import RUN_FIGURES
from tests.conftest import FOCUS_YAML, REPO, focus_sweep, invoke

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def png_size(data: bytes) -> tuple[int, int]:
    """(width, height) from a PNG's IHDR chunk."""
    assert data[:8] == PNG_MAGIC and data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def _check_png(path):
    data = path.read_bytes()
    width, height = png_size(data)
    assert 800 <= width <= 2000 and 300 <= height <= 1200, (path.name, width, height)
    assert 10_000 < len(data) < 1_000_000, (path.name, len(data))


def test_run_writes_every_figure_and_embeds_it(tmp_path):
    out = tmp_path / "run"
    assert invoke("run", FOCUS_YAML, "--cycle", "udds", "--out", out, "--plots").exit_code == 0
    report = (out / "report.md").read_text()
    for name in RUN_FIGURES:
        _check_png(out / name)
        assert f"]({name})" in report
    assert sorted(p.name for p in out.glob("*.png")) == sorted(RUN_FIGURES)  # no measured drive: no more


def test_plotting_changes_no_number_and_is_repeatable(tmp_path):
    plain, drawn, again = tmp_path / "plain", tmp_path / "drawn", tmp_path / "again"
    assert invoke("run", FOCUS_YAML, "--cycle", "nedc", "--out", plain).exit_code == 0
    assert invoke("run", FOCUS_YAML, "--cycle", "nedc", "--out", drawn, "--plots").exit_code == 0
    assert invoke("run", FOCUS_YAML, "--cycle", "nedc", "--out", again, "--plots").exit_code == 0
    for name in ("forward.csv", "backward.csv", "summary.json"):
        assert (plain / name).read_bytes() == (drawn / name).read_bytes(), name
    with_figures = (drawn / "report.md").read_text()
    assert with_figures.split("## Figures")[0].rstrip() == (plain / "report.md").read_text().rstrip()
    for name in RUN_FIGURES:
        assert (drawn / name).read_bytes() == (again / name).read_bytes(), name


def test_batch_and_sweep_figures(tmp_path):
    configs = [REPO / "configs" / "focus.yaml", REPO / "configs" / "leaf2013.yaml"]
    batch = tmp_path / "batch"
    result = invoke("batch", *configs, "--cycles", "ece15,eudc", "--out", batch, "--method", "backward", "--plots")
    assert result.exit_code == 0, result.output
    _check_png(batch / "consumption.png")
    assert "](consumption.png)" in (batch / "summary.md").read_text()
    # each run's figures, drawn by whichever batch process was free, are `evsim run`'s
    single = tmp_path / "single"
    assert (
        invoke("run", configs[1], "--cycle", "eudc", "--method", "backward", "--out", single, "--plots").exit_code == 0
    )
    for name in RUN_FIGURES:
        assert (batch / "leaf2013-eudc" / name).read_bytes() == (single / name).read_bytes(), name
        assert f"]({name})" in (batch / "leaf2013-eudc" / "report.md").read_text()
    sweep = tmp_path / "sweep"
    varies = ("body.mass_kg=1400:2000:4", "battery.capacity_kwh=18,23")
    result = invoke(*focus_sweep(*varies), "--out", sweep, "--plots")
    assert result.exit_code == 0, result.output
    for name in ("sweep_body_mass_kg.png", "sweep_battery_capacity_kwh.png"):
        _check_png(sweep / name)
        assert f"]({name})" in (sweep / "sweep.md").read_text()


def test_the_energy_figure_s_parts_add_up_to_the_battery_s_net_energy(focus):
    """The waterfall stacks the ledger's parts from the wheels to the battery: their sum is the
    battery's net energy (its SOC drop) to within the ledger's residual, for both methods."""
    from evcli.inputs.cycles import resolve_cycle
    from evcli.studies.run import run_vehicle

    outcome = run_vehicle(focus, "focus", resolve_cycle("udds"), ("backward", "forward"), "compiled")
    for method in ("backward", "forward"):
        s = outcome.summary(method)
        parts = sum(s[key] for key, _ in plots.ENERGY_PARTS)
        assert parts + s["ledger_residual_kwh"] == pytest.approx(s["net_battery_energy_kwh"], rel=1e-12)
        assert abs(s["ledger_residual_kwh"]) < 1e-9 * s["net_battery_energy_kwh"]


@pytest.mark.parametrize(
    ("path", "label"),
    [
        ("body.mass_kg", "body: mass [kg]"),
        ("battery.capacity_kwh", "battery: capacity [kWh]"),
        ("road_load.air_density_kg_m3", "road load: air density [kg/m^3]"),
        ("road_load.drag_coefficient", "road load: drag coefficient"),
        ("motor.copper_loss_coeff_w_per_nm2", "motor: copper loss coeff w per nm2"),  # a compound unit stays
    ],
)
def test_a_sweep_axis_is_named_by_its_field_and_unit(path, label):
    assert plots.axis_label(path) == label
