"""
The hybrid integrator: one member advanced through its phases and events (compiled).

``advance`` takes a member's natural steps (DOP853 on the blade, on its edge and on the
casing wall; closed-form sub-steps in flight) and handles its events (phases.py) until it
reaches a target time or its run ends, writing snapshots at the output times on the way.
Every output time lies in the last step when it is written, on that step's interpolant, so
the same parameters give the same trajectory however the calls are spaced. The entry points
below are that one function called for one member (the Simulator) or, in a parallel loop,
for every member of an array (the Batch), on every core.

Arguments: ``prm`` and ``st`` a member's parameter and state rows (layout.py), or 2-D arrays
of them; ``ev`` its event buffer (rows of layout.EVENT_WIDTH; none kept if it has no rows);
``out_t`` absolute output times (s, increasing) and ``out`` their snapshots.

"""

import numba
import numpy as np

from . import dop853
from .events import first_crossing, INTERIOR, TABLE, values
from .jit import entry, jitable, parallel_entry
from .layout import END, FLIGHT, LANDING, N_EVENTS, NONE, NOT_FINISHED, S_A_END, S_A_PREV, \
    S_EVENTS, S_G, S_H_FLIGHT, S_HELD, S_PEND, S_PEND_TAU, S_PHASE, S_T0, S_TAU, \
    S_TAU_BOUND, S_TAU_NEW, S_TAU_OLD, S_TERM, SNAP_WIDTH
from .motion import below_flight, snapshot, state_at
from .phases import _pend, carry_on, fail, handle, start

REACHED, FULL, FINISHED = range(3)  # how advance returns
# An event handled writes at most this many events: the buffer must have room for them.
EVENTS_PER_HANDLE = 3


@jitable
def _scratch():
    """Return the work arrays of one member: stages and states, event values, look times."""
    return (np.empty((dop853.WORK_ROWS, 4)), np.empty((4, N_EVENTS)),
            np.empty(INTERIOR.size + 1))


@jitable
def _step(prm, st, ev, K, G, T):
    """Take one natural step of the current segment; set its pending event if one ends it."""
    if st[S_PHASE] == FLIGHT:
        _flight_step(prm, st, G, T)
        return
    floor = dop853.step(prm, st, K)
    if floor > 0.0:
        fail(prm, st, ev, floor)
        return
    t_old, t_new = st[S_TAU_OLD], st[S_TAU_NEW]
    for k in range(INTERIOR.size):
        T[k] = t_old + INTERIOR[k] * (t_new - t_old)
    T[INTERIOR.size] = t_new
    G[0, :] = st[S_G:S_G + N_EVENTS]
    e, t_hit = first_crossing(prm, st, T, 0.0, G)
    if e >= 0:
        st[S_TAU] = t_hit
        _pend(st, TABLE[int(st[S_PHASE])][e], t_hit, state_at(prm, st, t_hit))
        return
    st[S_G:S_G + N_EVENTS] = G[0]
    st[S_TAU] = t_new
    if t_new >= st[S_TAU_BOUND]:
        _pend(st, END, t_new, state_at(prm, st, t_new))


@jitable
def _flight_step(prm, st, G, T):
    """Advance a flight one sub-step; set its pending event at an event or the end time."""
    t_old = st[S_TAU]
    t_new = min(t_old + st[S_H_FLIGHT], st[S_TAU_BOUND])
    a_near = st[S_A_END]
    T[0], T[1] = t_old, t_new
    G[0, :] = st[S_G:S_G + N_EVENTS]
    e, t_hit = first_crossing(prm, st, T[:2], a_near, G)
    st[S_A_PREV] = a_near
    if e >= 0:
        code = TABLE[FLIGHT][e]
        if code == LANDING and t_hit == 0.0:
            t_hit = t_new  # a flight of no length would start again where it ends
        st[S_TAU] = t_hit
        _pend(st, code, t_hit, below_flight(prm, st, t_hit, a_near))
        return
    st[S_G:S_G + N_EVENTS] = G[0]
    st[S_TAU] = t_new
    st[S_A_END] = values(prm, st, t_new, a_near, G[1])
    if t_new >= st[S_TAU_BOUND]:
        _pend(st, END, t_new, below_flight(prm, st, t_new, a_near))


