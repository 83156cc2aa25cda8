/* Derived flight quantities reported alongside the state (mirror of rv6dof/observations.py). */
#ifndef RV_OBSERVATIONS_H
#define RV_OBSERVATIONS_H

#include "dynamics.h"

/* altitude speed alpha_total mach qbar knudsen F_Ax F_Ay F_Az x_cp static_margin
   latitude longitude flight_path_angle heading */
enum { OBSERVATION_SIZE = 15 };

/* The observations at `state` and time (s); thrust (N) along n1. */
void observe(const double state[STATE_SIZE], const FlightModel *model, double thrust, double time_s,
             double out[OBSERVATION_SIZE]);

/* (geodetic latitude, longitude, flight-path angle, heading), rad, of the velocity
   relative to the Earth air_n (N components) at time_s; flat Earth: the start point's. */
void ground_track(const double state[STATE_SIZE], const FlightModel *model, const double air_n[3],
                  double time_s, double out[4]);

#endif
