"""
Many particles at once: the Simulator's phases and events, vectorized over members.

A member is one particle with its own parameters (a Params: blade, friction, speed, start).
Members do not interact. Each one goes through the same phases and events as the single
``Simulator`` (sliding, stuck, flight; lift_off, landing, stick, the edges, end_time) and
switches phase on its own; the engine advances all members of a phase together with numpy:

- sliding: DOP853 with scipy's tableau (core/integrator.py), each member with its own step
  size and accept/reject, the same initial step, error norm and step control as
  ``integrator.Dop853``; events looked for at the same interior points (phases.INTERIOR) of
  the dense output and located by a vectorized bracketing root finder (Illinois). The
  stages, the interpolant and the event values at the interior points run in a compiled
  kernel (core/_kernel.py, numba), which compiles dynamics.sliding_rhs itself: in numpy
  the same step cost twice as much, short of the target (see the README);
- stuck: at rest, co-rotating, until its end time;
- flight: the closed form of phases.Flight with its sub-steps, landing inelastic;
- at the casing (stage 2, casing_phases.py) on the blade's edge: lifting (casing.edge_rhs by
  the same DOP853, in numpy: one degree of freedom) and carried; on the casing wall alone
  (on_casing, casing.wall_rhs by the same numpy DOP853) in batch_casing.py, entered from a
  flight or off the edge, back on the edge at a landing; discharge at conveyor_height.

The equations are those of dynamics.py, casing.py and geometry.py, called on arrays of
members; per member parameters come as a small struct of arrays with Blade's attribute
names (r, p).
Time is common to all members: ``advance_to(t)`` (a timer, the node) or ``run(t_end)``.
The blade angle of every member is phi = phi0 - omega t (phi0 = 0 by default: the
Simulator's Frame(0, 0, omega)).

"""

from dataclasses import dataclass, fields
import math
from typing import Mapping, Sequence

import numpy as np
from scipy.integrate._ivp import dop853_coefficients as _c

from . import casing, dynamics, geometry, results
from .integrator import _D_MATRIX, _N, ERROR_EXPONENT, MAX_FACTOR, MIN_FACTOR, SAFETY
from .params import ParameterError, Params, SPECS
from .phases import EDGE_TOL, INTERIOR, STOP_SPEED, TIME_TOL

SLIDING, STUCK, FLIGHT, HELD, LIFTING, CARRIED, ON_CASING = range(7)
PHASE_NAMES = (results.SLIDING, results.STUCK, results.FLIGHT, '', results.LIFTING,
               results.CARRIED, results.ON_CASING)

# Event types of the log, as codes: EVENT_NAMES[code].
EVENT_NAMES = ('lift_off', 'landing', 'stick', 'at_casing', 'in_hole', 'at_shaft',
               'under_blade', 'end_time', 'error', 'leave_casing', 'discharge')
_EV = {name: code for code, name in enumerate(EVENT_NAMES)}
# Pending events that end a segment, in the order of the Simulator's lists (ties go to the
# first): sliding, flight, lifting, the wall alone (casing_phases.OnCasing); and end_time.
# 'inner' is at_shaft on a closed blade and in_hole on an open one; discharge (z reaching
# conveyor_height) never crosses without a top (its value is -inf).
_LIFT_OFF, _STOP, _INNER, _CASING, _END, _LANDING, _UNDER, _LEAVE, _PAINLEVE, _DISCHARGE = \
    range(10)
_SLIDING_EVENTS = (_DISCHARGE, _LIFT_OFF, _STOP, _INNER, _CASING)
_FLIGHT_EVENTS = (_LANDING, _DISCHARGE, _UNDER, _INNER, _CASING)
_LIFTING_EVENTS = (_DISCHARGE, _STOP, _LIFT_OFF, _LEAVE, _PAINLEVE)
_WALL_EVENTS = (_LANDING, _DISCHARGE, _UNDER)
_TERMINAL = (_INNER, _END, _UNDER, _DISCHARGE)

# Parameters whose validity depends on others (checked by building a Params per distinct
# combination); the rest are checked by range alone, vectorized.
_COUPLED = ('helicoid_type', 'inner_radius', 'outer_radius', 'helix_angle_deg', 'casing',
            'friction', 'static_friction', 'start_radius', 'casing_friction')
_ROOT_ITERATIONS = 200
BLOCK = 4096  # members stepped together at most (measured: 4096 beat 2048, 8192 and all)
# scipy's DOP853 tableau (as core/integrator.py), as dense rows for the kernel.
_N_ALL = _c.N_STAGES_EXTENDED
_A_DENSE = np.array(_c.A, dtype=float)
_B_DENSE = np.array(_c.B, dtype=float)
_E3_DENSE = np.array(_c.E3, dtype=float)
_E5_DENSE = np.array(_c.E5, dtype=float)
_SLIDE_KEYS = ('r', 'p', 'omega', 'friction', 'gravity', 'rtol', 'atol', 'u_inner_edge',
               'u_max', 'conveyor_height')
_LIFT_KEYS = ('r', 'p', 'outer_radius', 'omega', 'friction', 'f_casing', 'gravity', 'rtol',
              'atol', 'conveyor_height')


def _interior_weights() -> np.ndarray:
    """Return W with state(x) = y_old + W[k] . coeffs at x = INTERIOR[1:] (DenseStep)."""
    x = np.array(INTERIOR[1:])
    out = np.empty((x.size, 7))
    for k in range(7):
        coeffs = np.zeros((7, x.size))
        coeffs[k] = 1.0
        y = 0.0
        for i, f in enumerate(coeffs[::-1]):
            y = (y + f) * (x if i % 2 == 0 else 1.0 - x)
        out[:, k] = y
    return out


_INTERIOR_WEIGHTS = _interior_weights()


class _Struct:
    """A bag of per-member arrays: ``sub[idx]`` gives the same bag for some members."""

    def __init__(self, **arrays):
        self.__dict__.update(arrays)

    def __getitem__(self, idx) -> '_Struct':
        return _Struct(**{k: v[idx] for k, v in self.__dict__.items()})


def _pymax(a, b):
    """Return max(a, b) element by element as Python's max does (a unless b > a; NaN-safe)."""
    return np.where(b > a, b, a)


def _pymin(a, b):
    """Return min(a, b) element by element as Python's min does (a unless b < a)."""
    return np.where(b < a, b, a)


def _as_slice(idx):
    """Return idx (sorted, distinct) as a slice when it is a run of consecutive members."""
    if idx.size and idx[-1] - idx[0] + 1 == idx.size:
        return slice(int(idx[0]), int(idx[-1]) + 1)
    return idx


def _discharge_g(mp, z):
    """Return the discharge event's value z - conveyor_height (m); -inf without a top."""
    top = mp.conveyor_height
    return np.where(top > 0.0, z - top, -np.inf)


def _kernel():
    """Return the compiled DOP853 kernel module (imports numba, compiles on first use)."""
    from . import _kernel as kernel
    return kernel


def _sum4(q):
    """Return q[0] + q[1] + q[2] + q[3] (the integrator's left-to-right sum over states)."""
    return ((q[0] + q[1]) + q[2]) + q[3]


