"""
Many particles at once: a front end of the engine (engine.py) for an array of members.

A member is one particle with its own parameters (members.py); members do not interact. Each
runs the Simulator's compiled code, in a parallel loop on every core (engine.many; a single
member runs engine.one, so that no parallel code is compiled for it). Time is common to all:
``advance_to(t)`` (the node) or ``run(t_end)``; each blade angle is phi0 - omega t, unless
the blades start at another speed, omega0, and ramp to omega (ramp.profile).

"""

from dataclasses import dataclass
from typing import Sequence

import numba
import numpy as np

from . import engine, rhs
from .layout import E, EVENT_NAMES, EVENT_WIDTH, NOT_FINISHED, P, PHASE, Q, S, SNAP_WIDTH, \
    STATE_WIDTH, TOP, TOP_WIDTH
from .members import Members, members_from_params, members_from_values  # noqa: F401
from .output import frame_id_positions, phase_names

__all__ = ['Batch', 'BatchResult', 'Members', 'members_from_params', 'members_from_values']

EVENT_BUFFER = 8  # events per member taken from the engine at a time
# Members per core at a time: few (their costs differ much), enough to share work arrays.
CHUNK = 16


@dataclass(frozen=True)
class BatchResult:
    """
    What a batch run gives: positions at the output times, the end, and the events.

    ``t`` (s, shape (k,)); ``x``, ``y``, ``z``, ``lift_height``, ``axial_advance`` (m, shape
    (k, n)): absolute position of each member at each time in frame_id, its vertical rise
    and its advance along the screw's axis (held at a terminal event, as the Simulator does);
    ``phase`` (n,): each member's phase at the end (results.MOVING_PHASES or
    TERMINAL_PHASES); ``t_final`` (n,): when it ended (its terminal event, or t_end);
    ``events``: a dict of equal-length arrays ``member``, ``type`` (names), ``t`` (s), ``x``,
    ``y``, ``z`` (m), ``energy_lost`` (J: the kinetic energy an impact takes, at at_casing
    and landing; 0 for the other events) in order of occurrence per member.

    """

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    lift_height: np.ndarray
    phase: np.ndarray
    t_final: np.ndarray
    events: dict
    axial_advance: np.ndarray = None

    def member_events(self, i: int) -> list:
        """Return member i's events as (type, t) pairs, in order."""
        ev = self.events
        pick = ev['member'] == i
        return list(zip(ev['type'][pick].tolist(), ev['t'][pick].tolist()))

    def first_event_time(self, type_: str) -> np.ndarray:
        """Return, per member, the time (s) of its first event of a type (NaN if none)."""
        return self._first(type_, 't')

    def first_event_z(self, type_: str) -> np.ndarray:
        """Return, per member, z (m) at its first event of a type (NaN if none)."""
        return self._first(type_, 'z')

    def _first(self, type_: str, column: str) -> np.ndarray:
        ev = self.events
        out = np.full(len(self.phase), np.nan)
        pick = np.flatnonzero(ev['type'] == type_)[::-1]  # the first one written last
        out[ev['member'][pick]] = ev[column][pick]
        return out


