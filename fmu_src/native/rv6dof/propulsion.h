/* Propellant and mass flow of a thrust augmentation motor, quasi-static variable
   mass (mirror of rv6dof/propulsion.py; docs/equations.md, "Variable mass and thrust"). */
#ifndef RV_PROPULSION_H
#define RV_PROPULSION_H

#include <stddef.h>
#include "visibility.h"

RV_INTERNAL_BEGIN

/* The motor's propellant: mass at t = 0 (kg), specific impulse (s), station x_p
   (m from o, + toward the nose), radii of gyration k_xx, k (m; 0 = point mass). */
typedef struct {
    double mass, specific_impulse, station, kxx, k;
} Propellant;

/* Isp g_std (m/s): thrust per unit mass flow. */
double rv_exhaust_velocity(const Propellant *propellant);

/* Every reason this propellant is not physical for a body from the nose
   (x = reference_station) to the base (x = reference_station - vehicle_length),
   each as Propellant.problems words it, written one after another into
   out[i * item_size] (at most `most`). The count. */
int rv_propellant_problems(const Propellant *propellant, double reference_station, double vehicle_length,
                           char *out, size_t item_size, int most);

/* The mass properties of the dry vehicle plus m_p of propellant (LoadedMass). */
typedef struct {
    double dry[4];              /* (m, x_cm, Ixx, I_cm) of the dry vehicle */
    double dry_i;               /* the dry vehicle's I about o */
    double m, moment, ixx, i_o, x_p, kxx_sq, transverse;
} LoadedMass;

void rv_loaded_mass(LoadedMass *loaded, double m, double x_cm, double Ixx, double I, double I_cm,
                    const Propellant *propellant);

/* (m, x_cm, Ixx, I_cm) with m_p (kg) of propellant; exactly the dry values at m_p = 0. */
void rv_loaded(const LoadedMass *loaded, double m_p, double out[4]);

/* (m, x_cm, Ixx, I about o) with m_p (kg) of propellant (LoadedMass.properties). */
void rv_loaded_properties(const LoadedMass *loaded, double m_p, double out[4]);

/* Why a motor cannot give `thrust` (N) into problem, 1; or 0. */
int rv_thrust_problem(double thrust, char *problem, size_t size);

RV_INTERNAL_END

#endif