def _combine(row, stages):
    """
    Return sum_j row[j] stages[j] over the non-zero row[j], in order (integrator._combine).

    In that order, not as a BLAS dot product: where the error estimate is rounding alone
    (a right-hand side constant along a step), its rounding sets the next step's size.

    """
    out = 0.0
    for j in np.flatnonzero(row):
        out = out + row[j] * stages[j]
    return out


def _rms(v):
    return np.sqrt(_sum4(v * v) / 4.0)


@dataclass(frozen=True)
class Members:
    """
    The members' parameters as arrays of length n (SI units, as in Params).

    Blade: r (m), p = R tan(beta) (m/rad), inner_radius, outer_radius (m), u_inner_edge (m),
    u_max (m, inf without a casing), rho_max (m, inf without a casing), closed (bool);
    conveyor_height (m, 0 = none); particle: friction, f_static, f_casing, gravity (m/s^2),
    mass (kg); omega (rad/s), end_time (s),
    rtol, atol; start: u0 (m), a0 (rad), ud0 (m/s), ad0 (rad/s), z0 = p a0 (m).

    """

    r: np.ndarray
    p: np.ndarray
    inner_radius: np.ndarray
    outer_radius: np.ndarray
    u_inner_edge: np.ndarray
    u_max: np.ndarray
    rho_max: np.ndarray
    closed: np.ndarray
    conveyor_height: np.ndarray
    friction: np.ndarray
    f_static: np.ndarray
    f_casing: np.ndarray
    gravity: np.ndarray
    mass: np.ndarray
    omega: np.ndarray
    end_time: np.ndarray
    rtol: np.ndarray
    atol: np.ndarray
    u0: np.ndarray
    a0: np.ndarray
    ud0: np.ndarray
    ad0: np.ndarray
    z0: np.ndarray

    def __len__(self) -> int:
        return len(self.r)

    def struct(self) -> _Struct:
        """Return the arrays as a _Struct (indexable by members)."""
        return _Struct(**{f.name: getattr(self, f.name) for f in fields(self)})


def members_from_values(base: Params, values: Mapping[str, Sequence] = None) -> Members:
    """
    Return Members: ``base`` with the flat-named ``values`` (each a scalar or length n).

    Every value is checked as Params checks it: the range of each (vectorized), and the
    combinations of the coupled ones (blade, friction pair, start radius) by building one
    Params per distinct combination. Raises ParameterError naming the problem.

    """
    values = dict(values or {})
    flat = base.flat()
    for name in values:
        if name not in flat:
            raise ParameterError(f'unknown parameter {name!r}; known: {", ".join(flat)}')
    n = max([np.size(v) for v in values.values()] + [1])
    cols = {}
    for name in flat:
        raw = values.get(name, flat[name])
        cols[name] = _column(name, raw, n)
    blades = _coupled(base, cols, n)
    return _members(cols, blades, n)


def members_from_params(params: Sequence[Params]) -> Members:
    """Return Members for a sequence of Params, one member each."""
    if not params:
        raise ParameterError('a batch needs at least one member')
    names = params[0].flat().keys()
    flats = [p.flat() for p in params]
    return members_from_values(params[0], {k: [f[k] for f in flats] for k in names})


def _column(name: str, raw, n: int) -> np.ndarray:
    spec = SPECS.get(name)
    if spec is None:
        raise ParameterError(f'unknown parameter {name!r}; known: {", ".join(SPECS)}')
    arr = np.asarray(raw)
    if arr.ndim > 1 or (arr.ndim == 1 and arr.size not in (1, n)):
        raise ParameterError(f'{name} must be a scalar or have one value per member ({n})')
    if spec.type is float:
        if arr.dtype.kind not in 'iuf' or arr.dtype == bool:
            raise ParameterError(f'{name} must be numbers, got {arr.dtype} values')
        arr = arr.astype(float)
        bad = ~np.isfinite(arr) | (arr < spec.low) | (arr > spec.high)
        if bad.any():
            i = int(np.flatnonzero(np.atleast_1d(bad))[0])
            value = float(np.atleast_1d(arr)[i])
            raise ParameterError(f'member {i}: {name} = {value} is outside '
                                 f'[{spec.low}, {spec.high}] {spec.unit}'.strip())
    return np.broadcast_to(arr, (n,)).copy()


def _coupled(base: Params, cols: dict, n: int):
    """Validate each distinct combination of the coupled values; return (Params, index)."""
    keys = list(zip(*[cols[name].tolist() for name in _COUPLED]))
    distinct, inverse = {}, np.empty(n, dtype=int)
    for i, key in enumerate(keys):
        if key not in distinct:
            try:
                distinct[key] = (len(distinct), base.with_values(**dict(zip(_COUPLED, key))))
            except ParameterError as err:
                raise ParameterError(f'member {i}: {err}') from None
        inverse[i] = distinct[key][0]
    return [p for _, p in distinct.values()], inverse


def _members(cols: dict, blades, n: int) -> Members:
    params, index = blades

    def per_blade(get):
        return np.array([get(p) for p in params], dtype=float)[index]

    r = per_blade(lambda q: q.blade.r)
    p = per_blade(lambda q: q.blade.p)
    rho0 = cols['start_radius']
    return Members(
        r=r, p=p, inner_radius=cols['inner_radius'], outer_radius=cols['outer_radius'],
        u_inner_edge=per_blade(lambda q: q.blade.u_inner_edge),
        u_max=per_blade(lambda q: q.blade.u_max),
        rho_max=np.where(cols['casing'], cols['outer_radius'], np.inf),
        closed=cols['helicoid_type'] == 'closed', conveyor_height=cols['conveyor_height'],
        friction=cols['friction'], f_static=per_blade(lambda q: q.particle.f_static),
        f_casing=per_blade(lambda q: q.particle.f_casing),
        gravity=cols['gravity'], mass=cols['mass'], omega=cols['omega'], end_time=cols['end_time'],
        rtol=cols['rtol'], atol=cols['atol'],
        u0=np.sqrt(np.maximum(rho0 * rho0 - r * r, 0.0)),  # Blade.u_of_rho
        a0=cols['start_angle'], ud0=cols['start_u_dot'], ad0=cols['start_alpha_dot'],
        z0=p * cols['start_angle'])


