"""Knudsen-number bridge (Wilmoth, Mitcheltree and Moss 1999; models/aero/README.md)."""

import numpy as np
import pytest

from orchestrator.aero.bridge import KN_CONTINUUM, KN_FREE_MOLECULAR, bridge, bridge_factor


def test_limits_hit_exactly():
    assert bridge_factor(np.log10(KN_CONTINUUM)) == 0.0
    assert bridge_factor(np.log10(KN_FREE_MOLECULAR)) == 1.0
    assert np.all(bridge_factor(np.array([-8.0, -4.0, -3.0001])) == 0.0)
    assert np.all(bridge_factor(np.array([1.0001, 2.0, 8.0])) == 1.0)


def test_monotone():
    f = bridge_factor(np.linspace(-5.0, 3.0, 8001))
    assert np.all(np.diff(f) >= 0.0)
    assert np.all(np.diff(bridge_factor(np.linspace(-3.0, 1.0, 4001))) > 0.0)


@pytest.mark.parametrize("mean_free_path_m, length_m, expected", [
    (1.94e-3, 0.5, 0.0525),   # 74.7 km, Kn on d
    (4.04, 0.5, 0.9987),      # 121.9 km, Kn on d
    (1.94e-3, 1.52, 0.0017),  # 74.7 km, Kn on L
    (4.04, 1.52, 0.950),      # 121.9 km, Kn on L
])
def test_reference_factors(mean_free_path_m, length_m, expected):
    # Quoted values rounded to their last digit (models/aero/README.md); mean free paths
    # to 3 digits add up to 4e-4 in the factor.
    f = bridge_factor(np.log10(mean_free_path_m / length_m))
    assert f == pytest.approx(expected, abs=5e-4)


def test_bridge_blends_rows():
    cont, fm = np.array([0.07, 0.0]), np.array([2.0, -0.5])
    out = bridge(cont, fm, np.array([[-4.0], [-1.0], [2.0]]))
    assert out.shape == (3, 2)
    assert np.array_equal(out[0], cont) and np.array_equal(out[2], fm)
    assert out[1] == pytest.approx(cont + (fm - cont) * 0.5, rel=1e-14)  # sin^2(pi/4)
