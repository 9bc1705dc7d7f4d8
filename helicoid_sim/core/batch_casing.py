"""
Stage 2 in the batch engine: members at the casing (lifting, carried, on_casing), vectorized.

The phases of casing_phases.py and the transitions of Simulator (``_reach_casing``,
``_enter_edge``, ``_to_wall``, ``_land``, the stage-2 events) for many members at once. Batch
(batch.py) hands a member over where it reaches the casing (at_casing, from sliding or from a
flight) or starts on the edge; members of a stage-2 phase share Batch's solver arrays (state,
last step, event values, pending event), since a member is in one phase at a time.

- lifting: DOP853 on casing.edge_rhs (eq. C1), called on arrays of members, numpy stages with
  scipy's tableau summed in the order of integrator._combine, Batch's step control; events
  discharge, stop (alpha' = 0), lift_off (N1 < 0), leave_casing (N2 < 0);
- carried: at rest on the edge, co-rotating (casing.holding_forces), until its end time;
- on_casing: DOP853 on casing.wall_rhs in (psi, z, psi', z'); events landing (on the edge
  below, followed by its turn count), discharge, under_blade.

Events are looked for at the same interior points of each step (phases.INTERIOR) and located
by Batch's root finder. The equations are those of casing.py; nothing is copied.

"""

import math

import numpy as np
from scipy.integrate._ivp import dop853_coefficients as _c

from . import casing, geometry, results
from .batch import _Dense, _EV, _N_ALL, _pymax, _sum4, HELD
from .integrator import _D_MATRIX, _N
from .phases import INTERIOR

LIFTING, CARRIED, ON_CASING = 4, 5, 6  # Batch.phase codes after Batch's own
PHASE_NAMES = (results.LIFTING, results.CARRIED, results.ON_CASING)
STEPPED = (LIFTING, ON_CASING)
MOVING = (LIFTING, CARRIED, ON_CASING)
# Pending codes of stage-2 members (their own set: Batch routes them here by phase).
_DISCHARGE, _STOP, _LIFT_OFF, _LEAVE, _LANDING, _UNDER, _END = range(10, 17)
# The four event slots of each stepped phase, in the Simulator's order (ties go first):
# codes, directions (+1 rising, -1 falling) and strictness (phases.EdgeEvent).
_SLOTS = {
    LIFTING: ((_DISCHARGE, _STOP, _LIFT_OFF, _LEAVE), (1.0, -1.0, -1.0, -1.0),
              (False, True, False, False)),
    ON_CASING: ((_LANDING, _DISCHARGE, _UNDER, -1), (-1.0, 1.0, 1.0, 1.0),
                (True, False, False, False)),
}
_TERMINAL = {_DISCHARGE: (results.DISCHARGED, 'discharge'),
             _UNDER: (results.UNDER_BLADE, 'under_blade'), _END: (results.ENDED, 'end_time')}
_A_ROWS = [np.array(_c.A[s][:s], dtype=float) for s in range(_N_ALL)]
_B_ROW = np.array(_c.B, dtype=float)
_E3_ROW = np.array(_c.E3, dtype=float)
_E5_ROW = np.array(_c.E5, dtype=float)


def _edge_rhs(mp, y):
    """Return y' (4, n) on the edge: casing.edge_rhs on arrays of members."""
    return np.array(np.broadcast_arrays(*casing.edge_rhs(
        0.0, y, mp, mp.omega, mp.friction, mp.f_casing, mp.gravity, mp.s1)))


def _wall_rhs(mp, y):
    """Return y' (4, n) on the wall: casing.wall_rhs on arrays of members."""
    return np.array(np.broadcast_arrays(*casing.wall_rhs(
        0.0, y, mp.outer_radius, mp.f_casing, mp.gravity)))


_RHS = {LIFTING: _edge_rhs, ON_CASING: _wall_rhs}


def _combine(row, stages, count):
    """Return sum_j row[j] stages[j] over the non-zero row[j], j < count (as _combine)."""
    acc = 0.0
    for j in range(count):
        if row[j] != 0.0:
            acc = acc + row[j] * stages[j]
    return acc


