"""
The phase rules: which phase a member enters, and what each event does (compiled).

Stage 1: sliding (eq. 14 corrected), stuck, flight; stage 2 at the casing (casing.py):
on_edge (sliding on edge and casing), carried (at rest on the edge), on_casing (the wall
alone), stuck_on_casing (at rest on the wall alone, a tilted screw). ``handle`` ends a
segment at its event (events.py) and starts a new one, whose time counts from its start
(``begin``), or ends the run (the state held). Events are logged (``record``) with the
snapshot just after them. The phase diagram, every phase with the
events that leave it and where they lead, is in docs/engine.md.

"""

import math

import numpy as np

from . import casing, dynamics, geometry
from .dop853 import evaluate, initial_step
from .events import EDGE_TOL, keep_values, NO_EVENT, PEND, STOP_SPEED, values
from .jit import copy, jitable
from .layout import AUX, E, EV, NOT_FINISHED, P, PHASE, Q, S, SNAP_WIDTH
from .motion import below_flight, edge_angle, edge_below, flight_position, flight_velocity, \
    snapshot, state_at, wall_at, wall_kinematics, wall_state_of
from .rhs import blade_now, blade_of, carried_at, creep_speed, edge_forces_at, \
    edge_slip_sign, omega_at, phi_at, rest_step, rhs, sliding_forces, sticks_at

# Look-ahead (s) of the first-order test for leaving the blade where N = 0.
LOOK_AHEAD = 1e-6
# A flight starts with the gap to the sheet below just positive (opening): a gap closing at
# once (grazing) is a landing too, at the first look.
JUST_POSITIVE = 5e-324
# At rest while the blade ramps: the holding condition is looked at every this many s (it is
# a quadratic in omega: a sub-step this short steps over no slip that matters).
REST_STEP = 1e-3
# The events that end the run, by PEND code: the terminal phase, and the event logged. At
# the inner edge of a closed blade the phase is at_shaft (handle).
TERMINAL = np.full(len(PEND), -1)
TERMINAL_EVENT = np.full(len(PEND), -1)
for _code, _phase, _event in ((PEND.DISCHARGE, PHASE.DISCHARGED, EV.DISCHARGE),
                              (PEND.INNER, PHASE.IN_HOLE, EV.IN_HOLE),
                              (PEND.UNDER, PHASE.UNDER_BLADE, EV.UNDER_BLADE),
                              (PEND.END, PHASE.ENDED, EV.END_TIME)):
    TERMINAL[_code], TERMINAL_EVENT[_code] = _phase, _event


@jitable
def record(prm, st, ev, code, lost, aux, value):
    """Log an event with the snapshot of the segment just begun (or the held one)."""
    n = int(st[S.EVENTS])
    st[S.EVENTS] = n + 1
    if n >= ev.shape[0]:
        return
    row = ev[n]
    row[E.CODE], row[E.LOST], row[E.AUX], row[E.VALUE] = code, lost, aux, value
    if st[S.TERM] != NOT_FINISHED:
        copy(row[E.SNAP:], st[S.HELD:S.HELD + SNAP_WIDTH])
    else:
        snapshot(prm, st, 0.0, row[E.SNAP:])  # at the start of the segment just begun


@jitable
def insert(prm, st, ev, first, code, lost, aux):
    """Log an event before those logged since ``first`` (it caused them), state now."""
    n = int(st[S.EVENTS])
    record(prm, st, ev, code, lost, aux, 0.0)
    if n < ev.shape[0]:
        for j in range(ev.shape[1]):  # rows first..n turned by one, in place
            value = ev[n, j]
            for i in range(n, first, -1):
                ev[i, j] = ev[i - 1, j]
            ev[first, j] = value


@jitable
def begin(prm, st, tau, phase):
    """Start a new segment at tau (s) of the current one (begin_at, at T0 + tau)."""
    begin_at(prm, st, tau, phase, st[S.T0] + tau)


