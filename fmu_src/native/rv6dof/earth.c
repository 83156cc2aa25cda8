/* Round Earth models (mirror of rv6dof/earth.py, function for function and
   operation for operation; the bodies' constants come from rv6dof/bodies.py
   through the generated interface_table.h, see body.c). */
#include "numerics.h"
#include "earth.h"

#include <math.h>

#include "gravity.h"

static double dot(const double x[3], const double y[3])
{
    return x[0] * y[0] + x[1] * y[1] + x[2] * y[2];
}

/* max(x, 0.0) as Python evaluates it: 0.0 only where 0.0 > x (NaN and -0.0 pass through). */
static double at_least_zero(double x)
{
    return 0.0 > x ? 0.0 : x;
}

double rv_earth_b(const RoundEarth *earth)
{
    return earth->a * sqrt(1.0 - earth->e2);
}

void rv_round_earth(RoundEarth *earth, EarthKind kind, const double body[BODY_CONSTANTS], double latitude0,
                    double longitude0, double g0)
{
    double a, e2, gm, j2, omega;
    if (kind == EARTH_SPHERICAL) {
        a = EARTH_RADIUS_M; e2 = 0.0; gm = g0 * EARTH_RADIUS_M * EARTH_RADIUS_M; j2 = 0.0; omega = 0.0;
    } else {
        double f = body[BODY_F];
        a = body[BODY_A]; e2 = f * (2.0 - f); gm = body[BODY_GM]; j2 = body[BODY_J2]; omega = body[BODY_OMEGA];
    }
    double sp = sin(latitude0), cp = cos(latitude0), sl = sin(longitude0), cl = cos(longitude0);
    const double north[3] = {-sp * cl, -sp * sl, cp}, east[3] = {-sl, cl, 0.0}, down[3] = {-cp * cl, -cp * sl, -sp};
    double radius = a / sqrt(1.0 - e2 * sp * sp);  /* prime vertical radius of curvature */
    const double origin[3] = {radius * cp * cl, radius * cp * sl, radius * (1.0 - e2) * sp};
    /* I0 components of a vector with ECI components x: (north.x, east.x, down.x). */
    const double *axes[3] = {north, east, down};
    earth->kind = kind;
    earth->a = a;
    earth->e2 = e2;
    earth->gm = gm;
    earth->j2 = j2;
    earth->omega = omega;
    for (int i = 0; i < 3; i++) {
        earth->centre[i] = -dot(axes[i], origin);
        earth->k[i] = axes[i][2];
        earth->i0_to_eci[i][0] = north[i];
        earth->i0_to_eci[i][1] = east[i];
        earth->i0_to_eci[i][2] = down[i];
    }
}

void rv_from_centre(const RoundEarth *earth, const double position[3], double rho[3])
{
    const double *c = earth->centre;
    rho[0] = position[0] - c[0];
    rho[1] = position[1] - c[1];
    rho[2] = position[2] - c[2];
}

/* -GM/r^3 [(1 + 1.5 J2 (a/r)^2 (1 - 5 z^2/r^2)) rho + 3 J2 (a/r)^2 z k], z = k . rho */
int rv_gravitation(const RoundEarth *earth, const double rho[3], double out[3])
{
    double x = rho[0], y = rho[1], z_i0 = rho[2];
    double r2 = x * x + y * y + z_i0 * z_i0;
    double r = sqrt(r2);
    const double *k = earth->k;
    double z = k[0] * x + k[1] * y + k[2] * z_i0;
    if (r2 == 0.0) return RV_FLOAT_DIVISION_BY_ZERO;
    double oblate = earth->j2 * earth->a * earth->a / r2;
    double radial = 1.0 + 1.5 * oblate * (1.0 - 5.0 * z * z / r2);
    double axial = 3.0 * oblate * z;
    if (r2 * r == 0.0) return RV_FLOAT_DIVISION_BY_ZERO;
    double scale = -earth->gm / (r2 * r);
    out[0] = scale * (radial * x + axial * k[0]);
    out[1] = scale * (radial * y + axial * k[1]);
    out[2] = scale * (radial * z_i0 + axial * k[2]);
    return RV_OK;
}

void rv_air_velocity(const RoundEarth *earth, const double rho[3], const double velocity[3], double out[3])
{
    double w = earth->omega;
    const double *k = earth->k;
    out[0] = velocity[0] - w * (k[1] * rho[2] - k[2] * rho[1]);
    out[1] = velocity[1] - w * (k[2] * rho[0] - k[0] * rho[2]);
    out[2] = velocity[2] - w * (k[0] * rho[1] - k[1] * rho[0]);
}

/* Sphere: atan2 form and r - R. Ellipsoid: Heikkinen (1982), exact in closed
   form, as given in Zhu (1994), IEEE TAES 30(3). */
