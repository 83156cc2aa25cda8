/* Round Earth models seen from the launch frame I0 (mirror of rv6dof/earth.py;
   docs/equations.md, "Earth models"). The flat Earth has no object here: a
   FlightModel without a round Earth keeps gravity along i3 and h = -Z.

   spherical: non-rotating sphere of radius R_e (US 1976), gravity g0 (R_e / r)^2;
   any other body (wgs84, the other presets of rv6dof/bodies.py, a custom sphere or
   ellipsoid; body.c picks its constants): J2 gravitation, geodetic altitude
   (Heikkinen's closed form), the air turning with the body. */
#ifndef RV_EARTH_H
#define RV_EARTH_H

#include "numerics.h"
#include "visibility.h"

RV_INTERNAL_BEGIN

typedef enum { EARTH_SPHERICAL = 1, EARTH_BODY = 2 } EarthKind;

/* A body's constants, in this order (rv6dof.bodies.Body): equatorial radius a (m),
   flattening f, GM (m^3/s^2), J2, rotation rate omega (rad/s). */
enum { BODY_A, BODY_F, BODY_GM, BODY_J2, BODY_OMEGA, BODY_CONSTANTS };

/* A round Earth in I0 components (RoundEarth): k the unit spin axis, centre the
   Earth's centre (m), omega the rotation rate (rad/s), i0_to_eci the rows of the
   matrix taking I0 components to ECI components. */
typedef struct {
    EarthKind kind;
    double a, e2, gm, j2, omega;
    double k[3];
    double centre[3];
    double i0_to_eci[3][3];
} RoundEarth;

/* Polar radius (m), RoundEarth.b. */
double rv_earth_b(const RoundEarth *earth);

/* The model `kind` with I0 at geodetic (latitude0, longitude0) (rad); g0 (m/s^2)
   sets the US 1976 sphere's surface gravity (EARTH_SPHERICAL); EARTH_BODY takes
   `body` (BODY_CONSTANTS values; ignored for EARTH_SPHERICAL). */
void rv_round_earth(RoundEarth *earth, EarthKind kind, const double body[BODY_CONSTANTS], double latitude0,
                    double longitude0, double g0);

/* The position (m, I0) relative to the Earth's centre. */
void rv_from_centre(const RoundEarth *earth, const double position[3], double rho[3]);

/* Gravitational acceleration (m/s^2, I0) at rho (m, from the centre), J2 included.
   RV_OK, or where Python raises (see numerics.h). */
int rv_gravitation(const RoundEarth *earth, const double rho[3], double out[3]);

/* Velocity relative to the air turning with the Earth, v - omega_e k x rho (m/s, I0). */
void rv_air_velocity(const RoundEarth *earth, const double rho[3], const double velocity[3], double out[3]);

/* Geodetic latitude (rad) and altitude (m) at rho (m, from the centre).
   RV_OK, or where Python raises (see numerics.h; only within ~43 km of the centre). */
int rv_geodetic(const RoundEarth *earth, const double rho[3], double *latitude, double *altitude);

/* Longitude (rad, in [-pi, pi)) at rho (m, from the centre) and time (s). */
double rv_longitude(const RoundEarth *earth, const double rho[3], double time_s);

/* The local north, east and down unit vectors (I0 components) at rho, geodetic latitude (rad). */
void rv_local_north_east_down(const RoundEarth *earth, const double rho[3], double latitude,
                              double north[3], double east[3], double down[3]);

RV_INTERNAL_END

#endif
