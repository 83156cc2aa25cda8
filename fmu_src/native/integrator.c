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
    if (state_derivative(state, model, thrust, k1) != 0) return -1;
    axpy(state, half, k1, stage);
    if (state_derivative(stage, model, thrust, k2) != 0) return -1;
    axpy(state, half, k2, stage);
    if (state_derivative(stage, model, thrust, k3) != 0) return -1;
    axpy(state, h, k3, stage);
    if (state_derivative(stage, model, thrust, k4) != 0) return -1;
    double sixth = h / 6.0;
    for (int i = 0; i < STATE_SIZE; i++)
        out[i] = state[i] + sixth * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
    return 0;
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
        if (rk4_step(state, h, model, thrust, trial) != 0) {
            snprintf(problem, size, "state is not finite within an RK4 stage (math domain error)");
            return 1;
        }
        if (domain_problem(trial, problem, size)) return 1;
        memcpy(state, trial, sizeof trial);
    }
    return 0;
}
