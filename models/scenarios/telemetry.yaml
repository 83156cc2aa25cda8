# Fitting SYNTHETIC telemetry (models/telemetry/synthetic_flight.csv, made by
# scripts/make_synthetic_telemetry.py from a stated design, noise and seed):
# the lightweight vehicle's m, x_cm, Ixx, I and the aero scale C_A_scale from
# 12 s of 10 Hz velocity and rate samples with jitter, a gap and missing cells.
# The reference's mass properties are unknown (it is data), so the similarity
# start does not apply: the fit starts from the box centre.
scenario:
  name: synthetic telemetry fit
  fmu: native

components:
  candidate:
    vehicle: ../vehicles/lightweight.yaml

initial_state:              # the common part; each experiment overrides what differs
  altitude_ft: 400000
  speed_m_s: 7000.0
  flight_path_angle_deg: -25.0
  angle_of_attack_deg: 3.0
  psi_deg: 0.0
  p_bar_rad_s: 6.283185307179586
  q_rad_s: 0.02
  r_rad_s: 0.01

experiments:
  - name: flight
    reference:
      file: ../telemetry/synthetic_flight.csv
      time: {column: t, unit: s}
      channels:               # FMU output: the file's column, its unit, the noise sigma (that unit)
        u: {column: u_mps, unit: m/s, sigma: 0.5}
        v: {column: v_mps, unit: m/s, sigma: 0.5}
        w: {column: w_mps, unit: m/s, sigma: 0.5}
        q: {column: q_dps, unit: deg/s, sigma: 0.05}
        r: {column: r_dps, unit: deg/s, sigma: 0.05}
      window_s: [0.0, 12.0]

environment:
  density_scale: 1.0
  inverse_square_gravity: true
  g0: 9.80665

experiment:
  step_s: 0.01              # the master grid; the outputs reach the samples by a cubic spline
  max_step_s: 0.02
  stop: {altitude_below_ft: 245000}
  max_time_s: 60.0

objective:
  candidate: candidate
  weights: {u: 1, v: 1, w: 1, q: 1, r: 1}   # unused by a file reference (weighted by sigma)

optimization:
  free: [m, x_cm, Ixx, I, C_A_scale]
  bounds:
    m: [1.0e-6, 14.996]
    x_cm: [-0.125, 0.125]
    Ixx: [0.5, 0.8]
    I: [3.0, 6.234375]
    C_A_scale: [0.8, 1.2]
  constraints:
    - name: I_lower
      linear: {I: 1.0, m: -0.015625}
      lower: 3.0
    - name: I_upper
      linear: {I: 1.0, m: -0.015625}
      upper: 6.0
  method: least_squares
  start: box_centre         # the reference's mass properties are unknown (data)
  max_iterations: 80

# How the fit's design scores against the data when what the model assumes is off: each
# sample flies the candidate from a dispersed entry state, density and aero scales (the
# samples are what they were: only the candidate moves).
robustness:
  samples: 50
  seed: 0
  dispersions:
    flight_path_angle_deg: {distribution: normal, sigma: 0.05}
    q_rad_s: {distribution: normal, sigma: 0.002}
    density_scale: {distribution: normal, sigma: 0.02, applies_to: candidate}
    C_N_scale: {distribution: normal, sigma: 0.01, applies_to: candidate}
  second_design: {x_cm: -0.20, Ixx: -0.05, I: -0.05}

# Which flight to fly next (`trajmatch rank-flights`, docs/matching.md "Experiment design"): each
# candidate repeats the flight above (its channels, sigmas and sample times) from its own entry,
# ranked by how much it would shrink m's Cramer-Rao bound at the fit.
flight_design:
  parameters: [m]
  criterion: A
  flights:
    - name: repeat            # the same flight again: every bound / sqrt 2
    - name: spin
      initial_state: {p_bar_rad_s: 4.0}
  ranges:
    flight_path_angle_deg: [-40, -20, 3]