@dataclass(frozen=True)
class BatchResult:
    """
    What a batch run gives: positions at the output times, the end, and the events.

    ``t`` (s, shape (k,)); ``x``, ``y``, ``z``, ``lift_height`` (m, shape (k, n)): absolute
    position of each member at each time (held at a terminal event, as the Simulator does);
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
    restarts some members from a new start angle at the current time (the node's stream).

    """

    def __init__(self, members: Members, phi0: float = 0.0, keep_events: bool = True):
        self.m = members
        # A stream that runs for hours (the node's cloud) keeps no event log.
        self.keep_events = keep_events
        self.phi0 = phi0  # blade angle at t = 0, rad; it turns as phi0 - omega t
        self.mp = members.struct()
        self._slide_all = _Struct(**{k: getattr(self.mp, k) for k in _SLIDE_KEYS})
        n = len(members)
        self.n = n
        self.t = 0.0
        self.a0, self.z0 = members.a0.copy(), members.z0.copy()  # refeed changes them
        self.phase = np.full(n, SLIDING, dtype=np.int8)
        self.terminal = np.full(n, '', dtype=object)
        self.t_start = np.zeros(n)
        self.t_bound = np.full(n, np.inf)
        self.t_end = np.zeros(n)
        self.pending = np.full(n, -1, dtype=np.int8)
        self.pend_t = np.zeros(n)
        self.pend_y = np.zeros((4, n))
        self.held_t = np.zeros(n)
        self.held_pos = np.zeros((3, n))
        # Sliding: the solver's state, and the last step's dense output.
        self.y = np.zeros((4, n))
        self.f = np.zeros((4, n))
        self.h_abs = np.zeros(n)
        self.g = np.zeros((len(_SLIDING_EVENTS), n))
        self.has_step = np.zeros(n, dtype=bool)
        self.step_t = np.zeros((2, n))
        self.step_y = np.zeros((2, 4, n))
        self.coeffs = np.zeros((7, 4, n))
        # Flight: the closed form and the sheet tracked below.
        self.pos0 = np.zeros((3, n))
        self.vel0 = np.zeros((3, n))
        self.t_fly = np.zeros(n)
        self.a_prev = np.zeros(n)
        self.a_end = np.zeros(n)
        self.h_flight = np.zeros(n)
        self.s1 = np.ones(n)  # lifting: the sign of alpha' that the blade friction opposes
        self._log = []  # (members, codes, t, x, y, z, energy lost) arrays, in order
        from .batch_casing import CasingWall  # stage 2 off the blade (it imports this module)
        self.wall = CasingWall(self)
        self._start(np.arange(n), 0.0, self._start_states(np.arange(n)))

    # Public interface.

    @property
    def finished(self) -> np.ndarray:
        """Tell, per member, whether a terminal event has ended its run."""
        return self.phase == HELD

    def phase_names(self) -> np.ndarray:
        """Return each member's current phase name (object array)."""
        names = np.array(PHASE_NAMES, dtype=object)[self.phase]
        held = self.phase == HELD
        names[held] = self.terminal[held]
        return names

    def advance_to(self, t: float) -> None:
        """Advance every member to simulated time t (s), not earlier than ``self.t``."""
        if not t >= self.t:
            raise ValueError(f'cannot advance to t = {t} s: the batch is at {self.t} s')
        while True:
            need = (self.phase != HELD) & (self.t_end < t)
            if not need.any():
                break
            has = need & (self.pending >= 0)
            if has.any():
                self._handle(np.flatnonzero(has))
            for phase, step in ((SLIDING, self._slide), (FLIGHT, self._fly_step),
                                (LIFTING, self._lift), (ON_CASING, self.wall.step)):
                idx = np.flatnonzero(need & ~has & (self.phase == phase))
                # In blocks, so that a step's stages (16 x 4 doubles a member) stay in cache.
                for start in range(0, idx.size, BLOCK):
                    step(idx[start:start + BLOCK])
        self.t = t

    def finish(self, t: float) -> None:
        """Handle the events due at or before t (s), the end of a run (as Simulator.run)."""
        while True:
            due = (self.phase != HELD) & (self.pending >= 0) & (self.pend_t <= t)
            if not due.any():
                return
            self._handle(np.flatnonzero(due))

    def positions(self, t: float = None) -> np.ndarray:
        """Return the absolute position (m) of every member, shape (3, n), at t (s; now)."""
        t = self.t if t is None else t
        out = self.held_pos.copy()
        for phase in (SLIDING, STUCK, FLIGHT, LIFTING, CARRIED, ON_CASING):
            idx = np.flatnonzero(self.phase == phase)
            if idx.size:
                out[:, idx] = self._position(idx, phase, np.full(idx.size, t))
        return out

    def run(self, t_end: float, t_eval: Sequence[float] = None) -> BatchResult:
        """Advance to t_end (s), sampling at t_eval (default: only t_end); return the result."""
        t_eval = np.array([t_end] if t_eval is None else t_eval, dtype=float)
        pos = np.empty((len(t_eval), 3, self.n))
        for k, t in enumerate(t_eval):
            self.advance_to(t)
            pos[k] = self.positions(t)
        self.advance_to(t_end)
        self.finish(t_end)
        held = self.phase == HELD
        for k, t in enumerate(t_eval):  # a terminal event at or before t holds the state
            late = held & (self.held_t <= t)
            pos[k][:, late] = self.held_pos[:, late]
        t_final = np.where(held, self.held_t, t_end)
        return BatchResult(t_eval, pos[:, 0], pos[:, 1], pos[:, 2], pos[:, 2] - self.z0,
                           self.phase_names(), t_final, self.events())

    def events(self) -> dict:
        """Return every event so far, grouped by member in order (see BatchResult)."""
        if not self._log:
            cols = [np.zeros(0, dtype=int), np.zeros(0, dtype=int)] + [np.zeros(0)] * 5
        else:
            cols = [np.concatenate(c) for c in zip(*self._log)]
        order = np.argsort(cols[0], kind='stable')
        member, code, t, x, y, z, lost = (c[order] for c in cols)
        return {'member': member, 'type': np.array(EVENT_NAMES, dtype=object)[code],
                't': t, 'x': x, 'y': y, 'z': z, 'energy_lost': lost}

    def refeed(self, idx: np.ndarray, start_angle: np.ndarray) -> None:
        """Restart members idx from their start with new start angles (rad), at ``self.t``."""
        idx = np.asarray(idx, dtype=int)
        self.a0[idx] = start_angle
        self.z0[idx] = self.m.p[idx] * self.a0[idx]
        self._start(idx, self.t, self._start_states(idx))

    # Starting phases.

    def _start_states(self, idx):
        m = self.m
        return np.array((m.u0[idx], self.a0[idx], m.ud0[idx], m.ad0[idx]))

    def _start(self, idx, t, y):
        end = self.m.end_time[idx]
        self.t_start[idx] = t
        self.t_bound[idx] = np.where(end > 0.0, t + end, np.inf)
        self.terminal[idx] = ''
        self._enter_contact(idx, np.full(idx.size, t), y)

    def _enter_contact(self, idx, t, y):
        """Start the phase a member on the blade in state y is in (Simulator._enter_contact)."""
        on_edge = y[0] >= self.m.u_max[idx] - EDGE_TOL  # where the Simulator enters stage 2
        if on_edge.any():
            self._enter_edge(idx[on_edge], t[on_edge], y[1, on_edge], y[3, on_edge])
            idx, t, y = idx[~on_edge], t[~on_edge], y[:, ~on_edge]
            if not idx.size:
                return
        mp = self.mp[idx]
        leaves = self._leaves_blade(mp, y)
        speed = dynamics.relative_speed(mp, y)
        slide = ~leaves & (speed > STOP_SPEED)
        rest = ~leaves & ~slide
        stick = rest & dynamics.sticks_array(y, mp, mp.omega, mp.gravity, mp.f_static)
        y_rest = np.where(rest, np.array((y[0], y[1], 0.0 * y[0], 0.0 * y[0])), y)
        if leaves.any():
            self._start_flight(idx[leaves], t[leaves], y[:, leaves])
        move = slide | (rest & ~stick)
        if move.any():
            self._start_sliding(idx[move], t[move], y_rest[:, move])
        if stick.any():
            self._start_stuck(idx[stick], t[stick], y_rest[:, stick])

    @staticmethod
    def _leaves_blade(mp, y):
        """Tell whether members in state y leave the blade (Simulator._leaves_blade)."""
        n = dynamics.normal_force_per_mass(y, mp, mp.omega, mp.gravity)
        zero = n == 0.0
        out = n < 0.0
        if zero.any():
            rate = dynamics.sliding_rhs_array(y, mp, mp.omega, mp.friction, mp.gravity)
            ahead = y + 1e-6 * rate
            n_ahead = dynamics.normal_force_per_mass(ahead, mp, mp.omega, mp.gravity)
            out = np.where(zero, n_ahead < 0.0, out)
        return out

    def _start_sliding(self, idx, t, y):
        mp = self.mp[idx]
        self.phase[idx] = SLIDING
        self.pending[idx] = -1
        self.t_end[idx] = t
        self.y[:, idx] = y
        f = self._rhs(mp, y)
        self.f[:, idx] = f
        self.h_abs[idx] = self._initial_step(mp, t, y, f, self.t_bound[idx])
        self.g[:, idx] = self._sliding_g(mp, y)
        self.has_step[idx] = False

    def _start_stuck(self, idx, t, y, phase=STUCK):
        self.phase[idx] = phase
        self.y[:, idx] = y
        bound = self.t_bound[idx]
        self.t_end[idx] = bound
        finite = np.isfinite(bound)
        self.pending[idx] = np.where(finite, _END, -1)
        self.pend_t[idx] = bound
        self.pend_y[:, idx] = y
        self._record(idx, _EV['stick'], t, self._position_on_blade(self.mp[idx], t, y))

    def _enter_edge(self, idx, t, a, a_dot):
        """Start the stage-2 phase of members on the edge at alpha a, rate a_dot (rad/s)."""
        mp = self.mp[idx]
        y = np.array((mp.u_max, a, 0.0 * a, a_dot))
        paradox = casing.painleve_margin(a_dot, mp, mp.omega, mp.f_casing) <= 0.0
        if paradox.any():  # Simulator._painleve: no consistent contact forces
            self._fail(idx[paradox], t[paradox], y[:, paradox])
            keep = ~paradox
            idx, t, a, a_dot, y, mp = idx[keep], t[keep], a[keep], a_dot[keep], y[:, keep], \
                mp[keep]
        n1_rest, _, hold = casing.holding_forces(mp, mp.omega, mp.f_casing, mp.gravity)
        carried = (a_dot == 0.0) & (n1_rest > 0.0) & (np.abs(hold) <= mp.f_static * n1_rest)
        s1 = np.where(a_dot != 0.0, np.copysign(1.0, a_dot), np.where(hold > 0.0, -1.0, 1.0))
        a_dd, n1, _ = casing.contact_forces(a_dot, mp, mp.omega, mp.friction, mp.f_casing,
                                            mp.gravity, s1)
        wall = ~carried & (n1 < 0.0)
        # At rest and unable to start the way the holding force says (the band's edge): held.
        carried |= ~wall & (a_dot == 0.0) & (s1 * a_dd <= 0.0)
        lift = ~carried & ~wall
        if carried.any():
            self._start_stuck(idx[carried], t[carried], y[:, carried], CARRIED)
        if wall.any():  # onto the casing wall alone (batch_casing.py)
            self.wall.leave_edge(idx[wall], t[wall], y[:, wall])
        if lift.any():
            self._start_lifting(idx[lift], t[lift], y[:, lift], s1[lift])

    def _start_lifting(self, idx, t, y, s1):
        self.phase[idx] = LIFTING
        self.pending[idx] = -1
        self.t_end[idx] = t
        self.y[:, idx] = y
        self.s1[idx] = s1
        mp = self._lift_sub(idx)
        f = self._lift_rhs(mp, y)
        self.f[:, idx] = f
        self.h_abs[idx] = self._initial_step(mp, t, y, f, self.t_bound[idx], self._lift_rhs)
        self.g[:, idx] = self._lifting_g(mp, y)
        self.has_step[idx] = False

    def _start_flight(self, idx, t, y):
        mp = self.mp[idx]
        phi = self.phi0 - mp.omega * t
        pos = np.array(geometry.absolute_position(mp, phi, y[0], y[1]))
        vel = np.array(geometry.absolute_velocity(mp, mp.omega, phi, *y))
        self.phase[idx] = FLIGHT
        self.pending[idx] = -1
        self.t_fly[idx] = t
        self.t_end[idx] = t
        self.pos0[:, idx], self.vel0[:, idx] = pos, vel
        self.a_prev[idx] = self.a_end[idx] = y[1]
        speed = np.hypot(vel[0], vel[1])
        turn_rate = np.abs(mp.omega) + speed / _pymax(mp.inner_radius, 1e-3)
        self.h_flight[idx] = _pymin(1e-3, 0.05 / (turn_rate + 1e-12))
        g = self._flight_g(mp, self._probe(idx, t, y[1]))
        g[0] = _pymax(g[0], math.ulp(0.0))  # leaving with zero gap, opening (phases.Flight)
        self.g[:, idx] = g
        self._record(idx, _EV['lift_off'], t, pos)

    # Events and their handling.

    def _handle(self, idx):
        """End the members' segments at their pending events and start what follows."""
        kind, t, y = self.pending[idx], self.pend_t[idx], self.pend_y[:, idx]
        self.pending[idx] = -1
        phase = self.phase[idx]
        term = np.isin(kind, _TERMINAL)
        if term.any():
            self._hold(idx[term], kind[term], t[term], y[:, term])
        entry = (kind == _CASING) & (phase == SLIDING)
        if entry.any():  # Simulator._reach_casing from the blade
            j = idx[entry]
            mp = self.mp[j]
            lost = self.m.mass[j] * casing.entry_energy_lost(mp, y[2, entry])
            a_dot = casing.entry_alpha_dot(mp, y[2, entry], y[3, entry])
            at = np.array((mp.u_max, y[1, entry], 0.0 * a_dot, a_dot))
            self._record(j, _EV['at_casing'], t[entry],
                         self._position_on_blade(mp, t[entry], at), lost)
            self._enter_edge(j, t[entry], y[1, entry], a_dot)
        # Stage 2 off the blade (batch_casing.py): from a flight into the casing, off the
        # edge (N1 < 0), and back onto the edge from the wall.
        into = (kind == _CASING) & (phase == FLIGHT)
        if into.any():
            self.wall.enter_from_flight(idx[into], t[into], y[:, into])
        edge = phase == LIFTING
        off = edge & (kind == _LIFT_OFF)
        if off.any():
            self.wall.leave_edge(idx[off], t[off], y[:, off])
        back = (phase == ON_CASING) & (kind == _LANDING)
        if back.any():
            self.wall.land(idx[back], t[back], y[:, back])
        leave = edge & (kind == _LEAVE)
        if leave.any():  # the guard: N2 < 0 cannot come first (casing.py), as the Simulator
            self._start_sliding(idx[leave], t[leave], y[:, leave])
            self._record(idx[leave], _EV['leave_casing'], t[leave],
                         self._position_on_blade(self.mp[idx[leave]], t[leave], y[:, leave]))
        paradox = edge & (kind == _PAINLEVE)
        if paradox.any():
            self._fail(idx[paradox], t[paradox], y[:, paradox])
        halt = edge & (kind == _STOP)
        if halt.any():
            self._enter_edge(idx[halt], t[halt], y[1, halt], 0.0 * t[halt])
        lift = (kind == _LIFT_OFF) & ~edge
        if lift.any():
            self._start_flight(idx[lift], t[lift], y[:, lift])
        land = (kind == _LANDING) & (phase == FLIGHT)
        if land.any():
            pos = self._position(idx[land], FLIGHT, t[land])
            lost = self._landing_loss(idx[land], t[land], pos, y[:, land])
            self._record(idx[land], _EV['landing'], t[land], pos, lost)
            self._enter_contact(idx[land], t[land], y[:, land])
        stop = (kind == _STOP) & ~edge
        if stop.any():
            zero = 0.0 * t[stop]
            rest = np.array((y[0, stop], y[1, stop], zero, zero))
            self._enter_contact(idx[stop], t[stop], rest)

    def _hold(self, idx, kind, t, y, phase_now=None, record=True):
        """End the members' runs at a terminal event; hold their positions from then on."""
        pos = np.empty((3, idx.size))
        now = self.phase[idx] if phase_now is None else np.full(idx.size, phase_now)
        for phase in (SLIDING, STUCK, FLIGHT, LIFTING, CARRIED, ON_CASING):
            sel = now == phase
            if sel.any():
                if phase == FLIGHT:
                    pos[:, sel] = self._position(idx[sel], FLIGHT, t[sel])
                elif phase == ON_CASING:
                    pos[:, sel] = self.wall.position_of(idx[sel], y[:, sel])
                else:
                    pos[:, sel] = self._position_on_blade(self.mp[idx[sel]], t[sel], y[:, sel])
        names = np.full(idx.size, results.ENDED, dtype=object)
        names[kind == _UNDER] = results.UNDER_BLADE
        names[kind == _DISCHARGE] = results.DISCHARGED
        inner = kind == _INNER
        names[inner] = np.where(self.m.closed[idx[inner]], results.AT_SHAFT, results.IN_HOLE)
        event = {_END: 'end_time', _DISCHARGE: 'discharge'}
        pairs = zip(kind.tolist(), names.tolist())
        codes = np.array([_EV[event.get(k, name)] for k, name in pairs])
        self.phase[idx] = HELD
        self.terminal[idx] = names
        self.held_t[idx] = t
        self.held_pos[:, idx] = pos
        if record:
            self._record(idx, codes, t, pos)

    def _landing_loss(self, idx, t, pos, y):
        """Return the energy (J) of the normal relative velocity lost landing (Simulator._land)."""
        mp = self.mp[idx]
        vel = self._flight_velocity(idx, t)
        bx, by, _ = geometry.blade_velocity(mp.omega, pos[0], pos[1])
        normal = geometry.unit_normal(mp, self.phi0 - mp.omega * t, y[0], y[1])
        v_n = (vel[0] - bx) * normal[0] + (vel[1] - by) * normal[1] + vel[2] * normal[2]
        return 0.5 * self.m.mass[idx] * v_n * v_n

    def _record(self, idx, code, t, pos, energy=0.0):
        """Log events of members idx at times t (s), positions pos (m), energy lost (J)."""
        if not self.keep_events:
            return
        code = np.broadcast_to(np.asarray(code), idx.shape).astype(int)
        energy = np.broadcast_to(np.asarray(energy, dtype=float), idx.shape).copy()
        self._log.append((idx.copy(), code, np.asarray(t, dtype=float).copy(),
                          pos[0].copy(), pos[1].copy(), pos[2].copy(), energy))

    def _fail(self, idx, why_t, y=None):
        """End the members' runs in phase error (step size underflow, Painleve's paradox)."""
        if y is None:
            pos = self._position_on_blade(self.mp[idx], self.t_end[idx], self.y[:, idx])
            wall = self.phase[idx] == ON_CASING
            pos[:, wall] = self.wall.position_of(idx[wall], self.y[:, idx[wall]])
        else:
            pos = self._position_on_blade(self.mp[idx], why_t, y)
        self.phase[idx] = HELD
        self.terminal[idx] = results.ERROR
        self.held_t[idx] = why_t
        self.held_pos[:, idx] = pos
        self._record(idx, _EV['error'], why_t, pos)

    # Sliding: vectorized DOP853.

    @staticmethod
    def _rhs(mp, y):
        return dynamics.sliding_rhs_array(y, mp, mp.omega, mp.friction, mp.gravity)

    def _sliding_g(self, mp, y):
        """Values of the sliding events (_SLIDING_EVENTS), shape (5, n)."""
        return np.array((_discharge_g(mp, mp.p * y[1]),
                         dynamics.normal_force_per_mass(y, mp, mp.omega, mp.gravity),
                         dynamics.relative_speed(mp, y) - STOP_SPEED,
                         y[0] - (mp.u_inner_edge - EDGE_TOL),
                         y[0] - mp.u_max))

    def _initial_step(self, mp, t, y, f, t_bound, rhs=None):
        """Hairer's starting step, as integrator.Dop853._initial_step, per member."""
        rhs = rhs or self._rhs
        interval = t_bound - t
        scale = mp.atol + np.abs(y) * mp.rtol
        d0, d1 = _rms(y / scale), _rms(f / scale)
        with np.errstate(divide='ignore', invalid='ignore'):
            h0 = np.where((d0 < 1e-5) | (d1 < 1e-5), 1e-6, 0.01 * d0 / d1)
            h0 = _pymin(h0, interval)
            f1 = rhs(mp, y + h0 * f)
            d2 = _rms((f1 - f) / scale) / h0
            h1 = np.where((d1 <= 1e-15) & (d2 <= 1e-15), _pymax(1e-6, h0 * 1e-3),
                          (0.01 / _pymax(d1, d2)) ** (1.0 / 8.0))
        h = _pymin(_pymin(_pymin(100.0 * h0, h1), interval), np.inf)
        return np.where(interval <= 0.0, 0.0, h)

    @staticmethod
    def _attempt(mp, y, f, h, stages):
        """
        Try a step h (s) from y for each member: fill stages[:13]; return (y_new, error).

        The compiled kernel (core/_kernel.py): integrator.Dop853._try and _error_norm.

        """
        kernel = _kernel()
        y_new, err = np.empty_like(y), np.empty_like(h)
        kernel.attempt(np.ascontiguousarray(y), np.ascontiguousarray(f), h, mp.r, mp.p,
                       mp.omega, mp.friction, mp.gravity, mp.rtol, mp.atol, _A_DENSE,
                       _B_DENSE, _E3_DENSE, _E5_DENSE, stages, y_new, err)
        return y_new, err

    def _slide(self, idx):
        """One accepted DOP853 step for each member idx, then its events (Sliding.step)."""
        step = self._accepted_step(idx, self._sub(idx), self._attempt)
        if step is None:
            return
        idx, t_old, t_new, h, y_old, y_new, f_old, stages, mp = step
        f_new = stages[_N]
        coeffs = self._dense(mp, h, y_old, y_new, f_old, f_new, stages)
        dense = self._keep_step(idx, t_old, t_new, y_old, y_new, f_new, coeffs)
        self._sliding_events(idx, mp, dense, t_old, h)

    def _keep_step(self, idx, t_old, t_new, y_old, y_new, f_new, coeffs):
        """Store an accepted step (the solver's state and dense output); return the latter."""
        every = _as_slice(idx)  # a slice copies faster
        self.has_step[every] = True
        self.step_t[:, every] = (t_old, t_new)
        self.step_y[:, :, every] = (y_old, y_new)
        self.coeffs[:, :, every] = coeffs
        self.y[:, every], self.f[:, every] = y_new, f_new
        return _Dense(t_old, t_new, y_old, y_new, coeffs)

    def _accepted_step(self, idx, mp, attempt):
        """Try steps until accepted (integrator.Dop853.step); return the accepted data."""
        t, y, f = self.t_end[idx], self.y[:, idx], self.f[:, idx]
        bound = self.t_bound[idx]
        n = idx.size
        min_step = 10.0 * np.abs(np.nextafter(t, np.inf) - t)
        h_abs = _pymax(self.h_abs[idx], min_step)
        rejected = np.zeros(n, dtype=bool)
        accepted = np.zeros(n, dtype=bool)
        stages = np.empty((_N_ALL, 4, n))
        y_new, t_new, h_used, h_next = np.empty((4, n)), np.empty(n), np.empty(n), np.empty(n)
        todo = np.arange(n)
        while todo.size:
            under = h_abs[todo] < min_step[todo]
            if under.any():
                self._fail(idx[todo[under]], t[todo[under]])
                todo = todo[~under]
                if not todo.size:
                    break
            whole = todo.size == n
            sub = mp if whole else mp[todo]
            buf = stages if whole else np.empty((_N_ALL, 4, todo.size))
            tn = _pymin(t[todo] + h_abs[todo], bound[todo])
            h = tn - t[todo]
            yn, err = attempt(sub, y[:, todo], f[:, todo], h, buf)
            ok = err < 1.0
            with np.errstate(divide='ignore', invalid='ignore', over='ignore'):
                grow = SAFETY * err ** ERROR_EXPONENT
            factor = np.where(err == 0.0, MAX_FACTOR, _pymin(MAX_FACTOR, grow))
            factor = np.where(rejected[todo], _pymin(1.0, factor), factor)
            good = todo[ok]
            accepted[good] = True
            if whole:  # the rejected members' entries are overwritten by their retries
                y_new, t_new, h_used, h_next = yn, tn, h, h * factor
            else:
                y_new[:, good], t_new[good], h_used[good] = yn[:, ok], tn[ok], h[ok]
                h_next[good] = (h * factor)[ok]
                stages[:, :, good] = buf[:, :, ok]
            bad = todo[~ok]
            h_abs[bad] = (h * _pymax(MIN_FACTOR, grow))[~ok]
            rejected[bad] = True
            todo = bad
        if not accepted.any():
            return None
        if not accepted.all():
            pos = np.flatnonzero(accepted)
            idx, t, y, f, mp = idx[pos], t[pos], y[:, pos], f[:, pos], mp[pos]
            y_new, t_new, h_used, h_next = y_new[:, pos], t_new[pos], h_used[pos], h_next[pos]
            stages = stages[:, :, pos]
        self.h_abs[idx] = h_next
        return idx, t, t_new, h_used, y, y_new, f, stages, mp

    # Lifting, on the blade's edge and the casing: DOP853 in numpy (one degree of freedom).

    @staticmethod
    def _lift_rhs(mp, y):
        """Return casing.edge_rhs for many members: [0, alpha', 0, alpha''] (eq. C1)."""
        out = np.zeros_like(y)
        out[1] = y[3]
        out[3] = casing.contact_forces(y[3], mp, mp.omega, mp.friction, mp.f_casing,
                                       mp.gravity, mp.s1)[0]
        return out

    @staticmethod
    def _lifting_g(mp, y):
        """Values of the lifting events (_LIFTING_EVENTS), shape (5, n)."""
        _, n1, n2 = casing.contact_forces(y[3], mp, mp.omega, mp.friction, mp.f_casing,
                                          mp.gravity, mp.s1)
        margin = casing.painleve_margin(y[3], mp, mp.omega, mp.f_casing)
        return np.array((_discharge_g(mp, mp.p * y[1]), mp.s1 * y[3], n1, n2, margin))

    def _lift_sub(self, idx):
        where = _as_slice(idx)
        sub = _Struct(**{k: getattr(self.mp, k)[where] for k in _LIFT_KEYS})
        sub.s1 = self.s1[where]
        return sub

    def _lift_attempt(self, mp, y, f, h, stages, rhs=None):
        """
        Try a step h (s) of the lifting equation: integrator.Dop853._try, _error_norm.

        rhs(mp, y), default the lifting equation, may be another (the casing wall's).

        """
        rhs = rhs or self._lift_rhs
        stages[0] = f
        for s in range(1, _N):
            stages[s] = rhs(mp, y + h * _combine(_A_DENSE[s], stages))
        y_new = y + h * _combine(_B_DENSE, stages)
        stages[_N] = rhs(mp, y_new)
        scale = mp.atol + _pymax(np.abs(y), np.abs(y_new)) * mp.rtol
        e5 = _sum4((_combine(_E5_DENSE, stages) / scale) ** 2)
        e3 = _sum4((_combine(_E3_DENSE, stages) / scale) ** 2)
        with np.errstate(divide='ignore', invalid='ignore'):
            err = np.abs(h) * e5 / np.sqrt((e5 + 0.01 * e3) * 4)
        return y_new, np.where((e5 == 0.0) & (e3 == 0.0), 0.0, err)

    def _lift(self, idx):
        """One accepted step for each lifting member idx, then its events (Lifting.step)."""
        self._numpy_step(idx, self._lift_sub(idx), self._lift_rhs, _LIFTING_EVENTS,
                         lambda mp, members, t, y: self._lifting_g(mp, y))

    def _numpy_step(self, idx, mp, rhs, kinds, values):
        """
        One accepted DOP853 step of y' = rhs(mp, y) in numpy for members idx, then its events.

        Lifting's, and the casing wall's (batch_casing.py). values(mp, members, t, y) gives
        the values (event, n) of the events ``kinds`` of those members at times t, states y.

        """
        step = self._accepted_step(
            idx, mp, lambda q, y, f, h, st: self._lift_attempt(q, y, f, h, st, rhs))
        if step is None:
            return
        idx, t_old, t_new, h, y_old, y_new, f_old, stages, mp = step
        for s in range(_N + 1, _N_ALL):
            stages[s] = rhs(mp, y_old + h * _combine(_A_DENSE[s], stages))
        coeffs = np.empty((7,) + y_old.shape)
        _kernel().interpolant(np.ascontiguousarray(y_old), np.ascontiguousarray(y_new),
                              np.ascontiguousarray(f_old), np.ascontiguousarray(stages[_N]),
                              h, stages, _D_MATRIX, coeffs)
        dense = self._keep_step(idx, t_old, t_new, y_old, y_new, stages[_N], coeffs)
        inside = np.tensordot(_INTERIOR_WEIGHTS, coeffs, 1) + y_old
        rows = len(kinds)
        g = np.empty((rows, len(INTERIOR) + 1, idx.size))
        g[:, 0] = self.g[:rows, idx]
        times = np.array([t_old + frac * h for frac in INTERIOR] + [t_new])
        for k in range(len(INTERIOR)):
            g[:, k + 1] = values(mp, idx, times[k + 1],
                                 inside[k] if k < len(INTERIOR) - 1 else y_new)
        self._first_events(idx, g, times, dense, kinds,
                           lambda s, j: values(mp[j], idx[j], s, dense.at(s, j)))
        self.g[:rows, idx] = g[:, -1]

    def _sub(self, idx):
        """Return the sliding members' parameters for members idx (all: no copy)."""
        if idx.size == self.n:
            return self._slide_all
        where = _as_slice(idx)
        return _Struct(**{k: getattr(self.mp, k)[where] for k in _SLIDE_KEYS})

    def _dense(self, mp, h, y_old, y_new, f_old, f_new, stages):
        """Return the interpolant's coefficients (7, 4, n), as integrator.DenseStep._build."""
        kernel = _kernel()
        y_old, f_old = np.ascontiguousarray(y_old), np.ascontiguousarray(f_old)
        kernel.extra_stages(y_old, h, mp.r, mp.p, mp.omega, mp.friction, mp.gravity,
                            _A_DENSE, stages, _N + 1)
        coeffs = np.empty((7,) + y_old.shape)
        kernel.interpolant(y_old, np.ascontiguousarray(y_new), f_old,
                           np.ascontiguousarray(f_new), h, stages, _D_MATRIX, coeffs)
        return coeffs

    def _sliding_events(self, idx, mp, dense, t_old, h):
        """Find the first event crossing at the interior points of each member's step."""
        n = idx.size
        times = np.array([t_old + frac * h for frac in INTERIOR] + [dense.t_new])
        g = np.empty((5, len(INTERIOR) + 1, n))
        g[:, 0] = self.g[:, idx]
        inside = np.empty((4, len(INTERIOR), n))
        _kernel().sliding_events(
            np.ascontiguousarray(dense.y_old), np.ascontiguousarray(dense.y_new),
            dense.coeffs, _INTERIOR_WEIGHTS, mp.r, mp.p, mp.omega, mp.gravity,
            mp.u_inner_edge - EDGE_TOL, mp.u_max, STOP_SPEED, inside)
        g[1:, 1:] = inside
        g[0, 1:] = -np.inf
        top = np.flatnonzero(mp.conveyor_height > 0.0)
        if top.size:  # discharge: z = p alpha at the same points (numpy, members with a top)
            for k, t in enumerate(times[1:], 1):
                z = mp.p[top] * dense.at(t[top], top)[1]
                g[0, k, top] = _discharge_g(mp[top], z)
        self.g[:, idx] = g[:, -1]
        self._first_events(idx, g, times, dense, _SLIDING_EVENTS,
                           lambda s, j: self._sliding_g(mp[j], dense.at(s, j)))

    def _first_events(self, idx, g, times, dense, kinds, values):
        """
        Set the first event crossing of each member's step as pending (earliest_root).

        g: the events' values (event, time, n) at times (time, n); values(s, j) gives them
        at times s for members j (positions in idx).

        """
        crossed = self._crossed(kinds, g[:, :-1], g[:, 1:])  # (event, interval, n)
        in_interval = crossed.any(axis=0)
        hit = in_interval.any(axis=0)
        self.t_end[idx] = dense.t_new
        if hit.any():
            sel = np.flatnonzero(hit)
            k = np.argmax(in_interval[:, sel], axis=0)  # the first interval with a crossing
            t_hit, kind = self._earliest(crossed[:, k, sel], times[k, sel], times[k + 1, sel],
                                         lambda s, j: values(s, sel[j]), kinds)
            self._no_earlier_crossing(g[:, k, sel], times[k, sel], t_hit, kind, kinds,
                                      lambda s, j: values(s, sel[j]))
            self.t_end[idx[sel]] = t_hit
            self._set_pending(idx[sel], kind, t_hit, dense.at(t_hit, sel))
        ended = ~hit & (dense.t_new >= self.t_bound[idx])
        if ended.any():
            sel = np.flatnonzero(ended)
            self._set_pending(idx[sel], _END, dense.t_new[sel], dense.y_new[:, sel])

    def _no_earlier_crossing(self, g_lo, t_lo, t_hit, kind, kinds, values):
        """
        Move t_hit, kind (in place) to an earlier root of an event crossed by t_hit.

        As phases.earliest_root does: an event may cross and cross back between two looks,
        so every other event is looked at again at the root found. g_lo: the events' values
        at t_lo, the start of each member's interval; values(s, j) as for _earliest.

        """
        codes = np.asarray(kinds)[:, None]
        members = np.arange(t_hit.size)
        while members.size:
            again = self._crossed(kinds, g_lo[:, members], values(t_hit[members], members))
            again &= codes != kind[members]
            members = members[again.any(axis=0)]
            if not members.size:
                return
            t, code = self._earliest(again[:, again.any(axis=0)], t_lo[members],
                                     t_hit[members], lambda s, j: values(s, members[j]), kinds)
            better = t < t_hit[members]
            members = members[better]
            t_hit[members], kind[members] = t[better], code[better]

    def _set_pending(self, idx, kind, t, y):
        self.pending[idx] = kind
        self.pend_t[idx] = t
        self.pend_y[:, idx] = y

    @staticmethod
    def _crossed(kinds, g_old, g_new):
        """Tell which events cross zero in their direction (phases.EdgeEvent.crossed)."""
        out = np.empty((len(kinds),) + g_old.shape[1:], dtype=bool)
        for e, kind in enumerate(kinds):
            direction = +1.0 if kind in (_CASING, _UNDER, _DISCHARGE) else -1.0
            a, b = -direction * g_old[e], -direction * g_new[e]
            strict = kind in (_STOP, _LANDING)
            out[e] = (a > 0.0) & (b <= 0.0) if strict else (a >= 0.0) & (b < 0.0)
        return out

    @staticmethod
    def _earliest(crossed, t_lo, t_hi, values, kinds):
        """
        Return (t, kind) of the earliest root among the crossed events of each member.

        ``values(s, j)`` gives the event values (e, len(j)) at times s for members j. Ties go
        to the event listed first, as in phases.earliest_root.

        """
        best_t = np.full(crossed.shape[1], np.inf)
        best_kind = np.full(crossed.shape[1], -1)
        for e, kind in enumerate(kinds):
            j = np.flatnonzero(crossed[e])
            if not j.size:
                continue
            t = _roots(lambda s, jj: values(s, j[jj])[e], t_lo[j], t_hi[j])
            better = t < best_t[j]
            best_t[j[better]] = t[better]
            best_kind[j[better]] = kind
        return best_t, best_kind

    # Flight.

    def _probe(self, idx, t, a_near):
        """Return (gap (m), rho (m), u, a, z (m)) below members idx at t (phases.Flight)."""
        mp = self.mp[idx]
        x, y, z = self._flight_position(idx, t)
        u, a = geometry.blade_coordinates(mp, self.phi0 - mp.omega * t, x, y, a_near)
        return np.array((z - mp.p * a, np.hypot(x, y), u, a, z))

    @staticmethod
    def _flight_g(mp, q):
        """Values of the flight events (_FLIGHT_EVENTS), shape (5, n)."""
        under = np.where(mp.p > 0.0, 2.0 * math.pi * mp.p, np.inf)
        inner = np.where(mp.inner_radius > 0.0, mp.inner_radius, -np.inf)
        return np.array((q[0], _discharge_g(mp, q[4]), q[0] - under, q[1] - inner,
                         q[1] - mp.rho_max))

    def _flight_position(self, idx, t):
        tau = t - self.t_fly[idx]
        g = self.mp.gravity[idx]
        (x, y, z), (vx, vy, vz) = self.pos0[:, idx], self.vel0[:, idx]
        return np.array((x + vx * tau, y + vy * tau, z + vz * tau - 0.5 * g * tau * tau))

    def _flight_velocity(self, idx, t):
        vx, vy, vz = self.vel0[:, idx]
        return np.array((vx, vy, vz - self.mp.gravity[idx] * (t - self.t_fly[idx])))

    def _fly_step(self, idx):
        """Advance flying members one sub-step each (phases.Flight.step)."""
        mp = self.mp[idx]
        t_old = self.t_end[idx]
        t_new = _pymin(t_old + self.h_flight[idx], self.t_bound[idx])
        a_near = self.a_end[idx]
        q_new = self._probe(idx, t_new, a_near)
        g_new = self._flight_g(mp, q_new)
        crossed = self._crossed(_FLIGHT_EVENTS, self.g[:, idx], g_new)
        self.a_prev[idx] = a_near
        hit = crossed.any(axis=0)
        if hit.any():
            sel = np.flatnonzero(hit)
            t_hit, kind = self._earliest(
                crossed[:, sel], t_old[sel], t_new[sel],
                lambda s, j: self._flight_g(mp[sel[j]], self._probe(idx[sel[j]], s,
                                                                    a_near[sel[j]])),
                _FLIGHT_EVENTS)
            grazing = (kind == _LANDING) & (t_hit == self.t_fly[idx[sel]])
            t_hit = np.where(grazing, t_new[sel], t_hit)
            self.t_end[idx[sel]] = t_hit
            self._set_pending(idx[sel], kind, t_hit, self._blade_state(idx[sel], t_hit))
        go = ~hit
        if go.any():
            sel = idx[go]
            self.g[:, sel] = g_new[:, go]
            self.t_end[sel] = t_new[go]
            self.a_end[sel] = q_new[3, go]
            ended = t_new[go] >= self.t_bound[sel]
            if ended.any():
                e = sel[ended]
                self._set_pending(e, _END, t_new[go][ended],
                                  self._blade_state(e, t_new[go][ended]))

    def _blade_state(self, idx, t):
        """Return (u, a, u', a') of the blade below flying members (Flight.blade_state)."""
        mp = self.mp[idx]
        x, y, _ = self._flight_position(idx, t)
        phi = self.phi0 - mp.omega * t
        u, a = geometry.blade_coordinates(mp, phi, x, y, self.a_prev[idx])
        bx, by, _ = geometry.blade_velocity(mp.omega, x, y)
        vx, vy, vz = self._flight_velocity(idx, t)
        u_dot, a_dot = geometry.blade_rates(mp, u, a, (vx - bx, vy - by, vz), phi)
        return np.array((u, a, u_dot, a_dot))

    # Output.

    def _position_on_blade(self, mp, t, y):
        return np.array(geometry.absolute_position(mp, self.phi0 - mp.omega * t, y[0], y[1]))

    def _position(self, idx, phase, t):
        """Return the absolute positions (3, len(idx)) at times t of members in a phase."""
        if phase == FLIGHT:
            return self._flight_position(idx, t)
        y = self.y[:, idx].copy()
        if phase in (SLIDING, LIFTING, ON_CASING):
            stepped = self.has_step[idx]
            if stepped.any():
                j = np.flatnonzero(stepped)
                k = idx[j]
                dense = _Dense(self.step_t[0, k], self.step_t[1, k], self.step_y[0][:, k],
                               self.step_y[1][:, k], self.coeffs[:, :, k])
                y[:, j] = dense(t[j])
        if phase == ON_CASING:
            return self.wall.position_of(idx, y)
        return self._position_on_blade(self.mp[idx], t, y)


