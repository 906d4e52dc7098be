"""Electric motor with the loss-constants model, paper eqs. (6)-(10).

P_loss = k_c T^2 + k_i w + k_w w^3 + C (eq. 7) and P_elec = T w + P_loss (eq. 8), for both signs of
T: this is our reading of the garbled eq. (5) (see model-notes.md). The torque limit is
min(T_max, P_max / w) (eqs. 9-10), the same when motoring and generating.
"""

import numpy as np

MIN_SPEED_FOR_POWER_LIMIT_RAD_S = 1e-6  # below this P_max / w is taken as unbounded


def torque_limit_nm(speed_rad_s, max_torque_nm, max_power_w, min_speed_rad_s=MIN_SPEED_FOR_POWER_LIMIT_RAD_S):
    """Largest torque magnitude at a speed, paper eqs. (9)-(10): min(T_max, P_max / w)  [N m].
    ``min_speed_rad_s`` may be given as an array of MIN_SPEED_FOR_POWER_LIMIT_RAD_S (the forward
    loop does: numpy's array-array operations are faster than scalar-array ones)."""
    return np.minimum(max_torque_nm, max_power_w / np.maximum(speed_rad_s, min_speed_rad_s))


def loss_power_w(torque_nm, speed_rad_s, copper_loss_coeff, iron_loss_coeff, windage_loss_coeff, constant_loss_w):
    """Motor loss, paper eq. (7): k_c T^2 + k_i w + k_w w^3 + C  [W]."""
    return (
        copper_loss_coeff * (torque_nm * torque_nm)
        + iron_loss_coeff * speed_rad_s
        + windage_loss_coeff * (speed_rad_s * speed_rad_s * speed_rad_s)
        + constant_loss_w
    )


def electrical_power_w(torque_nm, speed_rad_s, copper_loss_coeff, iron_loss_coeff, windage_loss_coeff, constant_loss_w):
    """Electrical power into the motor, paper eqs. (6) and (8): T w + P_loss  [W]."""
    loss_w = loss_power_w(
        torque_nm, speed_rad_s, copper_loss_coeff, iron_loss_coeff, windage_loss_coeff, constant_loss_w
    )
    return torque_nm * speed_rad_s + loss_w


def torque_for_electrical_power_nm(
    electrical_power_w, speed_rad_s, copper_loss_coeff, iron_loss_coeff, windage_loss_coeff, constant_loss_w
):
    """Torque at which the motor draws a given electrical power: eq. (8) solved for T  [N m].

    k_c T^2 + w T + (k_i w + k_w w^3 + C - P) = 0; the root on the branch where power rises with
    torque, T = (-w + sqrt(w^2 - 4 k_c (L0 - P))) / (2 k_c), written in the cancellation-free
    form 2 (P - L0) / (w + sqrt(...)). Where no real root exists (P below the minimum the motor can
    reach at that speed) the torque of minimum power, -w / (2 k_c), is returned.
    """
    speed_loss_w = speed_rad_s * (iron_loss_coeff + windage_loss_coeff * speed_rad_s * speed_rad_s) + constant_loss_w
    surplus_w = electrical_power_w - speed_loss_w
    # below the motor's least power at this speed, -w^2 / (4 k_c), take the torque that reaches it
    # (-inf when k_c = 0: then every power is reachable); at w = 0 this gives T = 0 for P <= L0
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        reachable_w = np.divide(-(speed_rad_s * speed_rad_s), 4.0 * np.asarray(copper_loss_coeff, dtype=float))
    surplus_w = np.maximum(surplus_w, np.nan_to_num(reachable_w, nan=0.0, neginf=-np.inf))
    discriminant = np.maximum(speed_rad_s * speed_rad_s + 4.0 * copper_loss_coeff * surplus_w, 0.0)
    return 2.0 * surplus_w / np.maximum(speed_rad_s + np.sqrt(discriminant), 1e-12)


def inverter_dc_power_w(ac_power_w, inverter_efficiency):
    """DC-bus power of the inverter feeding the motor: P/eta motoring, P*eta generating  [W]."""
    return np.where(ac_power_w >= 0.0, ac_power_w / inverter_efficiency, ac_power_w * inverter_efficiency)


def inverter_ac_power_w(dc_power_w, inverter_efficiency):
    """Inverse of :func:`inverter_dc_power_w`: AC power for a given DC-bus power  [W]."""
    return np.where(dc_power_w >= 0.0, dc_power_w * inverter_efficiency, dc_power_w / inverter_efficiency)
