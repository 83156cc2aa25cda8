#include "numerics.h"
#include "gravity.h"

double rv_gravity(double altitude_m, double g0, int inverse_square)
{
    if (!inverse_square) return g0;
    double ratio = EARTH_RADIUS_M / (EARTH_RADIUS_M + altitude_m);
    return g0 * ratio * ratio;
}
