/* Where the nonrolling-frame model is valid: psi' = r / cos(theta) is singular at
   theta = +-90 deg, and the model ends at the ground (mirror of rv6dof/domain.py). */
#include "numerics.h"
#include "domain.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "text.h"

int rv_altitude_of(const double state[STATE_SIZE], const FlightModel *model, double *altitude)
{
    if (!model->has_earth) {
        *altitude = -state[2];
        return RV_OK;
    }
    double rho[3], latitude;
    rv_from_centre(&model->earth, state, rho);
    return rv_geodetic(&model->earth, rho, &latitude, altitude);
}

int rv_domain_problem(const double state[STATE_SIZE], const FlightModel *model, char *problem, size_t size)
{
    double theta = state[4];
    double sum = 0.0;  /* sum(state): left to right, so a sum that overflows is not finite either */
    for (int i = 0; i < STATE_SIZE; i++) sum += state[i];
    char a[RV_REPR_SIZE], b[RV_REPR_SIZE];
    if (!isfinite(sum)) {
        size_t n = (size_t)snprintf(problem, size, "state is not finite: (");
        for (int i = 0; i < STATE_SIZE && n < size; i++)
            n += (size_t)snprintf(problem + n, size - n, "%s%s", rv_repr_double(state[i], a),
                                  i + 1 < STATE_SIZE ? ", " : ")");
        return 1;
    }
    if (cos(theta) < model->cos_theta_limit) {
        double theta_limit = rv_theta_limit_rad();
        double theta_deg = theta * (180.0 / RV_PI);
        snprintf(problem, size, "pitch angle theta = %s deg is within %s deg of the +-90 deg "
                 "singularity of the nonrolling frame", rv_fixed_double(theta_deg, 3, a),
                 rv_fixed_double(90 - theta_limit * (180.0 / RV_PI), 1, b));
        return 1;
    }
    if (!model->has_earth) {
        if (-state[2] < 0.0) {
            snprintf(problem, size, "altitude %s m is below the ground (0 m)", rv_fixed_double(-state[2], 1, a));
            return 1;
        }
        return 0;
    }
    double altitude;
    if (rv_altitude_of(state, model, &altitude) != RV_OK) {
        /* Python raises here (within ~43 km of the Earth's centre): stop with a reason instead */
        snprintf(problem, size, "the geodetic altitude is not defined at this state (near the Earth's centre)");
        return 1;
    }
    if (altitude < -GROUND_TOLERANCE_M) {
        snprintf(problem, size, "altitude %s m is below the ground (0 m)", rv_fixed_double(altitude, 3, a));
        return 1;
    }
    return 0;
}
