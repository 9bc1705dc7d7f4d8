"""
Where a member is at a time in its segment: the state of each phase, for the compiled engine.

On the blade (sliding, on_edge): the last step's interpolant; at rest (stuck, carried):
constant (also while the blade ramps); in flight: closed form (gravity only) from the start's
position and velocity; on the casing wall alone: the interpolated wall state [psi, z, psi',
z'] (x = R sin psi, y = R cos psi). Off the blade the blade state is that of the point below.

"""

import math

from . import casing, geometry
from .dop853 import evaluate
from .jit import jitable
from .layout import NOT_FINISHED, P, PHASE, Q, S
from .rhs import blade_at, blade_of, omega_at, phi_at


@jitable
def flight_position(prm, st, tau):
    """
    Return the absolute (x, y, z), m, of a flight at tau (s), in the screw's frame.

    Gravity there is (g_cross, 0, -g_axial) (docs/model.md §11; g_cross = 0 when vertical).

    """
    g, drift = prm[P.G_AXIAL], 0.5 * prm[P.G_CROSS] * tau * tau
    return (st[S.POS0] + st[S.VEL0] * tau + drift, st[S.POS0 + 1] + st[S.VEL0 + 1] * tau,
            st[S.POS0 + 2] + st[S.VEL0 + 2] * tau - 0.5 * g * tau * tau)


@jitable
def flight_velocity(prm, st, tau):
    """Return the absolute (vx, vy, vz), m/s, of a flight at tau (s), in the screw's frame."""
    return (st[S.VEL0] + prm[P.G_CROSS] * tau, st[S.VEL0 + 1],
            st[S.VEL0 + 2] - prm[P.G_AXIAL] * tau)


@jitable
def wall_kinematics(prm, w):
    """Return the absolute position (m) and velocity (m/s) of wall state w."""
    radius = prm[P.OUTER_RADIUS]
    s, c = math.sin(w[0]), math.cos(w[0])
    return ((radius * s, radius * c, w[1]),
            (radius * w[2] * c, -radius * w[2] * s, w[3]))


@jitable
def wall_state_of(pos, vel):
    """Return [psi, z, psi', z'] on the wall from an absolute position and velocity."""
    psi = math.atan2(pos[0], pos[1])  # x = R sin psi, y = R cos psi
    radius = math.hypot(pos[0], pos[1])
    psi_dot = (vel[0] * math.cos(psi) - vel[1] * math.sin(psi)) / radius
    return (psi, pos[2], psi_dot, vel[2])


@jitable
def wall_at(st, tau):
    """Return the wall state [psi, z, psi', z'] at tau (s): held at rest, or interpolated."""
    if st[S.PHASE] == PHASE.STUCK_ON_CASING:
        return (st[S.Y], st[S.Y + 1], st[S.Y + 2], st[S.Y + 3])
    return evaluate(st, tau)


@jitable
def edge_angle(prm, st, tau, psi, turns):
    """Return alpha_e = eps - phi - psi + 2 pi turns (rad) of the edge at psi (eq. 5)."""
    u_c = casing.edge_terms(blade_of(prm))[0]
    return math.atan2(prm[P.R], u_c) - phi_at(st, tau) - psi + 2.0 * math.pi * turns


@jitable
def edge_below(prm, st, tau, w):
    """
    Return the edge state (u_c, alpha_e, 0, (w_rel . P_a) / L^2) below wall state w at tau.

    The rate: of the relative velocity's part along the edge, w_rel = R (psi' - omega) e_psi
    + z' e_z, P_a = -R e_psi + p e_z.

    """
    u_c, _, length, _ = casing.edge_terms(blade_of(prm))
    along = -prm[P.OUTER_RADIUS] ** 2 * (w[2] - omega_at(st, tau)) + prm[P.P] * w[3]
    return (u_c, edge_angle(prm, st, tau, w[0], st[S.TURNS]), 0.0, along / length ** 2)


@jitable
def below_flight(prm, st, tau, a_near):
    """Return (u, a, u', a') below a flight at tau (s): the sheet nearest a_near (rad)."""
    blade = blade_of(prm)
    x, y, z = flight_position(prm, st, tau)
    vx, vy, vz = flight_velocity(prm, st, tau)
    phi = phi_at(st, tau)
    u, a = geometry.blade_coordinates(blade, phi, x, y, a_near)
    bx, by, _ = geometry.blade_velocity(omega_at(st, tau), x, y)
    u_dot, a_dot = geometry.blade_rates(blade, u, a, (vx - bx, vy - by, vz), phi)
    return (u, a, u_dot, a_dot)


@jitable
def state_at(prm, st, tau):
    """Return the blade state (u, alpha, u', alpha') at tau (s) in any phase."""
    phase = st[S.PHASE]
    if phase == PHASE.STUCK or phase == PHASE.CARRIED:  # at rest, also while the blade ramps
        return (st[S.Y], st[S.Y + 1], st[S.Y + 2], st[S.Y + 3])
    if phase == PHASE.FLIGHT:
        return below_flight(prm, st, tau, st[S.A_PREV])
    if phase == PHASE.ON_CASING or phase == PHASE.STUCK_ON_CASING:
        return edge_below(prm, st, tau, wall_at(st, tau))
    return evaluate(st, tau)


@jitable
def kinematics(prm, st, tau, y):
    """Return the absolute position (m) and velocity (m/s) at tau, blade state y there."""
    phase = st[S.PHASE]
    if phase == PHASE.FLIGHT:
        return flight_position(prm, st, tau), flight_velocity(prm, st, tau)
    if phase == PHASE.ON_CASING or phase == PHASE.STUCK_ON_CASING:
        return wall_kinematics(prm, wall_at(st, tau))
    blade, phi = blade_of(prm), phi_at(st, tau)
    return (geometry.absolute_position(blade, phi, y[0], y[1]),
            geometry.absolute_velocity(blade, omega_at(st, tau), phi, y[0], y[1], y[2], y[3]))


@jitable
def snapshot(prm, st, tau, out):
    """Write into out the state of the member at tau (s from T0), laid out as layout.Q."""
    y = state_at(prm, st, tau)
    pos, vel = kinematics(prm, st, tau, y)
    out[Q.T] = st[S.T0] + tau
    out[Q.PHASE] = st[S.PHASE]
    out[Q.TERM] = NOT_FINISHED
    out[Q.U], out[Q.A], out[Q.UD], out[Q.AD] = y
    out[Q.X], out[Q.Y], out[Q.Z] = pos
    out[Q.VX], out[Q.VY], out[Q.VZ] = vel
    out[Q.PHI] = phi_at(st, tau)
    _, out[Q.OMEGA], out[Q.OMEGA_DOT] = blade_at(st, tau)
    out[Q.S1] = st[S.S1] if st[S.PHASE] == PHASE.ON_EDGE else 0.0
    out[Q.X0] = st[S.X0]
