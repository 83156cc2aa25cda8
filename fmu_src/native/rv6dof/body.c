/* The body of the parameter `earth` (mirror of rv6dof.assembly.earth_of,
   rv6dof.bodies.body_from_parameters). */
#include "numerics.h"
#include "body.h"

#include <string.h>

#include "interface_table.h"

typedef struct {
    const char *name;
    double constants[BODY_CONSTANTS];
} body_preset;

static const body_preset PRESETS[RV_N_BODY_PRESETS] = {RV_BODY_PRESETS};

EarthKind rv_body_of(const char *name, const double *reals, double body[BODY_CONSTANTS])
{
    int sphere = strcmp(name, "sphere") == 0;
    if (strcmp(name, "spherical") == 0) {
        memset(body, 0, BODY_CONSTANTS * sizeof body[0]);
        return EARTH_SPHERICAL;
    }
    if (sphere || strcmp(name, "ellipsoid") == 0) {
        body[BODY_A] = reals[RV_VR_body_radius];
        body[BODY_F] = sphere ? 0.0 : reals[RV_VR_body_flattening];
        body[BODY_GM] = reals[RV_VR_body_gm];
        body[BODY_J2] = sphere ? 0.0 : reals[RV_VR_body_j2];
        body[BODY_OMEGA] = reals[RV_VR_body_rotation_rate];
        return EARTH_BODY;
    }
    for (int i = 0; i < RV_N_BODY_PRESETS; i++) {
        if (strcmp(name, PRESETS[i].name) == 0) {
            memcpy(body, PRESETS[i].constants, BODY_CONSTANTS * sizeof body[0]);
            return EARTH_BODY;
        }
    }
    memset(body, 0, BODY_CONSTANTS * sizeof body[0]);   /* not reached: `name` is a checked choice */
    return EARTH_SPHERICAL;
}
