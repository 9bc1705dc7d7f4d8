"""The single particle: a front end of the engine (engine.py) for one member."""

from dataclasses import replace
import math
from typing import Optional, Sequence

import numpy as np

from . import engine, output, results
from .layout import EVENT_WIDTH, NOT_FINISHED, P, PHASE, PHASE_NAMES, S, SNAP_WIDTH, \
    STATE_WIDTH, TOP_WIDTH
from .members import members_from_params
from .params import Params
from .results import Event, Sample, Trajectory
from .rhs import omega_at, phi_at

EVENT_BUFFER = 64  # events taken from the engine at a time
_NO_TIMES = np.zeros(0)
_NO_TOPS = np.zeros((0, TOP_WIDTH))  # one particle, one top (engine.py)


class Simulator:
    """
    A particle on a rotating helicoid, advanced in simulated time (s).

    Construct once; then either ``advance_to(t)`` repeatedly (a timer) or ``run(t_end,
    t_eval)`` (a study). Both take the integrator's natural steps and interpolate the
    output times on its dense output, so the same parameters give the same trajectory
    however the calls are spaced. Time never goes back; a restart (``reset`` or a change of
    blade or start) puts the particle back at its start at the current time, on the blade
    as it has turned by then, turning as it did: a ramp of its speed goes on through it.

    """

    def __init__(self, params: Params):
        self._events = []
        self._t = 0.0
        self._held: Optional[Sample] = None
        self._last_good: Optional[Sample] = None
        self._state = np.zeros(STATE_WIDTH)
        self._buffer = np.zeros((EVENT_BUFFER, EVENT_WIDTH))
        self._work = engine.work(1)
        self._one = np.zeros((1, SNAP_WIDTH))
        engine.ready(engine.one)
        self._use(params)
        self._call(engine.OP.START, 0.0, 0.0, self._row[P.OMEGA])  # at the target speed at once

    def _use(self, params: Params) -> None:
        self._params = params
        self._row = members_from_params([params]).rows()[0].copy()

    @property
    def params(self) -> Params:
        """Return the parameters in force."""
        return self._params

    @property
    def t(self) -> float:
        """Return the current simulated time, s."""
        return self._t

    @property
    def phase(self) -> str:
        """Return the current phase: one of MOVING_PHASES or TERMINAL_PHASES."""
        if self._held is not None:
            return self._held.phase
        return PHASE_NAMES[int(self._state[S.PHASE])]

    @property
    def finished(self) -> bool:
        """Tell whether a terminal event has ended the run (the state is then held)."""
        return self._held is not None

    @property
    def blade_angle(self) -> float:
        """Return the blade's actual angle phi (rad) at the current time: it turns at -omega."""
        return float(phi_at(self._state, self._t - self._state[S.T0]))

    @property
    def blade_speed(self) -> float:
        """Return the blade's actual speed omega (rad/s) now: the target once a ramp is over."""
        return float(omega_at(self._state, self._t - self._state[S.T0]))

    @property
    def events(self) -> tuple:
        """Every event so far, in order."""
        return tuple(self._events)

    def drop_events(self) -> None:
        """Forget the events so far (a caller that has handled them: the node, run after run)."""
        self._events.clear()

    def sample(self) -> Sample:
        """Return the state at the current time."""
        return self.advance_to(self._t)

    def advance_to(self, t: float) -> Sample:
        """Advance to simulated time t (s), not earlier than ``self.t``; return the state."""
        if not t >= self._t:
            raise ValueError(f'cannot advance to t = {t} s: the simulation is at {self._t} s')
        self._call(engine.OP.ADVANCE, t, times=np.array([float(t)]))
        self._t = t
        if self._held is not None:
            return self._frozen(t)
        sample = output.samples(self._one, self._row)[0]
        if not sample.is_finite():
            self._fail(f'the state stopped being finite at t = {t} s')
            return self._frozen(t)
        self._last_good = sample
        return sample

    def _call(self, op: int, t: float, phi: float = 0.0, omega: float = 0.0,
              times: np.ndarray = _NO_TIMES, out: np.ndarray = None) -> int:
        """
        Do an engine operation on the particle (engine.one); return the snapshots written.

        At t (s), the blade at phi (rad) turning at omega (rad/s) for START, snapshots at
        times into out (default the one of advance_to). The events are drained after each
        call, and a call that filled the event buffer is made again, until it is done.

        """
        counts, status = np.array([0]), np.array([engine.STATUS.FULL])
        out = self._one if out is None else out
        while status[0] == engine.STATUS.FULL:
            engine.one(op, self._row[None], self._state[None], float(t), np.array([float(phi)]),
                       np.array([float(omega)]), times, counts, out[None], self._buffer[None],
                       _NO_TOPS, status, *self._work)
            self._drain()
        return int(counts[0])

    def _drain(self) -> None:
        """Turn the engine's new events into Event objects; note a run that has ended."""
        st = self._state
        n = min(int(st[S.EVENTS]), len(self._buffer))
        st[S.EVENTS] = 0.0
        for event in output.events(self._buffer[:n], self._row):
            if event.type == 'error' and event.detail.startswith('integration failed'):
                # The state held is the last one given out, as for a state gone non-finite.
                held = replace(self._last_good or event.sample, phase=results.ERROR)
                event = replace(event, t=self._t, sample=held)
            self._events.append(event)
        if self._held is None and st[S.TERM] != NOT_FINISHED:
            self._held = self._events[-1].sample

    def _frozen(self, t: float) -> Sample:
        """Return the held state at time t (s): after the event it stands still."""
        held = self._held
        if t == held.t:
            return held
        return replace(held, t=t, vx=0.0, vy=0.0, vz=0.0, u_dot=0.0, alpha_dot=0.0,
                       relative_speed=0.0)

    def _sample_at(self, t: float) -> Sample:
        """Return the engine's current state at t (s) as a Sample."""
        out = np.zeros((1, SNAP_WIDTH))
        self._call(engine.OP.CURRENT, t, out=out)
        return output.samples(out, self._row)[0]

    def run(self, t_end: float, t_eval: Sequence[float] = None) -> Trajectory:
        """
        Advance to t_end (s), sampling at t_eval (s, increasing, in [t, t_end]).

        The default t_eval is every 1 ms from the current time. A terminal event ends the
        run early: its state is the last sample.

        """
        t_eval = self._output_times(t_end, t_eval)
        # Events at the start time belong to this run too (those of the construction).
        first_event = sum(1 for e in self._events if e.t < self._t)
        snaps = np.zeros((len(t_eval), SNAP_WIDTH))
        k = self._call(engine.OP.ADVANCE, t_end, times=t_eval, out=snaps) if self._held is None \
            else 0
        self._t = t_end
        self._call(engine.OP.FINISH, t_end)  # an event exactly at t_end belongs to this run
        columns = output.columns(snaps[:k], self._row)
        held = self._held
        if held is not None:  # the held state replaces a row at the event's own time
            columns = results.stack_columns([columns, results.sample_columns(held)])
            keep = np.append(columns['t'][:-1] < held.t, True)
            columns = {name: column[keep] for name, column in columns.items()}
        status = 1 if held is not None else 0
        message = (f'{held.phase} at t = {held.t:.9g} s' if held is not None
                   else f'reached t = {t_end:.9g} s')
        if held is not None and held.phase == results.ERROR:  # say why
            message += f': {self._events[-1].detail}'
        return Trajectory(columns, tuple(self._events[first_event:]), self.phase, status,
                          message)

    def _output_times(self, t_end: float, t_eval) -> np.ndarray:
        if not (math.isfinite(t_end) and t_end >= self._t):
            raise ValueError(f't_end must be finite and >= {self._t} s, got {t_end}')
        if t_eval is None:
            n = max(1, int(round((t_end - self._t) / 1e-3)))
            return np.linspace(self._t, t_end, n + 1)
        t_eval = np.asarray(t_eval, dtype=float)
        if t_eval.ndim != 1 or np.any(np.diff(t_eval) < 0.0):
            raise ValueError('t_eval must be a 1-D increasing sequence of times')
        if t_eval.size and (t_eval[0] < self._t or t_eval[-1] > t_end):
            raise ValueError(f't_eval must lie in [{self._t}, {t_end}] s')
        return t_eval

    def set_params(self, params: Params) -> bool:
        """
        Apply new parameters at the current time.

        Return True when they restarted the particle from its start (a change of blade or
        start), False when it carries on from where it is. A new omega with
        omega_accel_limit > 0 is a target: the blade ramps to it from its actual speed now
        (mid-ramp too: from where it is), at that angular acceleration.

        """
        restart = self._params.needs_restart(params)
        self._use(params)
        if restart:
            self._restart('parameters changed the blade or the start')
        else:
            self._call(engine.OP.CARRY_ON, self._t)
        return restart

    def reset(self) -> None:
        """
        Restart the particle from its start state at the current simulated time.

        The blade goes on as it was, from its actual angle and speed: mid-ramp, it ramps on to
        the target at the limit and gets there when it would have without the reset.

        """
        self._restart('reset')

    def _restart(self, why: str) -> None:
        t, phi, omega = self._t, self.blade_angle, self.blade_speed
        self._held = None
        first = len(self._events)
        self._call(engine.OP.START, t, phi, omega)
        self._events.insert(first, Event('restart', t, self._sample_at(t), why))

    def _fail(self, why: str) -> None:
        good = self._last_good or self._sample_at(self._t)
        self._held = replace(good, phase=results.ERROR)
        self._state[S.TERM] = PHASE.ERROR
        self._events.append(Event('error', self._t, self._held, why))