def _attempt(rhs, mp, y, f, h, stages):
    """
    Try a DOP853 step h (s) from y for each member: fill stages[:13]; return (y_new, error).

    integrator.Dop853._try and _error_norm on arrays (4, n), for any right-hand side.

    """
    stages[0] = f
    for s in range(1, _N):
        stages[s] = rhs(mp, y + h * _combine(_A_ROWS[s], stages, s))
    y_new = y + h * _combine(_B_ROW, stages, _N)
    stages[_N] = rhs(mp, y_new)
    scale = mp.atol + _pymax(np.abs(y), np.abs(y_new)) * mp.rtol
    e5 = _sum4((_combine(_E5_ROW, stages, _N + 1) / scale) ** 2)
    e3 = _sum4((_combine(_E3_ROW, stages, _N + 1) / scale) ** 2)
    with np.errstate(divide='ignore', invalid='ignore'):
        err = np.abs(h) * e5 / np.sqrt((e5 + 0.01 * e3) * 4.0)
    return y_new, np.where((e5 == 0.0) & (e3 == 0.0), 0.0, err)


def _dense(rhs, mp, h, y_old, y_new, f_old, f_new, stages):
    """Return the interpolant's coefficients (7, 4, n), as integrator.DenseStep._build."""
    for s in range(_N + 1, _N_ALL):
        stages[s] = rhs(mp, y_old + h * _combine(_A_ROWS[s], stages, s))
    dy = y_new - y_old
    coeffs = np.empty((7,) + y_old.shape)
    coeffs[0], coeffs[1], coeffs[2] = dy, h * f_old - dy, 2.0 * dy - h * (f_new + f_old)
    coeffs[3:] = h * np.einsum('ks,sjn->kjn', _D_MATRIX, stages)
    return coeffs


