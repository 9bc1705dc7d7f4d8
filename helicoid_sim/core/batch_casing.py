"""
Stage 2 off the blade in the batch engine: members on the casing wall alone (on_casing).

casing_phases.OnCasing and the Simulator's transitions to and from it, for many members at
once: entering the casing from a flight (the radial velocity is lost), leaving the blade's
edge when N1 would turn negative (lift_off), and landing back on the edge below (all of the
relative velocity but its part along the edge is lost). Batch (batch.py) hands members over
at those events and steps them here; they share its solver arrays (state, last step, event
values, pending event), since a member is in one phase at a time.

The wall state is y = [psi, z, psi', z'] (rad, m, rad/s, m/s), x = R sin psi, y = R cos psi;
it is integrated by Batch's numpy DOP853 (``Batch._numpy_step``) on casing.wall_rhs called on
arrays of members; its events (landing, discharge, under_blade) are looked for at the
interior points of each step, as for the phases on the blade. The equations are casing.py's.

"""

import math

import numpy as np

from . import casing, geometry
from .batch import _discharge_g, _EV, _pymax, _WALL_EVENTS, ON_CASING


def _wall_rhs(mp, y):
    """Return y' (4, n) on the wall: casing.wall_rhs on arrays of members."""
    return np.array(np.broadcast_arrays(*casing.wall_rhs(
        0.0, y, mp.outer_radius, mp.f_casing, mp.gravity)))


class CasingWall:
    """
    The on_casing phase of a Batch's members: entry, steps, events, landing, positions.

    Per member it keeps the edge's constants u_c (m), L = |P_a| (m), eps = atan2(r, u_c)
    (rad), and the turn count of the edge below a member on the wall (OnCasing.turns).

    """

    def __init__(self, batch):
        self.b = batch
        self.u_c, _, self.length, _ = casing.edge_terms(batch.mp)
        self.eps = np.arctan2(batch.mp.r, self.u_c)
        self.turns = np.zeros(batch.n)

    # Entering (Simulator._reach_casing from a flight, Simulator._to_wall).

    def enter_from_flight(self, idx, t, y):
        """Members flying into the casing at t (s), blade states y below: at_casing."""
        b = self.b
        pos, vel = b._flight_position(idx, t), b._flight_velocity(idx, t)
        radial = (pos[0] * vel[0] + pos[1] * vel[1]) / np.hypot(pos[0], pos[1])
        lost = 0.5 * b.m.mass[idx] * radial * radial
        self._start(idx, t, pos, vel, y[1])
        b._record(idx, _EV['at_casing'], t, self.position_of(idx, b.y[:, idx]), lost)

    def leave_edge(self, idx, t, y):
        """Members leaving the blade's edge (N1 < 0) at t (s), edge states y: lift_off."""
        b, mp = self.b, self.b.mp[idx]
        phi = b.phi0 - mp.omega * t
        pos = np.array(geometry.absolute_position(mp, phi, y[0], y[1]))
        vel = np.array(geometry.absolute_velocity(mp, mp.omega, phi, *y))
        self._start(idx, t, pos, vel, y[1])
        b._record(idx, _EV['lift_off'], t, self.position_of(idx, b.y[:, idx]))

    def _start(self, idx, t, pos, vel, a_near):
        """Start OnCasing from a position and velocity; the edge below is near a_near (rad)."""
        b, mp = self.b, self.b.mp[idx]
        psi = np.arctan2(pos[0], pos[1])  # simulator._wall_state
        psi_dot = (vel[0] * np.cos(psi) - vel[1] * np.sin(psi)) / np.hypot(pos[0], pos[1])
        y = np.array((psi, pos[2], psi_dot, vel[2]))
        self.turns[idx] = np.round((a_near - self._edge_angle(idx, t, psi, 0.0)) /
                                   (2.0 * math.pi))
        b.phase[idx] = ON_CASING
        b.pending[idx] = -1
        b.t_end[idx] = t
        b.y[:, idx] = y
        f = _wall_rhs(mp, y)
        b.f[:, idx] = f
        b.h_abs[idx] = b._initial_step(mp, t, y, f, b.t_bound[idx], _wall_rhs)
        g = self._values(mp, idx, t, y)
        g[0] = _pymax(g[0], math.ulp(0.0))  # leaving the blade with zero gap, opening
        b.g[:len(_WALL_EVENTS), idx] = g
        b.has_step[idx] = False

    # Stepping and events (OnCasing.step).

    def step(self, idx):
        """One accepted step for each member idx on the wall, then its events."""
        self.b._numpy_step(idx, self.b.mp[idx], _wall_rhs, _WALL_EVENTS, self._values)

    def _edge_angle(self, idx, t, psi, turns):
        """Return alpha (rad) of the edge point at polar angle psi (rad) at t (s)."""
        phi = self.b.phi0 - self.b.mp.omega[idx] * t
        return self.eps[idx] - phi - psi + 2.0 * math.pi * turns

    def _values(self, mp, idx, t, y):
        """Return the values (3, n) of _WALL_EVENTS: gap, z - top, gap - 2 pi p (m)."""
        gap = y[1] - mp.p * self._edge_angle(idx, t, y[0], self.turns[idx])
        under = np.where(mp.p > 0.0, gap - 2.0 * math.pi * mp.p, -np.inf)
        return np.array((gap, _discharge_g(mp, y[1]), under))

    # Landing (Simulator._land from OnCasing).

    def land(self, idx, t, w):
        """Members on the wall in states w landing on the edge below at t (s): landing."""
        b, mp = self.b, self.b.mp[idx]
        a_e = self._edge_angle(idx, t, w[0], self.turns[idx])
        # w_rel = R (psi' - omega) e_psi + z' e_z; its part along P_a = -R e_psi + p e_z stays.
        w_psi = mp.outer_radius * (w[2] - mp.omega)
        along = -mp.outer_radius ** 2 * (w[2] - mp.omega) + mp.p * w[3]
        a_dot = along / self.length[idx] ** 2
        kept = a_dot * self.length[idx]
        lost = b.m.mass[idx] * 0.5 * (w_psi * w_psi + w[3] * w[3] - kept * kept)
        edge = np.array((self.u_c[idx], a_e, 0.0 * t, a_dot))
        b._record(idx, _EV['landing'], t, b._position_on_blade(mp, t, edge), lost)
        b._enter_edge(idx, t, a_e, a_dot)

    def position_of(self, idx, y):
        """Return the absolute positions (3, n) of members idx in wall states y."""
        radius = self.b.mp.outer_radius[idx]
        return np.array((radius * np.sin(y[0]), radius * np.cos(y[0]), y[1]))
