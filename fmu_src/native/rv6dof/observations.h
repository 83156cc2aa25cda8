/* Derived flight quantities reported alongside the state (mirror of rv6dof/observations.py). */
#ifndef RV_OBSERVATIONS_H
#define RV_OBSERVATIONS_H

#include "dynamics.h"
#include "visibility.h"

RV_INTERNAL_BEGIN

/* altitude speed alpha_total mach qbar knudsen F_Ax F_Ay F_Az x_cp static_margin
   latitude longitude flight_path_angle heading
   F_Ax_aero thrust_applied axial_specific_force mass propellant_remaining x_cm_now Ixx_now I_now */
enum { OBSERVATION_SIZE = 23, PROPULSION_OUTPUTS = 8 };

/* The observations at `state` and time (s); thrust: the input (N) along n1;
   propellant: the motor's propellant left (kg; ignored without a motor). */
void rv_observe(const double state[STATE_SIZE], const FlightModel *model, double thrust, double time_s,
                double propellant, double out[OBSERVATION_SIZE]);

/* (F_Ax_aero, thrust_applied, axial_specific_force, mass, propellant_remaining,
   x_cm_now, Ixx_now, I_now): the thrust applied now (the input without a motor,
   else the input while propellant is left and 0 after burn-out), (F_Ax_aero +
   thrust_applied) / mass, and the current mass properties (I about o). */
void rv_propulsion_outputs(const FlightModel *model, double thrust, double propellant, double f_aero,
                           double out[PROPULSION_OUTPUTS]);

/* (geodetic latitude, longitude, flight-path angle, heading), rad, of the velocity
   relative to the Earth air_n (N components) at time_s; flat Earth: the start point's. */
void rv_ground_track(const double state[STATE_SIZE], const FlightModel *model, const double air_n[3],
                     double time_s, double out[4]);

RV_INTERNAL_END

#endif
