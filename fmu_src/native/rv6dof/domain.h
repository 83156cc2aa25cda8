/* Where the nonrolling-frame model is valid (mirror of rv6dof/domain.py). */
#ifndef RV_DOMAIN_H
#define RV_DOMAIN_H

#include <stddef.h>

#include "dynamics.h"
#include "visibility.h"

RV_INTERNAL_BEGIN

/* How far below the surface a round-Earth state may be (m) before it counts as
   underground (the geodetic conversion's round-off); the flat test is exact. */
#define GROUND_TOLERANCE_M 1e-3

/* Altitude of o (m): -Z on the flat Earth, the geodetic altitude on a round one.
   RV_OK, or where Python raises (numerics.h). */
int rv_altitude_of(const double state[STATE_SIZE], const FlightModel *model, double *altitude);

/* 0 inside the domain; 1 outside, with why in problem (Python's message).
   model: its Earth (flat or round) only. */
int rv_domain_problem(const double state[STATE_SIZE], const FlightModel *model, char *problem, size_t size);

RV_INTERNAL_END

#endif
