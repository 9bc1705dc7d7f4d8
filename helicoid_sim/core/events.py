"""
Events: the zero crossings that end a segment, one table per phase, found by one root finder.

The events that end a segment are declared once, in ``PENDING``: each with its direction
(rising or falling) and whether it is strict (a start exactly at zero left out). Each moving
phase has a value function that returns the values of its events; ``events_of`` writes the
events' codes beside it, into the phase's row of ``TABLE``, in the order ties are broken.
An event absent in a member (no top, casing, hole) is -inf (rising) or +inf (falling): it
never crosses. A root is located by Brent's method (scipy's brentq, with its tolerances).
At rest (stuck, carried) the one event is the slip, f_s N - F falling through zero. It is
looked at only while the blade's speed ramps; otherwise the holding force is constant. At
rest on the casing wall alone (stuck_on_casing) the wall is still and holds for good: the
events are the edge below coming round to the particle (landing) and the blade above.

"""

from collections import namedtuple
import math

import numpy as np

from . import casing, dynamics, geometry
from .dop853 import evaluate
from .jit import inlined, jitable
from .layout import codes, N_EVENTS, P, PHASE, S
from .motion import edge_angle, flight_position
from .results import MOVING_PHASES
from .rhs import blade_now, blade_of, carried_margin, edge_forces_at, omega_at, \
    phi_at, sliding_forces, STOP_SPEED, stuck_margin, wall_speed

# Starts are often exactly on an inner edge: rounding must not count as crossing it, m.
EDGE_TOL = 1e-12
# Where events are also looked for inside each step, as fractions of the step.
INTERIOR = np.array((0.0, 0.2, 0.4, 0.6, 0.8))
# Root finding of events, s (absolute, and relative to the time).
TIME_TOL = 1e-14
TIME_RTOL = 4.0 * np.finfo(float).eps
MAX_ITERATIONS = 100

Pending = namedtuple('Pending', 'name rising strict meaning')
Pending.__doc__ = ('An event that ends a segment: its name, whether its value crosses zero '
                   'rising, whether strictly (a start at zero left out), its meaning.')
# The events that end a segment, by code (PEND). The ends of the segment's bound (end,
# ramp_end) cross nothing: they are pended at the bound.
PENDING = (
    Pending('lift_off', False, False, 'N falls through 0 (N1 on the edge): off the blade'),
    Pending('stop', False, True, "the relative speed falls to STOP_SPEED (on the edge, alpha')"),
    Pending('inner', False, False, 'the inner edge is reached: the hole, or the shaft'),
    Pending('casing', True, False, 'the casing is reached'),
    Pending('end', False, False, "the run's end time"),
    Pending('landing', False, True, 'the gap to the blade below falls to 0'),
    Pending('under', True, False, 'the gap reaches the next turn above: under the blade'),
    Pending('leave', False, False, 'N2 falls through 0: off the casing'),
    Pending('painleve', False, False, "the edge's contact forces have no solution"),
    Pending('discharge', True, False, 'z reaches the top, conveyor_height'),
    Pending('ramp_end', False, False, "the blade's ramp reaches its target speed"),
    Pending('slip', False, False, 'at rest, f_s N - F falls through 0 (while ramping)'),
)
PEND = codes('Pend', [event.name for event in PENDING])
NO_EVENT = -1  # no event pending; in TABLE, no event
RISING = np.array([event.rising for event in PENDING])
STRICT = np.array([event.strict for event in PENDING])
# The events of each moving phase (rows: PHASE codes), in the order of the values that the
# phase's value function returns, which is the order ties are broken in; NO_EVENT pads.
TABLE = np.full((len(MOVING_PHASES), N_EVENTS), NO_EVENT)


def events_of(phase: int, *events: int):
    """
    Return a decorator: func gives the values of the phase's events, in this order.

    It writes the phase's row of TABLE, so that each event's code sits beside the function
    of its value. func(prm, st, tau, a_near) returns (N_EVENTS values, alpha below).

    """
    def decorate(func):
        TABLE[phase, :len(events)] = events
        return inlined(func)
    return decorate


@jitable
def crossed(code, g_old, g_new):
    """Tell whether going from g_old to g_new crosses zero in the event's direction."""
    a, b = (-g_old, -g_new) if RISING[code] else (g_old, g_new)
    if STRICT[code]:
        return a > 0.0 and b <= 0.0
    return a >= 0.0 and b < 0.0


@jitable
def _top(prm, z):
    """Return z - conveyor_height (m) of the discharge event; -inf without a top."""
    return z - prm[P.CONVEYOR_HEIGHT] if prm[P.CONVEYOR_HEIGHT] > 0.0 else -np.inf


@jitable
def _under(prm, gap):
    """Return gap - 2 pi p (m) of the under_blade event; -inf on a flat blade."""
    return gap - 2.0 * math.pi * prm[P.P] if prm[P.P] > 0.0 else -np.inf


