# Full-weight re-entry vehicle: the method's Table 1 (the target).
# Mass properties about the reference point o, 0.91 m behind the nose; SI units.
vehicle:
  name: full-weight vehicle (Table 1)
  description: >
    Sphere-cone, nose radius 5 cm, base radius 25 cm, length 152 cm; centre of
    mass at o (91 cm behind the nose). Elsewhere the source quotes 149.7 kg and
    22.500 kg m^2; Table 1's values are used.
  parameters:
    m: 149.96            # kg
    x_cm: 0.0            # m from o, positive toward the nose
    Ixx: 2.56            # kg m^2, axial
    I: 22.477            # kg m^2, transverse, about o
    reference_station: 0.91   # m behind the nose: where point o is
