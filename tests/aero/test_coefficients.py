"""Integrated coefficients against the reference values of models/aero/README.md.

Tolerance on a quoted reference value: half a unit in its last quoted digit
(the reference's rounding) plus 1e-4 relative (the example mesh's
discretisation error, from the refinement test below); every one of these is
also checked against the 0.5 % band of the database's acceptance test
(docs/testing.md).
"""

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import quad

from orchestrator.aero.coefficients import (
    Reference,
    body_loads,
    case_panels,
    coefficient_table,
    regime_models,
    zero_alpha_derivatives,
)
from orchestrator.aero.free_molecular import DiffuseReflection
from orchestrator.aero.geometry import MeshSpec, load_geometry

REPO = Path(__file__).resolve().parents[2]
CASE = load_geometry(REPO / "models" / "aero" / "example_geometry.yaml")
REF = Reference.from_case(CASE)
PANELS = case_panels(CASE)
CONTINUUM, _ = regime_models(CASE)


def free_molecular(wall_K):
    """Reference conditions: 121.92 km, T_inf 382.6 K, R 321 J/(kg K), V 6,500 m/s (s = 13.1)."""
    case = CASE.with_flow(design_speed_m_s=6500.0, freestream_temperature_K=382.6,
                          gas_constant_J_kgK=321.0, wall_temperature_K=wall_K)
    return regime_models(case)[1]


def check_reference(value, quoted: str):
    ref = float(quoted)
    decimals = len(quoted.split(".")[1]) if "." in quoted else 0
    tol = 0.5 * 10.0 ** -decimals + 1e-4 * abs(ref)
    assert abs(value - ref) <= 0.005 * abs(ref), (value, quoted)
    assert abs(value - ref) <= tol, (value, quoted, tol)


@pytest.fixture(scope="module")
def continuum():
    return zero_alpha_derivatives(CONTINUUM, PANELS, REF)


@pytest.fixture(scope="module")
def fm_300():
    return zero_alpha_derivatives(free_molecular(300.0), PANELS, REF)


@pytest.fixture(scope="module")
def fm_1000():
    return zero_alpha_derivatives(free_molecular(1000.0), PANELS, REF)


def test_continuum_reference(continuum):
    check_reference(continuum.C_A0, "0.06875")
    check_reference(continuum.C_Na, "1.7706")
    check_reference(continuum.x_cp_from_nose_m, "0.9513")
    check_reference(continuum.C_ma, "-0.1462")
    check_reference(continuum.C_mq, "-2.485")
    assert continuum.C_lp == 0.0  # pressure passes through the axis


def test_free_molecular_reference_300K(fm_300):
    assert free_molecular(300.0).speed_ratio == pytest.approx(13.1, abs=0.05)
    check_reference(fm_300.C_A0, "2.026")
    check_reference(fm_300.C_Na, "2.428")
    check_reference(fm_300.x_cp_from_nose_m, "1.419")
    check_reference(fm_300.C_ma, "-2.47")
    check_reference(fm_300.C_mq, "-5.49")
    check_reference(fm_300.C_lp, "-0.500")


def test_free_molecular_reference_1000K(fm_1000):
    check_reference(fm_1000.C_A0, "2.041")
    check_reference(fm_1000.C_Na, "2.774")
    check_reference(fm_1000.x_cp_from_nose_m, "1.362")
    check_reference(fm_1000.C_ma, "-2.51")


def test_continuum_closed_forms(continuum):
    """Bertin's sphere-cone Newtonian closed forms, tighter than the quotes.

    The forms: models/aero/README.md, "Continuum limit".
    """
    g = CASE.geometry
    th, b, cp = g.cone_half_angle_rad, g.nose_radius_m / g.base_radius_m, CONTINUUM.cp_max
    cap = cp * b * b / 2 * math.cos(th) ** 4
    cone = cp * math.cos(th) ** 2 * (1 - b * b * math.cos(th) ** 2)
    apex = g.tangency_station_m - g.tangency_radius_m / math.tan(th)
    x_t, x_b = g.tangency_station_m - apex, g.length_m - apex
    x_bar = 2 / 3 * (x_b ** 3 - x_t ** 3) / ((x_b ** 2 - x_t ** 2) * math.cos(th) ** 2)
    x_cp = (cone * (x_bar + apex) + cap * g.nose_radius_m) / (cone + cap)

    def dcmq(x):  # cone loads act through the axis at X / cos^2 th_c
        lever = (x / math.cos(th) ** 2 + apex - REF.station_m) / REF.length_m
        return cone * 2 * x / (x_b ** 2 - x_t ** 2) * lever ** 2
    c_mq = (-2 * quad(dcmq, x_t, x_b, epsabs=1e-13)[0]
            - 2 * cap * ((g.nose_radius_m - REF.station_m) / REF.length_m) ** 2)
    # Tolerances: mesh error (refinement test) of the example mesh, x2.
    assert continuum.C_A0 == pytest.approx(cp * (math.sin(th) ** 2 + b * b / 2 * math.cos(th) ** 4),
                                           rel=2e-4)
    assert continuum.C_Na == pytest.approx(cone + cap, rel=2e-5)
    assert continuum.x_cp_from_nose_m == pytest.approx(x_cp, abs=3e-5)
    assert continuum.C_mq == pytest.approx(c_mq, rel=5e-5)


