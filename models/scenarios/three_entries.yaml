# Three experiments, one design: the candidate is fitted to three flights of a
# target with known mass properties (the lightweight vehicle at m = 10 kg,
# x_cm = -0.05 m, Ixx = 0.62, I = 5.2 kg m^2), entered at flight-path angles of
# -20, -25 and -30 deg, each flight with its own start and the same weights.
# The measurement noise below (per sample, 0.01 s) is stated so that the
# Cramer-Rao bounds of each flight alone and of the three together can be
# compared: `trajmatch optimize` prints them side by side.
scenario:
  name: three entry angles, one design
  fmu: native

components:
  target:
    vehicle: ../vehicles/lightweight.yaml
    parameters: {m: 10.0, x_cm: -0.05, Ixx: 0.62, I: 5.2}   # and C_A_scale 1 (the FMU's default)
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
  - name: entry_20
    initial_state: {flight_path_angle_deg: -20.0}
    reference: target
  - name: entry_25
    initial_state: {flight_path_angle_deg: -25.0}
    reference: target
  - name: entry_30
    initial_state: {flight_path_angle_deg: -30.0}
    reference: target

environment:
  density_scale: 1.0
  inverse_square_gravity: true
  g0: 9.80665

experiment:
  step_s: 0.01
  max_step_s: 0.02
  stop:                     # each reference flight stops at the first grid point below
    altitude_below_ft: 245000
  max_time_s: 60.0

objective:
  candidate: candidate
  # W_c = 1 / sigma_c^2: J is the output-error cost of the stated noise (velocities 1 m/s,
  # pitch and yaw rates 1e-3 rad/s per sample of 0.01 s)
  weights: {u: 1.0, v: 1.0, w: 1.0, q: 1.0e6, r: 1.0e6}
  noise: {u: 1.0, v: 1.0, w: 1.0, q: 1.0e-3, r: 1.0e-3}

optimization:
  free: [m, x_cm, Ixx, I, C_A_scale]   # C_A_scale: the FMU's factor on the axial force coefficient
  bounds:
    C_A_scale: [0.8, 1.2]
    m: [1.0e-6, 14.996]     # the FMU's floor (it flies no m below 1e-6 kg) to 0.1 m2
    x_cm: [-0.125, 0.125]
    Ixx: [0.5, 0.8]
    I: [3.0, 6.234375]
  constraints:
    - name: I_lower
      linear: {I: 1.0, m: -0.015625}
      lower: 3.0
    - name: I_upper
      linear: {I: 1.0, m: -0.015625}
      upper: 6.0
  method: least_squares
  start: similarity         # the rules of thumb on the first experiment
  max_iterations: 60

# The Monte Carlo (`trajmatch robustness`) and the robust design (`optimize --robust N`) over
# the three flights: each sample is one set of errors, flown in every experiment and scored as
# the fit scores (J = sum of the experiments'). A design dispersion moves the one vehicle; an
# entry-state or density error moves every experiment's own value by the same amount.
robustness:
  samples: 50
  seed: 0
  dispersions:
    x_cm: {distribution: uniform, half_width: 0.20, relative: true}
    Ixx: {distribution: uniform, half_width: 0.05, relative: true}
    I: {distribution: uniform, half_width: 0.05, relative: true}
    flight_path_angle_deg: {distribution: normal, sigma: 0.1}
    q_rad_s: {distribution: normal, sigma: 0.005}
    density_scale: {distribution: normal, sigma: 0.05, applies_to: both}
    C_N_scale: {distribution: normal, sigma: 0.02, applies_to: candidate}
  second_design: {x_cm: -0.20, Ixx: -0.05, I: -0.05}
