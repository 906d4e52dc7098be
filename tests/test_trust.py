"""Results a user can trust: a config that validates never ends in a traceback, and the paper's
comparison appears for the paper's vehicle (by its numbers, not its name) and only then."""

from __future__ import annotations

import numpy as np

from tests.conftest import FOCUS_YAML, invoke

PAPER_SECTION = "## Against the paper's Table 2 (UDDS)"


def _config(tmp_path, replacements: dict[str, str], name: str = "edited.yaml"):
    text = FOCUS_YAML.read_text()
    for old, new in replacements.items():
        assert old in text, old
        text = text.replace(old, new)
    path = tmp_path / name
    path.write_text(text)
    return path


def test_a_fraction_typed_for_a_percent_runs_to_an_invalid_result_without_a_traceback(tmp_path):
    config = _config(tmp_path, {"efficiency_pct: 97 ": "efficiency_pct: 0.97 "})  # both efficiencies
    result = invoke("run", config, "--cycle", "udds", "--out", tmp_path / "out")
    assert result.exit_code == 1, result.output  # invoke() holds it to no internal error
    assert "not a valid cycle result" in result.stderr


def test_a_driver_with_every_gain_zero_runs_to_an_invalid_result_without_a_traceback(tmp_path):
    config = _config(tmp_path, {"kp_per_mps: 0.5 ": "kp_per_mps: 0 ", "ki_per_m: 0.2 ": "ki_per_m: 0 ",
                                "kd_s_per_m: 0.02 ": "kd_s_per_m: 0 ",
                                "feedforward: true ": "feedforward: false "})  # fmt: skip
    result = invoke("run", config, "--cycle", "udds", "--out", tmp_path / "out")
    assert result.exit_code == 1, result.output
    report = (tmp_path / "out" / "report.md").read_text()
    assert PAPER_SECTION in report and "n/a" in report  # the paper's vehicle, whose forward run never moved


def test_the_paper_comparison_is_chosen_by_the_vehicle_s_numbers_not_its_name(tmp_path):
    assert invoke("run", FOCUS_YAML, "--cycle", "udds", "--out", tmp_path / "paper").exit_code == 0
    assert PAPER_SECTION in (tmp_path / "paper" / "report.md").read_text()
    heavier = _config(tmp_path, {"mass_kg: 1700 ": "mass_kg: 1900 "})  # name unchanged, Table 1 not
    assert invoke("run", heavier, "--cycle", "udds", "--out", tmp_path / "heavy").exit_code == 0
    assert PAPER_SECTION not in (tmp_path / "heavy" / "report.md").read_text()
    renamed = _config(tmp_path, {"name: Ford Focus Electric 2013": "name: My test car"}, "renamed.yaml")
    assert invoke("run", renamed, "--cycle", "udds", "--out", tmp_path / "renamed").exit_code == 0
    assert PAPER_SECTION in (tmp_path / "renamed" / "report.md").read_text()


def test_sweep_statistics_use_valid_results_only(tmp_path):
    """The issue's sweep: a variant whose battery reached its floor or that left the EPA band is
    not a valid result; the spread, best and worst and figures use the valid ones and say how
    many were left out and why."""
    import numpy as np

    import evcli

    out = tmp_path / "sweep"
    varies = ["battery.soc_min_pct=5:40:8", "battery.initial_soc_pct=30:90:7", "motor.max_power_kw=40:150:5"]
    args = ["sweep", "focus", "--cycle", "hwfet", *[x for v in varies for x in ("--vary", v)]]
    result = invoke(*args, "--samples", "200", "--seed", "3", "--out", out, "--plots")
    assert result.exit_code == 0, result.output
    table = evcli.read_sweep(out)
    markdown = (out / "sweep.md").read_text()
    for method, limit in (("backward", "shortfall_time_s"), ("forward", "epa_longest_excursion_s")):
        simulated = table["valid"] == 1
        floor = table[f"{method}.range_at_soc_floor"] == 1
        off_cycle = table[f"{method}.{limit}"] >= 2.0
        expected = simulated & ~floor & ~off_cycle
        assert floor.sum() > 0  # the sweep really has variants that empty their battery
        assert (table[f"{method}.valid"] == 1).sum() == expected.sum()
        assert f"{expected.sum()} of {simulated.sum()} simulated variants are valid {method} results" in markdown
        assert f"{floor.sum()} reached the SOC floor" in markdown
        best_worst = markdown.split(f"### {method}: best and worst consumption")[1].split("###")[0]
        for line in best_worst.splitlines():
            if line.startswith(("| best", "| worst")):
                variant = int(line.split("|")[2])
                assert table.loc[variant, f"{method}.valid"] == 1, line
        valid_consumption = table.loc[expected, f"{method}.consumption_kwh_per_100km"]
        assert f"| consumption_kwh_per_100km | {valid_consumption.min():.4g}" in markdown
    assert np.isfinite(table["forward.valid"][table["valid"] == 1]).all()


