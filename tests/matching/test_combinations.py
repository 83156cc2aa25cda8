"""Well-determined combinations (issue 31, item 5): delta-method bounds of named functions of the
parameters and the Fisher matrix's eigen-directions, against closed forms."""

import math

import numpy as np
import pytest

from orchestrator.matching.combinations import direction_text, eigen_directions, named_bounds

FREE = ["m", "x_cm", "Ixx", "I", "C_A_scale"]
VALUES = {"m": 10.0, "x_cm": -0.05, "Ixx": 0.62, "I": 5.2, "C_A_scale": 1.05}
SPAN = np.array([15.0, 0.25, 0.3, 3.2, 0.4])


def rows_by_name(rows):
    return {r["name"]: r for r in rows}


def test_the_ratio_of_independent_estimates_has_the_summed_relative_variances():
    """Cov diagonal: var(C_A/m) / (C_A/m)^2 = (sd_C / C)^2 + (sd_m / m)^2 (first order); in the
    scaled parameters sd_z = sd_SI / span."""
    sd = np.array([0.5, 1e-3, 2e-3, 0.02, 0.04])
    cov = np.diag((sd / SPAN) ** 2)
    rows = rows_by_name(named_bounds(FREE, VALUES, SPAN, {"plain": cov}))
    expected = math.hypot(0.04 / 1.05, 0.5 / 10.0)
    assert rows["C_A_scale/m"]["value"] == pytest.approx(0.105, rel=1e-15)
    assert rows["C_A_scale/m"]["plain"]["relative"] == pytest.approx(expected, rel=1e-12)
    assert rows["m"]["plain"]["bound"] == pytest.approx(0.5, rel=1e-12)
    assert rows["m"]["plain"]["relative"] == pytest.approx(0.05, rel=1e-12)
    transverse = math.sqrt(0.02 ** 2 + (0.05 ** 2 * 0.5) ** 2 + (2 * 10.0 * 0.05 * 1e-3) ** 2)
    assert rows["I - m x_cm^2"]["value"] == pytest.approx(5.2 - 10.0 * 0.0025, rel=1e-15)
    assert rows["I - m x_cm^2"]["plain"]["bound"] == pytest.approx(transverse, rel=1e-12)


def test_correlated_estimates_can_determine_a_combination_better_than_either():
    """m and C_A_scale perfectly correlated along C_A/m constant (their scaled deviations in the
    ratio of that curve's tangent): the ratio's bound vanishes while each alone stays large."""
    tangent = np.array([VALUES["m"] / SPAN[0], 0.0, 0.0, 0.0, VALUES["C_A_scale"] / SPAN[4]])   # d ln m = d ln C
    cov = 0.01 * np.outer(tangent, tangent) + np.diag([0.0, 1e-8, 1e-8, 1e-8, 0.0])
    rows = rows_by_name(named_bounds(FREE, VALUES, SPAN, {"plain": cov}))
    assert rows["C_A_scale/m"]["plain"]["relative"] < 1e-12
    assert rows["m"]["plain"]["relative"] == pytest.approx(0.1, rel=1e-12)


def test_a_combination_is_listed_only_when_its_parameters_are_free():
    free, span = ["x_cm", "Ixx", "I"], SPAN[1:4]
    names = [r["name"] for r in named_bounds(free, VALUES, span, {"plain": np.eye(3) * 1e-6})]
    assert names == ["x_cm", "Ixx", "I"]
    names = [r["name"] for r in named_bounds(FREE, VALUES, SPAN, {"plain": np.eye(5) * 1e-6})]
    assert names == ["C_A_scale/m", "I - m x_cm^2", "Ixx/(I - m x_cm^2)", *FREE]


def test_the_eigen_directions_and_the_forms_they_match():
    """F with one strong direction along grad_z(C_A/m) (lambda 1e6) and weak isotropic rest
    (lambda 1): the first direction is C_A_scale/m, cos 1, bound 1e-3 of a bound range."""
    grad = np.array([-VALUES["C_A_scale"] / VALUES["m"] ** 2 * SPAN[0], 0, 0, 0, SPAN[4] / VALUES["m"]])
    u = grad / np.linalg.norm(grad)
    F = 1e6 * np.outer(u, u) + (np.eye(5) - np.outer(u, u))
    directions = eigen_directions(F, FREE, VALUES, SPAN)
    first = directions[0]
    assert first["eigenvalue"] == pytest.approx(1e6, rel=1e-12)
    assert first["bound"] == pytest.approx(1e-3, rel=1e-12)
    assert first["matches"] == "C_A_scale/m" and first["cosine"] == pytest.approx(1.0, abs=1e-12)
    coefficients = np.array(list(first["coefficients"].values()))
    assert np.allclose(coefficients, -u, atol=1e-12)       # sign: the largest coefficient positive
    assert direction_text(first) == "+0.97 m -0.25 C_A_scale"     # (0.1575, -0.04) / 0.1625
    assert [d["eigenvalue"] for d in directions[1:]] == pytest.approx([1.0] * 4, abs=1e-9)   # eps x 1e6
    assert eigen_directions(np.zeros((5, 5)), FREE, VALUES, SPAN)[0]["bound"] == math.inf
