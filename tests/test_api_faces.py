"""The Python API does what the command line does: evcli.label, evcli.range_test and
evcli.import_track give the numbers `evsim label`, `evsim range` and `evsim cycles import` write,
and a Result's figures are `evsim run`'s, byte for byte."""

from __future__ import annotations

import json

import numpy as np
import pytest

import evcli
from evcli.outputs.figures import _png
from tests.conftest import FOCUS_YAML, REPO, invoke

GPX = REPO / "tests" / "fixtures" / "gpx" / "around-visnjan-with-car.gpx"
LOG = REPO / "tests" / "fixtures" / "logs" / "focus-udds-log.csv"


def _numbers(document):
    """A JSON document with its floats as they are written (the CLI's file) for comparison."""
    return json.loads(json.dumps(document))


def test_label_gives_what_evsim_label_writes(tmp_path):
    assert invoke("label", FOCUS_YAML, "--out", tmp_path / "label").exit_code == 0
    written = json.loads((tmp_path / "label" / "label.json").read_text())["methods"]
    assert _numbers(evcli.label(evcli.load_spec(FOCUS_YAML))) == written


def test_range_test_gives_what_evsim_range_writes(tmp_path):
    assert invoke("range", FOCUS_YAML, "--cycle", "udds,hwfet", "--full", "--out", tmp_path / "range").exit_code == 0
    written = json.loads((tmp_path / "range" / "range.json").read_text())["methods"]
    api = evcli.range_test(evcli.load_spec(FOCUS_YAML), ["udds", "hwfet"], full=True)
    assert _numbers(api) == written
    assert api["backward"]["range_km"] > 0.0


@pytest.mark.parametrize("source", [GPX, LOG], ids=["gpx", "log"])
def test_import_track_gives_the_cycle_evsim_cycles_import_writes(tmp_path, monkeypatch, source):
    monkeypatch.chdir(tmp_path)
    target = tmp_path / "imported.csv"
    assert invoke("cycles", "import", source, "--out", target, "--smooth-m", "50").exit_code == 0
    from_file = evcli.load_cycle(target)
    from_api = evcli.import_track(source, smooth_m=50.0)
    for column in ("time_s", "speed_mps", "grade_frac", "aux_w"):
        assert np.array_equal(getattr(from_api, column), getattr(from_file, column)), column
    assert from_api.content_hash() == from_file.content_hash()


def test_a_results_figures_are_evsim_runs(tmp_path):
    assert invoke("run", FOCUS_YAML, "--cycle", "ece15", "--out", tmp_path / "run", "--plots").exit_code == 0
    result = evcli.simulate(evcli.load_spec(FOCUS_YAML), "ece15")
    written = result.figures(tmp_path / "api")
    assert sorted(p.name for p in written) == sorted(p.name for p in (tmp_path / "run").glob("*.png"))
    for path in written:
        assert path.read_bytes() == (tmp_path / "run" / path.name).read_bytes(), path.name
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("a user's file")
    with pytest.raises(evcli.EvsimError, match="mine"):
        result.figures(tmp_path / "mine")  # a folder evsim did not write is left as it is
    assert (tmp_path / "mine" / "notes.txt").read_text() == "a user's file"
    assert result.figures(tmp_path / "api", force=True) == written  # written again only when asked
    figure = result.plot("speed")
    assert _png(figure) == (tmp_path / "run" / "speed.png").read_bytes()
    with pytest.raises(evcli.EvsimError, match="plot 'nope': not a figure of this run"):
        result.plot("nope")
