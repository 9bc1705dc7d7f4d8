"""
The stage-1 phases as segments of a trajectory: sliding, stuck and flight.

A segment starts at a time and state, extends itself one natural step at a time
(``step``), can be sampled anywhere in its last step (``state_at``), and ends at an event
(``pending``: the event's name, time and state). The simulator joins segments. The stage-2
phases, at the casing, are in casing_phases.py.

Blade angle: phi(t) = phi0 - omega (t - t0) within a segment (the blade turns clockwise
seen from above for omega > 0, as in the paper).

"""

from dataclasses import dataclass
import math
import sys
from typing import Callable, List, Optional, Sequence, Tuple

import numpy as np
from scipy.optimize import brentq

from . import dynamics, geometry
from .integrator import Dop853
from .params import Params

# A particle whose relative speed falls to this (m/s) has stopped: friction brings V to zero
# in finite time, and what is cut off is below 1e-14 m of travel. Not a regularisation: the
# particle then sticks, or restarts from rest along the force if static friction cannot hold.
STOP_SPEED = 1e-7
# Starts are often exactly on an inner edge: rounding must not count as crossing it, m.
EDGE_TOL = 1e-12
# Where events are also looked for inside each sliding step, as fractions of the step.
INTERIOR = (0.0, 0.2, 0.4, 0.6, 0.8)
# Root finding of events, s.
TIME_TOL = 1e-14


@dataclass(frozen=True)
class Pending:
    """An event that ends a segment: its type, time t (s) and the blade state there."""

    type: str  # noqa: A003 (the event type)
    t: float
    y: Tuple[float, ...]


@dataclass(frozen=True)
class Frame:
    """The blade's angle phi0 (rad) at time t0 (s); it turns at -omega (rad/s)."""

    t0: float
    phi0: float
    omega: float

    def phi(self, t: float) -> float:
        """Return the blade angle (rad) at time t (s)."""
        return self.phi0 - self.omega * (t - self.t0)


class EdgeEvent:
    """
    An event that ends a segment where ``func(y)`` crosses zero.

    ``direction`` +1 counts rising crossings, -1 falling ones; ``strict`` leaves out a start
    exactly at zero.

    """

    def __init__(self, type_: str, func: Callable[[Sequence[float]], float], direction: int,
                 strict: bool = False):
        self.type, self.func, self.direction, self.strict = type_, func, direction, strict

    def crossed(self, g_old: float, g_new: float) -> bool:
        """Tell whether going from g_old to g_new crosses zero in this event's direction."""
        a, b = -self.direction * g_old, -self.direction * g_new
        # Positive before, negative after, in the event's direction.
        if self.strict:
            return a > 0.0 and b <= 0.0
        return a >= 0.0 and b < 0.0


def discharge_events(blade, z_of: Callable[[Sequence[float]], float]) -> List[EdgeEvent]:
    """Return [the discharge event] when the conveyor has a top, else []; z_of gives z (m)."""
    top = blade.conveyor_height
    if top <= 0.0:
        return []
    return [EdgeEvent('discharge', lambda y: z_of(y) - top, +1)]


def _root(func: Callable[[float], float], t_old: float, t_new: float) -> float:
    """Return the zero of func in [t_old, t_new] (s); an end where no sign change is seen."""
    fa, fb = func(t_old), func(t_new)
    if fa == 0.0:
        return t_old
    if fa * fb > 0.0:
        # Rounding at a grazing start: the crossing is not resolved within the step.
        return t_new
    return brentq(func, t_old, t_new, xtol=TIME_TOL, rtol=4 * sys.float_info.epsilon)


def earliest_root(events, value_at, times: Sequence[float], g_old: List[float], values=None):
    """
    Return the first event crossing over consecutive times (s), and the events' values.

    ``times`` starts where ``g_old`` was taken; the result is ((t, event) or None, the
    values at the last time looked at). Checking inside a step, not only at its end,
    catches an event function that dips through zero and back within the step.
    ``values``, if given, are the states at times[1:] (default: ``value_at`` of each).

    """
    if values is None:
        values = [value_at(t) for t in times[1:]]
    for t_old, t_new, state in zip(times[:-1], times[1:], values):
        g_new = [e.func(state) for e in events]
        best = None
        for e, a, b in zip(events, g_old, g_new):
            if e.crossed(a, b):
                t = _root(lambda s: e.func(value_at(s)), t_old, t_new)
                if best is None or t < best[0]:
                    best = (t, e)
        if best is not None:
            return _no_earlier_crossing(events, value_at, t_old, g_old, best), g_new
        g_old = g_new
    return None, g_old