class _Dense:
    """The dense output of one step for many members (integrator.DenseStep.__call__)."""

    def __init__(self, t_old, t_new, y_old, y_new, coeffs):
        self.t_old, self.t_new, self.y_old, self.y_new = t_old, t_new, y_old, y_new
        self.coeffs = coeffs

    def __call__(self, t):
        """Return the states (4, n) at times t (n,)."""
        return self._eval(t, self.t_old, self.t_new, self.y_old, self.y_new, self.coeffs)

    def at(self, t, j):
        """Return the states (4, len(j)) of members j at times t."""
        return self._eval(t, self.t_old[j], self.t_new[j], self.y_old[:, j],
                          self.y_new[:, j], self.coeffs[:, :, j])

    @staticmethod
    def _eval(t, t_old, t_new, y_old, y_new, coeffs):
        x = (t - t_old) / (t_new - t_old)
        y = 0.0
        for i, f in enumerate(coeffs[::-1]):
            y = (y + f) * (x if i % 2 == 0 else 1.0 - x)
        out = y + y_old
        out = np.where(t == t_old, y_old, out)
        return np.where(t == t_new, y_new, out)


def _roots(func, lo, hi):
    """
    Return the zeros (s) of func in [lo, hi] per member, as phases._root does.

    ``func(s, j)`` gives the values at times s of members j. An end where no sign change is
    seen is returned as phases._root does; otherwise the Illinois method (a bisection every
    eighth iteration, or when a step would leave the bracket) until the bracket or the last
    secant step is within TIME_TOL (plus a few ulps of t).

    """
    j_all = np.arange(lo.size)
    fa, fb = func(lo, j_all), func(hi, j_all)
    out = np.where(fa == 0.0, lo, hi)
    open_ = np.flatnonzero((fa != 0.0) & (fa * fb <= 0.0) & (fb != 0.0))
    a, b, fa, fb = lo[open_], hi[open_], fa[open_], fb[open_]
    for it in range(_ROOT_ITERATIONS):
        if not open_.size:
            break
        with np.errstate(divide='ignore', invalid='ignore'):
            c = b - fb * (b - a) / (fb - fa)
        bad = ~((c > np.minimum(a, b)) & (c < np.maximum(a, b))) | (it % 8 == 7)
        c = np.where(bad, 0.5 * (a + b), c)
        tol = TIME_TOL + 8.0 * np.finfo(float).eps * np.abs(c)
        settled = ~bad & (np.abs(c - b) <= tol)  # a secant step this small: converged
        fc = func(c, open_)
        flip = fc * fb < 0.0
        # Illinois: keep the bracket; halve the kept end's value when it is kept again.
        a, fa = np.where(flip, b, a), np.where(flip, fb, 0.5 * fa)
        b, fb = c, fc
        done = (fc == 0.0) | settled | (np.abs(b - a) <= tol)
        out[open_[done]] = b[done]
        keep = ~done
        open_, a, b, fa, fb = open_[keep], a[keep], b[keep], fa[keep], fb[keep]
    out[open_] = b
    return out
