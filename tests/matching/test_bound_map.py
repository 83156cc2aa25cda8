"""The bound map (orchestrator.matching.bound_map) where a constraint pins a parameter: no FMU."""

import numpy as np

from orchestrator.config.scenario import LinearConstraint
from orchestrator.matching.bound_map import bound_map
from orchestrator.matching.design_space import DesignSpace

I_FORM = ({"I": 1.0, "m": -0.015625}, 3.0, 6.0)     # the telemetry scenario's I_lower, I_upper


def profile_point(i_value: float) -> DesignSpace:
    """A profile of I fixed at i_value, m and x_cm free: the I form becomes a bound on m alone,
    [64 (I - 6), 64 (I - 3)], met with m's box [1e-6, 60]."""
    coefficients, lower, upper = I_FORM
    return DesignSpace(("m", "x_cm"), np.array([1e-6, -0.125]), np.array([60.0, 0.125]),
                       (LinearConstraint("I_lower", coefficients, lower, None),
                        LinearConstraint("I_upper", coefficients, None, upper)), {"I": i_value})


def test_a_parameter_pinned_by_a_constraint_maps_both_ways():
    """At I = 6 + 60 / 64 the form leaves m the one value 60 (its box's end): the map has a
    zero column there, and a design still maps to w and back (it raised LinAlgError: Singular
    matrix, ending `trajmatch optimize --profile I` at that grid point)."""
    space = profile_point(6.9375)
    mapping = bound_map(space)
    z = space.to_scaled({"m": 60.0, "x_cm": 0.01})
    w = mapping.to_w(z)
    assert np.all(np.isfinite(w))
    np.testing.assert_allclose(mapping.to_z(w), z, atol=1e-12)
    for w in np.random.default_rng(2).random((20, 2)):    # every w: m = 60, x_cm as w says
        design = space.to_design(mapping.to_z(w))
        assert design["m"] == 60.0
        assert design["x_cm"] == -0.125 + 0.25 * w[1]


def test_an_unpinned_point_still_inverts_exactly():
    space = profile_point(5.2)
    mapping = bound_map(space)
    for w in np.random.default_rng(3).random((20, 2)):
        np.testing.assert_allclose(mapping.to_w(mapping.to_z(w)), w, atol=1e-12)
