# The worked example extended below 245,000 ft with thrust augmentation
# (docs/method.md, "Three-FMU system"): the lightweight vehicle carries a small
# solid motor whose thrust law (build/ThrustLaw.fmu) makes its axial specific
# force the full-weight vehicle's,
#     T = clamp(m a_ref - F_Ax_aero, 0, thrust_max),
# a_ref being the target's recorded axial specific force (an onboard schedule).
# Same vehicles, initial state, environment and weights as example.yaml; the
# window runs from 400,000 ft down to 100,000 ft.
#
# The motor, the project's choices: Isp = 250 s and thrust_max = 10 kN (a
# small solid motor), the propellant a point mass (radii of gyration 0) on the
# axis. Free: the dry mass properties and the propellant mass and station.
# Table 2 applies to the launch vehicle (dry + propellant):
#  - m + propellant_mass <= 14.996 kg (0.1 m2);
#  - x_cm and propellant_station in [-0.125, 0.125] m, so the launch centre of
#    mass, a mass-weighted mean of the two, is inside Table 2's bound too;
#  - 3.0 + m_L x_max^2 <= I_L <= 6.0 + m_L x_max^2 on the launch values
#    m_L = m + m_p, I_L = I + m_p x_p^2 (x_max = 0.125 m). This is nonlinear
#    in x_p; with |x_p| <= x_max, 0 <= m_p x_p^2 <= m_p x_max^2, so the two
#    LINEAR rows below imply it (an inner approximation): the lower one is
#    exact at x_p = 0, the upper one at |x_p| = x_max.
#  - Ixx_L = Ixx (point-mass propellant on the axis) in [0.5, 0.8].
scenario:
  name: thrust-augmented lightweight vehicle matching the full-weight vehicle, 400,000 to 100,000 ft
  fmu: native              # native (build/RV6DOF_native.fmu, the C twin), python or a path: any FMU with the propulsion variables

components:
  target:
    vehicle: ../vehicles/full_weight.yaml
  candidate:
    vehicle: ../vehicles/lightweight.yaml
    parameters:            # the motor; propellant_mass and propellant_station are free below
      propellant_mass: 6.0       # kg: start value (the rough estimate for 100,000 ft)
      specific_impulse: 250.0    # s
      propellant_station: 0.0    # m from o
      propellant_kxx: 0.0        # point mass
      propellant_k: 0.0
  motor:
    fmu: thrust_law        # build/ThrustLaw.fmu
    parameters:
      thrust_max: 10000.0  # N
      mode: drag_compensation

connections:               # outputs at t_k feed inputs over [t_k, t_k+1]; the law is evaluated first
  - connect(target.axial_specific_force, motor.a_ref)
  - connect(candidate.F_Ax_aero, motor.F_Ax_aero)
  - connect(candidate.mass, motor.mass)
  - connect(motor.thrust, candidate.thrust)

initial_state:              # the same for every vehicle (example.yaml)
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

experiment:                 # step_s: the communication step. The loop through the thrust law is
  # Jacobi (docs/method.md): the thrust over [t_k, t_k+1] is the law's answer to t_k-1, so it lags
  # the drag, which grows about 1 % per 0.01 s near 100,000 ft. At step_s = 0.01 that lag alone
  # leaves the design's speed 2.2e-2 (SMM) off the target's at the bottom (matched, |dV|/V <=
  # 1e-3, down to about 101,700 ft); at 0.005 the lag halves and the speed is matched over the
  # whole window (docs/examples.md, "Thrust-augmented example").
  step_s: 0.005
  max_step_s: 0.02
  stop:
    component: target
    altitude_below_ft: 100000
  max_time_s: 60.0

objective:
  reference: target
  candidate: candidate
  weights: {X: 0, Y: 0, Z: 0, psi: 0, theta: 0, u: 1, v: 1, w: 1, p_bar: 1, q: 1, r: 1}
  epsilon_tolerance: 0.05

similarity:
  min_static_margin: 0.0

optimization:
  free: [m, x_cm, Ixx, I, propellant_mass, propellant_station]
  bounds:
    m: [1.0e-6, 14.996]     # the FMU's floor (it flies no m below 1e-6 kg) to 0.1 m2
    x_cm: [-0.125, 0.125]
    Ixx: [0.5, 0.8]
    I: [3.0, 6.234375]
    propellant_mass: [0.0, 14.996]
    propellant_station: [-0.125, 0.125]
  constraints:
    - name: launch_mass        # m + m_p <= 0.1 m2
      linear: {m: 1.0, propellant_mass: 1.0}
      upper: 14.996
    - name: I_lower            # I - (m + m_p) x_max^2 >= 3.0 (implies the launch row)
      linear: {I: 1.0, m: -0.015625, propellant_mass: -0.015625}
      lower: 3.0
    - name: I_upper            # I - m x_max^2 <= 6.0 (implies the launch row)
      linear: {I: 1.0, m: -0.015625}
      upper: 6.0
  method: SLSQP
  start: similarity
  max_iterations: 12        # J is dominated by the transverse channels, unmatched below 245,000 ft
  ftol: 1.0e-6
  finite_difference_step: 1.0e-4
  penalty: 1.0e3
  workers: 1
  flat_fallback: false      # the flat direction (m with propellant_mass): the optimiser's values stand
