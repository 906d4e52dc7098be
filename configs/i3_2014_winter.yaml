# configs/i3_2014.yaml on a winter morning: the same car with a lumped cabin (section cabin, docs/model.md)
# whose heat capacity and conductance were fitted to the heater energy of seven of TU Munich's winter
# drives (TripB02-B16; benchmarks/i3_cabin.py, docs/validation.md), reported on the other six, and a
# lumped pack fitted to the logged pack temperatures (benchmarks/i3_pack.py), reported likewise.
# 2014 BMW i3 (60 Ah, battery-electric, no range extender). "Published" values are BMW's figures
# as commonly quoted in the press and spec sheets (not re-checked against the original documents
# here); every other value is an assumption with its reason. Model and units: see the README.
name: BMW i3 2014 (winter)
description: configs/i3_2014.yaml with a cabin that warms up and a pack with a temperature, fitted to TU Munich's drives (benchmarks/i3_cabin.py, benchmarks/i3_pack.py).

body:
  mass_kg: 1331                         # published curb mass 1,195 kg (DIN) + 136 kg (EPA test weight = curb + 300 lb)

road_load:
  kind: physical
  drag_coefficient: 0.29                # published
  frontal_area_m2: 2.38                 # published figure as commonly quoted
  rolling_resistance_coefficient: 0.0085  # assumed: narrow 155/70 R19 low-rolling-resistance tyres
  # air_density_kg_m3 left out: dry air at conditions.ambient_c (1.269 kg/m^3 at 5 C; docs/model.md)

wheels:
  radius_m: 0.34                        # 155/70 R19: 0.350 m unloaded; assumed 3 % deflection under load
  inertia_kg_m2: 3.6                    # assumed: 4 x 0.9 kg m^2 for the large-diameter, narrow 19-inch wheels

transmission:
  kind: fixed_ratio
  gear_ratio: 9.665                     # published single reduction ratio
  efficiency_pct: 97                    # assumed: single-speed reduction with differential, 95-98 % typical

motor:
  kind: rated                           # no published loss data: eq. (7)'s losses as the default shares of peak power, fitted to seven of TU Munich's measured drives TripA01-A10 of this car (docs/validation.md, "The default loss model")
  max_torque_nm: 250                    # published
  max_power_kw: 125                     # published
  inverter_efficiency_pct: 97           # assumed: 95-98 % typical (the default loss model's fit took it so)
  inertia_kg_m2: 0.05                   # assumed: rotor of a 125 kW machine

regen:
  fade_zero_speed_kmh: 5                # assumed
  fade_full_speed_kmh: 15               # assumed

brakes:
  max_deceleration_mps2: 8.0            # assumed: full brake pedal ~0.8 g on dry asphalt

battery:
  kind: internal_resistance
  capacity_kwh: 21.6                    # published 60 Ah cells, 96 in series at 3.75 V nominal (quoted as 22 kWh)
  open_circuit_voltage_v: 360           # published nominal: 96 cells in series
  internal_resistance_ohm: 0.1          # assumed: ~1 mOhm per 60 Ah prismatic cell, 96 in series
  min_voltage_v: 260                    # assumed: 2.7 V per cell x 96
  max_charge_power_kw: 50               # assumed: the 50 kW of its DC fast charge
  initial_soc_pct: 80                   # assumed: a start well inside the window
  soc_min_pct: 8                        # assumed: BMS buffers (about 18.8 of 21.6 kWh usable)
  soc_max_pct: 95                       # assumed: BMS top buffer

conditions:
  ambient_c: 5                          # assumed: the winter drives' mean outside air was 5.7 C (3 to 9 C)

battery_thermal:
  kind: lumped                          # the pack's constants from TU Munich's logged pack temperatures (benchmarks/i3_pack.py, docs/validation.md)
  heat_capacity_j_per_k: 259000         # fitted to the pack's rise over TripA01-A10 and TripB02-B16: 259 +- 65 kJ/K
  conductance_w_per_k: 17.7             # fitted with it: 17.7 +- 8.9 W/K (to the outside air)
  temperature_c:    [-20,  -10,    0,    5,   25,   45]
  resistance_scale: [5.60, 3.63, 2.43, 2.01, 1.00, 0.54]  # Arrhenius, E = 0.249 +- 0.011 eV, fitted to the same drives' 1 s resistance at 4.6-30.6 C (extrapolated beyond)
  charge_limit_pct: [5,    10,   30,  100,  100,  100]    # assumed below 5 C: the drives took 50 kW at packs of 8 C and more and never had a colder pack; a Li-ion pack is kept from fast charging toward 0 C (lithium plating)
cabin:
  kind: lumped
  heat_capacity_j_per_k: 122600         # fitted to TripB02-B16's heater energy: 123 +- 100 kJ/K (the spread over resamplings of seven drives)
  heat_loss_w_per_k: 74.0               # fitted with it: 74 +- 60 W/K (shell and ventilation)
  solar_gain_w: 0                       # assumed: winter, dark or cloudy on most drives
  setpoint_c: 22                        # the dataset's target cabin temperature on every winter drive
  gain_w_per_k: 1000                    # assumed: full heat until within 7 K of the set-point, then proportional
  heating_cop: 1.0                      # a resistive high-voltage coolant heater (the log's heater voltage and current)
  cooling_cop: 2.5                      # assumed; not used in winter
  max_power_w: 7000                     # the training drives' highest heater power (7.0 kW; one sample of 36 kW aside)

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
  efficiency_pct: 88                    # assumed: wall to battery for Level 2 home charging, the battery's charging loss included; 85-90 % is what field studies report (VEIC 2014, An Assessment of Level 1 and Level 2 EV Charging Efficiency, veic.org); not in the paper, and it changes no battery (DC) figure

simulation:
  time_step_s: 0.1
