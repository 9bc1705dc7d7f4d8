"""The blade mesh of core/mesh.py against eq. (1) written out here, and its triangles."""

import math

from helicoid_sim.core import Blade
from helicoid_sim.core import geometry
from helicoid_sim.core.mesh import (blade_mesh, blade_u_range, RADIAL_SEGMENTS,
                                    rotation_z_quaternion, SEGMENTS_PER_TURN,
                                    triangle_points)
import numpy as np
import pytest
from scipy.integrate import trapezoid

BLADES = [Blade('closed', 0.03, 0.1, 15.0), Blade('open', 0.03, 0.1, 15.0),
          Blade('closed', 0.0, 0.1, 0.0), Blade('closed', 0.02, 0.1, 30.0, casing=False)]


@pytest.mark.parametrize('blade', BLADES, ids=lambda b: f'{b.helicoid_type}-{b.helix_angle_deg}')
@pytest.mark.parametrize('turns', [1.0, 2.0])
def test_vertices_lie_on_eq1_between_the_edges(blade, turns):
    vertices, triangles = blade_mesh(blade, turns=turns, alpha_center=0.4)
    r, p, big_r = blade.r, blade.outer_radius * math.tan(math.radians(blade.helix_angle_deg)), \
        blade.outer_radius
    rho = np.hypot(vertices[:, 0], vertices[:, 1])
    assert rho.min() == pytest.approx(blade.inner_radius, abs=1e-12)
    assert rho.max() == pytest.approx(big_r, abs=1e-12)
    # Every vertex is X = r cos a - u sin a, Y = r sin a + u cos a, Z = p a for some u, a.
    a = vertices[:, 2] / p if p > 0 else None
    if a is not None:
        u = np.sqrt(np.maximum(rho ** 2 - r ** 2, 0.0))
        assert np.allclose(vertices[:, 0], r * np.cos(a) - u * np.sin(a), atol=1e-12)
        assert np.allclose(vertices[:, 1], r * np.sin(a) + u * np.cos(a), atol=1e-12)
        assert a.min() == pytest.approx(0.4 - math.pi * turns, abs=1e-12)
        assert a.max() == pytest.approx(0.4 + math.pi * turns, abs=1e-12)
    else:
        assert np.all(vertices[:, 2] == 0.0)
    assert np.all(np.isfinite(vertices))
    assert triangles.dtype.kind == 'i' and triangles.min() == 0
    assert triangles.max() == len(vertices) - 1
    assert len(triangles) == 2 * math.ceil(SEGMENTS_PER_TURN * turns) * RADIAL_SEGMENTS


@pytest.mark.parametrize('blade', BLADES[:2], ids=['closed', 'open'])
def test_triangles_face_up_and_are_not_degenerate(blade):
    vertices, triangles = blade_mesh(blade, turns=1.0)
    corners = vertices[triangles]
    normal = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    area = 0.5 * np.linalg.norm(normal, axis=1)
    assert area.min() > 1e-8
    # Each faces the side of the upward unit normal (eq. 11) at its centroid; at the open
    # blade's vertical inner edge a flat triangle's own normal may dip below horizontal.
    u_c, a_c = geometry.blade_coordinates(blade, 0.0, *corners.mean(axis=1)[:, :2].T, 0.0)
    a_c = a_c + 2 * math.pi * np.round((corners.mean(axis=1)[:, 2] / blade.p - a_c)
                                       / (2 * math.pi))
    up = np.column_stack(np.broadcast_arrays(*geometry.unit_normal(blade, 0.0, u_c, a_c)))
    assert np.all(np.einsum('ij,ij->i', normal, up) > 0.0)
    # The mesh area approaches the blade's: integral of |e_u x P_a| = sqrt(u^2 + p^2) du da.
    u_in, u_out = blade_u_range(blade)
    u = np.linspace(u_in, u_out, 20001)
    # scipy's trapezoid: numpy 1.26 (Ubuntu 24.04's) has no np.trapezoid.
    exact = 2 * math.pi * trapezoid(np.sqrt(u ** 2 + blade.p ** 2), u)
    assert area.sum() == pytest.approx(exact, rel=1e-2)
    fine_v, fine_t = blade_mesh(blade, turns=1.0, segments_per_turn=144, radial_segments=24)
    fine = fine_v[fine_t]
    fine_area = 0.5 * np.linalg.norm(
        np.cross(fine[:, 1] - fine[:, 0], fine[:, 2] - fine[:, 0]), axis=1).sum()
    assert abs(fine_area - exact) < 0.5 * abs(area.sum() - exact)  # it converges


def test_triangle_list_and_rotation_match_the_turned_blade():
    blade = BLADES[1]
    vertices, triangles = blade_mesh(blade, turns=1.0, segments_per_turn=8, radial_segments=2)
    points = triangle_points(vertices, triangles)
    assert points.shape == (3 * len(triangles), 3)
    assert np.array_equal(points[3:6], vertices[triangles[1]])
    phi = -2.3
    qx, qy, qz, qw = rotation_z_quaternion(phi)
    assert math.isclose(qx * qx + qy * qy + qz * qz + qw * qw, 1.0)
    angle = 2.0 * math.atan2(qz, qw)
    c, s = math.cos(angle), math.sin(angle)
    rotated = vertices @ np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]).T
    # The same vertex on the blade turned to phi, from the geometry module (eq. 5).
    u = np.linspace(*blade_u_range(blade), 3)
    a = np.linspace(-math.pi, math.pi, 9)
    uu, aa = np.meshgrid(u, a)
    expected = np.column_stack([c.ravel() for c in np.broadcast_arrays(
        *geometry.absolute_position(blade, phi, uu, aa))])
    assert np.allclose(rotated, expected, atol=1e-12)


def test_bad_mesh_arguments_are_refused():
    with pytest.raises(ValueError, match='turns must be a positive number'):
        blade_mesh(BLADES[0], turns=0.0)
    with pytest.raises(ValueError, match='segments_per_turn must be >= 3'):
        blade_mesh(BLADES[0], segments_per_turn=2)