@jitable
def begin_at(prm, st, tau, phase, t0):
    """
    Start a new segment at tau (s) of the current one, at absolute time t0 (s).

    The blade goes on from its angle and speed at tau: toward the target speed prm omega at
    the angular acceleration omega_accel_limit (at once when 0); the segment ends where the
    ramp does (ramp.profile), so that omega' is constant within it. Where the caller knows
    t0 (carry_on's t) it is given, not summed: T0 + (t - T0) can miss t by an ulp, and an
    advance to t then took a step from just before t, so that two changes at one time gave
    another run with an advance between them than without.

    """
    phi, omega = phi_at(st, tau), omega_at(st, tau)
    st[S.PHI0] = phi - 2.0 * math.pi * math.floor(phi / (2.0 * math.pi) + 0.5)
    st[S.T0] = t0
    target, limit = prm[P.OMEGA], prm[P.OMEGA_ACCEL_LIMIT]
    st[S.TARGET] = target
    st[S.TAU] = 0.0
    st[S.TAU_BOUND] = st[S.T_BOUND] - st[S.T0]
    if limit > 0.0 and omega != target:
        st[S.OMEGA], st[S.OMEGA_DOT] = omega, math.copysign(limit, target - omega)
        st[S.RAMP_TAU] = abs(target - omega) / limit
        st[S.TAU_BOUND] = min(st[S.TAU_BOUND], st[S.RAMP_TAU])
    else:
        st[S.OMEGA], st[S.OMEGA_DOT], st[S.RAMP_TAU] = target, 0.0, 0.0
    st[S.PHASE] = phase
    st[S.PEND] = NO_EVENT
    st[S.HAS_STEP] = 0.0


@jitable
def _integrated(prm, st, y, phase):
    """Start an integrated phase (sliding, on_edge, the wall) from state y."""
    st[S.PHASE] = phase
    st[S.Y:S.Y + 4] = y
    st[S.F], st[S.F + 1], st[S.F + 2], st[S.F + 3] = rhs(prm, st, st[S.TAU], y)
    initial_step(prm, st)
    keep_values(st, values(prm, st, 0.0, 0.0)[0])


@jitable
def _at_rest(prm, st, y, phase):
    """
    Start a phase at rest (stuck, carried): it lasts until the run's end time.

    While the blade's speed ramps the holding force changes with omega and omega', and on a
    tilted screw with the blade's angle: the phase is looked at in sub-steps (the slip event,
    events.py) up to the segment's end (rhs.rest_step).

    """
    st[S.PHASE] = phase
    st[S.Y:S.Y + 4] = y
    step = rest_step(prm, st, REST_STEP)
    if step > 0.0:
        st[S.H_FLIGHT] = step
        keep_values(st, values(prm, st, 0.0, 0.0)[0])
        return
    st[S.TAU] = st[S.TAU_BOUND]
    if np.isfinite(st[S.TAU_BOUND]):
        pend(st, PEND.END, st[S.TAU_BOUND], y)


@jitable
def bound_code(st):
    """Return the pending code at the segment's bound: the ramp's end or the run's."""
    if st[S.OMEGA_DOT] != 0.0 and st[S.RAMP_TAU] < st[S.T_BOUND] - st[S.T0]:
        return PEND.RAMP_END
    return PEND.END


@jitable
def pend(st, code, tau, y):
    """Make code the pending event, at tau (s from T0) in state y: the segment ends there."""
    st[S.PEND], st[S.PEND_TAU] = code, tau
    st[S.PEND_Y:S.PEND_Y + 4] = y


