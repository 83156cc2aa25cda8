/* C1 interpolation on uniform grids (mirror of rv6dof/interpolation.py). */
#ifndef RV_INTERPOLATION_H
#define RV_INTERPOLATION_H

#include <stddef.h>
#include "visibility.h"

RV_INTERNAL_BEGIN

/* Node slopes (grid units) of the monotone cubic through values[0..n-1], n >= 2. */
void rv_pchip_slopes(const double *values, size_t n, size_t stride, double *slopes);

/* Per interval i the cubic c0 + t (c1 + t (c2 + t c3)) from node i:
   segments[4 i .. 4 i + 3]; slopes is scratch of n doubles. */
void rv_cubic_segments(const double *values, size_t n, double *slopes, double *segments);

/* (interval, local t) of a grid coordinate x clamped to [0, top]; NaN reads as 0. */
void rv_grid_coordinate(double x, double top, size_t *interval, double *t);

/* Node data (f, f_a, f_k, f_ak) of the bicubic Hermite surface through
   values[k * cols + a]: nodes[4 (k * cols + a) + 0..3]. scratch: rows + cols
   doubles. */
void rv_hermite_nodes(const double *values, size_t rows, size_t cols, double *nodes, double *scratch);

/* Cubic Hermite basis at t: (value at 0, value at 1, slope at 0, slope at 1). */
void rv_hermite_weights(double t, double w[4]);

RV_INTERNAL_END

#endif
