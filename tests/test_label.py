"""`evsim label`: label figures from the city and highway runs by the EPA's rules."""

from __future__ import annotations

import json

import pytest

from evcli.inputs.cycles import resolve_cycle
from evcli.inputs.resources import bundled_dir
from evcli.inputs.spec import load_spec
from evcli.studies.label import combined, combined_harmonic, label_of, mpge
from evcli.studies.run import run_vehicle
from tests.conftest import FOCUS_YAML, invoke

CONFIGS = sorted(bundled_dir("configs").glob("*.yaml"))


def test_the_rules_by_hand():
    """MPGe = 33,705 Wh / (Wh/mi); 55/45: 200 and 300 Wh/mi combine to 245 Wh/mi, and their
    MPGe (168.525 and 112.35) combine harmonically to 33,705 / 245 = 137.571... MPGe."""
    assert mpge(200.0) == pytest.approx(168.525)
    assert combined(200.0, 300.0) == pytest.approx(245.0)
    assert combined_harmonic(mpge(200.0), mpge(300.0)) == pytest.approx(33705.0 / 245.0)


@pytest.mark.parametrize("config", CONFIGS, ids=lambda p: p.stem)
def test_label_figures_follow_from_city_and_highway(config):
    """For every bundled config and both engines: the combined figures are the 55/45 rule of the
    city and highway ones (harmonic on MPGe and range, arithmetic on consumption), every MPGe is
    33.705 kWh over its consumption, the adjusted figures are the unadjusted ones over (or times)
    0.7, and the city and highway consumption are those of a single `evsim run`."""
    spec = load_spec(config)
    outcome = label_of(spec, config.stem)
    for method in outcome.methods:
        f = outcome.figures(method)
        city, highway, both = f["city"], f["highway"], f["combined"]
        for section in (city, highway, both):
            assert section["wall_mpge"] == pytest.approx(33705.0 / section["wall_wh_per_mi"], rel=1e-12)
            assert section["adjusted_wall_mpge"] == pytest.approx(0.7 * section["wall_mpge"], rel=1e-12)
            assert section["adjusted_range_km"] == pytest.approx(0.7 * section["range_km"], rel=1e-12)
            assert section["adjusted_wall_kwh_per_100km"] == pytest.approx(
                section["adjusted_wall_wh_per_mi"] / 10.0 / 1.609344, rel=1e-12
            )
        assert both["wall_mpge"] == pytest.approx(
            1.0 / (0.55 / city["wall_mpge"] + 0.45 / highway["wall_mpge"]), rel=1e-12
        )
        assert both["adjusted_wall_mpge"] == pytest.approx(
            1.0 / (0.55 / city["adjusted_wall_mpge"] + 0.45 / highway["adjusted_wall_mpge"]), rel=1e-12
        )
        assert both["range_km"] == pytest.approx(1.0 / (0.55 / city["range_km"] + 0.45 / highway["range_km"]))
        assert both["dc_wh_per_mi"] == pytest.approx(0.55 * city["dc_wh_per_mi"] + 0.45 * highway["dc_wh_per_mi"])
        run = run_vehicle(spec, config.stem, resolve_cycle("udds"), (method,)).summary(method)
        assert city["wall_wh_per_mi"] == run["wall_consumption_wh_per_mi"]
        assert city["dc_wh_per_mi"] == run["consumption_wh_per_mi"]


def test_label_command_writes_json_and_markdown(tmp_path):
    result = invoke("label", FOCUS_YAML, "-o", tmp_path / "l")
    assert result.exit_code == 0, result.output
    assert "Combined 55/45" in result.stdout
    document = json.loads((tmp_path / "l" / "label.json").read_text())
    assert document["schema"] == "evsim.label/1" and document["valid"]
    forward = document["methods"]["forward"]
    assert forward["combined"]["adjusted_wall_mpge"] == pytest.approx(
        33705.0 / forward["combined"]["adjusted_wall_wh_per_mi"]
    )
    assert set(forward) == {"city", "highway", "combined", "wltp"}


def test_a_label_from_an_invalid_run_says_so_and_exits_1(tmp_path):
    """A Focus of 20 kW cannot follow the HWFET: the label is written, marked, and exits 1."""
    weak = tmp_path / "weak.yaml"
    weak.write_text(FOCUS_YAML.read_text().replace("max_power_kw: 107", "max_power_kw: 20"))
    assert "max_power_kw: 20" in weak.read_text()
    result = invoke("label", weak, "-o", tmp_path / "l")
    assert result.exit_code == 1
    assert "not a valid cycle result" in result.stderr
    assert "(not valid)" in (tmp_path / "l" / "label.md").read_text()
    assert json.loads((tmp_path / "l" / "label.json").read_text())["valid"] is False
