"""SAE J2951 drive-quality ratings: known answers on hand-built traces, and the Focus's forward
runs with and without its driver's feed-forward."""

from __future__ import annotations

import json

import numpy as np
import pytest

from evcli.engine.drive_quality import j2951_ratings
from evcli.inputs.cycles import bundled_cycle_names, resolve_cycle
from evcli.inputs.spec import load_spec
from evcli.studies.run import run_vehicle
from tests.conftest import FOCUS_YAML, REPO, invoke, paper_driver, variant

ROAD = (150.0, 0.0, 0.4, 1500.0)  # F0 [N], F1, F2 [N/(m/s)^2], ETW [kg]


def trapezoid_trace():
    """0 to 10 m/s in 10 s, 30 s at 10 m/s, back to 0 in 10 s, at 10 Hz, with a rest either side."""
    time_s = np.arange(0.0, 60.0 + 1e-9, 0.1)
    speed = np.clip(np.minimum(time_s - 5.0, 55.0 - time_s), 0.0, 10.0)
    return time_s, speed


def test_a_perfect_trace_rates_zero():
    time_s, speed = trapezoid_trace()
    ratings = j2951_ratings(time_s, speed, speed, *ROAD)
    for key in ("er_pct", "dr_pct", "eer_pct", "ascr_pct", "iwr_pct", "rmsse_kmh"):
        assert ratings[key] == 0.0, key


def test_a_trace_one_percent_faster():
    """Every speed 1.01 times the schedule's: the distance 1 % more (DR = 1 %), every acceleration
    1 % more (ASCR = 1 %), the inertia force and the distance each 1 % more (IWR = 1.01^2 - 1 =
    2.01 %). ER by hand, M_e = 1.015 x 1500 = 1522.5 kg: accelerating (v = t, 10 s) the force is
    F0 + F2 v^2 + M_e a, worth F0 50 + F2 2500 + M_e 50 = 84,625 J; cruising 30 s at 10 m/s,
    (F0 + 100 F2) 300 = 57,000 J; braking, F0 + F2 v^2 - M_e < 0 is clipped to nothing. Driven:
    1.01 F0 50 + 1.01^3 F2 2500 + 1.01^2 M_e 50 = 86,260.4 J and (F0 + 102.01 F2) 303 = 57,813.6 J,
    so ER = 144,074.0 / 141,625 - 1 = 1.7293 % (the smoothing at the corners moves it by 1e-5)."""
    time_s, speed = trapezoid_trace()
    ratings = j2951_ratings(time_s, 1.01 * speed, speed, *ROAD)
    assert ratings["dr_pct"] == pytest.approx(1.0, abs=1e-9)
    assert ratings["ascr_pct"] == pytest.approx(1.0, abs=1e-9)
    assert ratings["iwr_pct"] == pytest.approx(2.01, abs=1e-9)
    assert ratings["er_pct"] == pytest.approx(1.7293, abs=0.005)
    assert ratings["eer_pct"] == pytest.approx((1.0 - 1.01 / (1.0 + ratings["er_pct"] / 100.0)) * 100.0, rel=1e-12)


def test_energy_rating_by_hand():
    """Constant speed, no acceleration: CE = F_RL(v) v T, so a trace at 10.1 instead of 10 m/s
    has ER = (F_RL(10.1) 10.1) / (F_RL(10) 10) - 1, and EER = 1 - 1.01 / (1 + ER)."""
    time_s = np.arange(0.0, 100.0 + 1e-9, 0.1)
    target = np.full_like(time_s, 10.0)
    ratings = j2951_ratings(time_s, 1.01 * target, target, *ROAD)
    f0, _, f2, _ = ROAD
    expected_er = ((f0 + f2 * 10.1**2) * 10.1) / ((f0 + f2 * 10.0**2) * 10.0) - 1.0
    assert ratings["er_pct"] == pytest.approx(expected_er * 100.0, rel=1e-9)
    assert ratings["eer_pct"] == pytest.approx((1.0 - 1.01 / (1.0 + expected_er)) * 100.0, rel=1e-9)
    assert np.isnan(ratings["ascr_pct"]) and np.isnan(ratings["iwr_pct"])  # no speed change in the schedule
    assert ratings["rmsse_kmh"] == pytest.approx(0.1 * 3.6, rel=1e-9)


@pytest.mark.parametrize("cycle", ["udds", "nycc"])
def test_the_focus_feedforward_driver_rates_near_zero(focus, cycle):
    """The Focus's PID alone oscillates about the schedule (IWR and ASCR positive, EER as large as
    the forward - backward gap); with the feed-forward of the cycle's own demand every rating is
    within 0.01 %."""
    drive = resolve_cycle(cycle)
    plain = run_vehicle(paper_driver(focus), "focus", drive).j2951
    with_ff = run_vehicle(focus, "focus", drive).j2951
    assert plain["iwr_pct"] > 1.0 and plain["ascr_pct"] > 1.0 and plain["eer_pct"] > 0.5
    for key in ("er_pct", "dr_pct", "eer_pct", "ascr_pct", "iwr_pct"):
        assert abs(with_ff[key]) < 0.01, key


