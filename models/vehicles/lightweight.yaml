# Lightweight vehicle: 10 % of the full-weight mass, the same outer shape
# (hence the same aerodynamic database). Its mass properties are what the
# optimisation designs; the values here are only a nominal design that
# `trajmatch simulate` flies when no other parameters are given.
vehicle:
  name: lightweight vehicle
  description: 10 % of the mass of the full-weight vehicle, identical external shape.
  parameters:
    m: 14.996            # kg, the Table 2 upper bound (0.1 m2)
    x_cm: 0.0            # m from o, positive toward the nose
    Ixx: 0.65            # kg m^2
    I: 4.5               # kg m^2, transverse, about o
    reference_station: 0.91
