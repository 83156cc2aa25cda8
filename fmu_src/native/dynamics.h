/* Equations of motion in the nonrolling frame (mirror of rv6dof/dynamics.py). */
#ifndef RV_DYNAMICS_H
#define RV_DYNAMICS_H

#include "model.h"

enum { STATE_SIZE = 11 };  /* X, Y, Z, psi, theta, u, v, w, p_bar, q, r (rv6dof.frames) */

/* dx/dt (SI) into out; thrust (N) along n1. Returns 0, or -1 where Python's
   math.cos/sin raise ValueError (an infinite angle): the stage is not finite. */
int state_derivative(const double state[STATE_SIZE], const FlightModel *model, double thrust,
                     double out[STATE_SIZE]);

#endif
