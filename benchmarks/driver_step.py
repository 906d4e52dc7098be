"""The paper's step-response comparison of its PID and LQR drivers (its Figures 5 and 6), then the
same comparison for the bundled vehicles: rise time, overshoot and settling time of each, and the
figure docs/figures/driver_step.png.

    python benchmarks/driver_step.py

1. The paper's system, x' = A x + B u, y = C x with A = [1, 0; 2, 0], B = [1; 0], C = [0, 1]: the
   LQR u = -K x + N r with its K = [12.2912, 31.6228] (our Riccati solver gives that K for Q =
   1000 C'C, R = 1) and N = 31.6228, and its PID (P = 0.00012, I = 0.00047, D = 0.000068) on the
   same system, both for a unit step of r, integrated with RK4 at 1 ms.
2. Each bundled config driven forward by evsim's own engine from a steady 50 km/h to a step of
   55 km/h (small enough that the pedal stays off its limits), with its PID and with the LQR of
   LQR_WEIGHTS designed for it, both without feed-forward (the feedback loops themselves).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from tabulate import tabulate

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from evcli.engine.assembly import assemble
from evcli.engine.simulation import cycle_grid, simulate
from evcli.inputs.cycles import DriveCycle
from evcli.inputs.spec import load_spec
from evcli.outputs.figures import _figure, _png

REPO = Path(__file__).resolve().parents[1]
A = np.array([[1.0, 0.0], [2.0, 0.0]])
B = np.array([1.0, 0.0])
C = np.array([0.0, 1.0])
K_PAPER = np.array([12.2912, 31.6228])
N_PAPER = 31.6228
PID_PAPER = (0.00012, 0.00047, 0.000068)  # P, I, D
LQR_WEIGHTS = {"error_weight_per_mps2": 0.25, "integral_weight_per_m2": 0.04, "pedal_weight_per_frac2": 1.0}
STEP_FROM_KMH, STEP_TO_KMH = 50.0, 55.0
STEP_AT_S = 20.0  # after 20 s at 50 km/h the vehicle is steady there


def step_metrics(time_s, y, final) -> dict[str, float]:
    """Rise time (10 to 90 % of the step), overshoot (% of the step) and settling time (last entry
    into the 2 % band) of a unit-normalised response; NaN where not reached."""
    start = y[0]
    share = (y - start) / (final - start)
    if not np.all(np.isfinite(share)) or np.max(np.abs(share)) > 1e6:
        return {"rise_s": np.nan, "overshoot_pct": np.inf, "settling_s": np.nan}
    t10 = time_s[np.argmax(share >= 0.1)] if np.any(share >= 0.1) else np.nan
    t90 = time_s[np.argmax(share >= 0.9)] if np.any(share >= 0.9) else np.nan
    outside = np.flatnonzero(np.abs(share - 1.0) > 0.02)
    settled = time_s[outside[-1] + 1] if outside.size and outside[-1] + 1 < len(time_s) else np.nan
    return {
        "rise_s": t90 - t10,
        "overshoot_pct": max(share.max() - 1.0, 0.0) * 100.0,
        "settling_s": settled - time_s[0],
    }


def _rk4(derivative, state, dt, steps):
    out = [state]
    for _ in range(steps):
        k1 = derivative(state)
        k2 = derivative(state + 0.5 * dt * k1)
        k3 = derivative(state + 0.5 * dt * k2)
        k4 = derivative(state + dt * k3)
        state = state + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        out.append(state)
    return np.array(out)


def paper_responses(duration_s=10.0, dt=1e-3):
    """(time, LQR output, PID output) of the paper's system to a unit step."""
    steps = round(duration_s / dt)
    time_s = dt * np.arange(steps + 1)

    def lqr(x):
        return A @ x + B * (-K_PAPER @ x + N_PAPER)

    def pid(z):  # z = (x1, x2, integral of e); the derivative of e = -y' = -2 x1
        x, integral = z[:2], z[2]
        e, e_rate = 1.0 - C @ x, -(A @ x)[1]
        p, i, d = PID_PAPER
        u = p * e + i * integral + d * e_rate
        return np.array([*(A @ x + B * u), e])

    y_lqr = _rk4(lqr, np.zeros(2), dt, steps) @ C
    y_pid = _rk4(pid, np.zeros(3), dt, steps)[:, :2] @ C
    return time_s, y_lqr, y_pid


