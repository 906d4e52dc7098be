"""The charger (charger kinds ``constant`` and ``power_table``): every figure from the wall is the
battery's own (DC) figure put back through the charger's efficiency; a config without a charger
gives none (n/a), and its result stays valid."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml

from evcli.inputs.cycles import resolve_cycle
from evcli.inputs.spec import spec_from_mapping
from tests.conftest import invoke, run_one


def _with_charger(spec, charger):
    data = spec.model_dump()
    data["charger"] = charger
    return spec_from_mapping(data, "with a charger")


TABLE = {"kind": "power_table", "power_kw": [3.3, 6.6], "efficiency_pct": [85.0, 90.0]}


@pytest.mark.parametrize(
    ("charger", "efficiency"),
    [
        ({"kind": "constant", "efficiency_pct": 88.0}, 0.88),
        # halfway between 3.3 kW at 85 % and 6.6 kW at 90 %: 87.5 %, by hand
        (
            {"kind": "power_table", "power_kw": [3.3, 6.6], "efficiency_pct": [85.0, 90.0], "charging_power_kw": 4.95},
            0.875,
        ),
        (
            {"kind": "power_table", "power_kw": [3.3, 6.6], "efficiency_pct": [85.0, 90.0], "charging_power_kw": 11.0},
            0.90,
        ),
    ],
)
def test_the_wall_figures_are_the_battery_figures_through_the_charger(focus, charger, efficiency):
    summary, _ = run_one(_with_charger(focus, charger), resolve_cycle("udds"), "backward", keep_traces=False)
    np.testing.assert_allclose(summary["wall_energy_kwh"], summary["net_battery_energy_kwh"] / efficiency, rtol=1e-12)
    for unit in ("kwh_per_100km", "wh_per_mi"):
        wall, dc = summary[f"wall_consumption_{unit}"], summary[f"consumption_{unit}"]
        np.testing.assert_allclose(wall, dc / efficiency, rtol=1e-12)


def test_a_config_without_a_charger_gives_no_wall_figure_and_stays_valid(focus, tmp_path):
    """`charger: null` (a charger left out takes the default: tests/test_spec_sheet.py)."""
    data = focus.model_dump(mode="json")
    data["charger"] = None
    path = tmp_path / "no-charger.yaml"
    path.write_text(yaml.safe_dump(data))
    result = invoke("run", path, "--cycle", "udds", "--out", tmp_path / "out")
    assert result.exit_code == 0, result.output
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    text = json.dumps(summary)
    assert '"wall_consumption_kwh_per_100km": null' in text
    report = (tmp_path / "out" / "report.md").read_text()
    assert "The config gives no charger, so there is no figure from the wall (n/a)." in report


def test_the_bundled_configs_report_both_battery_and_wall_figures(tmp_path):
    from tests.conftest import FOCUS_YAML

    assert invoke("run", FOCUS_YAML, "--cycle", "udds", "--out", tmp_path / "out").exit_code == 0
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    backward = json.dumps(summary)
    assert "wall_consumption_wh_per_mi" in backward and "consumption_wh_per_mi" in backward
    report = (tmp_path / "out" / "report.md").read_text()
    assert "A published label figure (EPA, WLTP) is energy from the wall" in report


def test_a_bad_charger_table_is_one_line(focus, tmp_path):
    data = focus.model_dump(mode="json")
    data["charger"] = {
        "kind": "power_table",
        "power_kw": [3.3, 6.6, 11],
        "efficiency_pct": [85, 90],
        "charging_power_kw": 6,
    }
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    result = invoke("validate", path)
    assert result.exit_code == 2
    assert "charger: efficiency_pct has 2 values; it needs one per power_kw (3)" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
