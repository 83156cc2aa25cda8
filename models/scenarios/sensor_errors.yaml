# Fitting telemetry with sensor errors (models/telemetry/biased_late_flight.csv, SYNTHETIC: the
# shipped flight's truth, noise and seed, with its q gyro reading 0.25 deg/s high, five times its
# noise, and every time tag 20 ms late; scripts/make_synthetic_telemetry.py wrote it). The fit
# frees a q bias and a time-tag offset beside the vehicle's parameters: each enters the residual
# through what the sensor reads, (1 + scale) y(t - offset) + bias (docs/matching.md, "Sensor errors").
scenario:
  name: telemetry with a gyro bias and late time tags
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
      file: ../telemetry/biased_late_flight.csv
      time: {column: t, unit: s}
      channels:               # FMU output: the file's column, its unit, the noise sigma (that unit)
        u: {column: u_mps, unit: m/s, sigma: 0.5}
        v: {column: v_mps, unit: m/s, sigma: 0.5}
        w: {column: w_mps, unit: m/s, sigma: 0.5}
        q: {column: q_dps, unit: deg/s, sigma: 0.05, bias: [-1.0, 1.0]}   # a free bias (deg/s)
        r: {column: r_dps, unit: deg/s, sigma: 0.05}
      time_offset_s: [-0.05, 0.05]   # free: the tags' error (s)
      window_s: [0.1, 12.0]          # inside the flight for every offset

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