def vehicle_responses():
    """Per bundled config: (time, PID speed, LQR speed [km/h]) for the 50 to 55 km/h step."""
    time_s = np.arange(0.0, STEP_AT_S + 30.0 + 1e-9, 1.0)
    target_kmh = np.where(time_s < STEP_AT_S, STEP_FROM_KMH, STEP_TO_KMH)
    cycle = DriveCycle("step", time_s, target_kmh / 3.6, np.zeros_like(time_s))
    out = {}
    for path in sorted((REPO / "configs").glob("*.yaml")):
        spec = load_spec(path).with_values({"driver.feedforward": False})  # the feedback alone
        data = spec.model_dump()
        data["driver"] = {"kind": "lqr", **LQR_WEIGHTS, "feedforward": False}
        traces = {}
        for label, variant in (("PID", spec), ("LQR", type(spec).model_validate(data))):
            vehicle, driver, dt = assemble([variant])
            result = simulate("forward", vehicle, driver, cycle_grid("forward", cycle, dt))
            trace = result.trace_of(0)
            traces[label] = (trace["time_s"], trace["speed_mps"] * 3.6)
            if label == "LQR":
                traces["gains"] = (float(driver.kp_per_mps[0]), float(driver.ki_per_m[0]))
        out[path.stem] = traces
    return out


def main() -> None:
    time_s, y_lqr, y_pid = paper_responses()
    lqr, pid = step_metrics(time_s, y_lqr, 1.0), step_metrics(time_s, y_pid, 1.0)
    diverges = abs(y_pid[-1] - 1.0) > 1.0  # far from the target at the end, and moving away
    pid_row = ["unstable", "", f"y(10 s) = {y_pid[-1]:.3g}"] if diverges else [f"{pid[k]:.3f}" for k in pid]
    rows = [
        ["paper's LQR (K, N of Fig. 5)", *(f"{lqr[k]:.3f}" for k in ("rise_s", "overshoot_pct", "settling_s"))],
        ["paper's PID (P, I, D of Fig. 6)", *pid_row],
    ]
    print("The paper's system, a unit step:")
    print(tabulate(rows, headers=["driver", "rise s", "overshoot %", "settling s"], tablefmt="github"))
    vehicles = vehicle_responses()
    rows = []
    for name, traces in vehicles.items():
        for label in ("PID", "LQR"):
            t, v = traces[label]
            after = t >= STEP_AT_S - 1.0  # the target ramps up over the second before STEP_AT_S
            m = step_metrics(t[after] - t[after][0], v[after], STEP_TO_KMH)
            gains = f"kp {traces['gains'][0]:.3f}, ki {traces['gains'][1]:.3f}" if label == "LQR" else "config"
            rows.append([name, label, gains, *(f"{m[k]:.2f}" for k in ("rise_s", "overshoot_pct", "settling_s"))])
    print(f"\nThe bundled vehicles, forward, {STEP_FROM_KMH:g} to {STEP_TO_KMH:g} km/h:")
    headers = ["config", "driver", "gains", "rise s", "overshoot %", "settling s"]
    print(tabulate(rows, headers=headers, tablefmt="github"))
    fig, (top, bottom) = _figure("Step responses: the paper's drivers, and evsim's on the Focus", rows=2, height_in=6.5)
    top.plot(time_s, y_lqr, label="paper's LQR")
    top.plot(time_s, np.clip(y_pid, -0.5, 1.5), label="paper's PID (unstable)")
    top.axhline(1.0, color="black", linewidth=0.5)
    top.set_ylabel("output y [-]")
    top.legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize=8)
    for label in ("PID", "LQR"):
        t, v = vehicles["focus"][label]
        bottom.plot(t, v, label=f"Focus, {label}")
    bottom.axhline(STEP_TO_KMH, color="black", linewidth=0.5)
    bottom.set_ylabel("speed [km/h]")
    bottom.set_xlabel("time [s]")
    bottom.legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize=8)
    (REPO / "docs" / "figures" / "driver_step.png").write_bytes(_png(fig))
    print("\nwrote docs/figures/driver_step.png")


if __name__ == "__main__":
    main()
