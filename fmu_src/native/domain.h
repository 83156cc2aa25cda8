/* Where the nonrolling-frame model is valid (mirror of rv6dof/domain.py). */
#ifndef RV_DOMAIN_H
#define RV_DOMAIN_H

#include <stddef.h>

#include "dynamics.h"

/* 0 inside the domain; 1 outside, with why in problem (Python's message). */
int domain_problem(const double state[STATE_SIZE], char *problem, size_t size);

#endif
