/* Equations of motion in the nonrolling frame (mirror of rv6dof/dynamics.py). */
#ifndef RV_DYNAMICS_H
#define RV_DYNAMICS_H

#include "model.h"
#include "visibility.h"

RV_INTERNAL_BEGIN

enum { STATE_SIZE = 11 };  /* X, Y, Z, psi, theta, u, v, w, p_bar, q, r (rv6dof.frames) */

/* dx/dt (SI) into out; thrust (N) along n1. mass: the current (m, x_cm, Ixx, I_cm)
   of a vehicle burning propellant (propulsion.h, loaded); NULL = the model's own
   (dry) mass properties. RV_OK, or where Python raises (numerics.h; an infinite
   angle, or a round-Earth term): the stage is not finite. */
int rv_state_derivative(const double state[STATE_SIZE], const FlightModel *model, double thrust,
                        const double *mass, double out[STATE_SIZE]);

/* (altitude m, gravity in N m/s^2, velocity relative to the air in N m/s) on a
   round Earth. position: (X, Y, Z) of o in I0 (m); trig: (cos psi, sin psi, cos
   theta, sin theta); velocity_n: (u, v, w); v_heading = cos(theta) u + sin(theta) w.
   RV_OK, or where Python raises (numerics.h). */
int rv_round_earth_terms(const RoundEarth *earth, const double position[3], const double trig[4],
                         const double velocity_n[3], double v_heading, double *altitude, double gravity_n[3],
                         double air_n[3]);

RV_INTERNAL_END

#endif