def test_batch_rows_carry_each_method_s_own_validity(tmp_path):
    """A Focus with 215 N m instead of 250 on US06: the backward demand is missed for 4 s on end
    (not valid), while the forward drive stays inside the EPA band (valid): each row says its own.
    The Focus itself misses the demand in two single steps, which is tolerated: valid."""
    weaker = _config(tmp_path, {"max_torque_nm: 250 ": "max_torque_nm: 215 "})
    out = tmp_path / "batch"
    result = invoke("batch", weaker, FOCUS_YAML, "--cycles", "us06", "--out", out)
    assert result.exit_code == 1
    rows = {
        (cells[0], cells[4]): cells[5]
        for cells in (line.split(",") for line in (out / "summary.csv").read_text().splitlines()[1:])
    }
    assert rows == {
        ("edited-us06", "backward"): "False",
        ("edited-us06", "forward"): "True",
        ("focus-us06", "backward"): "True",
        ("focus-us06", "forward"): "True",
    }


# --- never a traceback on a config that validates -------------------------------------------------


def _within(field, draw_fraction: float) -> float:
    """A value inside a spec field's bounds, log-uniformly where the range spans decades."""
    import math

    low = high = None
    for item in field.metadata:
        low = getattr(item, "ge", None) if getattr(item, "ge", None) is not None else low
        low = getattr(item, "gt", None) if getattr(item, "gt", None) is not None else low
        high = getattr(item, "le", None) if getattr(item, "le", None) is not None else high
    low = 0.0 if low is None else float(low)
    high = 10 * max(low, 1.0) if high is None else float(high)
    floor = max(low, high * 1e-4)  # a spec may hold 1e-300; the engine's answer to that is its own test
    if floor > 0 and high / floor > 100:
        return math.exp(math.log(floor) + draw_fraction * (math.log(high) - math.log(floor)))
    return floor + draw_fraction * (high - floor)


def _random_spec(data):
    from hypothesis import strategies as st

    from evcli.inputs.spec import VehicleSpec, section_model

    focus = VehicleSpec.model_validate(__import__("yaml").safe_load(FOCUS_YAML.read_text()))
    raw = focus.model_dump()
    for section, values in raw.items():
        if not isinstance(values, dict):
            continue
        model = section_model(section, values.get("kind"))
        for name, field in model.model_fields.items():
            if field.annotation is float:
                values[name] = _within(field, data.draw(st.floats(0.0, 1.0), label=f"{section}.{name}"))
    battery = raw["battery"]
    battery["min_voltage_v"] = battery["open_circuit_voltage_v"] * data.draw(st.floats(0.5, 0.99), label="v_min")
    battery["soc_min_pct"], battery["soc_max_pct"] = sorted(data.draw(st.lists(st.floats(0, 100), min_size=2,
                                                                              max_size=2, unique=True)))  # fmt: skip
    share = data.draw(st.floats(0, 1), label="initial SOC in the window")
    battery["initial_soc_pct"] = battery["soc_min_pct"] + share * (battery["soc_max_pct"] - battery["soc_min_pct"])
    regen = raw["regen"]
    regen["fade_zero_speed_kmh"], regen["fade_full_speed_kmh"] = sorted(
        (regen["fade_zero_speed_kmh"], regen["fade_full_speed_kmh"])
    )
    raw["simulation"]["time_step_s"] = data.draw(st.sampled_from([0.05, 0.1, 0.5, 1.0]), label="time step")
    raw["driver"]["feedforward"] = data.draw(st.booleans(), label="feed-forward")
    return raw


def test_random_valid_specs_give_a_result_or_a_one_line_error():
    """Any spec inside every field's bounds, over a short cycle, both methods: a result (exit 0 or
    1) or evsim's own one-line error (exit 2), never an exception."""
    from hypothesis import HealthCheck, given, settings
    from hypothesis import strategies as st

    import evcli
    from evcli.errors import EvsimError
    from evcli.inputs.spec import spec_from_mapping

    cycle = evcli.load_cycle(time_s=[0, 5, 15, 25, 30], speed_mps=[0, 6, 14, 3, 0], grade_frac=[0, 0.04, -0.06, 0, 0])

    @settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
    @given(data=st.data())
    def check(data):
        raw = _random_spec(data)
        try:
            spec = spec_from_mapping(raw, "random.yaml")
            result = evcli.simulate(spec, cycle)
        except EvsimError as exc:
            assert "\n" not in str(exc)
            return
        from evcli.outputs.run_report import report_markdown, summary_json

        report_markdown(result.outcome)
        summary_json(result.outcome)
        for method in result.methods:
            assert len(result.trace(method)["time_s"]) >= 1

    check()


