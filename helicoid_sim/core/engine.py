"""
The hybrid integrator: members advanced through their phases and events (compiled).

docs/engine.md is the contract: the operations (``OP``) and the statuses they leave
(``STATUS``), the phase diagram, and the rows' fields with their units (layout.py).

``advance`` takes each member's natural steps (DOP853 on the blade, its edge and the casing
wall; closed-form sub-steps in flight) and handles its events (phases.py) until it reaches a
target time or its run ends, writing snapshots at output times on the way, each on the
interpolant of the step it lies in. The DOP853 steps of up to dop853.LANES members are
taken together, their stages interleaved (a member's stages are a chain; the lanes' chains
overlap on one core). ``one`` calls it for one member (the Simulator), ``many`` on chunks of
members in a parallel loop (the Batch). Arguments: ``prm``, ``st`` parameter and state rows
(layout.P, layout.S); ``ev`` the event buffers (no rows: none kept); ``tops`` the chains of
tops (layout.TOP; no rows: none); ``out_t`` absolute output times (s, increasing) and ``out``
their snapshots (layout.Q).

"""

import numba
from numba import types
import numpy as np

from . import dop853
from .events import first_crossing, INTERIOR, keep_values, NO_EVENT, PEND, TABLE, values
from .jit import copy, entry, jitable, ready
from .layout import codes, NOT_FINISHED, P, PHASE, Q, S, SNAP_WIDTH, TOP
from .motion import snapshot, state_at
from .phases import bound_code, carry_on, fail, handle, pend, start

# What an operation leaves in a member's status. REACHED: done (at the target time, for
# ADVANCE); FULL: to do, or stopped with its event buffer full (empty it and call again);
# FINISHED: its run ended before the target time; STEP (inside advance only): its next move
# is a DOP853 step.
STATUS = codes('Status', ('reached', 'full', 'finished', 'step'))
# An event handled writes at most this many events: the buffer must have room for them.
EVENTS_PER_HANDLE = 3


def work(chunks: int):
    """
    Return the work arrays (K, W, T, idx) of ``chunks`` chunks of members.

    The compiled code allocates nothing (see jit.py). Per chunk: its lanes' stages K and
    scalars W (dop853.py), the times T of a look at the events, the members idx in the lanes.

    """
    lanes = dop853.LANES
    return (np.empty((chunks, lanes, dop853.WORK_ROWS, 4)), np.empty((chunks, lanes,
            dop853.W_WIDTH)), np.empty((chunks, INTERIOR.size + 1)),
            np.empty((chunks, lanes), dtype=np.int64))


@jitable
def _substep(prm, st, T, tops):
    """
    Take a flight's sub-step, or one at rest (the blade ramping, or on the wall); its events.

    A flight's events are looked at its end, over the sheet below at its start (a_near).

    """
    flight = st[S.PHASE] == PHASE.FLIGHT
    t_old, a_near = st[S.TAU], st[S.A_END]
    t_new = min(t_old + st[S.H_FLIGHT], st[S.TAU_BOUND])
    T[0], T[1] = t_old, t_new
    if flight:
        st[S.A_PREV] = a_near
    _look(prm, st, T[:2], a_near, tops)


@jitable
def _stepped(prm, st, ev, floor, T, tops):
    """Look for events in the DOP853 step just taken, at its interior points and its end."""
    if floor > 0.0:
        fail(prm, st, ev, floor)
        return
    t_old, t_new = st[S.TAU_OLD], st[S.TAU_NEW]
    for k in range(INTERIOR.size):
        T[k] = t_old + INTERIOR[k] * (t_new - t_old)
    T[INTERIOR.size] = t_new
    _look(prm, st, T, 0.0, tops)


