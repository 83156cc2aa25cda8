/* Fixed-step classical Runge-Kutta (RK4) integration of the equations of motion.
   A communication step dt is split into n = ceil(dt / max_step) equal substeps. */
#include "numerics.h"
#include "integrator.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "domain.h"
#include "propulsion.h"
#include "text.h"

static void axpy(const double x[STATE_SIZE], double h, const double k[STATE_SIZE], double out[STATE_SIZE])
{
    for (int i = 0; i < STATE_SIZE; i++) out[i] = x[i] + h * k[i];
}

int rv_rk4_step(const double state[STATE_SIZE], double h, const FlightModel *model, double thrust,
                const double (*masses)[4], double out[STATE_SIZE])
{
    double k1[STATE_SIZE], k2[STATE_SIZE], k3[STATE_SIZE], k4[STATE_SIZE], stage[STATE_SIZE];
    double half = 0.5 * h;
    const double *start = masses ? masses[0] : NULL, *middle = masses ? masses[1] : NULL,
                 *end = masses ? masses[2] : NULL;
    int status;
    if ((status = rv_state_derivative(state, model, thrust, start, k1)) != RV_OK) return status;
    axpy(state, half, k1, stage);
    if ((status = rv_state_derivative(stage, model, thrust, middle, k2)) != RV_OK) return status;
    axpy(state, half, k2, stage);
    if ((status = rv_state_derivative(stage, model, thrust, middle, k3)) != RV_OK) return status;
    axpy(state, h, k3, stage);
    if ((status = rv_state_derivative(stage, model, thrust, end, k4)) != RV_OK) return status;
    double sixth = h / 6.0;
    for (int i = 0; i < STATE_SIZE; i++)
        out[i] = state[i] + sixth * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
    return RV_OK;
}

/* Python's ArithmeticError or ValueError in a stage, named as Python names it: 1. */
static int stage_problem(int status, char *problem, size_t size)
{
    snprintf(problem, size, "state is not finite within an RK4 stage (%s)",
             status == RV_FLOAT_DIVISION_BY_ZERO ? "float division by zero" : "math domain error");
    return 1;
}

long long rv_substep_count(double dt, double max_step)
{
    if (dt <= max_step) return 1;  /* the usual case, answered without the float round trip */
    return (long long)ceil(dt / max_step * (1.0 - 1e-12));
}

int rv_substep_problem(double dt, double max_step, char *problem, size_t size)
{
    double n = dt <= max_step ? 1.0 : ceil(dt / max_step * (1.0 - 1e-12));   /* as a double: no overflow */
    if (n <= RV_MAX_SUBSTEPS) return 0;
    char a[RV_REPR_SIZE], b[RV_REPR_SIZE];
    snprintf(problem, size, "communication step size %s s needs more than %d substeps of max_step = %s s "
             "(the cap per doStep): not integrated; take shorter communication steps",
             rv_repr_double(dt, a), RV_MAX_SUBSTEPS, rv_repr_double(max_step, b));
    return 1;
}

int rv_advance(double state[STATE_SIZE], double dt, double max_step, const FlightModel *model,
               double thrust, char *problem, size_t size)
{
    long long n = rv_substep_count(dt, max_step);
    double h = dt / (double)n;
    double trial[STATE_SIZE];
    for (long long i = 0; i < n; i++) {
        int status = rv_rk4_step(state, h, model, thrust, NULL, trial);
        if (status != RV_OK) return stage_problem(status, problem, size);
        if (rv_domain_problem(trial, model, problem, size)) return 1;
        memcpy(state, trial, sizeof trial);
    }
    return 0;
}

/* One piece of a substep (integrator._burn_pieces): its start and length (s), its
   thrust (N), whether it burns (then the propellant at its start, middle and end,
   kg; else the dry vehicle) and the propellant after it (kg). */
typedef struct {
    double start, length, thrust;
    int burning;
    double stages[3];
    double left;
} burn_piece;

/* The pieces of one substep of h (1 or 2) into pieces; the count. */
static int burn_pieces(double propellant, double mass_flow, double h, double thrust, burn_piece pieces[2])
{
    burn_piece *first = &pieces[0];
    if (propellant == 0.0) {   /* burnt out (or never loaded): dry vehicle, thrust cut */
        *first = (burn_piece){0.0, h, 0.0, 0, {0.0, 0.0, 0.0}, 0.0};
        return 1;
    }
    if (mass_flow == 0.0) {    /* not burning: constant mass */
        *first = (burn_piece){0.0, h, thrust, 1, {propellant, propellant, propellant}, propellant};
        return 1;
    }
    double time_left = propellant / mass_flow;
    double end = propellant - mass_flow * h;
    if (time_left > h && end > 0.0) {
        *first = (burn_piece){0.0, h, thrust, 1, {propellant, propellant - mass_flow * (0.5 * h), end}, end};
        return 1;
    }
    if (h < time_left) time_left = h;   /* min(time_left, h): burn-out in this substep, split it there */
    *first = (burn_piece){0.0, time_left, thrust, 1,
                          {propellant, propellant - mass_flow * (0.5 * time_left), 0.0}, 0.0};
    if (!(time_left < h)) return 1;
    pieces[1] = (burn_piece){time_left, h - time_left, 0.0, 0, {0.0, 0.0, 0.0}, 0.0};
    return 2;
}

int rv_advance_burning(double state[STATE_SIZE], double *propellant, double dt, double max_step,
                       const FlightModel *model, double thrust, int *burnt_out, double *burnout,
                       char *problem, size_t size)
{
    double mass_flow = thrust / rv_exhaust_velocity(&model->propellant);
    long long n = rv_substep_count(dt, max_step);
    double h = dt / (double)n;
    double trial[STATE_SIZE], masses[3][4];
    burn_piece pieces[2];
    *burnt_out = 0;
    for (long long index = 0; index < n; index++) {
        int count = burn_pieces(*propellant, mass_flow, h, thrust, pieces);
        for (int j = 0; j < count; j++) {
            const burn_piece *piece = &pieces[j];
            if (piece->burning)
                for (int k = 0; k < 3; k++) rv_loaded(&model->loaded_mass, piece->stages[k], masses[k]);
            int status = rv_rk4_step(state, piece->length, model, piece->thrust,
                                     piece->burning ? (const double (*)[4])masses : NULL, trial);
            if (status != RV_OK) return stage_problem(status, problem, size);
            if (rv_domain_problem(trial, model, problem, size)) return 1;
            if (piece->left == 0.0 && *propellant > 0.0) {
                *burnt_out = 1;
                *burnout = (double)index * h + piece->start + piece->length;
            }
            memcpy(state, trial, sizeof trial);
            *propellant = piece->left;
        }
    }
    return 0;
}

int rv_fly_step(double state[STATE_SIZE], double *propellant, double dt, double max_step,
                const FlightModel *model, double thrust, int *burnt_out, double *burnout,
                char *problem, size_t size)
{
    *burnt_out = 0;
    if (!model->has_propellant) return rv_advance(state, dt, max_step, model, thrust, problem, size);
    if (rv_thrust_problem(thrust, problem, size)) return 1;
    return rv_advance_burning(state, propellant, dt, max_step, model, thrust, burnt_out, burnout, problem, size);
}
