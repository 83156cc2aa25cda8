"""C1 interpolation on uniform grids: monotone piecewise-cubic Hermite (PCHIP).

Fixed-step RK4 keeps its fourth order only if the right-hand side is smooth;
a piecewise-linear table has a kink at every grid line. These interpolants
have continuous first derivatives everywhere (docs/equations.md, "Tables").

All slopes are in grid units (change per grid interval), so an interval is
evaluated at its local coordinate t in [0, 1] without the spacing.

Node slopes (Fritsch and Butland 1984, as SciPy's PchipInterpolator on a
uniform grid): inside, the harmonic mean of the two neighbouring secants when
they have the same sign, else 0 (no overshoot); at the ends SciPy's
three-point rule. Two nodes give the straight line.

The C twin (fmu_src/native/interpolation.c) mirrors these functions with the
same names and the same operation order.
"""

from math import floor


def pchip_slopes(values) -> list[float]:
    """Node slopes (grid units) of the monotone cubic through `values` (at least 2)."""
    secants = [b - a for a, b in zip(values, values[1:], strict=False)]
    if len(values) == 2:
        return [secants[0], secants[0]]
    inside = [2.0 * a * b / (a + b) if (a > 0.0 and b > 0.0) or (a < 0.0 and b < 0.0) else 0.0
              for a, b in zip(secants, secants[1:], strict=False)]
    return [_end_slope(secants[0], secants[1]), *inside, _end_slope(secants[-1], secants[-2])]


def _end_slope(first: float, second: float) -> float:
    """End slope from the end secant `first` and its neighbour `second` (SciPy's rule)."""
    slope = (3.0 * first - second) / 2.0
    if _sign(slope) != _sign(first):
        return 0.0
    if _sign(first) != _sign(second) and abs(slope) > abs(3.0 * first):
        return 3.0 * first
    return slope


def _sign(x: float) -> int:
    return (x > 0.0) - (x < 0.0)


def cubic_segments(values) -> list[tuple[float, float, float, float]]:
    """Per interval i the cubic c0 + t (c1 + t (c2 + t c3)), t in [0, 1] from node i."""
    slopes = pchip_slopes(values)
    segments = []
    for i in range(len(values) - 1):
        y0, y1, m0, m1 = values[i], values[i + 1], slopes[i], slopes[i + 1]
        rise = y1 - y0
        segments.append((y0, m0, 3.0 * rise - 2.0 * m0 - m1, m0 + m1 - 2.0 * rise))
    return segments


def grid_coordinate(x: float, top: float) -> tuple[int, float]:
    """(interval, local t) of a grid coordinate x clamped to [0, top] (top = intervals).

    NaN is clamped to 0, so a lookup never fails; the callers' domain checks
    report the non-finite state.
    """
    if x > 0.0:
        if x < top:
            i = floor(x)
            return i, x - i
        return int(top) - 1, 1.0
    return 0, 0.0


def hermite_nodes(values) -> tuple:
    """Node data of the bicubic Hermite surface through values[k][a] (rows k, columns a).

    Per node (row-major): (f, f_a, f_k, f_ak), slopes in grid units: f_a the
    PCHIP slope along a within the row, f_k along k within the column, f_ak the
    k-difference of f_a (central inside, one-sided at the ends). Any shared
    nodal data make the surface C1; these follow the monotone edges.
    """
    rows = len(values)
    slope_a = [pchip_slopes(row) for row in values]
    slope_k = list(zip(*(pchip_slopes(column) for column in zip(*values, strict=True)), strict=True))  # [k][a]
    nodes: list[tuple[float, float, float, float]] = []
    for k in range(rows):
        below, above = (k - 1, k + 1) if 0 < k < rows - 1 else ((0, 1) if k == 0 else (k - 1, k))
        scale = 0.5 if 0 < k < rows - 1 else 1.0
        twists = [scale * (up - down) for up, down in zip(slope_a[above], slope_a[below], strict=True)]
        nodes += zip(values[k], slope_a[k], slope_k[k], twists, strict=True)
    return tuple(nodes)


def hermite_weights(t: float) -> tuple[float, float, float, float]:
    """Cubic Hermite basis at t in [0, 1]: (value at 0, value at 1, slope at 0, slope at 1)."""
    t2 = t * t
    t3 = t2 * t
    return (2.0 * t3 - 3.0 * t2 + 1.0, 3.0 * t2 - 2.0 * t3, t3 - 2.0 * t2 + t, t3 - t2)
