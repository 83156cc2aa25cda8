"""Surface panels of a sphere-cone: nose cap, cone and flat base.

Body frame (docs/equations.md, "Frames": frame N without roll): x on the symmetry axis,
positive toward the nose, origin at the nose tip, so a point at station s
(m behind the nose) has x = -s; y, z = r cos(psi), r sin(psi). Each panel
is one parameter cell (meridional x azimuthal); its point and outward
normal are taken at the cell's parameter midpoint, its area is exact.
The midpoint rule converges as O(h^2) (checked in tests/aero).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .geometry import MeshSpec, SphereConeGeometry


@dataclass(frozen=True)
class Panels:
    """Panel points (n, 3) m, unit outward normals (n, 3), areas (n,) m^2."""

    points_m: np.ndarray
    normals: np.ndarray
    areas_m2: np.ndarray
    part: np.ndarray  # 0 cap, 1 cone, 2 base

    def __len__(self) -> int:
        return len(self.areas_m2)


def _revolve(x: np.ndarray, r: np.ndarray, n_x: np.ndarray, n_r: np.ndarray,
             ring_area: np.ndarray, n_psi: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Spread meridional cells (ring values) over n_psi azimuthal panels."""
    psi = (np.arange(n_psi) + 0.5) * (2.0 * math.pi / n_psi)
    c, s = np.cos(psi)[None, :], np.sin(psi)[None, :]
    shape = (len(x), n_psi)
    points = np.stack([np.broadcast_to(x[:, None], shape), r[:, None] * c, r[:, None] * s], -1)
    normals = np.stack([np.broadcast_to(n_x[:, None], shape), n_r[:, None] * c,
                        n_r[:, None] * s], -1)
    areas = np.broadcast_to(ring_area[:, None] / n_psi, shape)
    return points.reshape(-1, 3), normals.reshape(-1, 3), areas.reshape(-1)


def sphere_cone_panels(geometry: SphereConeGeometry, mesh: MeshSpec) -> Panels:
    """Closed panel mesh of the sphere-cone (cap, cone, base)."""
    r_n, r_b, length = geometry.nose_radius_m, geometry.base_radius_m, geometry.length_m
    th_c = geometry.cone_half_angle_rad
    n_psi = mesh.azimuth_panels

    # Cap: polar angle phi from the axis, 0 .. pi/2 - th_c, about the centre at s = r_n.
    phi_e = np.linspace(0.0, 0.5 * math.pi - th_c, mesh.cap_rings + 1)
    phi = 0.5 * (phi_e[1:] + phi_e[:-1])
    cap = _revolve(-r_n * (1.0 - np.cos(phi)), r_n * np.sin(phi), np.cos(phi), np.sin(phi),
                   2.0 * math.pi * r_n ** 2 * (np.cos(phi_e[:-1]) - np.cos(phi_e[1:])), n_psi)

    # Cone: station s from the tangency to the base; slant length ds / cos th_c.
    s_t, r_t = geometry.tangency_station_m, geometry.tangency_radius_m
    s_e = np.linspace(s_t, length, mesh.cone_rings + 1)
    r_e = r_t + (s_e - s_t) * math.tan(th_c)
    s_m, r_m = 0.5 * (s_e[1:] + s_e[:-1]), 0.5 * (r_e[1:] + r_e[:-1])
    ring = 2.0 * math.pi * r_m * np.diff(s_e) / math.cos(th_c)
    ones = np.ones_like(s_m)
    cone = _revolve(-s_m, r_m, math.sin(th_c) * ones, math.cos(th_c) * ones, ring, n_psi)

    # Base: flat disc at s = L facing rearward (-x).
    rb_e = np.linspace(0.0, r_b, mesh.base_rings + 1)
    rb_m = 0.5 * (rb_e[1:] + rb_e[:-1])
    ones = np.ones_like(rb_m)
    base = _revolve(-length * ones, rb_m, -ones, 0.0 * ones,
                    math.pi * (rb_e[1:] ** 2 - rb_e[:-1] ** 2), n_psi)

    parts = (cap, cone, base)
    return Panels(
        points_m=np.concatenate([p[0] for p in parts]),
        normals=np.concatenate([p[1] for p in parts]),
        areas_m2=np.concatenate([p[2] for p in parts]),
        part=np.concatenate([np.full(len(p[2]), i, dtype=np.int8) for i, p in enumerate(parts)]),
    )
