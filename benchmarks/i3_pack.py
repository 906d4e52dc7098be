"""The BMW i3's pack temperature from its logged drives: how its resistance changes with its
temperature, and a lumped pack's heat capacity and conductance, fitted to some of TU Munich's
trips and checked on the others. Prints figures, asserts nothing.

    python benchmarks/i3_pack.py PATH/TO/bmw-i3-trips

Resistance. Over 1 s the open-circuit voltage hardly moves, so the voltage's change over a second
is -R times the current's (discharge positive): R of a drive is -sum(dV dI) / sum(dI^2) over its
1 s differences, at the drive's mean pack temperature. An Arrhenius law, R = R_25 exp(E/k (1/T -
1/298.15 K)), is fitted by least squares to ln R over the training drives (TripA01-A10 and
TripB02-B16) and checked on the others. (An R over 1 s holds the fast part of the pack's
polarisation only; the scale over temperature is what the config takes from it.)

Heat. C dT/dt = I^2 R(T) - G (T - T_amb), with the config's resistance times that scale, the
logged current and ambient: over a drive C (T_end - T_start) = int I^2 R dt - G int (T - T_amb) dt,
linear in 1/C and G/C: least squares over the same training drives; then the closed loop (the
exact step of physics.heat, from each held-out drive's start temperature) against its end
temperature.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import evcli
from evcli.inputs.drive_logs import read_drive_log
from evcli.physics import heat

REPO = Path(__file__).resolve().parents[1]
TRAINING = (*(f"TripA{i:02d}" for i in range(1, 11)),
            "TripB02", "TripB03", "TripB05", "TripB06", "TripB11", "TripB13", "TripB16")  # fmt: skip
BOLTZMANN_EV_PER_K = 8.617333e-5
REFERENCE_K = 298.15
TABLE_C = (-20.0, -10.0, 0.0, 10.0, 25.0, 45.0)
RESAMPLINGS = 400


def drive(path: Path) -> dict:
    """A drive's 1 s samples, read by evsim's log reader (its current discharge positive): time
    [s], current [A], voltage [V], pack and ambient temperatures [C]."""
    log = read_drive_log(path)
    names = {"current_a": "current", "voltage_v": "voltage", "pack_c": "battery_temperature", "ambient_c": "ambient"}
    channels = {"time_s": log.time_s, **{name: log.channels[channel] for name, channel in names.items()}}
    ok = np.all([np.isfinite(v) for v in channels.values()], axis=0)
    return {name: values[ok][::10] for name, values in channels.items()}  # 10 Hz -> 1 s


def resistance_ohm(d: dict) -> float:
    d_voltage, d_current = np.diff(d["voltage_v"]), np.diff(d["current_a"])
    return float(-(d_voltage * d_current).sum() / (d_current * d_current).sum())


def arrhenius(temperatures_k: np.ndarray, resistances_ohm: np.ndarray) -> tuple[float, float]:
    """(R_25 [ohm], activation energy [eV]) of ln R = ln R_25 + E/k (1/T - 1/T_25), least squares."""
    x = 1.0 / temperatures_k - 1.0 / REFERENCE_K
    slope, intercept = np.polyfit(x, np.log(resistances_ohm), 1)
    return float(np.exp(intercept)), float(slope * BOLTZMANN_EV_PER_K)


def scale_at(temperature_k, energy_ev: float):
    return np.exp(energy_ev / BOLTZMANN_EV_PER_K * (1.0 / np.asarray(temperature_k) - 1.0 / REFERENCE_K))


def heat_terms(d: dict, resistance_25_ohm: float, energy_ev: float) -> tuple[float, float, float]:
    """(int I^2 R dt [J], int (T - T_amb) dt [K s], T_end - T_start [K]) of a drive."""
    dt_s = np.gradient(d["time_s"])
    pack_k = d["pack_c"] + 273.15
    heat_w = d["current_a"] ** 2 * resistance_25_ohm * scale_at(pack_k, energy_ev)
    rise_k = d["pack_c"][-5:].mean() - d["pack_c"][:5].mean()
    return float((heat_w * dt_s).sum()), float(((d["pack_c"] - d["ambient_c"]) * dt_s).sum()), float(rise_k)


def heat_fit(terms: list[tuple[float, float, float]]) -> tuple[float, float]:
    """(C [J/K], G [W/K]) of rise = heat / C - (G / C) exposure, least squares in 1/C and G/C."""
    rows = np.array([[heat_j, -exposure_k_s] for heat_j, exposure_k_s, _ in terms])
    inverse_c, g_over_c = np.linalg.lstsq(rows, np.array([rise_k for _, _, rise_k in terms]), rcond=None)[0]
    return 1.0 / inverse_c, g_over_c / inverse_c


def closed_loop_end_c(d: dict, capacity_j_per_k: float, conductance_w_per_k: float, resistance_25_ohm: float,
                      energy_ev: float) -> float:  # fmt: skip
    temperature_k = d["pack_c"][:5].mean() + 273.15
    for k in range(len(d["time_s"]) - 1):
        heat_w = d["current_a"][k] ** 2 * resistance_25_ohm * scale_at(temperature_k, energy_ev)
        dt_s = d["time_s"][k + 1] - d["time_s"][k]
        temperature_k = heat.temperature_after_k(temperature_k, heat_w, conductance_w_per_k, capacity_j_per_k,
                                                 d["ambient_c"][k] + 273.15, dt_s)  # fmt: skip
    return float(temperature_k - 273.15)


def main() -> None:
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    drives = {p.stem: drive(p) for p in sorted(Path(sys.argv[1]).glob("Trip*.csv"))}
    r_of = {name: resistance_ohm(d) for name, d in drives.items()}
    t_of = {name: float(d["pack_c"].mean()) + 273.15 for name, d in drives.items()}
    training = [n for n in drives if n in TRAINING]
    held_out = [n for n in drives if n not in TRAINING]
    r25_1s, energy_ev = arrhenius(np.array([t_of[n] for n in training]), np.array([r_of[n] for n in training]))
    print(f"1 s resistance, Arrhenius over {len(training)} training drives: R_25 {1000 * r25_1s:.1f} mOhm, "
          f"E {energy_ev:.3f} eV ({energy_ev * 96.485:.1f} kJ/mol)")  # fmt: skip
    for name in held_out:
        fitted = r25_1s * scale_at(t_of[name], energy_ev)
        print(f"  held out {name}  pack {t_of[name] - 273.15:5.1f} C  R {1000 * r_of[name]:5.1f} mOhm, "
              f"law {1000 * fitted:5.1f} ({100 * (fitted / r_of[name] - 1):+.0f} %)")  # fmt: skip
    pack_range_c = [min(t_of.values()) - 273.15, max(t_of.values()) - 273.15]
    print(f"  drives' mean pack temperatures {pack_range_c[0]:.1f} to {pack_range_c[1]:.1f} C")
    scales = scale_at(np.array(TABLE_C) + 273.15, energy_ev)
    print("  resistance_scale at " + ", ".join(f"{t:g} C {s:.2f}" for t, s in zip(TABLE_C, scales, strict=True)))

    config_r_ohm = evcli.load_spec(REPO / "configs" / "i3_2014.yaml").battery.internal_resistance_ohm
    terms = {n: heat_terms(drives[n], config_r_ohm, energy_ev) for n in drives}
    capacity_j_per_k, conductance_w_per_k = heat_fit([terms[n] for n in training])
    rng = np.random.default_rng(2026)
    resampled = [[training[i] for i in rng.integers(0, len(training), len(training))] for _ in range(RESAMPLINGS)]
    spread = np.std([heat_fit([terms[n] for n in names]) for names in resampled], axis=0)
    energy_spread = np.std([arrhenius(np.array([t_of[n] for n in names]), np.array([r_of[n] for n in names]))[1]
                            for names in resampled])  # fmt: skip
    print(f"  E +- {energy_spread:.3f} eV over {RESAMPLINGS} resamplings of the training drives")
    print(f"\nheat, the config's {config_r_ohm:g} ohm x that scale, fitted on the training drives: "
          f"C {capacity_j_per_k / 1e3:.0f} +- {spread[0] / 1e3:.0f} kJ/K, "
          f"G {conductance_w_per_k:.1f} +- {spread[1]:.1f} W/K")  # fmt: skip
    print("held out: pack temperature at the end, measured and the closed loop (from the drive's start)")
    errors = []
    for name in held_out:
        d = drives[name]
        end_c = closed_loop_end_c(d, capacity_j_per_k, conductance_w_per_k, config_r_ohm, energy_ev)
        measured_c = float(d["pack_c"][-5:].mean())
        errors.append(end_c - measured_c)
        print(f"  {name}  start {d['pack_c'][:5].mean():5.1f} C  end {measured_c:5.1f} C, simulated {end_c:5.1f} C "
              f"({end_c - measured_c:+.1f} K; rise {measured_c - d['pack_c'][:5].mean():.1f} K)")  # fmt: skip
    print(f"  end temperature error: mean {np.mean(errors):+.2f} K, RMS {np.sqrt(np.mean(np.square(errors))):.2f} K")


if __name__ == "__main__":
    main()