def test_standstill_rows_show_no_acceleration_and_no_road_load(focus):
    """A vehicle held by its brakes at a standstill has zero acceleration and no road-load force
    in the trace, in both engines (on a grade too: the brakes hold it there)."""
    import numpy as np

    from evcli.inputs.cycles import resolve_cycle
    from tests.conftest import hilly_cycle, run_one

    for cycle in (resolve_cycle("udds"), hilly_cycle()):
        for method in ("backward", "forward"):
            _, trace = run_one(focus, cycle, method)
            speed = trace["speed_mps"]
            held = np.flatnonzero((speed[1:] == 0.0) & (speed[:-1] == 0.0)) + 1
            assert held.size > 10
            for column in ("acceleration_mps2", "aero_force_n", "rolling_force_n", "grade_force_n", "inertia_force_n"):
                assert np.all(trace[column][held] == 0.0), (cycle.name, method, column)


def test_validate_lists_every_problem_of_a_config_one_line_each(tmp_path):
    config = tmp_path / "bad.yaml"
    config.write_text(FOCUS_YAML.read_text().replace("mass_kg: 1700 ", "mass_kg: -1 ").replace(
        "gear_ratio: 7.82 ", "gear_rato: 7.82 "))  # fmt: skip
    result = invoke("validate", config)
    assert result.exit_code == 2
    lines = result.stderr.splitlines()
    assert any("body.mass_kg: must be >= 1.0" in line for line in lines)
    assert any("transmission.gear_rato: unknown key; did you mean 'gear_ratio'?" in line for line in lines)
    assert any("transmission.gear_ratio: required field is missing" in line for line in lines)
    assert all(line.startswith("evsim: error: ") for line in lines) and len(lines) == 3


def test_plausible_slips_are_warned_about_never_refused(tmp_path):
    config = _config(tmp_path, {"efficiency_pct: 97 ": "efficiency_pct: 0.97 ", "mass_kg: 1700 ": "mass_kg: 1.7 "})
    result = invoke("run", config, "--cycle", "ece15", "--out", tmp_path / "out")
    assert result.exit_code == 1  # it ran: the vehicle just cannot follow the cycle
    warnings = [line for line in result.stderr.splitlines() if line.startswith("evsim: warning: ")]
    assert len(warnings) == 3  # two efficiencies and the mass
    assert any("transmission.efficiency_pct: 0.97 looks like a fraction" in w for w in warnings)
    assert any("body.mass_kg: 1.7 kg" in w for w in warnings)
    notes = (tmp_path / "out" / "report.md").read_text().split("Notes on the input:")[1]
    assert "motor.inverter_efficiency_pct: 0.97 looks like a fraction" in notes
    assert invoke("validate", FOCUS_YAML).stderr == ""  # the Focus has none


def test_diff_of_two_batches_names_the_changed_input_first(tmp_path):
    """Two batches that differ only in auxiliaries.power_w: the diff names that field, with both
    values, before any metric; residuals are compared by absolute tolerance, never as %."""
    import json

    base = tmp_path / "focus.yaml"
    base.write_text(FOCUS_YAML.read_text())
    more_aux = tmp_path / "more" / "focus.yaml"
    more_aux.parent.mkdir()
    more_aux.write_text(FOCUS_YAML.read_text().replace("power_w: 300 ", "power_w: 600 "))
    for config, out in ((base, "a"), (more_aux, "b")):
        assert invoke("batch", config, "--cycles", "ece15", "--out", tmp_path / out).exit_code == 0
    markdown = invoke("diff", tmp_path / "a", tmp_path / "b").output
    first_table = markdown.split("Inputs that differ:")[1]
    assert markdown.index("Inputs that differ:") < markdown.index("| method ")
    assert "| `auxiliaries.power_w` |   300 |   600 |" in first_table.split("\n\n")[1]
    report = json.loads(invoke("diff", tmp_path / "a", tmp_path / "b", "--format", "json").output)
    assert report["input_changes"] == {"focus/ece15": [{"field": "auxiliaries.power_w", "old": 300.0, "new": 600.0}]}
    residuals = [c for c in report["changes"] if "residual" in c["metric"]]
    assert residuals and all(c["change_pct"] is None and not c["beyond_tolerance"] for c in residuals)


