"""Each physics function against its equation, computed by hand."""

import math

import numpy as np
import pytest

from evcli.physics import battery, brakes, motor, road_load, transmission
from evcli.units import GRAVITY_MPS2


def test_aero_drag_eq18():
    # 1/2 * 1.2 * 0.26 * 2.42 * 20^2 = 151.008 N
    assert road_load.aero_drag_force_n(20.0, 1.2, 0.26, 2.42) == pytest.approx(151.008)


def test_rolling_and_grade_eq19_eq20():
    theta = math.atan(0.05)
    cos_grade, sin_grade = road_load.grade_cos_sin(0.05)
    assert (cos_grade, sin_grade) == pytest.approx((math.cos(theta), math.sin(theta)), rel=1e-15)
    assert road_load.grade_cos_sin(0.0) == (1.0, 0.0)  # a flat road exactly
    assert road_load.rolling_resistance_force_n(1700.0, 0.013, cos_grade, True) == pytest.approx(
        1700 * GRAVITY_MPS2 * 0.013 * math.cos(theta)
    )
    assert road_load.rolling_resistance_force_n(1700.0, 0.013, cos_grade, False) == 0.0
    assert road_load.grade_force_n(1700.0, sin_grade) == pytest.approx(1700 * GRAVITY_MPS2 * math.sin(theta))


def test_equivalent_mass_adds_reflected_inertia():
    # 1700 + (3.2 + 0.05 * 7.82^2) / 0.321^2
    expected = 1700 + (3.2 + 0.05 * 7.82**2) / 0.321**2
    assert road_load.equivalent_mass_kg(1700, 3.2, 0.05, 7.82, 0.321) == pytest.approx(expected)


def test_motor_loss_eq7_at_a_given_point():
    # k_c T^2 + k_i w + k_w w^3 + C at T = 100 N m, w = 300 rad/s with Table 1's constants and C = 50 W:
    # 0.12 * 1e4 + 0.01 * 300 + 1.2e-5 * 2.7e7 + 50 = 1200 + 3 + 324 + 50 = 1577 W
    assert motor.loss_power_w(100.0, 300.0, 0.12, 0.01, 1.2e-5, 50.0) == pytest.approx(1577.0)
    # eq. (8): P_in = T w + P_loss, motoring and generating
    for torque_nm in (100.0, -100.0):
        loss_w = motor.loss_power_w(torque_nm, 300.0, 0.12, 0.01, 1.2e-5, 50.0)
        assert motor.electrical_power_w(torque_nm, 300.0, loss_w) == pytest.approx(torque_nm * 300.0 + 1577)


# (torque, speed) pairs on the branch where power rises with torque, T >= -w / (2 k_c): beyond it
# eq. (8) has a second root, which the inverse deliberately does not return
INVERTIBLE = [(t, w) for t in (-240.0, -50.0, 0.0, 10.0, 250.0) for w in (5.0, 300.0, 900.0) if t >= -w / (2 * 0.12)]


@pytest.mark.parametrize(("torque_nm", "speed_rad_s"), INVERTIBLE)
def test_torque_for_electrical_power_inverts_eq8(torque_nm, speed_rad_s):
    coeffs = (0.12, 0.01, 1.2e-5, 20.0)
    power_w = motor.electrical_power_w(torque_nm, speed_rad_s, motor.loss_power_w(torque_nm, speed_rad_s, *coeffs))
    assert motor.torque_for_electrical_power_nm(power_w, speed_rad_s, *coeffs) == pytest.approx(torque_nm, abs=1e-9)


def test_torque_for_unreachable_power_is_the_torque_of_most_regen():
    # at 5 rad/s the motor can at best return -w^2/(4 k_c) + L0; asking for more gives T = -w/(2 k_c)
    coeffs = (0.12, 0.0, 0.0, 0.0)
    assert motor.torque_for_electrical_power_nm(-1e6, 5.0, *coeffs) == pytest.approx(-5.0 / (2 * 0.12))


def test_torque_limit_eq9_eq10():
    # below base speed the torque limit, above it P_max / w
    assert motor.torque_limit_nm(100.0, 250.0, 107_000.0) == pytest.approx(250.0)
    assert motor.torque_limit_nm(800.0, 250.0, 107_000.0) == pytest.approx(107_000.0 / 800.0)


def test_transmission_eq11_eq12_and_loss_sign():
    r, g, eta = 0.321, 7.82, 0.97
    assert transmission.motor_torque_from_wheel_force_nm(1000.0, g, r, eta) == pytest.approx(r * 1000 / (eta * g))
    assert transmission.motor_torque_from_wheel_force_nm(-1000.0, g, r, eta) == pytest.approx(-eta * r * 1000 / g)
    for force_n in (-3000.0, 2500.0):
        torque = transmission.motor_torque_from_wheel_force_nm(force_n, g, r, eta)
        assert transmission.wheel_force_from_motor_torque_n(torque, g, r, eta) == pytest.approx(force_n)
        speed_rad_s = transmission.motor_speed_rad_s(15.0, g, r)  # eq. (13)
        assert speed_rad_s == pytest.approx(g * 15.0 / r)
        assert torque * speed_rad_s - force_n * 15.0 > 0.0  # the gearbox always loses energy


def test_battery_current_eq16_and_power_limit_eq15():
    voc, r = 350.0, 0.1
    # I = (350 - sqrt(350^2 - 4 * 0.1 * 35000)) / 0.2
    expected = (350 - math.sqrt(350**2 - 4 * 0.1 * 35_000)) / 0.2
    current = battery.current_a(35_000.0, voc, r)
    assert current == pytest.approx(expected)
    assert battery.terminal_voltage_v(current, voc, r) * current == pytest.approx(35_000.0)  # V I = P
    assert battery.current_a(-20_000.0, voc, r) < 0  # charging
    assert battery.max_discharge_power_w(voc, 250.0, r) == pytest.approx(250 * 100 / 0.1)  # eq. (15)
    # at the power limit the terminal voltage is the minimum voltage
    i_max = battery.current_a(250_000.0, voc, r)
    assert battery.terminal_voltage_v(i_max, voc, r) == pytest.approx(250.0)


def test_soc_eq17():
    # 65.71 Ah pack, 10 A for 360 s = 1 Ah drawn
    assert battery.soc_frac(0.8, 10.0 * 360.0, 65.71) == pytest.approx(0.8 - 1 / 65.71)


def test_regen_fade_and_efficiency_eq3_eq4():
    fade = brakes.regen_fade_factor(np.array([0.0, 1.0, 2.5, 5.0, 9.0]), 1.0, 4.0)
    assert fade == pytest.approx([0.0, 0.0, 0.5, 1.0, 1.0])
    wheel_power_w = np.array([1000.0, -500.0, -1500.0, 0.0])
    available_w = brakes.available_braking_power_w(wheel_power_w)
    assert available_w == pytest.approx([0.0, 500.0, 1500.0, 0.0])
    available_j = float(available_w.sum()) * 2.0  # eq. (4) at dt = 2 s
    assert available_j == pytest.approx(4000.0)
    assert brakes.regen_efficiency(3000.0, available_j) == pytest.approx(0.75)  # eq. (3)
    no_braking, some = brakes.regen_efficiency([0.0, 1.0], [0.0, 4.0])
    assert np.isnan(no_braking) and some == pytest.approx(0.25)  # not defined without braking: n/a
