/* Which body a value of the parameter `earth` names, and its constants
   (mirror of rv6dof.assembly.earth_of and rv6dof/bodies.py). */
#ifndef RV_BODY_H
#define RV_BODY_H

#include "earth.h"
#include "visibility.h"

RV_INTERNAL_BEGIN

/* The kind of round model `name` selects and, for EARTH_BODY, its constants:
   a preset's (generated from rv6dof.bodies.PRESETS), or for "sphere" and
   "ellipsoid" the body_* parameters of `reals` (a sphere: f = 0, J2 = 0).
   `name` is a checked choice other than "flat". */
EarthKind rv_body_of(const char *name, const double *reals, double body[BODY_CONSTANTS]);

RV_INTERNAL_END

#endif
