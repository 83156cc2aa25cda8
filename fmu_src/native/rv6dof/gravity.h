/* Gravity magnitude along +i3, down (mirror of rv6dof/gravity.py). */
#ifndef RV_GRAVITY_H
#define RV_GRAVITY_H

#include "visibility.h"

RV_INTERNAL_BEGIN

#define EARTH_RADIUS_M 6356766.0  /* effective Earth radius of the US Standard Atmosphere 1976 (m) */
#define STANDARD_GRAVITY 9.80665  /* g0 (m/s^2) */

/* g(h) = g0 (R_e / (R_e + h))^2, or g0 when inverse_square is 0 (m/s^2). */
double rv_gravity(double altitude_m, double g0, int inverse_square);

RV_INTERNAL_END

#endif