@jitable
def start_flight(prm, st, pos, vel, a0):
    """Start a flight from an absolute position (m) and velocity (m/s), over alpha a0."""
    st[S.PHASE] = PHASE.FLIGHT
    st[S.POS0:S.POS0 + 3] = pos
    st[S.VEL0:S.VEL0 + 3] = vel
    st[S.A_PREV] = st[S.A_END] = a0
    # Sub-steps short enough that the blade turns little under the particle: the sheet below
    # (a continuous alpha) is tracked and no short hop is stepped over.
    turn_rate = max(abs(st[S.OMEGA]), abs(st[S.TARGET])) + \
        math.hypot(vel[0], vel[1]) / max(prm[P.INNER_RADIUS], 1e-3)
    st[S.H_FLIGHT] = min(1e-3, 0.05 / (turn_rate + 1e-12))
    keep_values(st, values(prm, st, 0.0, a0)[0])
    st[S.G] = max(st[S.G], JUST_POSITIVE)


@jitable
def start_wall(prm, st, pos, vel, a_near):
    """Start on the casing wall alone from a position and velocity; edge below near a_near."""
    w = wall_state_of(pos, vel)
    st[S.TURNS] = round((a_near - edge_angle(prm, st, 0.0, w[0], 0.0)) / (2.0 * math.pi))
    _integrated(prm, st, w, PHASE.ON_CASING)
    st[S.G] = max(st[S.G], JUST_POSITIVE)  # leaving the blade with zero gap, opening


@jitable
def on_wall_from_rest(prm, st, ev, w, prev):
    """
    Start what a particle at rest on the wall alone, wall state w (psi' = z' = 0), does.

    Gravity pulls it off the wall (N2 <= 0): a flight from rest. The still wall's friction
    holds it (casing.wall_holds): at rest until the edge below comes round to it. Otherwise
    it slides on from rest. docs/model.md §11, "At rest on the wall alone".

    """
    cross, f2, g = prm[P.G_CROSS], prm[P.F_CASING], prm[P.G_AXIAL]
    if casing.wall_holding(w[0], g, cross)[0] <= 0.0:
        _fly_off_wall(prm, st, w)
        record(prm, st, ev, EV.LEAVE_CASING, 0.0, AUX.NONE, 0.0)
    elif casing.wall_holds(w[0], f2, g, cross):
        _wall_rest(prm, st, w)
        if prev != PHASE.STUCK_ON_CASING:
            record(prm, st, ev, EV.STICK, 0.0, AUX.ON_WALL, 0.0)
    else:
        _integrated(prm, st, w, PHASE.ON_CASING)
        if prev == PHASE.STUCK_ON_CASING:
            record(prm, st, ev, EV.SLIP, 0.0, AUX.NONE, 0.0)


@jitable
def _fly_off_wall(prm, st, w):
    """Start a flight from wall state w, over the edge below it."""
    pos, vel = wall_kinematics(prm, w)
    start_flight(prm, st, pos, vel, edge_angle(prm, st, 0.0, w[0], st[S.TURNS]))


@jitable
def _wall_rest(prm, st, w):
    """
    Start at rest on the still wall in state w: it lasts until the edge below reaches it.

    The gap to the edge below falls as the blade turns: sub-steps of at most 0.05 rad of
    its turn, or to the segment's end where the blade stands still.

    """
    st[S.PHASE] = PHASE.STUCK_ON_CASING
    st[S.Y:S.Y + 4] = w
    turning = max(abs(st[S.OMEGA]), abs(st[S.TARGET]))
    if turning > 0.0:
        st[S.H_FLIGHT] = min(REST_STEP, 0.05 / turning)
        keep_values(st, values(prm, st, 0.0, 0.0)[0])
        return
    st[S.TAU] = st[S.TAU_BOUND]
    if np.isfinite(st[S.TAU_BOUND]):
        pend(st, PEND.END, st[S.TAU_BOUND], state_at(prm, st, st[S.TAU_BOUND]))


