"""rv6dof: six-DOF dynamics of an axisymmetric vehicle in the nonrolling frame.

The pure physics core of trajmatch. Plain float functions of (state, vehicle,
environment); no FMI, YAML or file I/O except in the explicit table loaders
(`load_atmosphere_table`, `load_aero_database`). The FMU slave, the
orchestrator and the tests all call this code.

Frames, state layout and signs follow docs/equations.md
(nonrolling frame N reached from the flat-Earth inertial frame I by yaw psi,
then pitch theta; see `rv6dof.frames`).
"""