int rv_geodetic(const RoundEarth *earth, const double rho[3], double *latitude, double *altitude)
{
    const double *k = earth->k;
    double z = k[0] * rho[0] + k[1] * rho[1] + k[2] * rho[2];
    double p = sqrt(at_least_zero(rho[0] * rho[0] + rho[1] * rho[1] + rho[2] * rho[2] - z * z));
    if (earth->e2 == 0.0) {
        *latitude = atan2(z, p);
        *altitude = sqrt(p * p + z * z) - earth->a;
        return RV_OK;
    }
    double a = earth->a, e2 = earth->e2;
    double b = rv_earth_b(earth);
    double e4 = e2 * e2;
    double ep2 = e2 / (1.0 - e2);
    double f54 = 54.0 * b * b * z * z;
    double g = p * p + (1.0 - e2) * z * z - e2 * (a * a - b * b);
    if (g * g * g == 0.0) return RV_FLOAT_DIVISION_BY_ZERO;
    double c = e4 * f54 * p * p / (g * g * g);
    if (c * c + 2.0 * c < 0.0) return RV_MATH_DOMAIN_ERROR;
    double s = cbrt(1.0 + c + sqrt(c * c + 2.0 * c));
    if (s == 0.0) return RV_FLOAT_DIVISION_BY_ZERO;
    double kk = s + 1.0 + 1.0 / s;
    if (3.0 * kk * kk * g * g == 0.0) return RV_FLOAT_DIVISION_BY_ZERO;
    double big_p = f54 / (3.0 * kk * kk * g * g);
    double q = sqrt(1.0 + 2.0 * e4 * big_p);  /* >= 1 (or NaN): the divisions by q and 1 + q cannot fail */
    double r0 = (-(big_p * e2 * p) / (1.0 + q)
                 + sqrt(at_least_zero(0.5 * a * a * (1.0 + 1.0 / q) - big_p * (1.0 - e2) * z * z / (q * (1.0 + q))
                                      - 0.5 * big_p * p * p)));
    double d = p - e2 * r0;
    double u = sqrt(d * d + z * z);
    double v = sqrt(d * d + (1.0 - e2) * z * z);
    if (a * v == 0.0) return RV_FLOAT_DIVISION_BY_ZERO;
    double z0 = b * b * z / (a * v);
    *latitude = atan2(z + ep2 * z0, p);
    *altitude = u * (1.0 - b * b / (a * v));
    return RV_OK;
}

double rv_longitude(const RoundEarth *earth, const double rho[3], double time_s)
{
    const double (*m)[3] = earth->i0_to_eci;
    double x = m[0][0] * rho[0] + m[0][1] * rho[1] + m[0][2] * rho[2];
    double y = m[1][0] * rho[0] + m[1][1] * rho[1] + m[1][2] * rho[2];
    double angle = atan2(y, x) - earth->omega * time_s;
    return angle - 2.0 * RV_PI * floor((angle + RV_PI) / (2.0 * RV_PI));
}

/* A unit vector perpendicular to k (at the poles, where east is undefined). */
static void any_perpendicular(const double k[3], double out[3])
{
    double trial[3] = {1.0, 0.0, 0.0};
    if (!(fabs(k[0]) < 0.9)) { trial[0] = 0.0; trial[1] = 1.0; }
    double d = dot(trial, k);
    double v[3] = {trial[0] - d * k[0], trial[1] - d * k[1], trial[2] - d * k[2]};
    double n = sqrt(dot(v, v));
    out[0] = v[0] / n;
    out[1] = v[1] / n;
    out[2] = v[2] / n;
}

void rv_local_north_east_down(const RoundEarth *earth, const double rho[3], double latitude,
                              double north[3], double east[3], double down[3])
{
    const double *k = earth->k;
    double z = k[0] * rho[0] + k[1] * rho[1] + k[2] * rho[2];
    double equatorial[3] = {rho[0] - z * k[0], rho[1] - z * k[1], rho[2] - z * k[2]};
    double p = sqrt(dot(equatorial, equatorial));
    double outward[3];
    if (p > 0.0) {
        for (int i = 0; i < 3; i++) outward[i] = equatorial[i] / p;
    } else {
        any_perpendicular(k, outward);
    }
    east[0] = k[1] * outward[2] - k[2] * outward[1];
    east[1] = k[2] * outward[0] - k[0] * outward[2];
    east[2] = k[0] * outward[1] - k[1] * outward[0];
    double sp = sin(latitude), cp = cos(latitude);
    for (int i = 0; i < 3; i++) {
        double up = cp * outward[i] + sp * k[i];
        north[i] = -sp * outward[i] + cp * k[i];
        down[i] = -up;
    }
}