@jitable
def leaves_blade(prm, st, y):
    """
    Tell whether a particle on the blade in state y leaves it: N < 0 (eq. 14).

    Or N = 0 and falling along the sliding motion (a first-order look ahead): at the vertical
    inner edge of an open blade at rest N = 0, yet the blade curves away under it.

    """
    tau = st[S.TAU]
    u_dd, a_dd, n = sliding_forces(prm, y, *blade_now(st, tau))
    if n != 0.0:
        return n < 0.0
    d = dynamics.with_friction(y, blade_of(prm), u_dd, a_dd, n, prm[P.FRICTION],
                               creep_speed(prm))
    ahead = (y[0] + LOOK_AHEAD * d[0], y[1] + LOOK_AHEAD * d[1], y[2] + LOOK_AHEAD * d[2],
             y[3] + LOOK_AHEAD * d[3])
    return sliding_forces(prm, ahead, *blade_now(st, tau + LOOK_AHEAD))[2] < 0.0


@jitable
def enter_contact(prm, st, ev, y, prev):
    """Start the phase that a particle on the blade in state y is in; prev: the last one."""
    blade = blade_of(prm)
    if prev == PHASE.ON_EDGE or prev == PHASE.CARRIED or y[0] >= prm[P.U_MAX] - EDGE_TOL:
        enter_edge(prm, st, ev, y[1], y[3], prev)
    elif leaves_blade(prm, st, y):
        fly(prm, st, ev, y)
    elif dynamics.relative_speed(blade, y) > STOP_SPEED:
        _integrated(prm, st, y, PHASE.SLIDING)
    elif sticks_at(prm, st, st[S.TAU], y):
        _at_rest(prm, st, (y[0], y[1], 0.0, 0.0), PHASE.STUCK)
        if prev != PHASE.STUCK:
            record(prm, st, ev, EV.STICK, 0.0, AUX.NONE, 0.0)
    else:
        _integrated(prm, st, (y[0], y[1], 0.0, 0.0), PHASE.SLIDING)
        if prev == PHASE.STUCK:
            record(prm, st, ev, EV.SLIP, 0.0, AUX.NONE, 0.0)


@jitable
def enter_edge(prm, st, ev, a, a_dot, prev):
    """Start the stage-2 phase of a particle on the edge at alpha a, rate a_dot (rad/s)."""
    blade, tau = blade_of(prm), st[S.TAU]
    y = (casing.edge_terms(blade)[0], a, 0.0, a_dot)
    if casing.painleve_margin(a_dot, blade, omega_at(st, tau), prm[P.F_CASING]) <= 0.0:
        painleve(prm, st, ev)
        return
    if a_dot == 0.0 and carried_at(prm, st, tau):
        _carried(prm, st, ev, y, prev)
        return
    s1 = math.copysign(1.0, a_dot) if a_dot != 0.0 else edge_slip_sign(prm, st, tau)
    a_dd, n1, _ = edge_forces_at(prm, st, tau, a, a_dot, s1)
    if n1 < 0.0:
        to_wall(prm, st, ev, y)
    elif a_dot == 0.0 and s1 * a_dd <= 0.0:
        # It cannot start to slide the way the holding force says: at the band's edge
        # (omega = omega_cr) the holding test is decided by rounding. Held; otherwise it
        # would creep the wrong way with friction pushing it, the stop event unseen.
        _carried(prm, st, ev, y, prev)
    else:
        st[S.S1] = s1
        _integrated(prm, st, y, PHASE.ON_EDGE)
        if prev == PHASE.CARRIED:
            record(prm, st, ev, EV.SLIP, 0.0, AUX.NONE, 0.0)


@jitable
def _carried(prm, st, ev, y, prev):
    _at_rest(prm, st, y, PHASE.CARRIED)
    if prev != PHASE.CARRIED:
        record(prm, st, ev, EV.STICK, 0.0, AUX.NONE, 0.0)