@jitable
def _look(prm, st, looks, a_near, tops):
    """Go to the end of the step looks[0]..looks[-1] (s), or pend its first event."""
    flight, t_new = st[S.PHASE] == PHASE.FLIGHT, looks[-1]
    last = (st[S.G], st[S.G + 1], st[S.G + 2], st[S.G + 3], st[S.G + 4])
    e, t_hit, g = first_crossing(prm, st, looks, a_near, last)
    # A top of a chain but its last: that grain is discharged, the member goes on in the
    # same step (its motion is the grains' still), from the crossing to the next top.
    lo = 0
    while e >= 0 and TABLE[int(st[S.PHASE])][e] == PEND.DISCHARGE and _chained(st, tops):
        g = _raise_top(prm, st, tops, t_hit, a_near)
        if g[e] <= 0.0:  # else the next top is crossed already (the same, to the root's tol)
            lo = _look_from(looks, lo, t_hit)
            e, t_hit, g = first_crossing(prm, st, looks[lo:], a_near, g)
    if e >= 0:
        code = TABLE[int(st[S.PHASE])][e]
        if flight and code == PEND.LANDING and t_hit == 0.0:
            # A flight of no length would start again where it ends: it lands at the step's
            # end instead. At the segment's bound the bound comes first: a landing there that
            # lifts off at once, with no time left, would do so forever (end_time 2.2e-16 s).
            t_hit = t_new
            if t_new >= st[S.TAU_BOUND]:
                code = bound_code(st)
        st[S.TAU] = t_hit
        pend(st, code, t_hit, state_at(prm, st, t_hit))
        return
    keep_values(st, g)
    st[S.TAU] = t_new
    if flight:
        st[S.A_END] = values(prm, st, t_new, a_near)[1]
    if t_new >= st[S.TAU_BOUND]:
        pend(st, bound_code(st), t_new, state_at(prm, st, t_new))


@jitable
def _chained(st, tops):
    """Tell whether the member's current top has a next in its chain (layout.TOP)."""
    return st[S.CHAIN] > 0.0 and tops[int(st[S.CHAIN]) - 1, TOP.NEXT] >= 0.0


@jitable
def _raise_top(prm, st, tops, tau, a_near):
    """Mark the current top crossed at tau (s), make the next current; its event values."""
    row = int(st[S.CHAIN]) - 1
    tops[row, TOP.T] = st[S.T0] + tau
    row = int(tops[row, TOP.NEXT])
    st[S.CHAIN] = row + 1
    prm[P.CONVEYOR_HEIGHT] = tops[row, TOP.Z]
    return values(prm, st, tau, a_near)[0]


@jitable
def _look_from(looks, lo, tau):
    """Return where the looks from tau (s) on start (after lo), that look set to tau."""
    j = lo + 1
    while j < looks.size and looks[j] <= tau:
        j += 1
    looks[j - 1] = tau
    return j - 1


@jitable
def _room(st, ev):
    """Tell whether the event buffer can take the events of one more handled event."""
    return ev.shape[0] == 0 or st[S.EVENTS] + EVENTS_PER_HANDLE <= ev.shape[0]


@jitable
def _until_step(prm, st, t_target, out_t, k, out, ev, T, tops):
    """
    Advance the member to t_target (s) or to its next DOP853 step: (outputs written, how).

    How: a STATUS, REACHED, FULL, FINISHED (see advance) or STEP. Snapshots out_t[k:] on
    the way.

    """
    while st[S.TERM] == NOT_FINISHED:
        t0 = st[S.T0]
        while k < out_t.size and out_t[k] - t0 <= st[S.TAU]:
            snapshot(prm, st, out_t[k] - t0, out[k])
            out[k, Q.T] = out_t[k]  # the time asked for, not t0 + (t - t0)
            k += 1
        if t_target - t0 <= st[S.TAU]:
            return k, STATUS.REACHED
        if not _room(st, ev):
            return k, STATUS.FULL
        phase = st[S.PHASE]
        if st[S.PEND] != NO_EVENT:
            handle(prm, st, ev)
        elif phase == PHASE.FLIGHT or phase == PHASE.STUCK or phase == PHASE.CARRIED or \
                phase == PHASE.STUCK_ON_CASING:
            # A flight, at rest while the blade ramps or on the wall: closed-form sub-steps.
            _substep(prm, st, T, tops)
        else:
            return k, STATUS.STEP
    return k, STATUS.FINISHED


@jitable
def advance(prm, st, t_target, out_t, k, out, ev, tops, status, lo, hi, work):
    """
    Advance members lo..hi-1 whose status is FULL to t_target (s, absolute).

    Member i (rows prm[i], st[i]) snapshots out_t[k[i]:] into out[i] on the way. k[i] is set
    to the count written. status[i] is set to REACHED, to FULL (its event buffer ev[i] has no
    room left: empty it and call again) or to FINISHED (its run ended first; the output times
    after its end are not written). Up to LANES members are in the lanes at a time, their DOP853
    steps taken together (dop853.steps); a member leaving them makes room for the next.

    """
    K, W, T, idx = work
    n, nxt = 0, lo  # the members in the lanes: idx[:n]; the next one to take in
    while True:
        m = q = 0
        while q < n or (m < dop853.LANES and nxt < hi):
            if q < n:
                i, q = idx[q], q + 1
            else:
                i, nxt = nxt, nxt + 1
                if status[i] != STATUS.FULL:
                    continue
            k[i], how = _until_step(prm[i], st[i], t_target, out_t, k[i], out[i], ev[i], T,
                                    tops)
            if how == STATUS.STEP:
                idx[m], m = i, m + 1
            else:
                status[i] = how
        if m == 0:
            return
        n = m
        dop853.steps(prm, st, idx, n, K, W)
        for lane in range(n):
            i = idx[lane]
            _stepped(prm[i], st[i], ev[i], W[lane, dop853.W_FLOOR], T, tops)