class Batch:
    """
    Many non-interacting particles advanced together in simulated time (s).

    Build it from Members (``members_from_params`` / ``members_from_values``). Then
    ``advance_to(t)`` repeatedly and ``positions()``, or ``run(t_end, t_eval)``. ``refeed``
    restarts some members from a new start angle at the current time, ``add`` makes room for
    more (the node's stream). ``tops`` (rows, default none) holds chains of tops: a member
    refed with one stands for several grains, its screw images (stream.py, layout.TOP).
    The blades start at phi0 (rad) turning at each member's omega, or at omega0 (rad/s), from
    which they ramp to omega at omega_accel_limit.

    """

    def __init__(self, members: Members, phi0: float = 0.0, keep_events: bool = True,
                 tops: int = 0, omega0: float = None):
        self.m = members
        # A stream that runs for hours (the node's cloud) keeps no event log.
        self.keep_events = keep_events
        self.tops = np.full((tops, TOP_WIDTH), np.nan)
        self._top = members.conveyor_height.copy()  # m: each member's own
        self.phi0 = phi0  # blade angle at t = 0, rad; it turns as phi0 - omega t (no ramp)
        self.n = n = len(members)
        self.t = 0.0
        self._prm = members.rows()  # refeed changes the start angles
        # The blade speed at t = 0 (rad/s): each member's omega, or omega0 (a blade mid-ramp,
        # the node's cloud) from which it ramps to omega at omega_accel_limit.
        omega = self._prm[:, P.OMEGA] if omega0 is None else np.full(n, float(omega0))
        self._st = np.zeros((n, STATE_WIDTH))
        self._ev = np.zeros((n, EVENT_BUFFER if keep_events else 0, EVENT_WIDTH))
        self._log = []  # (members, event records) arrays, in order
        self._where = np.zeros((n, 1, SNAP_WIDTH))  # positions(), every tick of the node
        self._work = engine.work(-(-n // CHUNK))
        self._fresh = np.zeros(n, dtype=bool)  # whose _where is their snapshot at self.t
        self._start(np.arange(n), np.full(n, float(phi0)), omega)

    @property
    def z0(self) -> np.ndarray:
        """Return each member's start height z0 = p alpha0 (m): lift is counted from it."""
        return self._prm[:, P.Z0]

    @property
    def finished(self) -> np.ndarray:
        """Tell, per member, whether a terminal event has ended its run."""
        return self._st[:, S.TERM] != NOT_FINISHED

    def phase_names(self) -> np.ndarray:
        """Return each member's current phase name (object array)."""
        return phase_names(self._st[:, S.PHASE], self._st[:, S.TERM])

    def advance_to(self, t: float) -> None:
        """Advance every member to simulated time t (s), not earlier than ``self.t``."""
        if not t >= self.t:
            raise ValueError(f'cannot advance to t = {t} s: the batch is at {self.t} s')
        # The snapshots at t taken on the way, for positions(): one pass over the members a
        # tick of the node, not two (a member that ends before t has none: its held one).
        self._fresh = self._call(engine.OP.ADVANCE, t, times=np.array([float(t)]),
                                 out=self._where) > 0
        self.t = t

    def _call(self, op, t, which=None, phi=None, omega=None, times=np.zeros(0), out=None):
        """Do an engine operation on members which (default all) until done (engine.many)."""
        status = np.full(self.n, engine.STATUS.REACHED, dtype=np.int64)
        status[slice(None) if which is None else which] = engine.STATUS.FULL
        k = np.zeros(self.n, dtype=np.int64)
        # The engine's signature (engine.MANY): floats, contiguous arrays (a column of _prm is
        # not one), or it would refuse the call.
        phi = np.zeros(self.n) if phi is None else np.ascontiguousarray(phi, dtype=float)
        omega = np.zeros(self.n) if omega is None else np.ascontiguousarray(omega, dtype=float)
        out = np.empty((self.n, 0, SNAP_WIDTH)) if out is None else out
        # The chunks are handed to the threads one at a time as they come free, not split in
        # equal shares beforehand: members' costs differ, and a shared machine slows a thread.
        previous = numba.set_parallel_chunksize(1)
        try:
            while (status == engine.STATUS.FULL).any():
                self._engine(op, self._prm, self._st, float(t), phi, omega, times, k, out,
                             self._ev, self.tops, status)
                self._drain()
        finally:
            numba.set_parallel_chunksize(previous)
        return k

    def _engine(self, *args) -> None:
        """Call engine.many, or engine.one for a single member (no parallel code to load)."""
        if self.n == 1:
            engine.ready(engine.one)
            engine.one(*args, *self._work)
        else:
            engine.ready(engine.many)
            engine.many(*args, CHUNK, *self._work)

    def finish(self, t: float) -> None:
        """Handle the events due at or before t (s), the end of a run (as Simulator.run)."""
        self._fresh[:] = False
        self._call(engine.OP.FINISH, t)

    def positions(self, t: float = None) -> np.ndarray:
        """Return the absolute position (m) of every member, shape (3, n), at t (s; now)."""
        t = self.t if t is None else t
        if t == self.t:  # those whose snapshot advance_to took are there already
            self._call(engine.OP.CURRENT, t, which=~self._fresh, out=self._where)
            self._fresh[:] = True
        else:
            self._call(engine.OP.CURRENT, t, out=self._where)
            self._fresh[:] = False
        return np.array(frame_id_positions(self._where, self._prm)[:3])[:, :, 0]

    def run(self, t_end: float, t_eval: Sequence[float] = None) -> BatchResult:
        """Advance to t_end (s), sampling at t_eval (default: only t_end); return the result."""
        t_eval = np.array([t_end] if t_eval is None else t_eval, dtype=float)
        snaps = np.zeros((self.n, len(t_eval), SNAP_WIDTH))
        self._fresh[:] = False
        k = self._call(engine.OP.ADVANCE, t_end, times=t_eval, out=snaps)
        self.t = t_end
        self.finish(t_end)
        held = self._st[:, S.HELD:S.HELD + SNAP_WIDTH]
        done = self.finished
        # After a terminal event, and at its time, the state is held.
        late = (np.arange(len(t_eval))[None, :] >= k[:, None]) | (
            done[:, None] & (held[:, None, Q.T] <= t_eval[None, :]))
        snaps[late] = np.broadcast_to(held[:, None, :], snaps.shape)[late]
        x, y, z, lift, axial = (a.T for a in frame_id_positions(snaps, self._prm))
        t_final = np.where(done, held[:, Q.T], t_end)
        return BatchResult(t_eval, x, y, z, lift, self.phase_names(), t_final, self.events(),
                           axial)

    def events(self) -> dict:
        """Return every event so far, grouped by member in order (see BatchResult)."""
        if self._log:
            member = np.concatenate([m for m, _ in self._log])
            records = np.concatenate([r for _, r in self._log])
        else:
            member, records = np.zeros(0, dtype=int), np.zeros((0, EVENT_WIDTH))
        order = np.argsort(member, kind='stable')
        member, records = member[order], records[order]
        snap = records[:, E.SNAP:]
        x, y, z = frame_id_positions(snap, self._prm[member])[:3]
        return {'member': member,
                'type': np.array(EVENT_NAMES, dtype=object)[records[:, 0].astype(int)],
                't': snap[:, Q.T], 'x': x, 'y': y, 'z': z, 'energy_lost': records[:, E.LOST]}

    def refeed(self, idx: np.ndarray, start_angle: np.ndarray, chain: np.ndarray = None) -> None:
        """
        Restart members idx from their start with new start angles (rad), at ``self.t``.

        Each on its blade as it turns then (``blades``): mid-ramp, it ramps on (a motor does
        not restart with the particle).

        ``chain``: per member, the first row of its chain of tops, linked in ``tops``
        beforehand (layout.TOP), or -1: its own conveyor_height (the default for all).

        """
        idx = np.asarray(idx, dtype=np.int64)
        self._prm[idx, P.A0] = start_angle
        self._prm[idx, P.Z0] = self._prm[idx, P.P] * self._prm[idx, P.A0]
        first = np.full(idx.size, -1) if chain is None else np.asarray(chain, dtype=np.int64)
        top, linked = self._top[idx], first >= 0
        top[linked] = self.tops[first[linked], TOP.Z]
        self._prm[idx, P.CONVEYOR_HEIGHT] = top
        st = self._st
        st[idx, S.CHAIN] = first + 1
        phi, omega = np.zeros(self.n), np.zeros(self.n)
        phi[idx], omega[idx] = self.blades(idx)
        self._start(idx, phi, omega)

    def blades(self, idx: np.ndarray) -> tuple:
        """Return the blade angles (rad) and speeds (rad/s) of members idx at ``self.t``."""
        st = self._st
        taus = self.t - st[idx, S.T0]  # s into each member's segment
        return (np.array([rhs.phi_at(st[i], tau) for i, tau in zip(idx, taus)]),
                np.array([rhs.omega_at(st[i], tau) for i, tau in zip(idx, taus)]))

    def add(self, count: int) -> None:
        """Add count members like member 0, on its blade, ended (phase ended) until refed."""
        n, more = self.n, int(count)
        self._prm = np.concatenate([self._prm, np.repeat(self._prm[:1], more, axis=0)])
        self._top = np.concatenate([self._top, np.repeat(self._top[:1], more)])
        st = np.repeat(self._st[:1], more, axis=0)
        st[:, S.CHAIN] = 0.0
        st[:, S.TERM] = PHASE.ENDED
        self._st = np.concatenate([self._st, st])
        self._ev = np.concatenate([self._ev, np.zeros((more,) + self._ev.shape[1:])])
        self._where = np.concatenate([self._where, np.zeros((more, 1, SNAP_WIDTH))])
        self._fresh = np.concatenate([self._fresh, np.zeros(more, dtype=bool)])
        self.n = n + more
        self._work = engine.work(-(-self.n // CHUNK))

    def _start(self, idx, phi, omega):
        """Start members idx at self.t, their blades at phi (rad), omega (rad/s), per member."""
        self._fresh[idx] = False
        self._call(engine.OP.START, self.t, which=idx, phi=phi, omega=omega)

    def _drain(self) -> None:
        """Move the events the engine wrote to the log."""
        counts = self._st[:, S.EVENTS].astype(np.int64)
        if self.keep_events and counts.any():
            cap = self._ev.shape[1]
            counts = np.minimum(counts, cap)
            rows = np.arange(cap)[None, :] < counts[:, None]
            self._log.append((np.repeat(np.arange(self.n), counts), self._ev[rows].copy()))
        self._st[:, S.EVENTS] = 0.0
