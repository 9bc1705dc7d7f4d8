"""
The hybrid integrator: one member advanced through its phases and events (compiled).

``advance`` takes a member's natural steps (DOP853 on the blade, its edge and the casing
wall; closed-form sub-steps in flight) and handles its events (phases.py) until it reaches a
target time or its run ends, writing snapshots at output times on the way, each on the
interpolant of the step it lies in. ``one`` calls it for one member (the Simulator), ``many``
in a parallel loop over members (the Batch). Arguments: ``prm``, ``st`` parameter and state
rows (layout.py); ``ev`` the event buffer (no rows: none kept); ``out_t`` absolute output
times (s, increasing) and ``out`` their snapshots.

"""

import numba
import numpy as np

from . import dop853
from .events import first_crossing, INTERIOR, keep_values, TABLE, values
from .jit import copy, entry, jitable, parallel_entry
from .layout import CARRIED, FLIGHT, LANDING, NONE, NOT_FINISHED, Q_T, S_A_END, S_A_PREV, \
    S_EVENTS, S_G, S_H_FLIGHT, S_HELD, S_PEND, S_PEND_TAU, S_PHASE, S_T0, S_TAU, S_TAU_BOUND, \
    S_TAU_NEW, S_TAU_OLD, S_TERM, SNAP_WIDTH, STUCK
from .motion import snapshot, state_at
from .phases import _pend, bound_code, carry_on, fail, handle, start

REACHED, FULL, FINISHED = range(3)  # how advance returns
# An event handled writes at most this many events: the buffer must have room for them.
EVENTS_PER_HANDLE = 3


def work(chunks: int):
    """
    Return the work arrays (K, T) of ``chunks`` chunks of members (the compiled code
    allocates nothing, see jit.py): each chunk's DOP853 stages, the times of a look.

    """
    return np.empty((chunks, dop853.WORK_ROWS, 4)), np.empty((chunks, INTERIOR.size + 1))


@jitable
def _step(prm, st, ev, K, T):
    """
    Take one natural step of the segment; set its pending event if one ends it.

    A DOP853 step on the blade, on its edge or on the wall (its events looked for at the
    interior points and the end), or a flight's sub-step (looked at its end, over the sheet
    below at its start: a_near), or one at rest while the blade ramps (the same sub-step).

    """
    phase = st[S_PHASE]
    flight = phase == FLIGHT
    if flight or phase == STUCK or phase == CARRIED:  # at rest: only while the blade ramps
        t_old, a_near = st[S_TAU], st[S_A_END]
        t_new = min(t_old + st[S_H_FLIGHT], st[S_TAU_BOUND])
        T[0], T[1] = t_old, t_new
        looks = T[:2]
        if flight:
            st[S_A_PREV] = a_near
    else:
        floor = dop853.step(prm, st, K)
        if floor > 0.0:
            fail(prm, st, ev, floor)
            return
        t_old, t_new, a_near, looks = st[S_TAU_OLD], st[S_TAU_NEW], 0.0, T
        for k in range(INTERIOR.size):
            T[k] = t_old + INTERIOR[k] * (t_new - t_old)
        T[INTERIOR.size] = t_new
    last = (st[S_G], st[S_G + 1], st[S_G + 2], st[S_G + 3], st[S_G + 4])
    e, t_hit, g = first_crossing(prm, st, looks, a_near, last)
    if e >= 0:
        code = TABLE[int(st[S_PHASE])][e]
        if flight and code == LANDING and t_hit == 0.0:
            t_hit = t_new  # a flight of no length would start again where it ends
        st[S_TAU] = t_hit
        _pend(st, code, t_hit, state_at(prm, st, t_hit))
        return
    keep_values(st, g)
    st[S_TAU] = t_new
    if flight:
        st[S_A_END] = values(prm, st, t_new, a_near)[1]
    if t_new >= st[S_TAU_BOUND]:
        _pend(st, bound_code(st), t_new, state_at(prm, st, t_new))


@jitable
def _room(st, ev):
    """Tell whether the event buffer can take the events of one more handled event."""
    return ev.shape[0] == 0 or st[S_EVENTS] + EVENTS_PER_HANDLE <= ev.shape[0]


@jitable
def advance(prm, st, t_target, out_t, k, out, ev, K, T):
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
            out[k, Q_T] = out_t[k]  # the time asked for, not t0 + (t - t0)
            k += 1
        if t_target - t0 <= st[S_TAU]:
            return k, REACHED
        if not _room(st, ev):
            return k, FULL
        if st[S_PEND] != NONE:
            handle(prm, st, ev)
        else:
            _step(prm, st, ev, K, T)
    return k, FINISHED


@jitable
def finish(prm, st, t_end, ev):
    """Handle the events due by t_end (s): they belong to a run that ends there."""
    while st[S_TERM] == NOT_FINISHED and st[S_PEND] != NONE and \
            st[S_PEND_TAU] <= t_end - st[S_T0]:
        if not _room(st, ev):
            return FULL
        handle(prm, st, ev)
    return REACHED


@jitable
def current(prm, st, t, out):
    """Write the member's snapshot at t (s, within its last step) or its held one."""
    if st[S_TERM] != NOT_FINISHED:
        copy(out, st[S_HELD:S_HELD + SNAP_WIDTH])
    else:
        snapshot(prm, st, t - st[S_T0], out)
        out[Q_T] = t


# The operations of the two entry points (each compiles the whole engine into itself).
START, CARRY_ON, ADVANCE, FINISH, CURRENT = range(5)


@jitable
def _apply(op, prm, st, t, phi, out_t, k, out, ev, K, T):
    """Do operation op on one member, work arrays K, T; return (outputs written, status)."""
    if op == START:
        start(prm, st, ev, t, phi)
    elif op == CARRY_ON:
        carry_on(prm, st, ev, t)
    elif op == ADVANCE:
        return advance(prm, st, t, out_t, k, out, ev, K, T)
    elif op == FINISH:
        return k, finish(prm, st, t, ev)
    else:
        current(prm, st, t, out[k])
    return k, REACHED


@entry
def one(op, prm, st, t, phi, out_t, k, out, ev, K, T):
    """
    Do op on one member (the Simulator); return (output times written, status).

    START at t (s), the blade at phi (rad); CARRY_ON at t with parameters prm; ADVANCE to t
    (see advance); FINISH the events due by t; write the CURRENT snapshot at t to out[k].

    """
    return _apply(op, prm, st, t, phi, out_t, k, out, ev, K[0], T[0])


@parallel_entry
def many(op, prm, st, t, phi, out_t, k, out, ev, status, chunk, K, T):
    """
    Do op (see ``one``) on every member whose status is FULL, on every core.

    Member i: rows prm[i], st[i], angle phi[i], outputs out[i] from k[i], events ev[i]; k[i],
    status[i] updated. In chunks of ``chunk`` members, chunk c with work arrays K[c], T[c].

    """
    n = prm.shape[0]
    for c in numba.prange((n + chunk - 1) // chunk):
        for i in range(c * chunk, min(n, (c + 1) * chunk)):
            if status[i] == FULL:
                k[i], status[i] = _apply(op, prm[i], st[i], t, phi[i], out_t, k[i], out[i],
                                         ev[i], K[c], T[c])
