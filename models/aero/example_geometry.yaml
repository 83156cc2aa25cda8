# Example sphere-cone of the trajectory-matching method (docs/method.md, Table 1;
# aerodynamics: models/aero/README.md).
# Regenerate the bundled database (see models/aero/README.md):
#   .venv/bin/trajmatch aero generate models/aero/example_geometry.yaml -o models/aero/example_sphere_cone.json
# All values SI.
name: example sphere-cone
description: >-
  Example re-entry sphere-cone (r_n 5 cm, R_b 25 cm, L 1.52 m, cone half-angle
  7.730 deg) from free-molecular (400,000 ft) to near-continuum (245,000 ft) flow.

geometry:
  nose_radius_m: 0.05
  base_radius_m: 0.25
  length_m: 1.52            # total length L; the cone half-angle is derived from it

reference:
  # Reference area pi R_b^2 and length d = 2 R_b = 0.5 m are derived, not set.
  moment_station_m: 0.91    # full-weight vehicle's centre of mass, behind the nose
  knudsen_length_m: 0.5     # Kn = lambda / d; on L the bridge would sit ~1 decade lower in altitude

flow:
  # Free-molecular speed ratio s = V / sqrt(2 R T_inf) is one number for the whole
  # table. The free-molecular coefficients only carry weight where the bridge
  # factor is near 1, i.e. at the top of the window (Kn_d > ~1, above ~110 km),
  # so T_inf and R are those of the top of the window, 121.92 km (400,000 ft) in
  # US 1976: T = 382.6 K, mean molar mass 25.9 g/mol -> R = 8.31446/0.0259 =
  # 321 J/(kg K). With V = 7,000 m/s: s = 14.12 (13.1 at 6,500 m/s). The
  # free-molecular coefficients move by O(1/s): between s = 13.1 and 14.1,
  # C_A0 by 0.15 %, C_N slope by 1.3 %, x_cp by 7 mm.
  design_speed_m_s: 7000.0
  freestream_temperature_K: 382.6
  gas_constant_J_kgK: 321.0
  wall_temperature_K: 300.0       # cold wall (the vehicle does not heat up in the window)
  accommodation_normal: 1.0       # fully diffuse re-emission (Schaaf and Chambre)
  accommodation_tangential: 1.0
  gamma: 1.4                      # for the Newtonian Cp_max (Rayleigh pitot, M -> inf): 1.8394
  skin_friction_coefficient: 0.0  # continuum: pressure only (matches the reference values)

table:
  alpha_step_deg: 1.0       # alpha_total 0..180 deg: 181 columns
  log10_knudsen_min: -4.0   # bridge is continuum below log10 Kn = -3 ...
  log10_knudsen_max: 2.0    # ... and free-molecular above log10 Kn = 1: 61 rows
  log10_knudsen_step: 0.1

mesh:
  # Midpoint-rule panels; this mesh is within 1e-4 (relative) of the converged
  # small-angle coefficients (tests/aero/test_coefficients.py).
  cap_rings: 40
  cone_rings: 160
  base_rings: 40
  azimuth_panels: 128