def test_summary_json_carries_the_ratings(tmp_path):
    result = invoke("run", FOCUS_YAML, "--cycle", "ece15", "-o", tmp_path / "r")
    assert result.exit_code == 0, result.output
    document = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert set(document["j2951"]["forward"]) == {"er_pct", "dr_pct", "eer_pct", "ascr_pct", "iwr_pct", "rmsse_kmh"}
    assert "SAE J2951 inertial work rating IWR" in (tmp_path / "r" / "report.md").read_text()


def test_a_sweep_rates_each_variant_as_a_run_does(focus):
    """A forward sweep's J2951 columns are each variant's own run's ratings (rtol 1e-12): on the
    10 Hz grid and at a 0.2 s step (resampled to 10 Hz), and for a variant the SOC floor stops
    early (rated over the rows it drove, against the schedule as far as it went)."""
    from evcli.studies.sweep import J2951_COLUMNS, make_plan, sweep_parts, sweep_variants

    drive = resolve_cycle("udds")
    plan = make_plan("focus", focus, drive, ["battery.initial_soc_pct=20.5,80.7", "simulation.time_step_s=0.1,0.2"],
                     ("forward",), None, 0)  # fmt: skip
    variants = sweep_variants(plan)
    parts = list(sweep_parts(plan, variants, keep_traces=False))
    keys = parts[0].summaries["forward"]
    forward = {key: np.concatenate([p.summaries["forward"][key] for p in parts]) for key in keys}
    for i in range(variants.count):
        soc, step = variants.table["battery.initial_soc_pct"][i], variants.table["simulation.time_step_s"][i]
        outcome = run_vehicle(
            variant(focus, **{"battery.initial_soc_pct": soc, "simulation.time_step_s": step}), "v", drive, ("forward",)
        )
        assert (forward["range_at_soc_floor"][i] == 1.0) == (soc < 21), i  # the premise: 20.5 % stops early
        for column in J2951_COLUMNS:
            expected = outcome.j2951[column.removeprefix("j2951_")]
            np.testing.assert_allclose(forward[column][i], expected, rtol=1e-12, err_msg=f"{column} of variant {i}")


def test_the_executors_keep_the_same_speeds(focus):
    """The speeds a sweep keeps for its ratings are the trace's speed column, in either executor."""
    from evcli.engine.assembly import assemble
    from evcli.engine.simulation import cycle_grid, simulate

    vehicle, driver, step_s = assemble([focus, variant(focus, **{"body.mass_kg": 2100})])
    grid = cycle_grid("forward", resolve_cycle("ece15"), step_s)
    traced = simulate("forward", vehicle, driver, grid, keep_traces=True, executor="numpy")
    for executor in ("numpy", "compiled"):
        kept = simulate("forward", vehicle, driver, grid, keep_traces=False, executor=executor, keep_speeds=True)
        for i in range(2):
            np.testing.assert_allclose(kept.speeds_mps[i], traced.trace_of(i)["speed_mps"], rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("config", sorted(p.stem for p in (REPO / "configs").glob("*.yaml")))
def test_every_bundled_config_drives_within_one_percent_of_backward(config):
    """With its own driver (feed-forward on, chosen by benchmarks/driver_tuning.py), each bundled
    config's forward net battery energy is within 1 % of backward on every bundled cycle it can
    follow (a valid forward result), and its J2951 energy-economy rating within 0.1 %: the
    difference left is the vehicle's, not the driver's."""
    spec = load_spec(REPO / "configs" / f"{config}.yaml")
    followed = 0
    for name in bundled_cycle_names():
        outcome = run_vehicle(spec, config, resolve_cycle(name))
        if not outcome.method_valid("forward"):
            continue
        followed += 1
        forward, backward = outcome.summary("forward"), outcome.summary("backward")
        gap = forward["net_battery_energy_kwh"] / backward["net_battery_energy_kwh"] - 1.0
        assert abs(gap) < 0.01, f"{config} on {name}: forward - backward {gap:+.2%}"
        assert abs(outcome.j2951["eer_pct"]) < 0.1, f"{config} on {name}"
    # and the premise: with the feed-forward every config follows every bundled cycle (the tuning
    # table of docs/drive-quality.md, "cannot follow: none"), so no cycle was passed over
    assert followed == len(bundled_cycle_names())


def test_the_rating_resamples_as_numpy_s_interp_does_bit_for_bit():
    """A trace off the 10 Hz grid is resampled by drive_quality.resampled (numba's own np.interp
    took most of the rating kernel's compile): numpy's np.interp's numbers exactly, from Python
    and compiled, for grid points before, on, between and after the samples."""
    import numba

    from evcli.engine.drive_quality import resampled

    rng = np.random.default_rng(11)
    time_s = np.cumsum(rng.uniform(0.05, 2.0, 300))
    values = rng.uniform(0.0, 30.0, 300)
    new_s = np.sort(np.concatenate([rng.uniform(time_s[0] - 5, time_s[-1] + 5, 2000), time_s[::7]]))
    expected = np.interp(new_s, time_s, values)
    assert np.array_equal(resampled(new_s, time_s, values), expected)
    assert np.array_equal(numba.njit(lambda n, t, v: resampled(n, t, v))(new_s, time_s, values), expected)