@jitable
def painleve(prm, st, ev):
    """
    End the run (phase error) where the edge has no consistent contact forces.

    The denominator of N1 is 0 (casing.painleve_margin): casing friction too large for this
    open blade (Painleve's paradox); otherwise it would leave the edge and land again in zero
    time, for ever. Held: the segment that led here (``handle`` put it in the held snapshot).

    """
    hold(prm, st, ev, PHASE.ERROR, EV.ERROR, AUX.PAINLEVE, 0.0)


@jitable
def hold(prm, st, ev, term, code, aux, value):
    """End the run in terminal phase term with the held snapshot; log event code, value."""
    st[S.TERM] = term
    st[S.HELD + Q.TERM] = term
    record(prm, st, ev, code, 0.0, aux, value)


@jitable
def fly(prm, st, ev, y):
    """Leave the blade in state y for a free flight."""
    pos, vel = _on_blade(prm, st, y)
    start_flight(prm, st, pos, vel, y[1])
    record(prm, st, ev, EV.LIFT_OFF, 0.0, AUX.NONE, 0.0)


@jitable
def to_wall(prm, st, ev, y):
    """Leave the blade's edge (N1 < 0) for the casing wall alone."""
    pos, vel = _on_blade(prm, st, y)
    start_wall(prm, st, pos, vel, y[1])
    record(prm, st, ev, EV.LIFT_OFF, 0.0, AUX.ONTO_WALL, 0.0)


@jitable
def _on_blade(prm, st, y):
    """Return the absolute position and velocity of blade state y now."""
    blade, phi, omega = blade_of(prm), phi_at(st, st[S.TAU]), omega_at(st, st[S.TAU])
    return (geometry.absolute_position(blade, phi, y[0], y[1]),
            geometry.absolute_velocity(blade, omega, phi, y[0], y[1], y[2], y[3]))


@jitable
def start(prm, st, ev, t, phi, omega):
    """
    Start the member from its start state at time t (s) on the blade at phi, omega.

    The blade's angle phi (rad) and speed omega (rad/s) then: it goes on from there toward
    prm omega at the limit (``begin``). A motor does not restart with the particle: a restart
    mid-ramp goes on ramping (the Simulator passes its blade's actual angle and speed).

    """
    y0 = (prm[P.U0], prm[P.A0], prm[P.UD0], prm[P.AD0])
    st[S.T0], st[S.PHI0], st[S.TAU] = t, phi, 0.0
    st[S.OMEGA] = st[S.TARGET] = omega
    st[S.OMEGA_DOT] = st[S.RAMP_TAU] = 0.0
    st[S.T_RUN] = t
    st[S.T_BOUND] = t + prm[P.END_TIME] if prm[P.END_TIME] > 0.0 else np.inf
    st[S.TERM] = NOT_FINISHED
    st[S.X0] = geometry.absolute_position(blade_of(prm), phi, y0[0], y0[1])[0]
    # A phase passed on is a float, as st holds it: an int would compile a second version
    # of each function it reaches (begin, enter_contact, ...: seconds of the engine's compile).
    begin(prm, st, 0.0, float(PHASE.STUCK))
    st[S.Y:S.Y + 4] = y0  # held, at rest, if the start has no consistent contact forces
    snapshot(prm, st, 0.0, st[S.HELD:S.HELD + SNAP_WIDTH])
    enter_contact(prm, st, ev, y0, float(NO_EVENT))


@jitable
def carry_on(prm, st, ev, t):
    """Apply new parameters prm at time t (s): the member carries on from where it is."""
    if st[S.TERM] != NOT_FINISHED:  # only the blade's turning changes
        begin_at(prm, st, t - st[S.T0], st[S.PHASE], t)
        return
    st[S.T_BOUND] = st[S.T_RUN] + prm[P.END_TIME] if prm[P.END_TIME] > 0.0 else np.inf
    tau = t - st[S.T0]
    y = state_at(prm, st, tau)
    if t >= st[S.T_BOUND]:
        pend(st, PEND.END, tau, y)
        handle(prm, st, ev)
    else:
        _go_on(prm, st, ev, tau, y, st[S.PHASE], t)