@events_of(PHASE.SLIDING, PEND.DISCHARGE, PEND.LIFT_OFF, PEND.STOP, PEND.INNER, PEND.CASING)
def _sliding(prm, st, tau, a_near):
    """Return z - top (m), N (eq. 14), V - STOP_SPEED (m/s), u - inner edge, u - u_max (m)."""
    blade, y = blade_of(prm), evaluate(st, tau)
    return (_top(prm, prm[P.P] * y[1]),
            sliding_forces(prm, y, *blade_now(st, tau))[2],
            dynamics.relative_speed(blade, y) - STOP_SPEED,
            y[0] - (prm[P.U_INNER_EDGE] - EDGE_TOL), y[0] - prm[P.U_MAX]), a_near


@events_of(PHASE.STUCK, PEND.SLIP)
def _stuck(prm, st, tau, a_near):
    """Return f_s N - F, the holding margin at rest (looked at while the blade ramps)."""
    return (stuck_margin(prm, st, tau, (st[S.Y], st[S.Y + 1])), np.inf, np.inf, np.inf,
            np.inf), a_near


@events_of(PHASE.FLIGHT, PEND.LANDING, PEND.DISCHARGE, PEND.UNDER, PEND.INNER, PEND.CASING)
def _flight(prm, st, tau, a_near):
    """
    Return gap (m), z - top, gap - 2 pi p, rho - inner radius, rho - casing radius (m).

    The gap is to the sheet below: the one near a_near (rad), that below the sub-step's
    start. Also returns alpha of that sheet at tau.

    """
    blade = blade_of(prm)
    x, y, z = flight_position(prm, st, tau)
    u, a = geometry.blade_coordinates(blade, phi_at(st, tau), x, y, a_near)
    gap, rho = z - prm[P.P] * a, math.hypot(x, y)
    inner = rho - prm[P.INNER_RADIUS] if prm[P.INNER_RADIUS] > 0.0 else np.inf
    return (gap, _top(prm, z), _under(prm, gap), inner, rho - prm[P.RHO_MAX]), a


@events_of(PHASE.ON_EDGE, PEND.DISCHARGE, PEND.STOP, PEND.LIFT_OFF, PEND.LEAVE, PEND.PAINLEVE)
def _on_edge(prm, st, tau, a_near):
    """Return z - top (m), s1 alpha' (rad/s), N1, N2, the Painleve margin (casing.py)."""
    blade, y = blade_of(prm), evaluate(st, tau)
    _, n1, n2 = edge_forces_at(prm, st, tau, y[1], y[3], st[S.S1])
    return (_top(prm, prm[P.P] * y[1]), st[S.S1] * y[3], n1, n2,
            casing.painleve_margin(y[3], blade, omega_at(st, tau), prm[P.F_CASING])), a_near


@events_of(PHASE.CARRIED, PEND.SLIP)
def _carried(prm, st, tau, a_near):
    """Return the holding margin on the edge (looked at while the blade ramps)."""
    return (carried_margin(prm, st, tau), np.inf, np.inf, np.inf, np.inf), a_near


@events_of(PHASE.ON_CASING, PEND.LANDING, PEND.DISCHARGE, PEND.UNDER, PEND.LEAVE, PEND.STOP)
def _on_casing(prm, st, tau, a_near):
    """
    Return the gap to the edge below (m), z - top, gap - 2 pi p, N2, v - STOP_SPEED.

    On the wall alone. N2 = R psi'^2 >= 0 on a vertical screw (inf there: no event); on a
    tilted one gravity across the axis can pull the particle off the wall, or press it on the
    wall, whose friction then can stop it (docs/model.md §11; inf on a vertical screw).

    """
    y = evaluate(st, tau)
    gap = y[1] - prm[P.P] * edge_angle(prm, st, tau, y[0], st[S.TURNS])
    if prm[P.G_CROSS] == 0.0:
        return (gap, _top(prm, y[1]), _under(prm, gap), np.inf, np.inf), a_near
    n2 = casing.wall_normal(y, prm[P.OUTER_RADIUS], prm[P.G_CROSS])
    return (gap, _top(prm, y[1]), _under(prm, gap), n2, wall_speed(prm, y) - STOP_SPEED), \
        a_near


@events_of(PHASE.STUCK_ON_CASING, PEND.LANDING, PEND.UNDER)
def _stuck_on_casing(prm, st, tau, a_near):
    """Return the gap to the edge below (m) and gap - 2 pi p: at rest on the wall alone."""
    gap = st[S.Y + 1] - prm[P.P] * edge_angle(prm, st, tau, st[S.Y], st[S.TURNS])
    return (gap, _under(prm, gap), np.inf, np.inf, np.inf), a_near


@jitable
def values(prm, st, tau, a_near):
    """
    Return the values of the phase's events at tau (s), and alpha below a flight there.

    In the order of the phase's row of TABLE. a_near (rad) picks the sheet below a flight:
    the one below its last sub-step's start.

    """
    phase = st[S.PHASE]
    if phase == PHASE.STUCK:
        return _stuck(prm, st, tau, a_near)
    if phase == PHASE.CARRIED:
        return _carried(prm, st, tau, a_near)
    if phase == PHASE.FLIGHT:
        return _flight(prm, st, tau, a_near)
    if phase == PHASE.SLIDING:
        return _sliding(prm, st, tau, a_near)
    if phase == PHASE.ON_EDGE:
        return _on_edge(prm, st, tau, a_near)
    if phase == PHASE.STUCK_ON_CASING:
        return _stuck_on_casing(prm, st, tau, a_near)
    return _on_casing(prm, st, tau, a_near)