@jitable
def finish(prm, st, t_end, ev):
    """Handle the events due by t_end (s): they belong to a run that ends there."""
    while st[S.TERM] == NOT_FINISHED and st[S.PEND] != NO_EVENT and \
            st[S.PEND_TAU] <= t_end - st[S.T0]:
        if not _room(st, ev):
            return STATUS.FULL
        handle(prm, st, ev)
    return STATUS.REACHED


@jitable
def current(prm, st, t, out):
    """Write the member's snapshot at t (s, within its last step) or its held one."""
    if st[S.TERM] != NOT_FINISHED:
        copy(out, st[S.HELD:S.HELD + SNAP_WIDTH])
    else:
        snapshot(prm, st, t - st[S.T0], out)
        out[Q.T] = t


# The operations of the two entry points (each compiles the whole engine into itself).
OP = codes('Op', ('start', 'carry_on', 'advance', 'finish', 'current'))

# The entry points' argument types, as the front ends pass them: C-contiguous arrays.
_F1, _F2, _F3, _F4 = types.float64[::1], types.float64[:, ::1], types.float64[:, :, ::1], \
    types.float64[:, :, :, ::1]
_I1, _I2 = types.int64[::1], types.int64[:, ::1]
_MEMBERS = (types.int64, _F2, _F2, types.float64, _F1, _F1, _F1, _I1, _F3, _F3, _F2, _I1)
_WORK = (_F4, _F3, _F2, _I2)  # work()
ONE = _MEMBERS + _WORK
MANY = _MEMBERS + (types.int64,) + _WORK


@jitable
def _apply(op, prm, st, t, phi, omega, out_t, k, out, ev, tops, status, lo, hi, work):
    """Do operation op on members lo..hi-1 whose status is FULL (see ``one``, ``many``)."""
    if op == OP.ADVANCE:
        advance(prm, st, t, out_t, k, out, ev, tops, status, lo, hi, work)
        return
    for i in range(lo, hi):
        if status[i] != STATUS.FULL:
            continue
        status[i] = STATUS.REACHED
        if op == OP.START:
            start(prm[i], st[i], ev[i], t, phi[i], omega[i])
        elif op == OP.CARRY_ON:
            carry_on(prm[i], st[i], ev[i], t)
        elif op == OP.FINISH:
            status[i] = finish(prm[i], st[i], t, ev[i])
        else:
            current(prm[i], st[i], t, out[i, k[i]])


@entry(ONE, 'one particle', 25)
def one(op, prm, st, t, phi, omega, out_t, k, out, ev, tops, status, K, W, T, idx):
    """
    Do op on one member (the Simulator): the arguments of ``many`` for one member.

    The operations and the statuses they leave: docs/engine.md. START at t (s), the blade at
    phi (rad) turning at omega (rad/s) (phases.start). CARRY_ON at t with parameters prm.
    ADVANCE to t (see advance). FINISH the events due by t. CURRENT: write the snapshot at t
    to out[k].

    """
    _apply(op, prm, st, t, phi, omega, out_t, k, out, ev, tops, status, 0, 1,
           (K[0], W[0], T[0], idx[0]))


@entry(MANY, 'many particles', 25, parallel=True)
def many(op, prm, st, t, phi, omega, out_t, k, out, ev, tops, status, chunk, K, W, T, idx):
    """
    Do op (see ``one``) on every member whose status is FULL, on every core.

    Member i: rows prm[i], st[i], its blade's angle phi[i] and speed omega[i] (START),
    outputs out[i] from k[i], events ev[i], its chain of tops in tops (layout.S.CHAIN); k[i],
    status[i] updated. In chunks of ``chunk`` members, chunk c with work arrays [c] (work).

    """
    n = prm.shape[0]
    for c in numba.prange((n + chunk - 1) // chunk):
        _apply(op, prm, st, t, phi, omega, out_t, k, out, ev, tops, status, c * chunk,
               min(n, (c + 1) * chunk), (K[c], W[c], T[c], idx[c]))


def compile_engine() -> None:
    """Compile the entry points (or load them from the cache): what an install step runs."""
    for dispatcher in (one, many):
        ready(dispatcher)
