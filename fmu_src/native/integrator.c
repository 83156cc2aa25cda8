/* Fixed-step classical Runge-Kutta (RK4) integration of the equations of motion.
   A communication step dt is split into n = ceil(dt / max_step) equal substeps. */
#include "numerics.h"
#include "integrator.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "domain.h"

static void axpy(const double x[STATE_SIZE], double h, const double k[STATE_SIZE], double out[STATE_SIZE])
{
    for (int i = 0; i < STATE_SIZE; i++) out[i] = x[i] + h * k[i];
}

int rk4_step(const double state[STATE_SIZE], double h, const FlightModel *model, double thrust,
             double out[STATE_SIZE])
{
    double k1[STATE_SIZE], k2[STATE_SIZE], k3[STATE_SIZE], k4[STATE_SIZE], stage[STATE_SIZE];
    double half = 0.5 * h;
    int status;
    if ((status = state_derivative(state, model, thrust, k1)) != RV_OK) return status;
    axpy(state, half, k1, stage);
    if ((status = state_derivative(stage, model, thrust, k2)) != RV_OK) return status;
    axpy(state, half, k2, stage);
    if ((status = state_derivative(stage, model, thrust, k3)) != RV_OK) return status;
    axpy(state, h, k3, stage);
    if ((status = state_derivative(stage, model, thrust, k4)) != RV_OK) return status;
    double sixth = h / 6.0;
    for (int i = 0; i < STATE_SIZE; i++)
        out[i] = state[i] + sixth * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
    return RV_OK;
}

long long substep_count(double dt, double max_step)
{
    if (dt <= max_step) return 1;  /* the usual case, answered without the float round trip */
    return (long long)ceil(dt / max_step * (1.0 - 1e-12));
}

int advance(double state[STATE_SIZE], double dt, double max_step, const FlightModel *model,
            double thrust, char *problem, size_t size)
{
    long long n = substep_count(dt, max_step);
    double h = dt / (double)n;
    double trial[STATE_SIZE];
    for (long long i = 0; i < n; i++) {
        int status = rk4_step(state, h, model, thrust, trial);
        if (status != RV_OK) {   /* Python's ArithmeticError or ValueError, named as Python names it */
            snprintf(problem, size, "state is not finite within an RK4 stage (%s)",
                     status == RV_FLOAT_DIVISION_BY_ZERO ? "float division by zero" : "math domain error");
            return 1;
        }
        if (domain_problem(trial, model, problem, size)) return 1;
        memcpy(state, trial, sizeof trial);
    }
    return 0;
}
