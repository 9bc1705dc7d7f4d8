"""
Events: the zero crossings that end a segment, one table per phase, found by one root finder.

Each phase has its events (``TABLE``, in the order ties are broken): a function of the state
whose zero it is, a direction (+1 rising, -1 falling), strict or not (a start exactly at zero
left out). An event absent in a member (no top, casing, hole) is -inf (rising) or +inf
(falling): it never crosses. A root is located by Brent's method (scipy's brentq, with its
tolerances). At rest (stuck, carried) the one event is the slip, f_s N - F falling through
zero, looked at only while the blade's speed ramps (otherwise the holding force is constant).

"""

import math

import numpy as np

from . import casing, dynamics, geometry
from .dop853 import evaluate
from .jit import jitable
from .layout import CARRIED, CASING, DISCHARGE, FLIGHT, INNER, LANDING, LEAVE, LIFT_OFF, \
    LIFTING, N_EVENTS, NONE, P_F2, P_P, P_RHO_MAX, P_RIN, P_TOP, P_U_INNER, P_U_MAX, PAINLEVE, \
    S_G, S_PHASE, S_S1, S_TURNS, S_Y, SLIDING, SLIP, STOP, STUCK, UNDER
from .motion import edge_angle, flight_position
from .rhs import blade_at, blade_now, blade_of, carried_margin, edge_forces, omega_at, \
    phi_at, sliding_forces, stuck_margin

# A particle whose relative speed falls to this (m/s) has stopped: friction brings V to zero
# in finite time, and what is cut off is below 1e-14 m of travel. Not a regularisation: the
# particle then sticks, or restarts from rest along the force if static friction cannot hold.
STOP_SPEED = 1e-7
# Starts are often exactly on an inner edge: rounding must not count as crossing it, m.
EDGE_TOL = 1e-12
# Where events are also looked for inside each step, as fractions of the step.
INTERIOR = np.array((0.0, 0.2, 0.4, 0.6, 0.8))
# Root finding of events, s (absolute, and relative to the time).
TIME_TOL = 1e-14
TIME_RTOL = 4.0 * np.finfo(float).eps
MAX_ITERATIONS = 100

# The events of each phase (rows: layout's phase codes; NONE pads).
TABLE = np.array((
    (DISCHARGE, LIFT_OFF, STOP, INNER, CASING),   # sliding
    (SLIP, NONE, NONE, NONE, NONE),               # stuck (looked at while ramping)
    (LANDING, DISCHARGE, UNDER, INNER, CASING),   # flight
    (DISCHARGE, STOP, LIFT_OFF, LEAVE, PAINLEVE),  # lifting
    (SLIP, NONE, NONE, NONE, NONE),               # carried (looked at while ramping)
    (LANDING, DISCHARGE, UNDER, NONE, NONE),      # on_casing
))
# Per event code (layout): rising (+1) or falling; strict.
RISING = np.isin(np.arange(SLIP + 1), (CASING, UNDER, DISCHARGE))
STRICT = np.isin(np.arange(SLIP + 1), (STOP, LANDING))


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
    return z - prm[P_TOP] if prm[P_TOP] > 0.0 else -np.inf


@jitable
def _under(prm, gap):
    """Return gap - 2 pi p (m) of the under_blade event; -inf on a flat blade."""
    return gap - 2.0 * math.pi * prm[P_P] if prm[P_P] > 0.0 else -np.inf


@jitable
def values(prm, st, tau, a_near):
    """
    Return (the values of the phase's events at tau (s), alpha below a flight there).

    a_near (rad) picks the sheet below a flight (the one at its last sub-step's start).

    """
    phase = st[S_PHASE]
    blade = blade_of(prm)
    if phase == STUCK:  # f_s N - F, at rest
        return (stuck_margin(prm, st, tau, (st[S_Y], st[S_Y + 1])), np.inf, np.inf, np.inf,
                np.inf), a_near
    if phase == CARRIED:
        return (carried_margin(prm, st, tau), np.inf, np.inf, np.inf, np.inf), a_near
    if phase == FLIGHT:
        x, y, z = flight_position(prm, st, tau)
        u, a = geometry.blade_coordinates(blade, phi_at(st, tau), x, y, a_near)
        gap, rho = z - prm[P_P] * a, math.hypot(x, y)
        inner = rho - prm[P_RIN] if prm[P_RIN] > 0.0 else np.inf
        return (gap, _top(prm, z), _under(prm, gap), inner, rho - prm[P_RHO_MAX]), a
    y = evaluate(st, tau)
    if phase == SLIDING:
        return (_top(prm, prm[P_P] * y[1]),
                sliding_forces(prm, y, *blade_now(st, tau))[2],
                dynamics.relative_speed(blade, y) - STOP_SPEED,
                y[0] - (prm[P_U_INNER] - EDGE_TOL), y[0] - prm[P_U_MAX]), a_near
    if phase == LIFTING:
        _, n1, n2 = edge_forces(prm, y[3], st[S_S1], *blade_at(st, tau)[1:])
        return (_top(prm, prm[P_P] * y[1]), st[S_S1] * y[3], n1, n2,
                casing.painleve_margin(y[3], blade, omega_at(st, tau), prm[P_F2])), a_near
    gap = y[1] - prm[P_P] * edge_angle(prm, st, tau, y[0], st[S_TURNS])  # on the wall
    return (gap, _top(prm, y[1]), _under(prm, gap), np.inf, np.inf), a_near


@jitable
def keep_values(st, g):
    """Store the event values g (5-tuple) as those of the last look."""
    st[S_G], st[S_G + 1], st[S_G + 2], st[S_G + 3], st[S_G + 4] = g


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
    table = TABLE[int(st[S_PHASE])]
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
        if e != skip and table[e] != NONE and crossed(table[e], g_old[e], g_new[e]):
            t = root(prm, st, e, a_near, t_old, t_new)
            if t < t_best or (best < 0 and skip < 0):
                best, t_best = e, t
    return best, t_best
