/* The flight model: one vehicle in one environment, with derived constants
   (mirror of rv6dof/model.py; mass properties of rv6dof/vehicle.py). */
#ifndef RV_MODEL_H
#define RV_MODEL_H

#include "aero_database.h"
#include "atmosphere.h"
#include "earth.h"
#include "propulsion.h"
#include "visibility.h"

RV_INTERNAL_BEGIN

typedef struct {
    double m, x_cm, Ixx, I_cm;            /* kg, m, kg m^2, kg m^2 (about the centre of mass): the dry vehicle */
    double I;                             /* the dry vehicle's transverse inertia about o (kg m^2) */
    int has_propellant;                   /* 0: no motor (Python's propellant None) */
    Propellant propellant;                /* the motor's propellant when has_propellant */
    LoadedMass loaded_mass;               /* the mass properties with propellant, when has_propellant */
    double g0;                            /* m/s^2 */
    int inverse_square_gravity;
    double density_scale;
    double area, ref_length;              /* m^2, m */
    double moment_shift;                  /* (s_o - s_db) / d */
    double log10_kn_length;               /* log10(L_kn density_scale), -inf in vacuum */
    int has_aero;
    double c_a_scale, c_n_scale, c_m_scale;
    int has_earth;                        /* 0: the method's flat Earth (Python's earth None) */
    RoundEarth earth;                     /* the round Earth when has_earth */
    double site[2];                       /* geodetic latitude and longitude of the start point (rad) */
    const AtmosphereTable *atmosphere;
    const AeroTable *aero;
    double cos_theta_limit;               /* cos(rv_theta_limit_rad()), once per model, not per step */
} FlightModel;

/* rv6dof.domain.THETA_LIMIT_RAD: radians(89.5), by libm at run time as Python does (rad). */
double rv_theta_limit_rad(void);

/* The FlightModel of checked values (rv6dof.assembly.flight_model): the dry mass
   properties, environment (earth NULL: flat; site: latitude0, longitude0),
   reference station (m behind the nose), aero scales, the motor's propellant
   (NULL: no motor). */
void rv_flight_model(FlightModel *model, double m, double x_cm, double Ixx, double I, double g0,
                     int inverse_square_gravity, double density_scale, const RoundEarth *earth,
                     const double site[2], double reference_station, const double aero_scales[3],
                     const AtmosphereTable *atmosphere, const AeroTable *aero, const Propellant *propellant);

/* I - m x_cm^2 (kg m^2), as MassProperties.I_cm. */
double rv_transverse_inertia_about_cm(double m, double x_cm, double I);

/* The table's (C_A, C_N, C_m, C_mq, C_lp, C_l0) with the aero scale factors applied. */
void rv_model_coefficients(const FlightModel *model, double alpha_rad, double log10_kn, double out[6]);

RV_INTERNAL_END

#endif
