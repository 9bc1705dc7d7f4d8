"""
Equations of motion of a particle on the rotating helicoid, one function per contact phase.

State on the blade: y = [u, alpha, u_dot, alpha_dot] (m, rad, m/s, rad/s), relative to the
blade. Per unit mass throughout; multiply by the mass for forces in newtons. Plain
arithmetic only, so that the compiled engine runs them on floats (core/jit.py) and the
same functions also work element by element on numpy arrays, for output (except
sliding_rhs and with_friction, which branch).

The corrected eq. (14) of docs/model.md §3 (cos(beta) cancelled there), with p = R tan(beta)
and w = omega - alpha':

    alpha'' = [u w (2u' - r w) - g p] / (p^2 + u^2)                  - f (N/m) alpha' / V
    u''     = [(r^2 + u^2 + p^2) u w^2 - 2 r u u' w + r g p] / (p^2 + u^2) - f (N/m) u' / V
    N/m     = [u g + p w (2u' - r w)] / sqrt(p^2 + u^2)
    V       = sqrt((u' + r alpha')^2 + alpha'^2 (u^2 + p^2))            (eq. 3, corrected)

On a tilted screw (docs/model.md §11) gravity's part along the axis, g cos(gamma), takes the
place of g in these, and its part across the axis, h = g sin(gamma), adds the terms of
``cross_gravity``.

"""

from typing import Sequence, Tuple

import numpy as np

from .params import Blade


def relative_speed(blade: Blade, y: Sequence[float]) -> float:
    """Return the speed V (m/s) relative to the blade, eq. (3): the metric length of (u', a')."""
    return metric_norm(blade, y[0], y[2], y[3])


def normal_force_per_mass(y: Sequence[float], blade: Blade, omega: float,
                          gravity: float) -> float:
    """Return N/m (m/s^2) of eq. (14): the reaction the blade must give to keep the contact."""
    u, _, ud, ad = y
    w = omega - ad
    return (u * gravity + blade.p * w * (2.0 * ud - blade.r * w)) / (blade.p ** 2 + u * u) ** 0.5


def free_acceleration(y: Sequence[float], blade: Blade, omega: float,
                      gravity: float) -> Tuple[float, float]:
    """Return (u'', alpha'') of eq. (14) without friction (rad/s^2, m/s^2)."""
    u, _, ud, ad = y
    r, p = blade.r, blade.p
    w = omega - ad
    d = p * p + u * u
    a_dd = (u * w * (2.0 * ud - r * w) - gravity * p) / d
    u_dd = ((r * r + u * u + p * p) * u * w * w - 2.0 * r * u * ud * w + r * gravity * p) / d
    return u_dd, a_dd


def cross_gravity(u: float, chi: float, blade: Blade, cross: float) -> Tuple[float, ...]:
    """
    Return the (u'', alpha'', N/m) that gravity's part across the axis adds (docs/model.md §11).

    cross is that part, h = g sin(gamma) (m/s^2), along the screw frame's x; chi = alpha +
    phi (rad) is the generatrix's angle there. h turns at -omega in the blade's frame:

        u''     += h r u cos(chi) / (p^2 + u^2) - h sin(chi)
        alpha'' += -h u cos(chi) / (p^2 + u^2)
        N/m     += -h p cos(chi) / sqrt(p^2 + u^2)

    """
    r, p = blade.r, blade.p
    d = p * p + u * u
    # Few operations, on purpose: more made the compiler inline sliding_forces no longer,
    # which changed the vertical model's results in the last bit (docs/engine.md).
    k = cross * np.cos(chi) / d
    return (k * r * u - cross * np.sin(chi), -k * u, -k * p * d ** 0.5)


def metric_norm(blade: Blade, u: float, du: float, da: float) -> float:
    """Return the length of the tangent vector e_u du + P_a da at u (the metric of eq. 3)."""
    return ((du + blade.r * da) ** 2 + da * da * (u * u + blade.p ** 2)) ** 0.5


def sliding_rhs(t: float, y: Sequence[float], blade: Blade, omega: float, friction: float,
                gravity: float) -> tuple:
    """
    Return y' = [u', alpha', u'', alpha''] while sliding: the corrected eq. (14).

    Friction acts against the relative velocity. At V = 0 (sliding starts from rest) its
    direction is undefined in eq. (14); the particle then starts along the frictionless
    acceleration, so friction opposes that (the limit of eq. 14 as V -> 0 along the path).

    """
    u_dd, a_dd = free_acceleration(y, blade, omega, gravity)
    return with_friction(y, blade, u_dd, a_dd,
                         normal_force_per_mass(y, blade, omega, gravity), friction)


def with_friction(y: Sequence[float], blade: Blade, u_dd: float, a_dd: float, n: float,
                  friction: float, creep: float = 0.0) -> tuple:
    """
    Return y' while sliding: the frictionless (u'', alpha'') less friction f N/m = f n.

    Friction acts against the relative velocity; from rest (V = 0), and up to the relative
    speed creep (m/s), against the frictionless acceleration (see sliding_rhs). The ramp's
    Euler terms enter through u_dd, a_dd and n.

    """
    u, _, ud, ad = y
    k = friction * n
    speed = relative_speed(blade, y)
    if speed > creep:
        du, da = ud / speed, ad / speed
    else:
        size = metric_norm(blade, u, u_dd, a_dd)
        du, da = (u_dd / size, a_dd / size) if size > 0.0 else (0.0, 0.0)
    return (ud, ad, u_dd - k * du, a_dd - k * da)
