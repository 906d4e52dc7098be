# 2013 Ford Focus Electric, the example vehicle of the source paper (its Table 1).
# Values marked "Table 1" are the paper's; every other value is an assumption the paper does not
# give (docs/model.md says where the paper is silent), with its source beside it.
name: Ford Focus Electric 2013
description: Paper Table 1 vehicle; assumptions commented field by field.

body:
  mass_kg: 1700                         # Table 1: m

road_load:
  kind: physical
  drag_coefficient: 0.26                # Table 1: C_d
  frontal_area_m2: 2.42                 # Table 1: A_f
  rolling_resistance_coefficient: 0.013 # Table 1: C_r
  air_density_kg_m3: 1.204              # assumed: dry air at 20 C, 101.325 kPa (the dynamometer test temperature range is 20-30 C)

wheels:
  radius_m: 0.321                       # Table 1: r_d
  inertia_kg_m2: 3.2                    # assumed: 4 x 0.8 kg m^2, a typical 16-inch wheel with tyre

transmission:
  kind: fixed_ratio
  gear_ratio: 7.82                      # Table 1: G = 7.82:1
  efficiency_pct: 97                    # assumed: single-speed helical reduction with differential, 95-98 % typical

motor:
  kind: loss_constants
  max_torque_nm: 250                    # Table 1: T_max
  max_power_kw: 107                     # Table 1: P_max
  copper_loss_coeff_w_per_nm2: 0.12     # Table 1: k_c (its unit printed as s/kgm^2; W/(N m)^2 dimensionally)
  iron_loss_coeff_w_per_rad_s: 0.01     # Table 1: k_i (printed as J; W/(rad/s) dimensionally)
  windage_loss_coeff_w_per_rad3_s3: 1.2e-5  # Table 1: k_w (printed as kgm^2; W/(rad/s)^3 dimensionally)
  constant_loss_w: 0                    # assumed: C of eq. (7) not given; the inverter's own loss is carried by inverter_efficiency_pct
  inverter_efficiency_pct: 97           # assumed: the paper takes it constant without a value; 95-98 % is typical of IGBT traction inverters
  inertia_kg_m2: 0.05                   # assumed: rotor of a ~100 kW traction machine, 0.03-0.06 kg m^2

regen:
  fade_zero_speed_kmh: 5                # assumed: regeneration blended out below walking pace, as production EVs do
  fade_full_speed_kmh: 15               # assumed: full regeneration available above 15 km/h

brakes:
  max_deceleration_mps2: 8.0            # assumed: full brake pedal ~0.8 g on dry asphalt

battery:
  kind: internal_resistance
  capacity_kwh: 23                      # Table 1: E
  open_circuit_voltage_v: 350           # Table 1: V_OC (constant: the paper gives no SOC curve)
  internal_resistance_ohm: 0.1          # Table 1: R_int
  min_voltage_v: 250                    # assumed: ~2.6 V per cell for a pack of 350 V nominal; eq. (15) then allows 250 kW
  max_charge_power_kw: 50               # assumed: ~2 C charge acceptance of a 23 kWh Li-ion pack
  initial_soc_pct: 80.7                 # Table 1: SOC initial
  soc_min_pct: 20                       # paper: the battery is not discharged below 20 %
  soc_max_pct: 95                       # assumed: BMS top buffer; no charging above it

auxiliaries:
  power_w: 300                          # assumed: lights, electronics, pumps; no HVAC (dynamometer test conditions)

driver:
  kind: pid
  kp_per_mps: 0.5                       # assumed: closed-loop time constant ~0.6 s at low speed (m_eq / (kp F_max))
  ki_per_m: 0.2                         # assumed: integral zero at ki/kp = 0.4 1/s, slower than the loop
  kd_s_per_m: 0.02                      # assumed: light damping; the paper's PID values are for its step demo, not this loop
  feedforward: true                     # evsim's choice, not the paper's: its PID alone (eq. 1) oscillates about the schedule and adds up to 2.7 % to the forward energy (NYCC) that is the driver's, not the car's, and no EPA band shows it; the feed-forward of the cycle's own demand takes it to within 0.31 % of backward on every bundled cycle (docs/drive-quality.md). false gives the paper's PID alone

charger:
  kind: constant
  efficiency_pct: 88                    # assumed: wall to battery for Level 2 home charging, the battery's charging loss included; 85-90 % is what field studies report (VEIC 2014, An Assessment of Level 1 and Level 2 EV Charging Efficiency, veic.org); not in the paper, and it changes no battery (DC) figure

simulation:
  time_step_s: 0.1                      # docs/model.md: the closed loop needs a finer step than the 1 Hz cycles
