"""The hybrid simulator: the phases on the blade and, at the casing, stage 2, joined by events."""

from dataclasses import replace
import math
from typing import Optional, Sequence

import numpy as np

from . import casing, dynamics, geometry, results
from .casing_phases import Carried, Lifting, OnCasing
from .params import Params
from .phases import EDGE_TOL, Flight, Frame, Pending, relative_velocity, Sliding, STOP_SPEED, \
    Stuck
from .results import Event, Sample, Trajectory

TERMINAL_OF_EVENT = {'discharge': results.DISCHARGED, 'in_hole': results.IN_HOLE,
                     'at_shaft': results.AT_SHAFT, 'under_blade': results.UNDER_BLADE,
                     'end_time': results.ENDED}


class Simulator:
    """
    A particle on a rotating helicoid, advanced in simulated time (s).

    Construct once; then either ``advance_to(t)`` repeatedly (a timer) or ``run(t_end,
    t_eval)`` (a study). Both take the integrator's natural steps and interpolate the
    output times on its dense output, so the same parameters give the same trajectory
    however the calls are spaced. Time never goes back; a restart (``reset`` or a change of
    blade or start) puts the particle back at its start at the current time, on the blade
    as it has turned by then.

    """

    def __init__(self, params: Params):
        self._params = params
        self._events = []
        self._t = 0.0
        self._frame = Frame(0.0, 0.0, params.omega)
        self._held: Optional[Sample] = None
        self._last_good: Optional[Sample] = None
        self._start_particle()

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
        return self._held.phase if self._held is not None else self._seg.phase

    @property
    def finished(self) -> bool:
        """Tell whether a terminal event has ended the run (the state is then held)."""
        return self._held is not None

    @property
    def blade_angle(self) -> float:
        """Return the blade angle phi (rad) at the current time: it turns at -omega."""
        return self._frame.phi(self._t)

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
        self._step_to(t)
        if self._held is not None:
            return self._frozen(t)
        sample = self._sample(self._seg, t)
        if not sample.is_finite():
            self._fail(f'the state stopped being finite at t = {t} s')
            return self._frozen(t)
        self._last_good = sample
        return sample

    def _frozen(self, t: float) -> Sample:
        """Return the held state at time t (s): after the event it stands still."""
        held = self._held
        if t == held.t:
            return held
        return replace(held, t=t, vx=0.0, vy=0.0, vz=0.0, u_dot=0.0, alpha_dot=0.0,
                       relative_speed=0.0)

    def run(self, t_end: float, t_eval: Sequence[float] = None) -> Trajectory:
        """
        Advance to t_end (s), sampling at t_eval (s, increasing, in [t, t_end]).

        The default t_eval is every 1 ms from the current time. A terminal event ends the
        run early: its state is the last sample.

        """
        t_eval = self._output_times(t_end, t_eval)
        # Events at the start time belong to this run too (those of the construction).
        first_event = sum(1 for e in self._events if e.t < self._t)
        columns = self._collect(t_eval)
        self._finish(t_end)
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

    def _collect(self, t_eval: np.ndarray) -> dict:
        """Advance through t_eval (s) and return the columns there, up to a terminal event."""
        parts, batch = [], _Batch()
        for t in t_eval:
            if self._held is None and self._seg.t_end < t:
                batch.evaluate()  # while the times still lie in the segment's last step
            self._step_to(t)
            if self._held is not None and self._held.t <= t:
                break
            if self._seg is not batch.seg:
                parts.extend(batch.flush(self._columns))
                batch = _Batch(self._seg)
            batch.add(t)
        parts.extend(batch.flush(self._columns))
        return results.stack_columns(parts)

    def _finish(self, t_end: float) -> None:
        """Advance to t_end (s) and handle an event exactly there: it belongs to this run."""
        if self._held is None:
            self._step_to(t_end)
        while self._held is None and self._seg.pending is not None and \
                self._seg.pending.t <= t_end:
            self._handle(self._seg.pending)

    def _step_to(self, t: float) -> None:
        """Take natural steps and handle events until the current segment reaches t (s)."""
        if not t >= self._t:
            raise ValueError(f'cannot advance to t = {t} s: the simulation is at {self._t} s')
        while self._held is None and self._seg.t_end < t:
            if self._seg.pending is not None:
                self._handle(self._seg.pending)
                continue
            try:
                self._seg.step()
            except (RuntimeError, ValueError, ZeroDivisionError, OverflowError) as err:
                self._fail(f'integration failed: {err}')
        self._t = t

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
        start), False when it carries on from where it is.

        """
        restart = self._params.needs_restart(params)
        t = self._t
        self._params = params
        self._frame = Frame(t, self._frame.phi(t), params.omega)
        if restart:
            self._restart('parameters changed the blade or the start')
        elif self._held is None:
            self._continue_from(self._seg, t)
        return restart

    def reset(self) -> None:
        """Restart the particle from its start state at the current simulated time."""
        self._restart('reset')

    # Phases and their transitions.

    def _restart(self, why: str) -> None:
        self._frame = Frame(self._t, self._frame.phi(self._t), self._params.omega)
        self._held = None
        first = len(self._events)
        self._start_particle()
        self._events.insert(first, Event('restart', self._t, self._sample(self._seg, self._t),
                                         why))

    def _start_particle(self) -> None:
        blade, start = self._params.blade, self._params.start
        self._z0 = blade.p * start.start_angle
        y0 = (blade.u_of_rho(start.start_radius), start.start_angle, start.start_u_dot,
              start.start_alpha_dot)
        self._seg = None
        self._t_start = self._t
        self._enter_contact(self._t, y0)

    def _t_bound(self) -> float:
        """Return the time (s) at which the run ends: end_time after the (re)start."""
        end = self._params.end_time
        return self._t_start + end if end > 0.0 else math.inf

    def _leaves_blade(self, y: Sequence[float]) -> bool:
        """
        Tell whether a particle on the blade in state y leaves it.

        It does when N < 0 (eq. 14), or when N = 0 and falling along the sliding motion (a
        first-order look ahead of 1 us): at the vertical inner edge of an open blade at rest,
        N = 0, yet the blade curves under the particle and it slides.

        """
        blade, omega, g = self._params.blade, self._frame.omega, self._params.particle.gravity
        n = dynamics.normal_force_per_mass(y, blade, omega, g)
        if n != 0.0:
            return n < 0.0
        rate = dynamics.sliding_rhs(0.0, y, blade, omega, self._params.particle.friction, g)
        ahead = [v + 1e-6 * d for v, d in zip(y, rate)]
        return dynamics.normal_force_per_mass(ahead, blade, omega, g) < 0.0

    def _enter_contact(self, t: float, y: Sequence[float]) -> None:
        """Start the phase that a particle on the blade in state y (at time t, s) is in."""
        blade, part, omega = self._params.blade, self._params.particle, self._frame.omega
        if isinstance(self._seg, (Lifting, Carried)) or (
                blade.casing and y[0] >= blade.u_max - EDGE_TOL):
            self._enter_edge(t, y[1], y[3])
            return
        was_stuck = isinstance(self._seg, Stuck)
        if self._leaves_blade(y):
            self._fly(t, y)
        elif dynamics.relative_speed(blade, y) > STOP_SPEED:
            self._seg = Sliding(self._params, self._frame, t, y, self._t_bound())
        elif dynamics.sticks(y, blade, omega, part.gravity, part.f_static):
            self._seg = Stuck(self._params, self._frame, t, y, self._t_bound())
            if not was_stuck:
                self._record('stick', t)
        else:
            rest = (y[0], y[1], 0.0, 0.0)
            self._seg = Sliding(self._params, self._frame, t, rest, self._t_bound())
            if was_stuck:
                self._record('slip', t, 'the holding force exceeds static friction')

    def _enter_edge(self, t: float, a: float, a_dot: float) -> None:
        """Start the stage-2 phase of a particle on the edge at alpha a, rate a_dot (rad/s)."""
        blade, part, omega = self._params.blade, self._params.particle, self._frame.omega
        f2, g = part.f_casing, part.gravity
        y = (casing.edge_terms(blade)[0], a, 0.0, a_dot)
        if casing.painleve_margin(a_dot, blade, omega, f2) <= 0.0:
            self._painleve(t, y)
            return
        was_carried = isinstance(self._seg, Carried)
        if a_dot == 0.0 and casing.carried(blade, omega, f2, g, part.f_static):
            self._seg = Carried(self._params, self._frame, t, y, self._t_bound())
            if not was_carried:
                self._record('stick', t)
            return
        s1 = math.copysign(1.0, a_dot) if a_dot != 0.0 else casing.slip_sign(
            blade, omega, f2, g)
        a_dd, n1, _ = casing.contact_forces(a_dot, blade, omega, part.friction, f2, g, s1)
        if n1 < 0.0:
            self._to_wall(t, y)
            return
        if a_dot == 0.0 and s1 * a_dd <= 0.0:
            # It cannot start to slide the way the holding force says: at the band's edge
            # (omega = omega_cr) the holding test is decided by rounding. Held; otherwise it
            # would creep the wrong way with friction pushing it, the stop event unseen.
            self._seg = Carried(self._params, self._frame, t, y, self._t_bound())
            if not was_carried:
                self._record('stick', t)
            return
        self._seg = Lifting(self._params, self._frame, t, y, self._t_bound(), s1)
        if was_carried:
            self._record('slip', t, 'the holding force exceeds static friction')

    def _painleve(self, t: float, y: Sequence[float]) -> None:
        """
        End the run (phase error) where the edge has no consistent contact forces.

        The denominator of N1 (casing.normal_denominator) is 0 (casing.painleve_margin):
        Coulomb friction at the casing is too large for this open blade (Painleve's paradox).
        Without this stop the particle would leave the edge and land on it again in zero
        time, for ever, or the integrator would fail at N1 growing without bound. The state
        held is that of the segment that led here (the start state at a start on the edge).

        """
        seg = self._seg if self._seg is not None else Stuck(
            self._params, self._frame, t, y, self._t_bound())
        self._held = replace(self._sample(seg, t), phase=results.ERROR)
        why = (f'no consistent contact forces on the edge at t = {t:.9g} s (Painleve: '
               f'casing_friction {self._params.particle.f_casing:g} is too large for this '
               'blade)')
        self._events.append(Event('error', t, self._held, why))

    def _to_wall(self, t: float, y: Sequence[float]) -> None:
        """Leave the blade's edge (N1 < 0) for the casing wall alone."""
        blade, phi = self._params.blade, self._frame.phi(t)
        pos = geometry.absolute_position(blade, phi, *y[:2])
        vel = geometry.absolute_velocity(blade, self._frame.omega, phi, *y)
        self._seg = OnCasing(self._params, self._frame, t, _wall_state(pos, vel), y[1],
                             self._t_bound())
        self._record('lift_off', t, 'onto the casing wall alone')

    def _reach_casing(self, old, t: float, y: Sequence[float]) -> None:
        """
        Enter stage 2: an inelastic impact with the casing, no friction impulse.

        From the blade: frictionless impulses along n1 and -e_r keep the relative velocity's
        part along the edge (casing.entry_alpha_dot). From a flight: the radial velocity is
        lost and the particle goes on along the wall.

        """
        blade, mass, first = self._params.blade, self._params.particle.mass, len(self._events)
        if isinstance(old, Flight):
            pos, vel = old.position(t), old.velocity(t)
            radial = (pos[0] * vel[0] + pos[1] * vel[1]) / math.hypot(pos[0], pos[1])
            lost = 0.5 * mass * radial * radial
            self._seg = OnCasing(self._params, self._frame, t, _wall_state(pos, vel), y[1],
                                 self._t_bound())
        else:
            lost = mass * casing.entry_energy_lost(blade, y[2])
            self._enter_edge(t, y[1], casing.entry_alpha_dot(blade, y[2], y[3]))
        self._events.insert(first, Event('at_casing', t, self._sample(self._seg, t),
                                         f'lost {lost:.6g} J at the casing', float(lost)))

    def _fly(self, t: float, y: Sequence[float]) -> None:
        blade, phi = self._params.blade, self._frame.phi(t)
        pos = geometry.absolute_position(blade, phi, y[0], y[1])
        vel = geometry.absolute_velocity(blade, self._frame.omega, phi, *y)
        self._seg = Flight(self._params, self._frame, t, pos, vel, y[1], self._t_bound())
        self._record('lift_off', t)

    def _handle(self, pending: Pending) -> None:
        """End the current segment at its event and start what follows."""
        old, t = self._seg, pending.t
        if pending.type in TERMINAL_OF_EVENT:
            phase = TERMINAL_OF_EVENT[pending.type]
            self._held = replace(self._sample(old, t), phase=phase)
            detail = ''
            if pending.type == 'discharge':
                held = self._held
                speed = math.sqrt(held.vx ** 2 + held.vy ** 2 + held.vz ** 2)
                detail = f'absolute speed {speed:.9g} m/s'
            self._events.append(Event(pending.type, t, self._held, detail))
        elif pending.type == 'at_casing':
            self._reach_casing(old, t, pending.y)
        elif pending.type == 'lift_off' and isinstance(old, Lifting):
            self._to_wall(t, pending.y)
        elif pending.type == 'lift_off':
            self._fly(t, pending.y)
        elif pending.type == 'landing':
            self._land(old, t)
        elif pending.type == 'stop':
            self._enter_contact(t, (pending.y[0], pending.y[1], 0.0, 0.0))
        elif pending.type == 'painleve':
            self._painleve(t, pending.y)
        elif pending.type == 'leave_casing':
            self._seg = Sliding(self._params, self._frame, t, pending.y, self._t_bound())
            self._record('leave_casing', t)

    def _land(self, flight, t: float) -> None:
        """Inelastic landing (from a Flight or OnCasing): the normal part of w is lost."""
        if isinstance(flight, OnCasing):  # on the edge: all but the part along it is lost
            lost = float(self._params.particle.mass * flight.energy_lost_at_landing(t))
            first = len(self._events)
            self._enter_edge(t, *flight.state_at(t)[1::2])
            self._events.insert(first, Event('landing', t, self._sample(self._seg, t),
                                             f'lost {lost:.6g} J landing on the edge', lost))
            return
        blade, phi = self._params.blade, flight.frame.phi(t)
        x, y, _ = flight.position(t)
        state = flight.blade_state(t)
        v_rel = relative_velocity(flight.frame.omega, (x, y), flight.velocity(t))
        normal = geometry.unit_normal(blade, phi, state[0], state[1])
        v_n = sum(v * n for v, n in zip(v_rel, normal))
        lost = 0.5 * self._params.particle.mass * float(v_n) ** 2
        first = len(self._events)
        self._enter_contact(t, state)
        self._events.insert(first, Event('landing', t, self._sample(self._seg, t),
                                         f'lost {lost:.6g} J of normal impact', lost))

    def _continue_from(self, seg, t: float) -> None:
        """Rebuild the current phase at time t with the parameters now in force."""
        if t >= self._t_bound():
            self._handle(Pending('end_time', t, tuple(seg.state_at(t))))
            return
        if isinstance(seg, Flight):
            self._seg = Flight(self._params, self._frame, t, seg.position(t), seg.velocity(t),
                               seg.blade_state(t)[1], self._t_bound())
        elif isinstance(seg, OnCasing):
            pos, vel = (tuple(float(v[0]) for v in seg.position(t)),
                        tuple(float(v[0]) for v in seg.velocity(t)))
            self._seg = OnCasing(self._params, self._frame, t, _wall_state(pos, vel),
                                 seg.state_at(t)[1], self._t_bound())
        else:
            self._enter_contact(t, seg.state_at(t))

    def _fail(self, why: str) -> None:
        good = self._last_good or self._sample(self._seg, self._seg.t_start)
        self._held = replace(good, phase=results.ERROR)
        self._events.append(Event('error', self._t, self._held, why))

    def _record(self, type_: str, t: float, detail: str = '') -> None:
        self._events.append(Event(type_, t, self._sample(self._seg, t), detail))

    # Output.

    def _sample(self, seg, t: float) -> Sample:
        """Return the Sample of segment seg at time t (s)."""
        columns = self._columns(seg, np.array([t]), np.array([seg.state_at(t)]))
        return Trajectory(columns, (), seg.phase, 0, '').sample(0)

    def _columns(self, seg, t: np.ndarray, states: np.ndarray) -> dict:
        """Return the output columns of segment seg at times t (s), blade states (n, 4)."""
        params, frame = seg.params, seg.frame
        blade, mass = params.blade, params.particle.mass
        y = states.T
        u, a = y[0], y[1]
        phi = frame.phi(t)
        on_casing = np.zeros_like(t)
        if isinstance(seg, (Flight, OnCasing)):
            pos, vel = seg.position(t), seg.velocity(t)
            vel = (vel[0] + 0.0 * t, vel[1] + 0.0 * t, vel[2])
            v_rel = relative_velocity(frame.omega, pos[:2], vel)
            speed = np.sqrt(v_rel[0] ** 2 + v_rel[1] ** 2 + v_rel[2] ** 2)
            normal = friction = np.zeros_like(t)
            rho = np.hypot(pos[0], pos[1])
            if isinstance(seg, OnCasing):
                on_casing = mass * seg.casing_force_per_mass(t)
        else:
            pos = geometry.absolute_position(blade, phi, u, a)
            vel = geometry.absolute_velocity(blade, frame.omega, phi, *y)
            speed = dynamics.relative_speed(blade, y)
            normal, friction, on_casing = self._contact_forces(seg, y)
            rho = np.hypot(blade.r, u)
        zeros = 0.0 * t  # broadcasts the constants of a flight or a stuck state
        columns = {'t': t, 'x': pos[0], 'y': pos[1], 'z': pos[2] + zeros, 'vx': vel[0],
                   'vy': vel[1], 'vz': vel[2] + zeros, 'u': u, 'alpha': a, 'u_dot': y[2],
                   'alpha_dot': y[3], 'rho': rho, 'lift_height': pos[2] - self._z0 + zeros,
                   'normal_force': normal, 'friction_force': friction,
                   'relative_speed': speed, 'casing_force': on_casing + zeros}
        columns['quaternion'] = np.column_stack(geometry.surface_quaternion(blade, phi, u, a))
        columns['phase'] = np.full(len(t), seg.phase, dtype=object)
        return columns

    @staticmethod
    def _contact_forces(seg, y: np.ndarray):
        """Return (N, friction, N2) in newtons of a segment on the blade, states y (4, n)."""
        params, omega = seg.params, seg.frame.omega
        blade, part = params.blade, params.particle
        mass, g = part.mass, part.gravity
        if isinstance(seg, Lifting):
            _, n1, n2 = seg.forces(y)
            return mass * n1, part.friction * mass * n1, mass * n2
        if isinstance(seg, Carried):
            n1, n2, hold = casing.holding_forces(blade, omega, part.f_casing, g)
            return mass * n1 + 0.0 * y[0], mass * abs(hold) + 0.0 * y[0], mass * n2 + 0.0 * y[0]
        normal = mass * dynamics.normal_force_per_mass(y, blade, omega, g)
        if isinstance(seg, Stuck):
            friction = mass * dynamics.holding_force_per_mass(y, blade, omega, g)
        else:
            friction = part.friction * normal
        return normal, friction, 0.0 * y[0]


def _wall_state(pos: Sequence[float], vel: Sequence[float]) -> tuple:
    """Return [psi, z, psi', z'] on the wall from an absolute position and velocity."""
    x, y, z = pos
    psi = math.atan2(x, y)  # x = R sin psi, y = R cos psi
    radius = math.hypot(x, y)
    psi_dot = (vel[0] * math.cos(psi) - vel[1] * math.sin(psi)) / radius
    return (psi, z, psi_dot, vel[2])


class _Batch:
    """Output times of one segment, evaluated a step at a time on its dense output."""

    def __init__(self, seg=None):
        self.seg, self.times, self.states, self.step_times = seg, [], [], []

    def add(self, t: float) -> None:
        """Add output time t (s), which lies in the segment's last step."""
        self.step_times.append(t)

    def evaluate(self) -> None:
        """Evaluate the times added since the last call, before the segment steps on."""
        if self.step_times:
            self.times.extend(self.step_times)
            self.states.append(self.seg.states_at(self.step_times))
            self.step_times = []

    def flush(self, columns_of) -> list:
        """Return [columns of all the times added], or [] when none were."""
        self.evaluate()
        if not self.times:
            return []
        return [columns_of(self.seg, np.array(self.times), np.vstack(self.states))]
