"""The Python API: the README's example runs as written, results equal the command line's,
changes are validated, DataFrames carry units in their column names."""

from __future__ import annotations

import doctest
import json

import numpy as np
import pytest

import evcli
from evcli import api
from tests.conftest import focus_sweep, invoke


def test_the_module_docstring_example():
    assert doctest.testmod(api).failed == 0


def test_simulate_gives_what_evsim_run_writes(tmp_path):
    assert invoke("run", "focus", "--cycle", "ece15", "--out", tmp_path / "run").exit_code == 0
    written = json.loads((tmp_path / "run" / "summary.json").read_text())["methods"]
    result = evcli.simulate(evcli.load_spec("focus"), "ece15")
    for method in ("backward", "forward"):
        for key, value in written[method].items():
            got = result.summary(method)[key]
            assert (value is None and not np.isfinite(got)) or got == pytest.approx(value, rel=1e-12), key


def test_changes_are_validated(focus):
    with pytest.raises(evcli.EvsimError, match=r"body\.mass_kg: must be >= 1\.0"):
        focus.with_values({"body.mass_kg": -1500})
    with pytest.raises(evcli.EvsimError, match=r"did you mean 'battery\.capacity_kwh'"):
        focus.with_values({"battery.capacity_kw": 30})
    with pytest.raises(evcli.EvsimError, match=r"must be >= 1\.0"):  # pydantic's own copy is checked too
        focus.model_copy(update={"body": focus.body.model_copy(update={"mass_kg": -1.0})})
    assert focus.with_values({"body.mass_kg": 1800}).body.mass_kg == 1800


def test_cycles_from_arrays_are_checked():
    cycle = evcli.load_cycle(time_s=[0, 10, 20], speed_mps=[0, 5, 5])
    assert cycle.distance_m == pytest.approx(25 + 50)  # trapezoids
    with pytest.raises(evcli.EvsimError, match="must increase"):
        evcli.load_cycle(time_s=[0, 10, 5], speed_mps=[0, 5, 5])
    with pytest.raises(evcli.EvsimError, match="finite"):
        evcli.load_cycle(time_s=[0, 10], speed_mps=[0, float("nan")])


def test_a_sweep_table_has_a_row_per_variant_with_units_in_its_columns(tmp_path):
    out = tmp_path / "sweep"
    assert invoke(*focus_sweep("body.mass_kg=1500:1900:5"), "--out", out).exit_code == 0
    table = evcli.read_sweep(out)
    assert list(table.index) == [0, 1, 2, 3, 4]
    assert list(table["body.mass_kg"]) == [1500, 1600, 1700, 1800, 1900]
    assert "backward.consumption_kwh_per_100km" in table.columns
    assert table["backward.net_battery_energy_kwh"].is_monotonic_increasing


def test_importing_evcli_does_not_import_pandas_or_numba():
    import subprocess
    import sys

    probe = "import sys, evcli; evcli.__version__; print('pandas' in sys.modules, 'numba' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["False", "False"]


def test_the_package_offers_every_name_of_the_api():
    """evcli's lazily loaded names (``evcli._API``, kept apart so that ``import evcli`` stays
    cheap) are api.__all__, each reachable from the package."""
    assert sorted(evcli._API) == sorted(api.__all__)
    for name in api.__all__:
        assert getattr(evcli, name) is getattr(api, name)
