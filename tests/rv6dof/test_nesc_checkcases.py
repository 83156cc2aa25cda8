"""NASA's six-DOF check-cases 1, 9 and 10 (NASA/TM-2015-218675) against the six NASA tools.

Reference values: tests/reference/nesc_checkcases.json, each with its source
file and line in nasa/simupy-flight (written by scripts/extract_nesc_reference.py).

Tolerance, per quantity: the spread (max - min) of the six tools around their
mean, factor 1, and the spread of sims 4-6 around their mean. Sims 4-6 agree
among themselves 10-40 times more closely than all six: sims 1 and 2 use
tabulated atmospheres 0.03-0.07 % off US 1976 at altitude, sim 2 writes few
digits and a geocentric latitude in case 10. The core's atmosphere is within
1e-4 of US 1976 at these altitudes, so it must sit inside the tight group too.
A floor of 1e-12 (ft, deg, ft/s) covers double round-off where the tools agree
to the last digit (the case 1 latitude and north velocity are zero to 1e-18).
"""

import pytest

from .nesc import CASES, fly_case, nasa_values, sphere_database

TIMES = (10.0, 20.0, 30.0)
FLOOR = 1e-12


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    database = sphere_database(tmp_path_factory.mktemp("nesc") / "sphere.json")
    return {case: fly_case(case, database, TIMES) for case in CASES}


@pytest.mark.parametrize("case", sorted(CASES, key=int))
@pytest.mark.parametrize("t", TIMES)
def test_checkcase_within_the_nasa_tools_spread(flown, case, t):
    ours = flown[case][t]
    for quantity, values in nasa_values(case, t).items():
        mean, spread = sum(values) / 6, max(values) - min(values)
        consensus = values[3:]
        mean_46 = sum(consensus) / 3
        spread_46 = max(consensus) - min(consensus)
        assert abs(ours[quantity] - mean) <= spread + FLOOR, (quantity, ours[quantity], mean, spread)
        assert abs(ours[quantity] - mean_46) <= spread_46 + FLOOR, (quantity, ours[quantity], mean_46,
                                                                     spread_46)