def test_continuum_skin_friction_option():
    # models/aero/README.md: C_lp ~ -C_f / (4 sin th_c) (cone estimate; the panels give ~1 % more),
    # roughly +0.03 in C_A for C_f ~ 0.004.
    case = CASE.with_flow(skin_friction_coefficient=0.004)
    model = regime_models(case)[0]
    d = zero_alpha_derivatives(model, PANELS, REF)
    assert d.C_lp == pytest.approx(-0.004 / (4 * math.sin(CASE.geometry.cone_half_angle_rad)),
                                   rel=0.02)
    # Axial friction at alpha = 0, exactly: C_f (axial tangent component x wetted area) / A.
    g = CASE.geometry
    th, phi = g.cone_half_angle_rad, 0.5 * math.pi - g.cone_half_angle_rad
    cone = math.pi * (g.base_radius_m ** 2 - g.tangency_radius_m ** 2) / math.tan(th)
    cap = 2 * math.pi * g.nose_radius_m ** 2 * (phi / 2 - math.sin(2 * phi) / 4)
    bare = zero_alpha_derivatives(CONTINUUM, PANELS, REF).C_A0
    assert d.C_A0 - bare == pytest.approx(0.004 * (cone + cap) / REF.area_m2, rel=1e-4)
    assert d.C_A0 - bare == pytest.approx(0.03, abs=0.002)


def test_free_molecular_hypersonic_limits():
    # s -> inf, full accommodation: C_A, C_Na -> 2 + O(1/s), x_cp -> base, C_lp = -1/2.
    d100 = zero_alpha_derivatives(DiffuseReflection(100.0, 300 / 382.6), PANELS, REF)
    d1000 = zero_alpha_derivatives(DiffuseReflection(1000.0, 300 / 382.6), PANELS, REF)
    assert d1000.C_A0 == pytest.approx(2.0, abs=1e-3)
    assert d1000.C_Na == pytest.approx(2.0, abs=1e-2)
    assert (d100.C_A0 - 2.0) / (d1000.C_A0 - 2.0) == pytest.approx(10.0, rel=0.02)
    assert (d100.C_Na - 2.0) / (d1000.C_Na - 2.0) == pytest.approx(10.0, rel=0.02)
    assert d1000.x_cp_from_nose_m == pytest.approx(CASE.geometry.length_m, abs=5e-3)
    assert d1000.C_lp == pytest.approx(-0.5, abs=2e-5)


@pytest.fixture(scope="module")
def tables():
    alpha = np.array([0.0, 5.0, 30.0, 90.0, 150.0, 180.0])
    return alpha, {name: coefficient_table(model, PANELS, REF, alpha)
                   for name, model in (("continuum", CONTINUUM), ("fm", free_molecular(300.0)))}


def test_normal_force_vanishes_on_axis(tables):
    alpha, t = tables
    for table in t.values():
        for key in ("C_N", "C_m", "C_l0"):
            assert abs(table[key][0]) < 1e-14 and abs(table[key][-1]) < 1e-14


def test_continuum_base_first(tables):
    # alpha = 180: only the flat base is windward, Cp_max over its whole area.
    _, t = tables
    assert t["continuum"]["C_A"][-1] == pytest.approx(-CONTINUUM.cp_max, rel=1e-13)


def test_signs(tables):
    _, t = tables
    for table in t.values():
        assert np.all(table["C_N"][1:-1] > 0)      # pushes away from the velocity side
        assert table["C_m"][1] < 0                  # statically stable about 0.91 m
        assert np.all(table["C_mq"] < 0)            # pitch damping
        assert np.all(table["C_lp"] <= 1e-12)       # roll damping


@pytest.mark.parametrize("model", ["continuum", "fm"])
def test_symmetric_in_angle_of_attack(model):
    m = CONTINUUM if model == "continuum" else free_molecular(300.0)
    alpha = np.radians([3.0, 20.0, 75.0, 130.0, 177.0])
    up, down = body_loads(m, PANELS, REF, alpha), body_loads(m, PANELS, REF, -alpha)
    scale = np.abs(up["C_A"]).max()
    assert np.allclose(down["C_N"], -up["C_N"], rtol=0, atol=1e-14 * scale)
    assert np.allclose(down["C_m"], -up["C_m"], rtol=0, atol=1e-14 * scale)
    assert np.allclose(down["C_A"], up["C_A"], rtol=0, atol=1e-14 * scale)


def test_refinement_converges_second_order():
    """Differences between successive refinements shrink ~4x (midpoint rule, O(h^2))."""
    base = MeshSpec(10, 40, 10, 32)
    values = []
    for k in (1, 2, 4):
        case = CASE.with_mesh(base.refined(k))
        panels = case_panels(case)
        row = []
        for model in regime_models(case.with_flow(design_speed_m_s=6500.0)):
            d = zero_alpha_derivatives(model, panels, REF)
            row += [d.C_A0, d.C_Na, d.x_cp_from_nose_m, d.C_mq]
        values.append(row)
    v = np.array(values)
    coarse, fine = np.abs(v[1] - v[0]), np.abs(v[2] - v[1])
    assert np.all(fine < coarse)
    assert np.all(coarse / fine > 3.5) and np.all(coarse / fine < 4.5)
    # The example mesh is base x4: Richardson error estimate fine/3 < 1e-4 relative.
    assert np.all(fine / 3 < 1e-4 * np.abs(v[2]))
