"""
A triangle mesh of the blade, for viewers: vertices from eq. (1), in the blade's own frame.

The blade's own frame is the absolute frame at blade angle phi = 0; the turned blade at phi is
this mesh rotated by phi about the z axis (geometry.absolute_position), so a viewer needs the
mesh once and the angle at each time. numpy only, no ROS.

"""

import math
from typing import Tuple

import numpy as np

from . import geometry
from .params import Blade

SEGMENTS_PER_TURN = 48  # angular cells per turn of alpha: 7.5 deg, a chord within 0.3 % of R
RADIAL_SEGMENTS = 6  # cells across the blade, between its inner and outer edges


def blade_u_range(blade: Blade) -> Tuple[float, float]:
    """
    Return (u_in, u_out), m: the blade's generatrix from its inner edge to the outer radius R.

    Inner edge: the shaft of a closed blade (the axis if there is none), the hole's edge of an
    open one (u = 0). A blade without a casing is drawn to R as well.

    """
    return blade.u_min, math.sqrt(blade.outer_radius ** 2 - blade.r ** 2)


def blade_mesh(blade: Blade, turns: float = 2.0, alpha_center: float = 0.0,
               segments_per_turn: int = SEGMENTS_PER_TURN,
               radial_segments: int = RADIAL_SEGMENTS) -> Tuple[np.ndarray, np.ndarray]:
    """
    Return (vertices, triangles) of the blade over ``turns`` turns of alpha around alpha_center.

    vertices: (n, 3) float, m, the points of eq. (1) on a grid of u (``blade_u_range``) and
    alpha in [alpha_center - pi turns, alpha_center + pi turns] (rad), blade frame (phi = 0);
    row-major, alpha by alpha: vertex i (radial_segments + 1) + j is alpha number i, u
    number j (j = 0: the inner edge).
    triangles: (m, 3) int, indices into vertices, two per grid cell, wound counter-clockwise
    seen from the upward normal (eq. 11).

    """
    if not (math.isfinite(turns) and turns > 0.0):
        raise ValueError(f'turns must be a positive number, got {turns}')
    if segments_per_turn < 3 or radial_segments < 1:
        raise ValueError('segments_per_turn must be >= 3 and radial_segments >= 1, got '
                         f'{segments_per_turn} and {radial_segments}')
    n_a = max(1, math.ceil(turns * segments_per_turn))
    u_in, u_out = blade_u_range(blade)
    u = np.linspace(u_in, u_out, radial_segments + 1)
    a = alpha_center + np.linspace(-math.pi * turns, math.pi * turns, n_a + 1)
    uu, aa = np.meshgrid(u, a)  # rows: alpha, columns: u
    x, y, z = geometry.absolute_position(blade, 0.0, uu, aa)
    vertices = np.column_stack([x.ravel(), y.ravel(), (z + 0.0 * uu).ravel()])
    return vertices, _grid_triangles(n_a, radial_segments)


def _grid_triangles(n_a: int, n_u: int) -> np.ndarray:
    """
    Return two triangles per cell of an (n_a + 1) x (n_u + 1) grid (row i: alpha, column j: u).

    Along +u then +alpha is counter-clockwise about the upward normal: e_u x P_a has the
    positive z component u (eq. 11 before normalising), so (i, j), (i, j+1), (i+1, j+1) and
    (i, j), (i+1, j+1), (i+1, j) face up.

    """
    i, j = np.meshgrid(np.arange(n_a), np.arange(n_u), indexing='ij')
    v00 = (i * (n_u + 1) + j).ravel()
    v01, v10 = v00 + 1, v00 + n_u + 1
    v11 = v10 + 1
    return np.concatenate([np.column_stack([v00, v01, v11]),
                           np.column_stack([v00, v11, v10])])


def triangle_points(vertices: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Return the (3 m, 3) corner points of the triangles, in order: a TRIANGLE_LIST."""
    return vertices[triangles.ravel()]


def rotation_z_quaternion(phi: float) -> Tuple[float, float, float, float]:
    """Return the unit quaternion (qx, qy, qz, qw) of a rotation by phi (rad) about z."""
    return (0.0, 0.0, math.sin(0.5 * phi), math.cos(0.5 * phi))
