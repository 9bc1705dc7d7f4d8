"""
The blade's motion and the right-hand side y' = f(tau, y) of each phase, for the engine.

The blade's speed in a segment: omega(tau) = OMEGA + OMEGA_DOT tau up to the ramp's end, then
TARGET (ramp.profile). Sliding: eq. (14) corrected at omega(tau), with the Euler terms of
ramp.py while the speed ramps, y = [u, alpha, u', alpha']; on_edge: eq. (C1) on the edge with
the edge's Euler terms, the same layout; on the casing wall alone: y = [psi, z, psi', z']
(absolute, no blade term). The forces that decide contact and holding are here too, once
for both front ends: the force rules take omega (rad/s) and omega' (rad/s^2), and on the
blade the blade angle phi (rad) before them (gravity turns in the blade's frame on a tilted
screw, docs/model.md §11), floats in the engine (``blade_now(st, tau)``, or
``blade_at(st, tau)[1:]`` on the edge), columns of snapshots in output.forces.

"""

import math

from numba import types
from numba.extending import overload
import numpy as np

from . import casing, dynamics, geometry, ramp
from .jit import BladeRow, jitable, OPTIONS
from .layout import P, PHASE, S

# A particle whose relative speed falls to this (m/s) has stopped: friction brings V to zero
# in finite time, and what is cut off is below 1e-14 m of travel. Not a regularisation: the
# particle then sticks, or restarts from rest along the force if static friction cannot hold.
STOP_SPEED = 1e-7


@jitable
def blade_of(prm):
    """Return the BladeRow (r, p, outer_radius in m) of a parameter row."""
    return BladeRow(prm[P.R], prm[P.P], prm[P.OUTER_RADIUS])


@jitable
def blade_at(st, tau):
    """Return (the angle turned since T0, rad; omega, rad/s; omega', rad/s^2) at tau (s)."""
    return ramp.profile(st[S.OMEGA], st[S.TARGET], st[S.OMEGA_DOT], st[S.RAMP_TAU], tau)


@jitable
def blade_now(st, tau):
    """Return (the blade angle phi, rad; omega, rad/s; omega', rad/s^2) at tau (s)."""
    turned, omega, omega_dot = blade_at(st, tau)
    return st[S.PHI0] - turned, omega, omega_dot


@jitable
def rest_step(prm, st, step):
    """
    Return the sub-step (s) at which a phase at rest is looked at; 0: its forces stay.

    While the blade's speed ramps, ``step``; on a tilted screw whose blade turns (gravity's
    part across the axis turns with it, docs/model.md §11) at most 0.05 rad of a turn.

    """
    if st[S.OMEGA_DOT] != 0.0:
        return step
    if prm[P.G_CROSS] != 0.0 and st[S.OMEGA] != 0.0:
        return min(step, 0.05 / abs(st[S.OMEGA]))
    return 0.0


@jitable
def phi_at(st, tau):
    """Return the blade angle (rad) at tau (s from the segment's start): phi0 - turned."""
    return st[S.PHI0] - blade_at(st, tau)[0]


@jitable
def omega_at(st, tau):
    """Return the blade speed (rad/s) at tau (s from the segment's start)."""
    return blade_at(st, tau)[1]


def ramping(omega_dot):
    """
    Tell whether omega' (rad/s^2, a float or an array) is not 0 (on an array: anywhere).

    The Euler terms are exactly 0 where omega' = 0 (ramp.py): on arrays they go to every row.

    """
    return np.any(omega_dot != 0.0)


@overload(ramping, jit_options=OPTIONS)
def _compiled_ramping(omega_dot):
    # The engine's omega' is a float. numba 0.58 (Ubuntu 24.04's) cannot compile np.any of a
    # scalar (a lowering error), and every caller retried the failed compile of the whole
    # chain below it: the engine's compile had not ended after 9 minutes.
    if isinstance(omega_dot, types.Float):
        return lambda omega_dot: omega_dot != 0.0
    return ramping


