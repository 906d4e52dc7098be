# 2013 Ford Focus Electric as certified: the EPA test car list's test weight and coast-down target
# coefficients (unadjusted, manufacturer-tested), the paper's Table 1 for what the list does not
# give, and assumptions with their reasons for the rest. configs/focus.yaml is the same car as the
# paper describes it (C_d, A_f, C_r); this one is the car on the dynamometer. No value was tuned to
# a published consumption (docs/validation.md compares them).
name: Ford Focus Electric 2013 (EPA)
description: EPA test weight and coast-down; paper Table 1 drivetrain; assumptions commented.

body:
  mass_kg: 1757.7                       # EPA test car list MY2013: equivalent test weight 3875 lb

road_load:
  kind: coastdown                       # the target coefficients hold the tyres, the air and the drivetrain spinning without torque
  a_lbf: 23.05                          # EPA test car list MY2013: target A
  b_lbf_per_mph: 0.3647                 # EPA test car list MY2013: target B
  c_lbf_per_mph2: 0.01897               # EPA test car list MY2013: target C

wheels:
  radius_m: 0.321                       # paper Table 1: r_d
  inertia_kg_m2: 3.2                    # assumed: 4 x 0.8 kg m^2, a typical 16-17 inch wheel with tyre

transmission:
  kind: fixed_ratio
  gear_ratio: 7.82                      # EPA test car list MY2013 (and paper Table 1): final drive 7.82
  efficiency_pct: 97                    # assumed: single-speed helical reduction with differential, 95-98 % typical; its drag when spinning is in the coast-down

motor:
  kind: loss_constants
  max_torque_nm: 250                    # Ford, 2013 Focus Electric: 250 N m (PMSM)
  max_power_kw: 107                     # Ford: 107 kW
  copper_loss_coeff_w_per_nm2: 0.12     # paper Table 1: k_c (this car's motor)
  iron_loss_coeff_w_per_rad_s: 0.01     # paper Table 1: k_i; spinning loss, already in the coast-down (docs/model.md)
  windage_loss_coeff_w_per_rad3_s3: 1.2e-5  # paper Table 1: k_w; as k_i, in the coast-down
  constant_loss_w: 0                    # assumed: the inverter's own loss is carried by inverter_efficiency_pct
  inverter_efficiency_pct: 97           # assumed: 95-98 % typical of IGBT traction inverters
  inertia_kg_m2: 0.05                   # assumed: rotor of a ~100 kW traction machine, 0.03-0.06 kg m^2

regen:
  fade_zero_speed_kmh: 5                # assumed: regeneration blended out below walking pace
  fade_full_speed_kmh: 15               # assumed: full regeneration above 15 km/h

brakes:
  max_deceleration_mps2: 8.0            # assumed: full brake pedal ~0.8 g on dry asphalt

battery:
  kind: internal_resistance
  capacity_kwh: 23                      # Ford: 23 kWh (paper Table 1: E)
  open_circuit_voltage_v: 350           # paper Table 1: V_OC
  internal_resistance_ohm: 0.1          # paper Table 1: R_int
  min_voltage_v: 250                    # assumed: ~2.6 V per cell at 350 V nominal
  max_charge_power_kw: 50               # assumed: ~2 C charge acceptance of a 23 kWh Li-ion pack
  initial_soc_pct: 80.7                 # paper Table 1: SOC initial
  soc_min_pct: 20                       # paper: not discharged below 20 %
  soc_max_pct: 95                       # assumed: BMS top buffer

auxiliaries:
  power_w: 300                          # assumed: lights, electronics, pumps; no HVAC (dynamometer test conditions)

driver:
  kind: pid
  kp_per_mps: 0.5                       # assumed: as configs/focus.yaml
  ki_per_m: 0.2
  kd_s_per_m: 0.02
  feedforward: true                     # the cycle's own demand as a pedal: forward within 0.6 % of backward on every bundled cycle, the PID alone up to 3.4 % on NYCC, its own speed oscillation (docs/drive-quality.md)

charger:
  kind: constant
  efficiency_pct: 88                    # assumed: wall to battery, Level 2, the battery's charging loss included; 85-90 % in field studies (VEIC 2014, An Assessment of Level 1 and Level 2 EV Charging Efficiency, veic.org)

simulation:
  time_step_s: 0.1
