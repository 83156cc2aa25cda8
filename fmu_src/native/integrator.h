/* Fixed-step RK4 integration (mirror of rv6dof/integrator.py). */
#ifndef RV_INTEGRATOR_H
#define RV_INTEGRATOR_H

#include <stddef.h>

#include "dynamics.h"

/* One classical RK4 step of length h (s): out = x + h/6 (k1 + 2 (k2 + k3) + k4).
   RV_OK, or where Python raises in a stage (numerics.h). */
int rk4_step(const double state[STATE_SIZE], double h, const FlightModel *model, double thrust,
             double out[STATE_SIZE]);

/* Number of equal substeps no longer than max_step that make up dt. */
long long substep_count(double dt, double max_step);

/* Integrate state over one communication step dt in place. 0, or 1 with the last
   good state kept and the reason in problem (domain exit or a non-finite stage). */
int advance(double state[STATE_SIZE], double dt, double max_step, const FlightModel *model,
            double thrust, char *problem, size_t size);

#endif