@jitable
def _go_on(prm, st, ev, tau, y, prev, t0):
    """Start a new segment at tau, time t0 (s), in which the member goes on (state y there)."""
    if prev == PHASE.FLIGHT:
        pos, vel = flight_position(prm, st, tau), flight_velocity(prm, st, tau)
        begin_at(prm, st, tau, prev, t0)  # PHASE.FLIGHT
        start_flight(prm, st, pos, vel, y[1])
    elif prev == PHASE.ON_CASING:
        pos, vel = wall_kinematics(prm, evaluate(st, tau))
        begin_at(prm, st, tau, prev, t0)  # PHASE.ON_CASING
        start_wall(prm, st, pos, vel, y[1])
    elif prev == PHASE.STUCK_ON_CASING:
        w = wall_at(st, tau)
        begin_at(prm, st, tau, prev, t0)
        on_wall_from_rest(prm, st, ev, w, prev)
    else:
        begin_at(prm, st, tau, prev, t0)
        enter_contact(prm, st, ev, y, prev)


@jitable
def _slip(prm, st, ev, tau, y, prev):
    """Start sliding where static friction stops holding a particle at rest (a ramp)."""
    begin(prm, st, tau, prev)
    if prev == PHASE.CARRIED:
        s1 = edge_slip_sign(prm, st, 0.0)
        if edge_forces_at(prm, st, 0.0, y[1], 0.0, s1)[1] < 0.0:
            to_wall(prm, st, ev, y)
            return
        st[S.S1] = s1
        _integrated(prm, st, y, PHASE.ON_EDGE)
    elif leaves_blade(prm, st, y):
        fly(prm, st, ev, y)
        return
    else:
        _integrated(prm, st, y, PHASE.SLIDING)
    record(prm, st, ev, EV.SLIP, 0.0, AUX.NONE, 0.0)


@jitable
def handle(prm, st, ev):
    """End the current segment at its pending event and start what follows."""
    code, tau = int(st[S.PEND]), st[S.PEND_TAU]
    p = st[S.PEND_Y:S.PEND_Y + 4]
    y = (p[0], p[1], p[2], p[3])
    prev = st[S.PHASE]
    st[S.TAU] = tau
    snapshot(prm, st, tau, st[S.HELD:S.HELD + SNAP_WIDTH])  # held if the run ends here
    first = int(st[S.EVENTS])
    if TERMINAL[code] >= 0:
        inner = code == PEND.INNER and prm[P.CLOSED] != 0.0  # the shaft, not the hole
        hold(prm, st, ev, PHASE.AT_SHAFT if inner else TERMINAL[code],
             EV.AT_SHAFT if inner else TERMINAL_EVENT[code], AUX.NONE, 0.0)
    elif code == PEND.PAINLEVE:
        painleve(prm, st, ev)
    elif code == PEND.CASING:
        _reach_casing(prm, st, ev, tau, y, prev, first)
    elif code == PEND.LANDING:
        _land(prm, st, ev, tau, prev, first)
    elif code == PEND.LIFT_OFF:
        begin(prm, st, tau, prev)
        if prev == PHASE.ON_EDGE:
            to_wall(prm, st, ev, y)
        else:
            fly(prm, st, ev, y)
    elif code == PEND.STOP and prev == PHASE.ON_CASING:  # on a tilted screw only
        w = evaluate(st, tau)
        begin(prm, st, tau, prev)
        on_wall_from_rest(prm, st, ev, (w[0], w[1], 0.0, 0.0), prev)
    elif code == PEND.STOP:
        begin(prm, st, tau, prev)
        enter_contact(prm, st, ev, (y[0], y[1], 0.0, 0.0), prev)
    elif code == PEND.RAMP_END:  # the blade at its target speed: a segment boundary only
        _go_on(prm, st, ev, tau, y, prev, st[S.T0] + tau)
    elif code == PEND.SLIP:
        _slip(prm, st, ev, tau, y, prev)
    elif code == PEND.LEAVE:  # a guard on a vertical screw: N2 < 0 cannot come first there
        w = evaluate(st, tau)  # on the wall alone, its state (y is the edge's below)
        begin(prm, st, tau, prev)
        if prev == PHASE.ON_CASING:  # off the wall alone: a flight over the edge below
            _fly_off_wall(prm, st, w)
        else:
            _integrated(prm, st, y, PHASE.SLIDING)
        record(prm, st, ev, EV.LEAVE_CASING, 0.0, AUX.NONE, 0.0)


