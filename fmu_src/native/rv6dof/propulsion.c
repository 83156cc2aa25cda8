/* Propellant and mass flow of a thrust augmentation motor (mirror of rv6dof/propulsion.py):
     m_p' = -T / (Isp g_std),   g_std = 9.80665 m/s^2 (whatever g0), T >= 0,
     m = m_dry + m_p,   x_cm = (m_dry x_cm,dry + m_p x_p) / m,
     Ixx = Ixx_dry + m_p k_xx^2,   I (about o) = I_dry + m_p (k^2 + x_p^2).
   Quasi-static: the rigid-body equations with the current mass properties. */
#include "numerics.h"
#include "propulsion.h"

#include <stdio.h>
#include <string.h>

#include "gravity.h"
#include "text.h"

double rv_exhaust_velocity(const Propellant *propellant)
{
    return propellant->specific_impulse * STANDARD_GRAVITY;
}

int rv_propellant_problems(const Propellant *propellant, double reference_station, double vehicle_length,
                           char *out, size_t item_size, int most)
{
    char a[RV_REPR_SIZE], b[RV_REPR_SIZE], c[RV_REPR_SIZE];
    int found = 0;
    if (propellant->mass < 0.0 && found < most)
        snprintf(out + item_size * (size_t)found++, item_size, "propellant_mass = %s must be >= 0 kg",
                 rv_repr_double(propellant->mass, a));
    const char *names[2] = {"propellant_kxx", "propellant_k"};
    const double values[2] = {propellant->kxx, propellant->k};
    for (int i = 0; i < 2; i++)
        if (values[i] < 0.0 && found < most)
            snprintf(out + item_size * (size_t)found++, item_size, "%s = %s must be >= 0 m", names[i],
                     rv_repr_double(values[i], a));
    if (propellant->mass > 0.0) {
        if (propellant->specific_impulse <= 0.0 && found < most)
            snprintf(out + item_size * (size_t)found++, item_size,
                     "specific_impulse = %s must be > 0 s when propellant_mass = %s > 0",
                     rv_repr_double(propellant->specific_impulse, a), rv_repr_double(propellant->mass, b));
        double base = reference_station - vehicle_length;
        if (!(base <= propellant->station && propellant->station <= reference_station) && found < most) {
            char d[RV_REPR_SIZE];
            snprintf(out + item_size * (size_t)found++, item_size,
                     "propellant_station = %s m is outside the body: it must lie between the base (%s m) "
                     "and the nose (%s m), measured from o toward the nose",
                     rv_repr_double(propellant->station, a), rv_repr_double(base, c),
                     rv_repr_double(reference_station, d));
        }
    }
    return found;
}

void rv_loaded_mass(LoadedMass *loaded, double m, double x_cm, double Ixx, double I, double I_cm,
                    const Propellant *propellant)
{
    loaded->dry[0] = m;
    loaded->dry[1] = x_cm;
    loaded->dry[2] = Ixx;
    loaded->dry[3] = I_cm;
    loaded->dry_i = I;
    loaded->m = m;
    loaded->ixx = Ixx;
    loaded->i_o = I;
    loaded->moment = m * x_cm;
    loaded->x_p = propellant->station;
    loaded->kxx_sq = propellant->kxx * propellant->kxx;
    loaded->transverse = propellant->k * propellant->k + loaded->x_p * loaded->x_p;  /* k^2 + x_p^2 */
}

void rv_loaded(const LoadedMass *loaded, double m_p, double out[4])
{
    if (m_p == 0.0) {
        memcpy(out, loaded->dry, sizeof loaded->dry);
        return;
    }
    double m = loaded->m + m_p;
    double x_cm = (loaded->moment + m_p * loaded->x_p) / m;
    out[0] = m;
    out[1] = x_cm;
    out[2] = loaded->ixx + m_p * loaded->kxx_sq;
    out[3] = loaded->i_o + m_p * loaded->transverse - m * x_cm * x_cm;
}

void rv_loaded_properties(const LoadedMass *loaded_mass, double m_p, double out[4])
{
    if (m_p == 0.0) {
        out[0] = loaded_mass->dry[0];
        out[1] = loaded_mass->dry[1];
        out[2] = loaded_mass->dry[2];
        out[3] = loaded_mass->dry_i;
        return;
    }
    double now[4];
    rv_loaded(loaded_mass, m_p, now);
    out[0] = now[0];
    out[1] = now[1];
    out[2] = now[2];
    out[3] = loaded_mass->i_o + m_p * loaded_mass->transverse;
}

int rv_thrust_problem(double thrust, char *problem, size_t size)
{
    if (!(thrust < 0.0)) return 0;
    char text[RV_REPR_SIZE];
    snprintf(problem, size, "input thrust = %s N must be >= 0 N for a motor (propellant_mass > 0): it cannot pull",
             rv_repr_double(thrust, text));
    return 1;
}