@jitable
def sliding_forces(prm, y, phi, omega, omega_dot):
    """
    Return (u'', alpha'') without friction and N/m on the blade at the blade angle phi.

    Eq. (14) with gravity's part along the axis, the Euler terms and, on a tilted screw,
    gravity's part across it (docs/model.md §11).

    """
    blade, g = blade_of(prm), prm[P.G_AXIAL]
    u_dd, a_dd = dynamics.free_acceleration(y, blade, omega, g)
    n = dynamics.normal_force_per_mass(y, blade, omega, g)
    if ramping(omega_dot):
        du, da = ramp.euler_acceleration(y[0], blade.r, blade.p, omega_dot)
        u_dd, a_dd = u_dd + du, a_dd + da
        n = n + ramp.euler_normal_force_per_mass(y[0], blade.p, omega_dot)
    return with_cross_gravity(prm, y, phi, u_dd, a_dd, n)


@jitable
def with_cross_gravity(prm, y, phi, u_dd, a_dd, n):
    """
    Return (u'', alpha'', N/m) with the terms of gravity's part across the axis added (§11).

    On arrays and floats alike; nothing is added on a vertical screw (g_cross 0), whose
    results stay those of the vertical model to the bit (docs/engine.md, "One engine for
    every tilt").

    """
    cross = prm[P.G_CROSS]
    if cross == 0.0:
        return u_dd, a_dd, n
    du, da, dn = dynamics.cross_gravity(y[0], y[1] + phi, blade_of(prm), cross)
    return u_dd + du, a_dd + da, n + dn


@jitable
def rest_forces(prm, u, a, phi, omega, omega_dot):
    """
    Return (N/m, F/m) of a particle at rest at (u, alpha) on the blade (m/s^2).

    F is the frictionless acceleration's metric length (at rest there is no Coriolis force),
    with the Euler terms (dynamics.metric_norm).

    """
    u_dd, a_dd, n = sliding_forces(prm, (u, a, 0.0, 0.0), phi, omega, omega_dot)
    return n, dynamics.metric_norm(blade_of(prm), u, u_dd, a_dd)


@jitable
def edge_gravity(prm, a, phi):
    """
    Return (radial, along), m/s^2: gravity across a tilted axis at the edge point alpha a (rad).

    Its parts along e_r and e_psi at the particle (casing.py) when the blade angle is phi
    (rad); (0, 0) on a vertical screw (docs/model.md §11). On arrays and floats alike.

    """
    cross = prm[P.G_CROSS]
    if cross == 0.0:
        return 0.0, 0.0
    blade = blade_of(prm)
    x, y, _ = geometry.absolute_position(blade, phi, casing.edge_terms(blade)[0], a)
    return cross * x / blade.outer_radius, cross * y / blade.outer_radius


@jitable
def edge_forces(prm, a_dot, s1, omega, omega_dot, radial=0.0, along=0.0):
    """
    Return (alpha'', N1/m, N2/m) on the edge, rate a_dot, s1: eqs. (C1)-(C3) + Euler.

    radial, along: gravity across a tilted axis at the particle (edge_gravity).

    """
    blade, f1, f2 = blade_of(prm), prm[P.FRICTION], prm[P.F_CASING]
    a_dd, n1, n2 = casing.contact_forces(a_dot, blade, omega, f1, f2, prm[P.G_AXIAL], s1,
                                         radial, along)
    if ramping(omega_dot):
        da, dn1, dn2 = ramp.edge_euler_terms(a_dot, blade.r, blade.p, blade.outer_radius,
                                             omega, omega_dot, f1, f2, s1)
        a_dd, n1, n2 = a_dd + da, n1 + dn1, n2 + dn2
    return a_dd, n1, n2


@jitable
def edge_forces_at(prm, st, tau, a, a_dot, s1):
    """Return edge_forces of the member at alpha a (rad), rate a_dot, at tau (s)."""
    _, omega, omega_dot = blade_at(st, tau)
    radial, along = edge_gravity(prm, a, phi_at(st, tau))
    return edge_forces(prm, a_dot, s1, omega, omega_dot, radial, along)