@jitable
def _reach_casing(prm, st, ev, tau, y, prev, first):
    """
    Enter stage 2: an inelastic impact with the casing, no friction impulse.

    From the blade: onto the edge, keeping the relative velocity's part along it
    (casing.entry_alpha_dot); from a flight: onto the wall, the radial velocity lost.

    """
    blade, mass = blade_of(prm), prm[P.MASS]
    if prev == PHASE.FLIGHT:
        pos, vel = flight_position(prm, st, tau), flight_velocity(prm, st, tau)
        radial = (pos[0] * vel[0] + pos[1] * vel[1]) / math.hypot(pos[0], pos[1])
        lost = 0.5 * mass * radial * radial
        begin(prm, st, tau, prev)
        start_wall(prm, st, pos, vel, y[1])
    else:
        lost = mass * casing.entry_energy_lost(blade, y[2])
        begin(prm, st, tau, prev)
        enter_edge(prm, st, ev, y[1], casing.entry_alpha_dot(blade, y[2], y[3]), prev)
    insert(prm, st, ev, first, EV.AT_CASING, lost, AUX.NONE)


@jitable
def _land(prm, st, ev, tau, prev, first):
    """Inelastic landing (from a flight or the wall): the normal part of w is lost."""
    blade, mass, omega = blade_of(prm), prm[P.MASS], omega_at(st, tau)
    if prev == PHASE.ON_CASING or prev == PHASE.STUCK_ON_CASING:
        # On the edge: all but the part along it is lost, |w|^2 - w_a^2.
        w = wall_at(st, tau)
        edge = edge_below(prm, st, tau, w)
        w_psi = blade.outer_radius * (w[2] - omega)
        along = edge[3] * casing.edge_terms(blade)[2]
        lost = mass * 0.5 * (w_psi * w_psi + w[3] * w[3] - along * along)
        begin(prm, st, tau, prev)
        enter_edge(prm, st, ev, edge[1], edge[3], prev)
        insert(prm, st, ev, first, EV.LANDING, lost,
               AUX.EDGE_ARRIVES if prev == PHASE.STUCK_ON_CASING else AUX.ON_EDGE)
        return
    x, y_, _ = flight_position(prm, st, tau)
    vel = flight_velocity(prm, st, tau)
    state = below_flight(prm, st, tau, st[S.A_PREV])
    bx, by, _ = geometry.blade_velocity(omega, x, y_)
    n = geometry.unit_normal(blade, phi_at(st, tau), state[0], state[1])
    v_n = (vel[0] - bx) * n[0] + (vel[1] - by) * n[1] + vel[2] * n[2]
    begin(prm, st, tau, prev)
    enter_contact(prm, st, ev, state, prev)
    insert(prm, st, ev, first, EV.LANDING, 0.5 * mass * v_n * v_n, AUX.NONE)


@jitable
def fail(prm, st, ev, floor):
    """End the run in error: the step size fell below its floor (s) at the time reached."""
    snapshot(prm, st, st[S.TAU], st[S.HELD:S.HELD + SNAP_WIDTH])
    hold(prm, st, ev, PHASE.ERROR, EV.ERROR, AUX.UNDERFLOW, floor)