@jitable
def keep_values(st, g):
    """Store the event values g (5-tuple) as those of the last look."""
    st[S.G], st[S.G + 1], st[S.G + 2], st[S.G + 3], st[S.G + 4] = g


@jitable
def _value(prm, st, e, tau, a_near):
    return values(prm, st, tau, a_near)[0][e]


@jitable
def root(prm, st, e, a_near, lo, hi):
    """Return the zero (s) of event e in [lo, hi]; an end where no sign change is seen."""
    f_lo, f_hi = _value(prm, st, e, lo, a_near), _value(prm, st, e, hi, a_near)
    if f_lo == 0.0:
        return lo
    if f_lo * f_hi > 0.0:
        # Rounding at a grazing start: the crossing is not resolved within the step.
        return hi
    return _brent(prm, st, e, a_near, lo, hi, f_lo, f_hi)


@jitable
def _brent(prm, st, e, a_near, x_pre, x_cur, f_pre, f_cur):
    """Brent's method as scipy's brentq (zeros.c), from a bracket with its values."""
    x_blk = f_blk = s_pre = s_cur = 0.0
    if f_cur == 0.0:
        return x_cur
    for _ in range(MAX_ITERATIONS):
        if f_pre != 0.0 and f_cur != 0.0 and (f_pre < 0.0) != (f_cur < 0.0):
            x_blk, f_blk = x_pre, f_pre
            s_pre = s_cur = x_cur - x_pre
        if abs(f_blk) < abs(f_cur):
            x_pre, x_cur, x_blk = x_cur, x_blk, x_cur
            f_pre, f_cur, f_blk = f_cur, f_blk, f_cur
        delta = 0.5 * (TIME_TOL + TIME_RTOL * abs(x_cur))
        s_bis = 0.5 * (x_blk - x_cur)
        if f_cur == 0.0 or abs(s_bis) < delta:
            return x_cur
        bisect = True
        if abs(s_pre) > delta and abs(f_cur) < abs(f_pre):
            if x_pre == x_blk:  # interpolate
                s_try = -f_cur * (x_cur - x_pre) / (f_cur - f_pre)
            else:  # extrapolate
                d_pre = (f_pre - f_cur) / (x_pre - x_cur)
                d_blk = (f_blk - f_cur) / (x_blk - x_cur)
                s_try = -f_cur * (f_blk * d_blk - f_pre * d_pre) / (
                    d_blk * d_pre * (f_blk - f_pre))
            if 2.0 * abs(s_try) < min(abs(s_pre), 3.0 * abs(s_bis) - delta):
                s_pre, s_cur = s_cur, s_try
                bisect = False
        if bisect:
            s_pre = s_cur = s_bis
        x_pre, f_pre = x_cur, f_cur
        if abs(s_cur) > delta:
            x_cur += s_cur
        else:
            x_cur += delta if s_bis > 0.0 else -delta
        f_cur = _value(prm, st, e, x_cur, a_near)
    return x_cur


@jitable
def first_crossing(prm, st, times, a_near, g_old):
    """
    Return (event index or -1, its time, the values at the last time looked at).

    Over consecutive times (s; inside a step too: a function may dip through zero and back),
    from the values g_old (5-tuple) at times[0].

    """
    table = TABLE[int(st[S.PHASE])]
    for k in range(1, times.size):
        g_new = values(prm, st, times[k], a_near)[0]
        best, t_best = _earliest(prm, st, table, a_near, times[k - 1], times[k], g_old, g_new,
                                 -1)
        # An event can cross and back between two looks (z over the top and down again): at
        # the root found, every other event is looked at again, for an earlier root.
        while best >= 0:
            g = values(prm, st, t_best, a_near)[0]
            earlier, t_earlier = _earliest(prm, st, table, a_near, times[k - 1], t_best, g_old,
                                           g, best)
            if earlier < 0:
                return best, t_best, g_new
            best, t_best = earlier, t_earlier
        g_old = g_new
    return -1, 0.0, g_old


@jitable
def _earliest(prm, st, table, a_near, t_old, t_new, g_old, g_new, skip):
    """
    Return (the event crossed from g_old at t_old to g_new at t_new (s) first, or -1; its root).

    Every event of the phase but ``skip`` (-1: none). With a skip, only a root before t_new
    counts (an event earlier than the one skipped, whose root t_new is).

    """
    best, t_best = -1, t_new
    for e in range(N_EVENTS):
        if e != skip and table[e] != NO_EVENT and crossed(table[e], g_old[e], g_new[e]):
            t = root(prm, st, e, a_near, t_old, t_new)
            if t < t_best or (best < 0 and skip < 0):
                best, t_best = e, t
    return best, t_best
