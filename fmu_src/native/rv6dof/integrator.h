/* Fixed-step RK4 integration (mirror of rv6dof/integrator.py). */
#ifndef RV_INTEGRATOR_H
#define RV_INTEGRATOR_H

#include <stddef.h>

#include "dynamics.h"
#include "visibility.h"

RV_INTERNAL_BEGIN

/* One classical RK4 step of length h (s): out = x + h/6 (k1 + 2 (k2 + k3) + k4).
   masses: the vehicle's (m, x_cm, Ixx, I_cm) at the step's start, middle and end
   (propulsion.h), for the stages there; NULL = the model's, constant.
   RV_OK, or where Python raises in a stage (numerics.h). */
int rv_rk4_step(const double state[STATE_SIZE], double h, const FlightModel *model, double thrust,
                const double (*masses)[4], double out[STATE_SIZE]);

/* Most substeps one communication step may take (rv6dof.integrator.MAX_SUBSTEPS). */
#define RV_MAX_SUBSTEPS 100000

/* Number of equal substeps no longer than max_step that make up dt; dt / max_step
   must be within the cap (rv_substep_problem). */
long long rv_substep_count(double dt, double max_step);

/* 0, or 1 with the reason in problem when a step of dt (s) in substeps of max_step (s)
   would take more than RV_MAX_SUBSTEPS (integrator.substep_problem). */
int rv_substep_problem(double dt, double max_step, char *problem, size_t size);

/* Integrate state over one communication step dt in place. 0, or 1 with the last
   good state kept and the reason in problem (domain exit or a non-finite stage). */
int rv_advance(double state[STATE_SIZE], double dt, double max_step, const FlightModel *model,
               double thrust, char *problem, size_t size);

/* advance for a vehicle with a motor (model->has_propellant; BurnStep): *propellant
   (kg) left at the step's start, thrust (N, >= 0, checked by the caller) held over
   the step while propellant lasts. The mass properties at each RK4 stage are the
   dry vehicle's plus the propellant left at that stage's time, linear in time; a
   substep in which the propellant runs out is split at the burn-out time, with no
   thrust after it. state and *propellant are updated in place (to the last good
   piece when it stops); *burnt_out is set to 1 and *burnout to the burn-out time
   (s from the step's start) when it burns out in this step. 0, or 1 with the
   reason in problem. */
int rv_advance_burning(double state[STATE_SIZE], double *propellant, double dt, double max_step,
                       const FlightModel *model, double thrust, int *burnt_out, double *burnout,
                       char *problem, size_t size);

/* One communication step of any vehicle (integrator.fly_step): advance without a
   motor (*propellant unchanged, no burn-out), advance_burning with one, whose thrust
   must not be negative (thrust_problem). What the FMU calls once per doStep; state
   and *propellant are updated in place as those do. 0, or 1 with the reason in problem. */
int rv_fly_step(double state[STATE_SIZE], double *propellant, double dt, double max_step,
                const FlightModel *model, double thrust, int *burnt_out, double *burnout,
                char *problem, size_t size);
RV_INTERNAL_END

#endif
