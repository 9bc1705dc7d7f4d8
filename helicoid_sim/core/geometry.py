"""
Geometry of the turning helicoid: blade coordinates (u, alpha) and the absolute frame.

The blade of eq. (1), X = r cos a - u sin a, Y = r sin a + u cos a, Z = p a (p = R tan beta),
is turned about the z axis by the blade angle phi (rad); the paper's phi = -omega t gives
eq. (5) with theta = omega t - a (docs/model.md §1, §2). Functions take phi rather than t
because omega may change during a run, and then phi is the integral of -omega dt.

Every function works on floats and, element by element, on numpy arrays.

"""

from typing import Tuple

import numpy as np

from .params import Blade

Vec3 = Tuple[float, float, float]


def absolute_position(blade: Blade, phi: float, u: float, a: float) -> Vec3:
    """Return (x, y, z), m, of the blade point (u m, a rad) when the blade angle is phi (rad)."""
    theta = -phi - a  # = omega t - a of eq. (5) when phi = -omega t
    s, c = np.sin(theta), np.cos(theta)
    return (u * s + blade.r * c, u * c - blade.r * s, blade.p * a)


def screw_motion(blade: Blade, delta: float) -> Tuple[float, float, float]:
    """
    Return the screw motion of a turn delta (rad): (cos delta, sin delta, rise p delta, m).

    The helicoid's symmetry: where the blade point (u, a) is, the point (u, a + delta) is so
    moved (absolute_position: theta is one less delta, z one more p delta). See screw.

    """
    return np.cos(delta), np.sin(delta), blade.p * delta


def screw(motion: Tuple[float, float, float], x: float, y: float, z: float) -> Vec3:
    """Return the point (x, y, z), m, turned about the z axis and raised by a screw_motion."""
    c, s, rise = motion
    return (c * x - s * y, s * x + c * y, z + rise)


def absolute_velocity(blade: Blade, omega: float, phi: float, u: float, a: float,
                      u_dot: float, a_dot: float) -> Vec3:
    """Return the absolute velocity (m/s) of a point moving on the blade: eq. (6)."""
    theta = -phi - a
    s, c = np.sin(theta), np.cos(theta)
    w = omega - a_dot  # theta'
    r = blade.r
    return (u_dot * s + (u * c - r * s) * w, u_dot * c - (u * s + r * c) * w, blade.p * a_dot)


def unit_normal(blade: Blade, phi: float, u: float, a: float) -> Vec3:
    """Return the blade's unit normal with positive z (eq. 11), absolute frame."""
    theta = -phi - a
    p = blade.p
    norm = np.hypot(p, u)
    return (p * np.cos(theta) / norm, -p * np.sin(theta) / norm, u / norm)


def generatrix_direction(phi: float, a: float) -> Vec3:
    """Return the unit vector along the generatrix (increasing u), absolute frame."""
    theta = -phi - a
    return (np.sin(theta), np.cos(theta), 0.0)


def surface_quaternion(blade: Blade, phi: float, u: float, a: float) -> Tuple[float, ...]:
    """
    Return the unit quaternion (qx, qy, qz, qw) of the surface frame at (u, a).

    Its axes: x along the generatrix, z the upward unit normal, y = z cross x. The
    generatrix is horizontal, so the frame is a tilt delta = atan2(p, u) about the
    generatrix followed by a turn gamma = pi/2 - theta about z: q = qz(gamma) qx(delta).

    """
    half_gamma = 0.5 * (0.5 * np.pi + phi + a)
    half_delta = 0.5 * np.arctan2(blade.p, u)
    cg, sg, cd, sd = np.cos(half_gamma), np.sin(half_gamma), np.cos(half_delta), np.sin(half_delta)
    return (cg * sd, sg * sd, sg * cd, cg * cd)


def blade_coordinates(blade: Blade, phi: float, x: float, y: float,
                      a_near: float) -> Tuple[float, float]:
    """
    Return (u, a) of the blade point with the same x, y as the absolute point (x, y).

    Of the sheets a + 2 pi k above one another, the one with a nearest to ``a_near`` (rad).

    """
    # Undo the blade's turn: blade-frame coordinates (X, Y).
    c, s = np.cos(phi), np.sin(phi)
    bx, by = c * x + s * y, -s * x + c * y
    rho = np.hypot(bx, by)
    u = np.sqrt(np.maximum(rho * rho - blade.r ** 2, 0.0))
    # The point r (cos a, sin a) + u (-sin a, cos a) has polar angle a + atan2(u, r).
    a = np.arctan2(by, bx) - np.arctan2(u, blade.r)
    a = a + 2.0 * np.pi * np.rint((a_near - a) / (2.0 * np.pi))
    return u, a


def blade_rates(blade: Blade, u: float, a: float, v_rel: Vec3, phi: float) -> Tuple[float, float]:
    """
    Return (u', a') of the tangential part of a relative velocity v_rel (m/s, absolute axes).

    Solves v_t = e_u u' + P_a a' with the metric of eq. (3): e_u . P_a = r and
    |P_a|^2 = r^2 + u^2 + p^2.

    """
    nx, ny, nz = unit_normal(blade, phi, u, a)
    vn = v_rel[0] * nx + v_rel[1] * ny + v_rel[2] * nz
    vt = (v_rel[0] - vn * nx, v_rel[1] - vn * ny, v_rel[2] - vn * nz)
    x, y, _ = absolute_position(blade, phi, u, a)
    ex, ey, _ = generatrix_direction(phi, a)
    along_u = vt[0] * ex + vt[1] * ey
    along_a = -vt[0] * y + vt[1] * x + vt[2] * blade.p  # v_t . P_a, P_a = (-y, x, p)
    a_dot = (along_a - blade.r * along_u) / (u * u + blade.p ** 2)
    return along_u - blade.r * a_dot, a_dot


def to_frame_id(tilt: float, x: float, y: float, z: float) -> Vec3:
    """
    Return the vector (x, y, z) of the screw's frame in frame_id: R_y(tilt) (tilt in rad).

    The screw's axis leans by tilt from the vertical in the x-z plane (docs/model.md §11):
    R_y takes (0, 0, 1) to (sin tilt, 0, cos tilt). At tilt 0 the vector is returned as it is.

    """
    if tilt == 0.0:
        return x, y, z
    c, s = np.cos(tilt), np.sin(tilt)
    return c * x + s * z, y, c * z - s * x


def quaternion_to_frame_id(tilt: float, q: Tuple[float, ...]) -> Tuple[float, ...]:
    """Return the orientation q (qx, qy, qz, qw) of the screw's frame in frame_id: q_y(tilt) q."""
    if tilt == 0.0:
        return q
    qx, qy, qz, qw = q
    s, c = np.sin(0.5 * tilt), np.cos(0.5 * tilt)
    # The Hamilton product (0, s, 0, c) q.
    return (c * qx + s * qz, c * qy + s * qw, c * qz - s * qx, c * qw - s * qy)


def blade_velocity(omega: float, x: float, y: float) -> Vec3:
    """Return the velocity (m/s) of the blade's material point at (x, y): (-omega z) x r."""
    return (omega * y, -omega * x, 0.0)
