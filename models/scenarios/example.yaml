# The method's worked example: a lightweight vehicle (10 % of the mass, same
# outer shape) designed to fly like the full-weight vehicle from 400,000 ft
# down to 245,000 ft.
#
# The method's source publishes neither the initial conditions nor the
# aerodynamics. The project's choices, stated here:
#  - start state: V = 7,000 m/s, flight-path angle -25 deg, 3 deg angle of
#    attack in the pitch plane, psi = 0, body spin 2 pi rad/s (1 rev/s),
#    q = 0.02 rad/s, r = 0.01 rad/s, at 400,000 ft;
#  - aerodynamics: the FMU's bundled sphere-cone database (models/aero/,
#    free-molecular to continuum, see models/aero/README.md);
#  - atmosphere: US Standard Atmosphere 1976, inverse-square gravity.
scenario:
  name: lightweight vehicle matching the full-weight vehicle, 400,000 to 245,000 ft
  fmu: native              # native (build/RV6DOF_native.fmu), native3 (its FMI 3.0 twin), python (build/RV6DOF.fmu) or a path

components:
  target:
    vehicle: ../vehicles/full_weight.yaml
  candidate:
    vehicle: ../vehicles/lightweight.yaml

initial_state:              # the same for every component
  altitude_ft: 400000
  speed_m_s: 7000.0
  flight_path_angle_deg: -25.0
  angle_of_attack_deg: 3.0
  psi_deg: 0.0
  p_bar_rad_s: 6.283185307179586
  q_rad_s: 0.02
  r_rad_s: 0.01

environment:
  density_scale: 1.0
  inverse_square_gravity: true
  g0: 9.80665

experiment:
  step_s: 0.01              # communication step
  max_step_s: 0.02          # longest RK4 substep inside the FMU (1.7e-8 of range, scripts/convergence_study.py)
  stop:                     # final time: first grid point at or below
    component: target
    altitude_below_ft: 245000
  max_time_s: 60.0

objective:
  reference: target
  candidate: candidate
  # W = diag(0,0,0,0,0, 1,1,1, 1,1,1): velocities and rates only, unscaled
  # (the similarity start makes scaling unnecessary, as in the method).
  weights: {X: 0, Y: 0, Z: 0, psi: 0, theta: 0, u: 1, v: 1, w: 1, p_bar: 1, q: 1, r: 1}
  epsilon_tolerance: 0.05   # SMM tolerance (fraction) for robustness statistics

similarity:
  min_static_margin: 0.0    # at the lowest altitude of the window

optimization:
  free: [m, x_cm, Ixx, I]
  bounds:                   # Table 2
    m: [1.0e-6, 14.996]     # 0 < m1 <= 0.1 m2 (the FMU's floor: it flies no m below 1e-6 kg)
    x_cm: [-0.125, 0.125]
    Ixx: [0.5, 0.8]
    I: [3.0, 6.234375]      # envelope of the m-dependent bounds below
  constraints:              # 3.0 + m x_max^2 <= I <= 6.0 + m x_max^2, x_max = 0.125 m
    - name: I_lower
      linear: {I: 1.0, m: -0.015625}
      lower: 3.0
    - name: I_upper
      linear: {I: 1.0, m: -0.015625}
      upper: 6.0
  method: SLSQP             # SLSQP (the method's SQP) | least_squares (TRF; the I constraints become a bound on I - m x_max^2)
  start: similarity         # similarity | box_centre | {m: ..., x_cm: ..., Ixx: ..., I: ...}
  max_iterations: 40
  ftol: 1.0e-12             # SLSQP's own stop inside a round (phi = 1 at each round's start)
  optimality_tolerance: 1.0e-6   # converged: the Gauss-Newton step left < 1e-6 of each bound range
  jacobian: forward         # residual Jacobian from n + 1 flights (central: 2 n + 1)
  finite_difference_step: 1.0e-4   # in scaled parameters (each bound range = 1)
  penalty: 1.0e3            # scaled J of a candidate the FMU rejects
  workers: 1                # parallel gradient flights (threads with the native FMU, processes with the python one)
  # static_margin_min: 0.0  # optional: x_cm >= x_cp at the window's bottom + this margin x L
  #                         # (statically stable there); Table 2 has no such constraint

# Monte Carlo dispersions for `trajmatch robustness` (docs/scale.md). The
# spreads are the project's choices, not the method's: build tolerances of the
# lightweight vehicle's mass properties (the method's check moves the centre
# of mass 20 % and the inertias about 5 %), entry-state errors shared by both
# vehicles (they start from the same state), an atmosphere density error
# shared by both, and scale errors on the candidate's aerodynamic coefficients.
# uniform: nominal +- half_width; normal: sigma; relative: a fraction of
# |nominal|, else in the key's unit (deg for *_deg, SI otherwise).
robustness:
  samples: 200              # default of --samples
  seed: 0                   # default of --seed
  dispersions:
    m: {distribution: normal, sigma: 0.005, relative: true}
    x_cm: {distribution: uniform, half_width: 0.20, relative: true}
    Ixx: {distribution: uniform, half_width: 0.05, relative: true}
    I: {distribution: uniform, half_width: 0.05, relative: true}
    speed_m_s: {distribution: normal, sigma: 10.0}
    flight_path_angle_deg: {distribution: normal, sigma: 0.1}
    angle_of_attack_deg: {distribution: uniform, half_width: 0.5}
    p_bar_rad_s: {distribution: normal, sigma: 0.05, relative: true}
    q_rad_s: {distribution: normal, sigma: 0.005}
    r_rad_s: {distribution: normal, sigma: 0.005}
    density_scale: {distribution: normal, sigma: 0.05, applies_to: both}
    C_A_scale: {distribution: normal, sigma: 0.02, applies_to: candidate}
    C_N_scale: {distribution: normal, sigma: 0.02, applies_to: candidate}
    C_m_scale: {distribution: normal, sigma: 0.02, applies_to: candidate}
  second_design: {x_cm: -0.20, Ixx: -0.05, I: -0.05}   # relative moves of the nominal design
