/* C1 interpolation on uniform grids: monotone piecewise-cubic Hermite (PCHIP).

   Mirror of rv6dof/interpolation.py, function for function and in the same
   operation order (Fritsch and Butland 1984 slopes, SciPy's end rule). */
#include "numerics.h"
#include "interpolation.h"

#include <math.h>

static int sign_of(double x) { return (x > 0.0) - (x < 0.0); }

/* End slope from the end secant `first` and its neighbour `second` (SciPy's rule). */
static double end_slope(double first, double second)
{
    double slope = (3.0 * first - second) / 2.0;
    if (sign_of(slope) != sign_of(first)) return 0.0;
    if (sign_of(first) != sign_of(second) && fabs(slope) > fabs(3.0 * first)) return 3.0 * first;
    return slope;
}

void rv_pchip_slopes(const double *values, size_t n, size_t stride, double *slopes)
{
    if (n == 2) {
        double secant = values[stride] - values[0];
        slopes[0] = secant;
        slopes[1] = secant;
        return;
    }
    for (size_t i = 1; i + 1 < n; i++) {
        double a = values[i * stride] - values[(i - 1) * stride];
        double b = values[(i + 1) * stride] - values[i * stride];
        slopes[i] = ((a > 0.0 && b > 0.0) || (a < 0.0 && b < 0.0)) ? 2.0 * a * b / (a + b) : 0.0;
    }
    double first = values[stride] - values[0];
    double second = values[2 * stride] - values[stride];
    double last = values[(n - 1) * stride] - values[(n - 2) * stride];
    double before = values[(n - 2) * stride] - values[(n - 3) * stride];
    slopes[0] = end_slope(first, second);
    slopes[n - 1] = end_slope(last, before);
}

void rv_cubic_segments(const double *values, size_t n, double *slopes, double *segments)
{
    rv_pchip_slopes(values, n, 1, slopes);
    for (size_t i = 0; i + 1 < n; i++) {
        double y0 = values[i], y1 = values[i + 1], m0 = slopes[i], m1 = slopes[i + 1];
        double rise = y1 - y0;
        double *c = segments + 4 * i;
        c[0] = y0;
        c[1] = m0;
        c[2] = 3.0 * rise - 2.0 * m0 - m1;
        c[3] = m0 + m1 - 2.0 * rise;
    }
}

void rv_grid_coordinate(double x, double top, size_t *interval, double *t)
{
    if (x > 0.0) {
        if (x < top) {
            double i = floor(x);
            *interval = (size_t)i;
            *t = x - i;
            return;
        }
        *interval = (size_t)top - 1;
        *t = 1.0;
        return;
    }
    *interval = 0;
    *t = 0.0;
}

void rv_hermite_nodes(const double *values, size_t rows, size_t cols, double *nodes, double *scratch)
{
    double *slope_a = scratch;          /* f_a of one row (cols) */
    double *column = scratch + cols;    /* f_k of one column (rows) */
    for (size_t a = 0; a < cols; a++) {
        rv_pchip_slopes(values + a, rows, cols, column);
        for (size_t k = 0; k < rows; k++) nodes[4 * (k * cols + a) + 2] = column[k];
    }
    for (size_t k = 0; k < rows; k++) {
        rv_pchip_slopes(values + k * cols, cols, 1, slope_a);
        for (size_t a = 0; a < cols; a++) {
            double *node = nodes + 4 * (k * cols + a);
            node[0] = values[k * cols + a];
            node[1] = slope_a[a];
        }
    }
    for (size_t k = 0; k < rows; k++) {
        size_t below, above;
        double scale;
        if (0 < k && k < rows - 1) {
            below = k - 1; above = k + 1; scale = 0.5;
        } else if (k == 0) {
            below = 0; above = 1; scale = 1.0;
        } else {
            below = k - 1; above = k; scale = 1.0;
        }
        for (size_t a = 0; a < cols; a++) {
            double twist = scale * (nodes[4 * (above * cols + a) + 1] - nodes[4 * (below * cols + a) + 1]);
            nodes[4 * (k * cols + a) + 3] = twist;
        }
    }
}

void rv_hermite_weights(double t, double w[4])
{
    double t2 = t * t;
    double t3 = t2 * t;
    w[0] = 2.0 * t3 - 3.0 * t2 + 1.0;
    w[1] = 3.0 * t2 - 2.0 * t3;
    w[2] = t3 - 2.0 * t2 + t;
    w[3] = t3 - t2;
}
