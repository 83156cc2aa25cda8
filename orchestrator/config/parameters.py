"""Names and units shared by the scenario's sections."""

FT = 0.3048
"""Metres per foot (altitude_ft keys)."""

DESIGN_PARAMETERS = ("m", "x_cm", "Ixx", "I")
"""The candidate's design: mass (kg), centre of mass from o (m), roll and transverse inertia (kg m^2)."""

VEHICLE_PARAMETERS = DESIGN_PARAMETERS + ("reference_station", "aero_database")
