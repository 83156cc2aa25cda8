/* The doStep arguments the co-simulation layer accepts for FMI 2 and FMI 3 (cosimulation.c),
   the Python slaves' rule (fmu_src/rv6dof/communication.py): a communication step size in
   (0, 1e9] s, and a communication point at the instance's time (the start time, then where
   the last step ended) to 1e-9 of it (at least 1e-9 s), with |t| <= 1e12 s. */
#ifndef RV_COMMUNICATION_H
#define RV_COMMUNICATION_H

#include <math.h>

#define RV_TIME_TOLERANCE 1e-9    /* relative (at least 1e-9 s): a doStep's start against the instance's time */
#define RV_MAX_TIME_S 1e12        /* |currentCommunicationPoint| at most (s), about 31,700 years */
#define RV_MAX_STEP_SIZE_S 1e9    /* a communication step at most (s) */

/* 1 when step_size (s) is not a communication step size (NaN included). */
static inline int rv_bad_step_size(double step_size) { return !(step_size > 0.0) || step_size > RV_MAX_STEP_SIZE_S; }

/* 1 when a doStep may not start at t (s) on an instance at time (s). */
static inline int rv_bad_communication_point(double t, double time)
{
    return !(fabs(t) <= RV_MAX_TIME_S) || !(fabs(t - time) <= RV_TIME_TOLERANCE * fmax(1.0, fabs(time)));
}

#endif