@jitable
def _room(st, ev):
    """Tell whether the event buffer can take the events of one more handled event."""
    return ev.shape[0] == 0 or st[S_EVENTS] + EVENTS_PER_HANDLE <= ev.shape[0]


@jitable
def advance(prm, st, t_target, out_t, k, out, ev, K, G, T):
    """
    Advance the member to t_target (s, absolute); snapshot out_t[k:] on the way.

    Return (the count of output times written, REACHED | FULL | FINISHED): FULL when the
    event buffer has no room left (empty it and call again), FINISHED when the run ended
    first (the output times after its end are not written).

    """
    while st[S_TERM] == NOT_FINISHED:
        t0 = st[S_T0]
        while k < out_t.size and out_t[k] - t0 <= st[S_TAU]:
            snapshot(prm, st, out_t[k] - t0, out[k])
            k += 1
        if t_target - t0 <= st[S_TAU]:
            return k, REACHED
        if not _room(st, ev):
            return k, FULL
        if st[S_PEND] != NONE:
            handle(prm, st, ev, K)
        else:
            _step(prm, st, ev, K, G, T)
    return k, FINISHED


@jitable
def finish(prm, st, t_end, ev, K):
    """Handle the events due by t_end (s): they belong to a run that ends there."""
    while st[S_TERM] == NOT_FINISHED and st[S_PEND] != NONE and \
            st[S_PEND_TAU] <= t_end - st[S_T0]:
        if not _room(st, ev):
            return FULL
        handle(prm, st, ev, K)
    return REACHED


@jitable
def current(prm, st, t, out):
    """Write the member's snapshot at t (s, within its last step) or its held one."""
    if st[S_TERM] != NOT_FINISHED:
        out[:] = st[S_HELD:S_HELD + SNAP_WIDTH]
    else:
        snapshot(prm, st, t - st[S_T0], out)


# One member (the Simulator).

@entry
def start_one(prm, st, ev, t, phi):
    """Start the member at t (s), the blade at phi (rad)."""
    K, G, T = _scratch()
    start(prm, st, ev, K, t, phi)


@entry
def carry_on_one(prm, st, ev, t):
    """Apply the parameter row prm at t (s): the member carries on where it is."""
    K, G, T = _scratch()
    carry_on(prm, st, ev, K, t)


@entry
def advance_one(prm, st, t_target, out_t, k, out, ev):
    """Advance one member (see advance)."""
    K, G, T = _scratch()
    return advance(prm, st, t_target, out_t, k, out, ev, K, G, T)


@entry
def finish_one(prm, st, t_end, ev):
    """Handle one member's events due by t_end (see finish)."""
    K, G, T = _scratch()
    return finish(prm, st, t_end, ev, K)


@entry
def current_one(prm, st, t, out):
    """Write one member's snapshot at t (s)."""
    current(prm, st, t, out)


# Many members (the Batch): the same functions in a parallel loop.

@parallel_entry
def start_many(prm, st, ev, which, t, phi):
    """Start members which (indices) at t (s), the blade at phi (rad)."""
    for j in numba.prange(which.size):
        i = which[j]
        K, G, T = _scratch()
        start(prm[i], st[i], ev[i], K, t, phi)


@parallel_entry
def advance_many(prm, st, t_target, out_t, k, out, ev, status):
    """Advance the members whose status is FULL (to do; see advance) to t_target (s)."""
    for i in numba.prange(prm.shape[0]):
        if status[i] == FULL:
            K, G, T = _scratch()
            k[i], status[i] = advance(prm[i], st[i], t_target, out_t, k[i], out[i], ev[i],
                                      K, G, T)


@parallel_entry
def finish_many(prm, st, t_end, ev, status):
    """Handle the events due by t_end (s) of the members whose status is FULL (to do)."""
    for i in numba.prange(prm.shape[0]):
        if status[i] == FULL:
            K, G, T = _scratch()
            status[i] = finish(prm[i], st[i], t_end, ev[i], K)


@parallel_entry
def current_many(prm, st, t, out):
    """Write every member's snapshot at t (s)."""
    for i in numba.prange(prm.shape[0]):
        current(prm[i], st[i], t, out[i])
