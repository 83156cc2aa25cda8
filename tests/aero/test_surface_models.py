"""Panel stress models: modified Newtonian and Schaaf-Chambre free-molecular flow."""

import math

import numpy as np
import pytest

from orchestrator.aero.free_molecular import DiffuseReflection
from orchestrator.aero.newtonian import ModifiedNewtonian, cp_max_rayleigh

NORMAL = np.array([[0.0, 0.0, 1.0]])


def velocity(theta_deg, speed=1.0):
    """Panel velocity through the air (units of V_inf) at incidence theta to the panel."""
    th = math.radians(theta_deg)
    return speed * np.array([[math.cos(th), 0.0, math.sin(th)]])


def test_cp_max_rayleigh():
    # models/aero/README.md: 1.8394 for gamma = 1.4 as M -> inf (quoted to 4 decimals).
    assert cp_max_rayleigh(1.4) == pytest.approx(1.8394, abs=5e-5)
    assert cp_max_rayleigh(1.4, mach=1e4) == pytest.approx(cp_max_rayleigh(1.4), rel=1e-7)
    # Mach 10 pitot: p02/p1 = 129.22 (NACA 1135 tables), Cp = (129.22 - 1)/70.
    assert cp_max_rayleigh(1.4, mach=10.0) == pytest.approx((129.22 - 1) / 70.0, rel=1e-4)


def test_newtonian_windward_and_shadow():
    model = ModifiedNewtonian(cp_max=1.8)
    cp, tau = model(velocity(30.0), NORMAL)
    assert cp[0] == pytest.approx(1.8 * 0.25, rel=1e-14)
    assert np.all(tau == 0.0)
    cp, _ = model(velocity(-30.0), NORMAL)
    assert cp[0] == 0.0
    cp, _ = model(velocity(30.0, speed=2.0), NORMAL)   # local q = 4 q_inf
    assert cp[0] == pytest.approx(4 * 1.8 * 0.25, rel=1e-14)


def test_newtonian_skin_friction_along_tangential_flow():
    cp, tau = ModifiedNewtonian(1.8, skin_friction=0.004)(velocity(30.0), NORMAL)
    # Panel moves +x, so the air drags it toward -x; magnitude C_f.
    assert tau[0] == pytest.approx([-0.004, 0.0, 0.0], abs=1e-15)
    _, tau = ModifiedNewtonian(1.8, skin_friction=0.004)(velocity(-30.0), NORMAL)
    assert np.all(tau == 0.0)  # none in shadow


def schaaf_chambre(s, theta, t_ratio, sn=1.0, st=1.0):
    """models/aero/README.md, "Free-molecular limit": the formulas written out with math for one panel."""
    x = s * math.sin(theta)
    k = math.sqrt(t_ratio)
    cp = ((((2 - sn) * x / math.sqrt(math.pi) + sn / 2 * k) * math.exp(-x * x)
           + ((2 - sn) * (x * x + 0.5) + sn / 2 * math.sqrt(math.pi) * k * x) * (1 + math.erf(x)))
          / s ** 2)
    tau = st * math.cos(theta) / (s * math.sqrt(math.pi)) * (
        math.exp(-x * x) + math.sqrt(math.pi) * x * (1 + math.erf(x)))
    return cp, tau


@pytest.mark.parametrize("theta_deg", [-60.0, -5.0, 0.0, 3.0, 30.0, 90.0])
@pytest.mark.parametrize("speed", [1.0, 1.7])
def test_free_molecular_matches_formulas(theta_deg, speed):
    s, t_ratio = 13.1, 300.0 / 382.6
    model = DiffuseReflection(s, t_ratio, 0.9, 0.8)
    cp, tau = model(velocity(theta_deg, speed), NORMAL)
    # Local speed ratio s |v|, local dynamic pressure |v|^2 q_inf.
    cp_ref, tau_ref = schaaf_chambre(s * speed, math.radians(theta_deg), t_ratio, 0.9, 0.8)
    # abs 1e-15: far on the lee side both sides are ~1e-160 with cancellation.
    assert cp[0] == pytest.approx(speed ** 2 * cp_ref, rel=1e-12, abs=1e-15)
    assert tau[0, 0] == pytest.approx(-speed ** 2 * tau_ref, rel=1e-12, abs=1e-15)
    assert tau[0, 1] == 0.0 and tau[0, 2] == 0.0   # tangential to the panel


def test_free_molecular_hypersonic_limits():
    # s -> inf, diffuse: Cp -> 2 sin^2 th; specular (sigma = 0): Cp -> 4 sin^2 th, no shear.
    for sigma, factor in ((1.0, 2.0), (0.0, 4.0)):
        cp, tau = DiffuseReflection(1e6, 1.0, sigma, sigma)(velocity(40.0), NORMAL)
        assert cp[0] == pytest.approx(factor * math.sin(math.radians(40.0)) ** 2, rel=1e-5)
    assert np.all(tau == 0.0)
    _, tau = DiffuseReflection(1e6, 1.0)(velocity(40.0), NORMAL)
    # Diffuse shear -> 2 sin th cos th.
    assert -tau[0, 0] == pytest.approx(math.sin(math.radians(80.0)), rel=1e-5)