@jitable
def edge_holding(prm, omega, omega_dot, radial=0.0, along=0.0):
    """Return (N1/m, N2/m, F/m) at rest on the edge: casing.holding_forces + Euler."""
    blade, f2 = blade_of(prm), prm[P.F_CASING]
    n1, n2, hold = casing.holding_forces(blade, omega, f2, prm[P.G_AXIAL], radial, along)
    if ramping(omega_dot):
        dn1, dn2, d_hold = ramp.carried_euler_terms(blade.r, blade.p, blade.outer_radius,
                                                    omega, omega_dot, f2)
        n1, n2, hold = n1 + dn1, n2 + dn2, hold + d_hold
    return n1, n2, hold


@jitable
def edge_holding_at(prm, st, tau):
    """Return edge_holding of the member carried at rest at its alpha (S.Y + 1), at tau (s)."""
    _, omega, omega_dot = blade_at(st, tau)
    radial, along = edge_gravity(prm, st[S.Y + 1], phi_at(st, tau))
    return edge_holding(prm, omega, omega_dot, radial, along)


@jitable
def stuck_margin(prm, st, tau, y):
    """Return f_s N - F (m/s^2) of a particle at rest at y on the blade at tau: >= 0 holds."""
    n, hold = rest_forces(prm, y[0], y[1], *blade_now(st, tau))
    return prm[P.F_STATIC] * n - hold


@jitable
def carried_margin(prm, st, tau):
    """Return f_s N1 - |F| (m/s^2) of a particle at rest on the edge at tau: >= 0 holds."""
    n1, _, hold = edge_holding_at(prm, st, tau)
    return prm[P.F_STATIC] * n1 - abs(hold)


@jitable
def edge_slip_sign(prm, st, tau):
    """Return the sign of alpha' with which a particle not held on the edge starts to slide."""
    return -1.0 if edge_holding_at(prm, st, tau)[2] > 0.0 else 1.0


@jitable
def rhs(prm, st, tau, y):
    """Return y' (a 4-tuple) at tau (s from T0), state y (4-tuple), in the member's phase."""
    phase = st[S.PHASE]
    if phase == PHASE.SLIDING:
        u_dd, a_dd, n = sliding_forces(prm, y, *blade_now(st, tau))
        return dynamics.with_friction(y, blade_of(prm), u_dd, a_dd, n, prm[P.FRICTION],
                                      creep_speed(prm))
    if phase == PHASE.ON_EDGE:
        return (0.0, y[3], 0.0, edge_forces_at(prm, st, tau, y[1], y[3], st[S.S1])[0])
    return casing.wall_rhs(0.0, y, prm[P.OUTER_RADIUS], prm[P.F_CASING], prm[P.G_AXIAL],
                           prm[P.G_CROSS], creep_speed(prm))


@jitable
def creep_speed(prm):
    """
    Return the relative speed (m/s) up to which friction opposes the frictionless acceleration.

    Above it friction opposes the relative velocity (eq. 14). On a vertical screw it is 0:
    only a start from rest takes the frictionless acceleration's direction. On a tilted
    screw it is STOP_SPEED: a grain that slips from rest there starts with no net force, and
    the direction of its velocity, below STOP_SPEED, is a stiff mode that the steps would
    follow at a billionth of a second (docs/model.md §11). On the casing wall alone the same.

    """
    return STOP_SPEED if prm[P.G_CROSS] != 0.0 else 0.0


@jitable
def wall_speed(prm, w):
    """Return the speed (m/s) of wall state w = [psi, z, psi', z'] on the still wall."""
    return math.hypot(prm[P.OUTER_RADIUS] * w[2], w[3])


@jitable
def sticks_at(prm, st, tau, y):
    """Tell whether a particle at rest at y on the blade stays at rest at tau (N > 0)."""
    n = rest_forces(prm, y[0], y[1], *blade_now(st, tau))[0]
    return n > 0.0 and stuck_margin(prm, st, tau, y) >= 0.0


@jitable
def carried_at(prm, st, tau):
    """Tell whether a particle at rest on the edge stays there at tau: N1 > 0, |F| <= f_s N1."""
    n1 = edge_holding_at(prm, st, tau)[0]
    return n1 > 0.0 and carried_margin(prm, st, tau) >= 0.0
