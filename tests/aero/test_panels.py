"""Surface mesh: exact areas, closure, normals, symmetry."""

import math
from pathlib import Path

import numpy as np
import pytest

from orchestrator.aero.geometry import MeshSpec, load_geometry
from orchestrator.aero.panels import sphere_cone_panels

REPO = Path(__file__).resolve().parents[2]
CASE = load_geometry(REPO / "models" / "aero" / "example_geometry.yaml")
MESH = MeshSpec(8, 30, 6, 24)


@pytest.fixture(scope="module")
def panels():
    return sphere_cone_panels(CASE.geometry, MESH)


def test_counts(panels):
    assert len(panels) == (8 + 30 + 6) * 24
    assert np.bincount(panels.part).tolist() == [8 * 24, 30 * 24, 6 * 24]


def test_areas_are_exact(panels):
    g = CASE.geometry
    th = g.cone_half_angle_rad
    cap = 2 * math.pi * g.nose_radius_m ** 2 * (1 - math.sin(th))
    slant = (g.length_m - g.tangency_station_m) / math.cos(th)
    cone = math.pi * (g.tangency_radius_m + g.base_radius_m) * slant
    base = math.pi * g.base_radius_m ** 2
    for part, exact in enumerate((cap, cone, base)):
        assert panels.areas_m2[panels.part == part].sum() == pytest.approx(exact, rel=1e-13)


def test_normals_unit_and_outward(panels):
    assert np.allclose(np.linalg.norm(panels.normals, axis=1), 1.0, atol=1e-14, rtol=0)
    centre = np.array([-0.5 * CASE.geometry.length_m, 0.0, 0.0])
    assert np.all(np.einsum("ij,ij->i", panels.points_m - centre, panels.normals) > 0)


def test_closed_surface(panels):
    # Divergence theorem: the vector area of a closed surface vanishes. Cone and
    # base are exact; the cap's midpoint normals make the axial part O(h^2).
    total = (panels.normals * panels.areas_m2[:, None]).sum(axis=0)
    assert np.allclose(total[1:], 0.0, atol=1e-15)
    finer = sphere_cone_panels(CASE.geometry, MeshSpec(16, 30, 6, 24))
    total_fine = (finer.normals * finer.areas_m2[:, None]).sum(axis=0)
    assert abs(total[0]) < 2e-4 * CASE.geometry.reference_area_m2
    assert abs(total_fine[0]) == pytest.approx(abs(total[0]) / 4, rel=0.01)


def test_points_on_the_surface(panels):
    g = CASE.geometry
    s = -panels.points_m[:, 0]
    r = np.hypot(panels.points_m[:, 1], panels.points_m[:, 2])
    cap = panels.part == 0
    assert np.allclose(np.hypot(s[cap] - g.nose_radius_m, r[cap]), g.nose_radius_m, atol=1e-15)
    cone = panels.part == 1
    expected = g.tangency_radius_m + (s[cone] - g.tangency_station_m) * math.tan(g.cone_half_angle_rad)
    assert np.allclose(r[cone], expected, atol=1e-15)
    assert np.all(s[panels.part == 2] == g.length_m)


def test_mesh_mirror_symmetric_in_z(panels):
    # Even azimuth count: every panel has a mirror image z -> -z (so C_N(-a) = -C_N(a)).
    key = lambda p: np.round(p, 12).tolist()  # noqa: E731
    points = sorted(map(key, panels.points_m))
    mirrored = sorted(map(key, panels.points_m * [1.0, 1.0, -1.0]))
    assert points == mirrored
