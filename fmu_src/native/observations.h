/* Derived flight quantities reported alongside the state (mirror of rv6dof/observations.py). */
#ifndef RV_OBSERVATIONS_H
#define RV_OBSERVATIONS_H

#include "dynamics.h"

enum { OBSERVATION_SIZE = 11 };  /* altitude speed alpha_total mach qbar knudsen F_Ax F_Ay F_Az x_cp static_margin */

void observe(const double state[STATE_SIZE], const FlightModel *model, double thrust,
             double out[OBSERVATION_SIZE]);

#endif