class CasingStage:
    """
    The stage-2 part of a Batch: its members' transitions, steps and positions.

    Per member it keeps what the stage-2 phases add to Batch's arrays: s1 (the sign of
    alpha' in a lifting segment), the turn count of the edge below a member on the wall, and
    the edge constants u_c (m), L = |P_a| (m) and eps = atan2(r, u_c) (rad).

    """

    def __init__(self, batch):
        self.b = batch
        n = batch.n
        self.s1 = np.ones(n)
        self.turns = np.zeros(n)
        mp = batch.mp
        self.u_c, _, self.length, _ = casing.edge_terms(mp)
        self.eps = np.arctan2(mp.r, self.u_c)

    def _params(self, idx):
        """Return the members' parameters with their s1 (a _Struct)."""
        mp = self.b.mp[idx]
        mp.s1 = self.s1[idx]
        return mp

    # Entering stage 2 (Simulator._reach_casing, _enter_edge, _to_wall).

    def reach_casing(self, idx, t, y, from_flight):
        """Members reaching the casing at t (s), blade states y: the entry impact, at_casing."""
        b, mp = self.b, self.b.mp[idx]
        if from_flight.any():
            j = np.flatnonzero(from_flight)
            k = idx[j]
            pos, vel = b._flight_position(k, t[j]), b._flight_velocity(k, t[j])
            radial = (pos[0] * vel[0] + pos[1] * vel[1]) / np.hypot(pos[0], pos[1])
            lost = 0.5 * b.m.mass[k] * radial * radial
            self._start_wall(k, t[j], pos, vel, y[1, j])
            b._record(k, _EV['at_casing'], t[j], self.position(k, ON_CASING, t[j]), lost)
        edge = ~from_flight
        if edge.any():
            j = np.flatnonzero(edge)
            k, sub = idx[j], mp[j]
            lost = b.m.mass[k] * casing.entry_energy_lost(sub, y[2, j])
            a_dot = casing.entry_alpha_dot(sub, y[2, j], y[3, j])
            at = np.array((self.u_c[k], y[1, j], 0.0 * a_dot, a_dot))
            b._record(k, _EV['at_casing'], t[j], b._position_on_blade(sub, t[j], at), lost)
            self.enter_edge(k, t[j], y[1, j], a_dot)

    def enter_edge(self, idx, t, a, a_dot):
        """Start the stage-2 phase of members on the edge at alpha a, rate a_dot (rad/s)."""
        b, mp = self.b, self.b.mp[idx]
        n1_hold, _, hold = casing.holding_forces(mp, mp.omega, mp.f_casing, mp.gravity)
        carried = (a_dot == 0.0) & (n1_hold > 0.0) & (np.abs(hold) <= mp.f_static * n1_hold)
        slip = np.where(hold > 0.0, -1.0, 1.0)  # casing.slip_sign
        s1 = np.where(a_dot != 0.0, np.copysign(1.0, a_dot), slip)
        n1 = casing.contact_forces(a_dot, mp, mp.omega, mp.friction, mp.f_casing, mp.gravity,
                                   s1)[1]
        y = np.array((self.u_c[idx], a, 0.0 * a, a_dot))
        wall = ~carried & (n1 < 0.0)
        lift = ~carried & ~wall
        if carried.any():
            k = idx[carried]
            rest = y[:, carried] * np.array([[1.0], [1.0], [0.0], [0.0]])
            b._start_stuck(k, t[carried], rest)  # records stick
            b.phase[k] = CARRIED
            b.pending[k] = np.where(np.isfinite(b.t_bound[k]), _END, -1)
        if wall.any():
            self._to_wall(idx[wall], t[wall], y[:, wall])
        if lift.any():
            self.s1[idx[lift]] = s1[lift]
            self._start_stepped(idx[lift], LIFTING, t[lift], y[:, lift])

    def _to_wall(self, idx, t, y):
        """Members leaving the edge (N1 < 0) for the wall alone: lift_off."""
        b, mp = self.b, self.b.mp[idx]
        phi = b.phi0 - mp.omega * t
        pos = np.array(geometry.absolute_position(mp, phi, y[0], y[1]))
        vel = np.array(geometry.absolute_velocity(mp, mp.omega, phi, *y))
        self._start_wall(idx, t, pos, vel, y[1])
        b._record(idx, _EV['lift_off'], t, self.position(idx, ON_CASING, t))

    def _start_wall(self, idx, t, pos, vel, a_near):
        """Start OnCasing: the wall state from pos, vel; the edge below near a_near (rad)."""
        psi = np.arctan2(pos[0], pos[1])  # x = R sin psi, y = R cos psi (_wall_state)
        psi_dot = (vel[0] * np.cos(psi) - vel[1] * np.sin(psi)) / np.hypot(pos[0], pos[1])
        y = np.array((psi, pos[2], psi_dot, vel[2]))
        raw = self._edge_angle(idx, t, psi, 0.0)
        self.turns[idx] = np.round((a_near - raw) / (2.0 * math.pi))
        self._start_stepped(idx, ON_CASING, t, y)
        # Leaving the blade with zero gap, opening: as for a flight, just positive.
        self.b.g[0, idx] = _pymax(self.b.g[0, idx], math.ulp(0.0))

    def _start_stepped(self, idx, phase, t, y):
        b = self.b
        mp = self._params(idx)
        rhs = _RHS[phase]
        b.phase[idx] = phase
        b.pending[idx] = -1
        b.t_end[idx] = t
        b.y[:, idx] = y
        f = rhs(mp, y)
        b.f[:, idx] = f
        b.h_abs[idx] = b._initial_step(mp, t, y, f, b.t_bound[idx], lambda q, v: rhs(q, v))
        b.g[:4, idx] = self._g(phase, mp, idx, t, y)
        b.has_step[idx] = False

    # Event values.

    def _edge_angle(self, idx, t, psi, turns):
        """Return alpha (rad) of the edge point at polar angle psi (rad) at t (OnCasing)."""
        phi = self.b.phi0 - self.b.mp.omega[idx] * t
        return self.eps[idx] - phi - psi + 2.0 * math.pi * turns

    def _g(self, phase, mp, idx, t, y):
        """Values (4, n) of the event slots of a stepped phase at times t, states y."""
        top = mp.conveyor_height
        if phase == LIFTING:
            _, n1, n2 = casing.contact_forces(y[3], mp, mp.omega, mp.friction, mp.f_casing,
                                              mp.gravity, mp.s1)
            discharge = np.where(top > 0.0, mp.p * y[1] - top, -np.inf)
            return np.array((discharge, mp.s1 * y[3], n1, n2))
        gap = y[1] - mp.p * self._edge_angle(idx, t, y[0], self.turns[idx])
        discharge = np.where(top > 0.0, y[1] - top, -np.inf)
        under = np.where(mp.p > 0.0, gap - 2.0 * math.pi * mp.p, -np.inf)
        return np.array((gap, discharge, under, np.full(gap.shape, -np.inf)))

    # Steps (Lifting.step, OnCasing.step).

    def step(self, idx, phase):
        """One accepted DOP853 step for members idx of a stepped phase, then its events."""
        b, rhs = self.b, _RHS[phase]
        mp = self._params(idx)
        step = b._accepted_step(idx, lambda q, y, f, h, st: _attempt(rhs, q, y, f, h, st),
                                mp, self._fail)
        if step is None:
            return
        idx, t_old, t_new, h, y_old, y_new, f_old, stages, mp = step
        f_new = stages[_N]
        coeffs = _dense(rhs, mp, h, y_old, y_new, f_old, f_new, stages)
        b.has_step[idx] = True
        b.step_t[:, idx] = (t_old, t_new)
        b.step_y[:, :, idx] = (y_old, y_new)
        b.coeffs[:, :, idx] = coeffs
        b.y[:, idx], b.f[:, idx] = y_new, f_new
        self._events(phase, idx, mp, _Dense(t_old, t_new, y_old, y_new, coeffs), t_old, h)

    def _events(self, phase, idx, mp, dense, t_old, h):
        """Find the first event crossing at the interior points of each member's step."""
        b = self.b
        codes, directions, strict = _SLOTS[phase]
        times = np.array([t_old + frac * h for frac in INTERIOR] + [dense.t_new])
        g = np.empty((4, len(times), idx.size))
        g[:, 0] = b.g[:4, idx]
        for k in range(1, len(times)):
            g[:, k] = self._g(phase, mp, idx, times[k], dense(times[k]))
        crossed = np.empty((4, len(times) - 1, idx.size), dtype=bool)
        for e in range(4):
            lo, hi = -directions[e] * g[e, :-1], -directions[e] * g[e, 1:]
            crossed[e] = (lo > 0.0) & (hi <= 0.0) if strict[e] else (lo >= 0.0) & (hi < 0.0)
        in_interval = crossed.any(axis=0)
        hit = in_interval.any(axis=0)
        b.g[:4, idx] = g[:, -1]
        b.t_end[idx] = dense.t_new
        if hit.any():
            sel = np.flatnonzero(hit)
            k = np.argmax(in_interval[:, sel], axis=0)
            t_hit, slot = b._earliest(
                crossed[:, k, sel], times[k, sel], times[k + 1, sel],
                lambda s, j: self._g(phase, mp[sel[j]], idx[sel[j]], s, dense.at(s, sel[j])),
                range(4))
            b.t_end[idx[sel]] = t_hit
            b._set_pending(idx[sel], np.array(codes)[slot], t_hit, dense.at(t_hit, sel))
        ended = ~hit & (dense.t_new >= b.t_bound[idx])
        if ended.any():
            sel = np.flatnonzero(ended)
            b._set_pending(idx[sel], _END, dense.t_new[sel], dense.y_new[:, sel])

    # Handling the events (Simulator._handle, _land).

    def handle(self, idx):
        """End the stage-2 members' segments at their pending events; start what follows."""
        b = self.b
        kind, t, y, phase = b.pending[idx], b.pend_t[idx], b.pend_y[:, idx], b.phase[idx]
        b.pending[idx] = -1
        for code, (name, event) in _TERMINAL.items():
            sel = kind == code
            if sel.any():
                self._hold(idx[sel], phase[sel], t[sel], y[:, sel], name, event)
        sel = kind == _STOP
        if sel.any():
            self.enter_edge(idx[sel], t[sel], y[1, sel], 0.0 * t[sel])
        sel = kind == _LIFT_OFF
        if sel.any():
            self._to_wall(idx[sel], t[sel], y[:, sel])
        sel = kind == _LEAVE
        if sel.any():
            b._start_sliding(idx[sel], t[sel], y[:, sel])
            b._record(idx[sel], _EV['leave_casing'], t[sel],
                      b._position_on_blade(b.mp[idx[sel]], t[sel], y[:, sel]))
        sel = kind == _LANDING
        if sel.any():
            self._land(idx[sel], t[sel], y[:, sel])

    def _edge_state(self, idx, t, w):
        """Return the edge states (4, n) below members on the wall in states w at t."""
        mp = self.b.mp[idx]
        a_e = self._edge_angle(idx, t, w[0], self.turns[idx])
        # w = R (psi' - omega) e_psi + z' e_z, P_a = -R e_psi + p e_z (OnCasing.states_at).
        along = -mp.outer_radius ** 2 * (w[2] - mp.omega) + mp.p * w[3]
        return np.array((self.u_c[idx], a_e, 0.0 * t, along / self.length[idx] ** 2))

    def _land(self, idx, t, w):
        """Landing from the wall on the edge: all but the part of w along the edge is lost."""
        b, mp = self.b, self.b.mp[idx]
        edge = self._edge_state(idx, t, w)
        w_psi = mp.outer_radius * (w[2] - mp.omega)
        along = edge[3] * self.length[idx]
        lost = b.m.mass[idx] * 0.5 * (w_psi * w_psi + w[3] * w[3] - along * along)
        b._record(idx, _EV['landing'], t, b._position_on_blade(mp, t, edge), lost)
        self.enter_edge(idx, t, edge[1], edge[3])

    def _hold(self, idx, phase, t, y, name, event):
        """End the members' runs at a terminal event; hold their positions from then on."""
        b = self.b
        pos = np.empty((3, idx.size))
        for p in (LIFTING, CARRIED, ON_CASING):
            sel = phase == p
            if sel.any():
                pos[:, sel] = self._position_of(idx[sel], p, t[sel], y[:, sel])
        b.phase[idx] = HELD
        b.terminal[idx] = name
        b.held_t[idx] = t
        b.held_pos[:, idx] = pos
        b._record(idx, _EV[event], t, pos)

    def _fail(self, idx, why_t):
        """End the members' runs in phase error (step size underflow)."""
        self._hold(idx, self.b.phase[idx], why_t, self.b.y[:, idx], results.ERROR, 'error')

    # Positions.

    def _position_of(self, idx, phase, t, y):
        """Return the absolute positions (3, n) of members in a phase, in states y at t."""
        if phase == ON_CASING:
            radius = self.b.mp.outer_radius[idx]
            return np.array((radius * np.sin(y[0]), radius * np.cos(y[0]), y[1]))
        return self.b._position_on_blade(self.b.mp[idx], t, y)

    def position(self, idx, phase, t):
        """Return the absolute positions (3, n) at times t of members in a stage-2 phase."""
        b = self.b
        y = b.y[:, idx].copy()
        stepped = b.has_step[idx] & (phase != CARRIED)
        if stepped.any():
            j = np.flatnonzero(stepped)
            k = idx[j]
            dense = _Dense(b.step_t[0, k], b.step_t[1, k], b.step_y[0][:, k],
                           b.step_y[1][:, k], b.coeffs[:, :, k])
            y[:, j] = dense(t[j])
        return self._position_of(idx, phase, t, y)