def _no_earlier_crossing(events, value_at, t_old: float, g_old: List[float], best):
    """
    Return best (t, event), or an earlier root of another event that is crossed by then.

    An event can cross and cross back between two looks (z over the top of the conveyor
    and down again while the particle stops at its highest point): at the root found, every
    other event is looked at again, so none is passed unnoticed.

    """
    while True:
        t_best, chosen = best
        state = value_at(t_best)
        earlier = None
        for e, a in zip(events, g_old):
            if e is not chosen and e.crossed(a, e.func(state)):
                t = _root(lambda s: e.func(value_at(s)), t_old, t_best)
                if t < t_best and (earlier is None or t < earlier[0]):
                    earlier = (t, e)
        if earlier is None:
            return best
        best = earlier


class Sliding:
    """Sliding on the blade: the corrected eq. (14), integrated by DOP853."""

    phase = 'sliding'

    def __init__(self, params: Params, frame: Frame, t0: float, y0: Sequence[float],
                 t_bound: float):
        self.params, self.frame, self.t_bound = params, frame, t_bound
        self.solver = Dop853(self._rhs(), t0, y0, t_bound, params.rtol, params.atol)
        self.events = self._events()
        self.g = [e.func(y0) for e in self.events]
        self.last = None  # the last accepted step (DenseStep)
        self.steps = 0
        self.t_start = self.t_end = t0
        self.y0 = tuple(y0)
        self.pending: Optional[Pending] = None

    def _rhs(self) -> Callable[[float, Sequence[float]], list]:
        """Return the right-hand side y' = rhs(t, y) of this phase."""
        blade, part, om = self.params.blade, self.params.particle, self.frame.omega
        f, g, rhs = part.friction, part.gravity, dynamics.sliding_rhs
        return lambda t, y: rhs(t, y, blade, om, f, g)

    def _events(self) -> List[EdgeEvent]:
        blade, om, g = self.params.blade, self.frame.omega, self.params.particle.gravity
        events = discharge_events(blade, lambda y: blade.p * y[1]) + [
            EdgeEvent('lift_off', lambda y: dynamics.normal_force_per_mass(y, blade, om, g), -1),
            EdgeEvent('stop', lambda y: dynamics.relative_speed(blade, y) - STOP_SPEED, -1,
                      strict=True),
            EdgeEvent('at_shaft' if blade.helicoid_type == 'closed' else 'in_hole',
                      lambda y: y[0] - (blade.u_inner_edge - EDGE_TOL), -1),
        ]
        if blade.casing:
            events.append(EdgeEvent('at_casing', lambda y: y[0] - blade.u_max, +1))
        return events

    def step(self) -> None:
        """Take one natural step; set ``pending`` if an event or t_bound ends the segment."""
        step = self.solver.step()
        self.last = step
        self.steps += 1
        h = step.t_new - step.t_old
        times = [step.t_old + f * h for f in INTERIOR] + [step.t_new]
        hit, self.g = earliest_root(self.events, step, times, self.g,
                                    step.many(times[1:]).tolist())
        if hit is not None:
            t, event = hit
            self.t_end = t
            self.pending = Pending(event.type, t, tuple(step(t)))
        else:
            self.t_end = step.t_new
            if step.t_new >= self.t_bound:
                self.pending = Pending('end_time', step.t_new, tuple(step.y_new))

    def state_at(self, t: float) -> Tuple[float, ...]:
        """Return the blade state y at time t (s) within the last step."""
        if self.last is None:
            return self.y0
        return tuple(self.last(t))

    def states_at(self, ts) -> np.ndarray:
        """Return the blade states at the times ts (s) within the last step, shape (n, 4)."""
        if self.last is None:
            return np.tile(self.y0, (len(ts), 1))
        return self.last.many(ts)


class Stuck:
    """At rest on the blade, co-rotating: forces are constant, so it lasts until changed."""

    phase = 'stuck'

    def __init__(self, params: Params, frame: Frame, t0: float, y0: Sequence[float],
                 t_bound: float):
        self.params, self.frame = params, frame
        self.y0 = (y0[0], y0[1], 0.0, 0.0)
        self.t_start = t0
        self.t_end = t_bound
        self.pending = Pending('end_time', t_bound, self.y0) if math.isfinite(t_bound) \
            else None
        self.steps = 0

    def step(self) -> None:
        """Nothing to integrate: the segment already reaches its bound."""

    def state_at(self, t: float) -> Tuple[float, ...]:
        """Return the blade state (constant) at time t (s)."""
        return self.y0

    def states_at(self, ts) -> np.ndarray:
        """Return the blade states at the times ts (s), shape (n, 4)."""
        return np.tile(self.y0, (len(ts), 1))