def test_rerunning_a_sweep_replaces_its_folder(tmp_path):
    from tests.conftest import focus_sweep

    args = [*focus_sweep("body.mass_kg=1500,1700"), "--out", tmp_path / "sweep"]
    assert invoke(*args).exit_code == 0
    again = invoke(*args)
    assert again.exit_code == 0 and "replaced the earlier results" in again.stderr


def test_batch_run_folders_are_unique(tmp_path):
    twice = invoke("batch", "focus", "focus", "--cycles", "ece15", "--out", tmp_path / "twice")
    assert twice.exit_code == 0 and sorted(p.name for p in (tmp_path / "twice").iterdir() if p.is_dir()) == [
        "focus-ece15"
    ]
    for folder, top in (("a", 20), ("b", 30)):
        (tmp_path / folder).mkdir()
        (tmp_path / folder / "hill.csv").write_text(f"time_s,speed_kmh\n0,0\n10,{top}\n20,0\n")
    cycles = f"{tmp_path / 'a' / 'hill.csv'},{tmp_path / 'b' / 'hill.csv'}"
    clash = invoke("batch", "focus", "--cycles", cycles, "--out", tmp_path / "clash")
    assert clash.exit_code == 2 and "different cycles of one name" in clash.stderr
    assert not (tmp_path / "clash").exists()


def test_figures_that_are_not_defined_read_n_a_and_no_zero_is_negative(tmp_path):
    """A cycle with no braking has no regen efficiency (n/a, not 0 %); nothing prints -0.0000."""
    import json
    import re

    cycle = tmp_path / "cruise.csv"
    cycle.write_text("time_s,speed_kmh\n0,50\n60,50\n")
    result = invoke("run", FOCUS_YAML, "--cycle", cycle, "--out", tmp_path / "out")
    assert result.exit_code == 0, result.output
    negative_zero = re.compile(r"-0\.0*(?![0-9])")
    assert "nan" not in result.output and not negative_zero.search(result.output)
    report = (tmp_path / "out" / "report.md").read_text()
    assert "| Regen efficiency (eq. 3)" in report
    assert "n/a" in next(line for line in report.splitlines() if line.startswith("| Regen efficiency"))
    assert not negative_zero.search(report)
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["methods"]["backward"]["regen_efficiency_pct"] is None


def test_diff_compares_two_sweeps_variant_by_variant(tmp_path):
    from tests.conftest import focus_sweep

    assert invoke(*focus_sweep("body.mass_kg=1500,1700,1900"), "--out", tmp_path / "a").exit_code == 0
    assert invoke(*focus_sweep("body.mass_kg=1500,1700,2000"), "--out", tmp_path / "b").exit_code == 0
    same = invoke("diff", tmp_path / "a", tmp_path / "a")
    assert same.exit_code == 0 and "No changes." in same.output
    import json

    report = json.loads(invoke("diff", tmp_path / "a", tmp_path / "b", "--format", "json").output)
    assert report["input_changes"] == {"variant 2": [{"field": "body.mass_kg", "old": 1900.0, "new": 2000.0}]}
    moved = {c["run"] for c in report["changes"] if c["beyond_tolerance"]}
    assert moved == {"variant 2"}  # the variants that are the same vehicle have the same figures


def test_the_batch_figure_marks_invalid_results(tmp_path):
    """An invalid result is drawn hatched, with a legend entry that says so (it is not hidden)."""
    from evcli.outputs.figures import batch_figure

    weak = _config(tmp_path, {"max_torque_nm: 250 ": "max_torque_nm: 215 "})
    out = tmp_path / "batch"
    assert invoke("batch", weak, "--cycles", "us06", "--out", out, "--plots").exit_code == 1
    import json

    documents = json.loads((out / "batch.json").read_text())["runs"]
    assert not documents[0]["validity"]["backward"]["valid"]
    from matplotlib.figure import Figure

    drawn = []
    original = Figure.savefig

    def keep(fig, *args, **kwargs):
        drawn.append(fig)
        return original(fig, *args, **kwargs)

    Figure.savefig = keep
    try:
        batch_figure(documents)
    finally:
        Figure.savefig = original
    (ax,) = drawn[-1].axes
    hatched = [bar for bar in ax.patches if bar.get_hatch() == "xx" and np.isfinite(bar.get_height())]
    assert len(hatched) == 1  # the backward bar of the one invalid result
    assert "not a valid result" in [text.get_text() for text in ax.get_legend().get_texts()]
