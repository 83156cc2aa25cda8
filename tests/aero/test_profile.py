"""Altitude profile of the shipped database (US 1976 mean free path) and its plot."""

from pathlib import Path

import numpy as np
import pytest

from orchestrator.aero.bridge import bridge_factor
from orchestrator.aero.database import load_database_checked
from orchestrator.aero.plot import plot_profile
from orchestrator.aero.profile import FT_TO_M, altitude_profile
from rv6dof.atmosphere import load_atmosphere_table

REPO = Path(__file__).resolve().parents[2]
SHIPPED = REPO / "models" / "aero" / "example_sphere_cone.json"
ATMOSPHERE = REPO / "models" / "atmosphere" / "us1976.csv"


@pytest.fixture(scope="module")
def db():
    return load_database_checked(SHIPPED)


@pytest.fixture(scope="module")
def profile(db):
    return altitude_profile(db, load_atmosphere_table(ATMOSPHERE))


def test_window_and_knudsen(profile):
    kft = profile.altitude_m / FT_TO_M / 1000
    assert kft[0] == pytest.approx(245.0) and kft[-1] == pytest.approx(400.0)
    # models/aero/README.md: lambda 1.94 mm at 74.7 km, 4.04 m at 121.9 km (3 digits: 0.5 %).
    assert profile.knudsen[0] == pytest.approx(1.94e-3 / 0.5, rel=5e-3)
    assert profile.knudsen[-1] == pytest.approx(4.04 / 0.5, rel=5e-3)
    assert np.all(np.diff(profile.knudsen) > 0)


def test_coefficients_follow_the_bridge(db, profile):
    c_a = db.coefficients["C_A"]
    cont, fm = c_a[0, 0], c_a[-1, 0]
    expected = cont + (fm - cont) * bridge_factor(np.log10(profile.knudsen))
    # Linear interpolation in 0.1-decade rows of the bridge: below 1e-3 absolute.
    assert np.allclose(profile.C_A0, expected, rtol=0, atol=1e-3)
    # Centre of pressure moves aft with altitude, from near 0.95 m toward the base.
    assert np.all(np.diff(profile.x_cp_from_nose_m) > 0)
    assert 0.95 < profile.x_cp_from_nose_m[0] < 1.0
    assert 1.40 < profile.x_cp_from_nose_m[-1] < db.length_m
    assert np.all(profile.C_mq < 0) and np.all(profile.C_lp <= 0)
    assert profile.C_lp[-1] == pytest.approx(-0.5, abs=2e-3)


def test_plot_writes_png(profile, tmp_path):
    path = plot_profile(profile, tmp_path / "profile.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