class Flight:
    """
    Free flight after lift-off: gravity only, in the absolute frame, solved in closed form.

    The blade is watched in sub-steps short enough that it turns little under the particle,
    so the sheet below (a continuous alpha) is tracked and no short hop is stepped over.

    """

    phase = 'flight'

    def __init__(self, params: Params, frame: Frame, t0: float, pos: Sequence[float],
                 vel: Sequence[float], a0: float, t_bound: float):
        self.params, self.frame, self.t_bound = params, frame, t_bound
        self.t_start = self.t_end = t0
        self.pos0, self.vel0 = tuple(pos), tuple(vel)
        self.a_prev = self.a_end = a0
        self.steps = 0
        self.pending: Optional[Pending] = None
        blade = params.blade
        speed = math.hypot(vel[0], vel[1])
        turn_rate = abs(frame.omega) + speed / max(blade.rho_min, 1e-3)
        self.h = min(1e-3, 0.05 / (turn_rate + 1e-12))
        self.events = self._events()
        self.g = [e.func(self._probe(t0, a0)) for e in self.events]
        # The particle leaves the blade with zero gap, opening: counted as just positive, so
        # that a gap closing at once (grazing) is a landing too, at the first look.
        self.g[0] = max(self.g[0], math.ulp(0.0))

    def position(self, t: float) -> Tuple[float, float, float]:
        """Return the absolute x, y, z (m) of the particle at time t (s)."""
        tau = t - self.t_start
        g = self.params.particle.gravity
        (x, y, z), (vx, vy, vz) = self.pos0, self.vel0
        return (x + vx * tau, y + vy * tau, z + vz * tau - 0.5 * g * tau * tau)

    def velocity(self, t: float) -> Tuple[float, float, float]:
        """Return the absolute vx, vy, vz (m/s) of the particle at time t (s)."""
        vx, vy, vz = self.vel0
        return (vx, vy, vz - self.params.particle.gravity * (t - self.t_start))

    def _probe(self, t: float, a_near: float) -> Tuple[float, ...]:
        """Return (gap to the sheet below (m), rho (m), u, a, z (m)) at time t (s)."""
        x, y, z = self.position(t)
        u, a = geometry.blade_coordinates(self.params.blade, self.frame.phi(t), x, y, a_near)
        return (z - self.params.blade.p * a, math.hypot(x, y), u, a, z)

    def _events(self) -> List[EdgeEvent]:
        blade = self.params.blade
        events = [EdgeEvent('landing', lambda q: q[0], -1, strict=True)]
        events += discharge_events(blade, lambda q: q[4])
        if blade.p > 0.0:
            events.append(EdgeEvent('under_blade', lambda q: q[0] - 2.0 * math.pi * blade.p, +1))
        if blade.inner_radius > 0.0:
            inner = 'in_hole' if blade.helicoid_type == 'open' else 'at_shaft'
            events.append(EdgeEvent(inner, lambda q: q[1] - blade.inner_radius, -1))
        if blade.casing:
            events.append(EdgeEvent('at_casing', lambda q: q[1] - blade.outer_radius, +1))
        return events

    def step(self) -> None:
        """Advance one sub-step; set ``pending`` at an event or at t_bound."""
        t_old, t_new = self.t_end, min(self.t_end + self.h, self.t_bound)
        a_near = self.a_end
        hit, g_new = earliest_root(self.events, lambda t: self._probe(t, a_near),
                                   (t_old, t_new), self.g)
        self.a_prev = a_near
        self.steps += 1
        if hit is not None:
            t, event = hit
            if event.type == 'landing' and t == self.t_start:
                t = t_new  # a flight of no length would start again where it ends
            self.t_end = t
            self.pending = Pending(event.type, t, self.blade_state(t))
            return
        self.g, self.t_end = g_new, t_new
        self.a_end = self._probe(t_new, a_near)[3]
        if t_new >= self.t_bound:
            self.pending = Pending('end_time', t_new, self.blade_state(t_new))

    def blade_state(self, t: float) -> Tuple[float, ...]:
        """
        Return (u, a, u', a') of the blade point below the particle at time t (s).

        The rates are those of the tangential part of the velocity relative to the blade.

        """
        blade = self.params.blade
        x, y, _ = self.position(t)
        phi = self.frame.phi(t)
        u, a = geometry.blade_coordinates(blade, phi, x, y, self.a_prev)
        v_rel = relative_velocity(self.frame.omega, (x, y), self.velocity(t))
        u_dot, a_dot = geometry.blade_rates(blade, u, a, v_rel, phi)
        return (u, a, u_dot, a_dot)

    def state_at(self, t: float) -> Tuple[float, ...]:
        """Return the blade state below the particle at time t (s) within the last sub-step."""
        return self.blade_state(t)

    def states_at(self, ts) -> np.ndarray:
        """Return the blade states below the particle at the times ts (s), shape (n, 4)."""
        return np.array([self.blade_state(t) for t in ts], dtype=float).reshape(-1, 4)


def relative_velocity(omega: float, xy: Sequence[float], vel: Sequence[float]) -> tuple:
    """Return the velocity (m/s) relative to the blade's material point at the same place."""
    bx, by, _ = geometry.blade_velocity(omega, xy[0], xy[1])
    return (vel[0] - bx, vel[1] - by, vel[2])
