"""The C1 interpolants of the tables (rv6dof.interpolation) against SciPy and their own claims."""

import math

import numpy as np
import pytest
from scipy.interpolate import PchipInterpolator

from rv6dof.aero_database import aero_table_from_dict, analytic_database
from rv6dof.interpolation import cubic_segments, grid_coordinate, hermite_nodes, hermite_weights, pchip_slopes

CASES = {
    "smooth": [math.exp(-0.3 * i) for i in range(12)],
    "extremum": [0.0, 1.0, 3.0, 2.0, 2.0, -1.0, -4.0, -3.5, 0.5],
    "end sign change": [0.0, 1.0, -2.0, -2.5, 1.0],
    "flat then steep": [1.0, 1.0, 1.0, 1.2, 5.0, 9.0],
    "two nodes": [2.0, -1.0],
}


def _evaluate(values, x):
    segments = cubic_segments(values)
    i, t = grid_coordinate(x, float(len(values) - 1))
    c0, c1, c2, c3 = segments[i]
    return c0 + t * (c1 + t * (c2 + t * c3))


@pytest.mark.parametrize("name", CASES)
def test_pchip_equals_scipy(name):
    values = CASES[name]
    xs = np.linspace(0.0, len(values) - 1, 97)
    reference = PchipInterpolator(np.arange(len(values)), values)
    scale = max(map(abs, values))
    for x in xs:
        assert _evaluate(values, x) == pytest.approx(float(reference(x)), abs=1e-14 * scale)
    np.testing.assert_allclose(pchip_slopes(values), reference.derivative()(np.arange(len(values))),
                               rtol=1e-13, atol=1e-15)


def test_pchip_is_continuous_in_slope_and_monotone():
    values = CASES["extremum"]
    slopes = pchip_slopes(values)
    segments = cubic_segments(values)
    for i in range(len(values) - 1):
        c0, c1, c2, c3 = segments[i]
        assert c0 + c1 + c2 + c3 == pytest.approx(values[i + 1], abs=1e-15)  # value at t = 1
        assert c1 == slopes[i] and c1 + 2 * c2 + 3 * c3 == pytest.approx(slopes[i + 1], abs=1e-14)
        inside = [_evaluate(values, i + t) for t in np.linspace(0, 1, 21)]
        assert min(inside) >= min(values[i:i + 2]) - 1e-15  # no overshoot of the data
        assert max(inside) <= max(values[i:i + 2]) + 1e-15


def test_clamping_and_nan():
    assert grid_coordinate(-3.0, 5.0) == (0, 0.0)
    assert grid_coordinate(7.5, 5.0) == (4, 1.0)
    assert grid_coordinate(math.nan, 5.0) == (0, 0.0)
    assert grid_coordinate(2.25, 5.0) == (2, 0.25)


def test_hermite_basis():
    assert hermite_weights(0.0) == (1.0, 0.0, 0.0, 0.0)
    assert hermite_weights(1.0) == (0.0, 1.0, 0.0, 0.0)
    w = hermite_weights(0.3)
    assert sum(w[:2]) == pytest.approx(1.0, abs=1e-15)  # reproduces constants


def test_bicubic_surface_reproduces_bilinear_data_and_is_c1():
    # f = 1 + 2a + 3k + 0.5 a k on integer nodes: every slope rule is exact for it,
    # so the surface must reproduce f everywhere.
    values = [[1 + 2 * a + 3 * k + 0.5 * a * k for a in range(6)] for k in range(4)]
    nodes = hermite_nodes(values)
    assert nodes[1 * 6 + 2] == (values[1][2], 2 + 0.5 * 1, 3 + 0.5 * 2, 0.5)
    database = analytic_database(C_A0=1.0, C_Na=2.0, C_ma=-0.5)
    table = aero_table_from_dict(database)
    # Across the grid line at alpha = 10 deg both value and slope are continuous.
    step = 1e-7
    at = math.radians(10.0)
    left = [table.coefficients(at - s, 0.3) for s in (2 * step, step)]
    right = [table.coefficients(at + s, 0.3) for s in (step, 2 * step)]
    centre = table.coefficients(at, 0.3)
    for c in range(3):
        slope_left = (centre[c] - left[1][c]) / step
        slope_right = (right[0][c] - centre[c]) / step
        assert slope_left == pytest.approx(slope_right, rel=1e-5, abs=1e-8)
    # Away from extrema (where the monotone rule flattens the slope: up to 3e-6
    # at 0 and 90 deg on this 0.5 deg grid) the shapes are matched to 1e-7.
    for alpha_deg in (7.7, 45.2, 133.0):
        c_a, c_n, c_m, *_ = table.coefficients(math.radians(alpha_deg), 1.0)
        assert c_a == pytest.approx(math.cos(math.radians(alpha_deg)), abs=1e-7)
        assert c_n == pytest.approx(2.0 * math.sin(math.radians(alpha_deg)), abs=1e-7)
