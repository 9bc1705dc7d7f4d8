"""
The engine's data: one member's rows of float64, and the integer codes stored in them.

Each row is declared as a list of fields (name, width, unit, meaning). The offsets are derived
from that list, in a namespace per row: ``P`` (parameters), ``S`` (state), ``Q`` (a snapshot),
``E`` (an event record), ``TOP`` (a top of a chain). ``S.TAU`` is the offset of the state's
field ``tau``; a field of width 4 spans ``S.Y`` to ``S.Y + 4``. Each set of codes is a
namespace too, made from one list of names: ``PHASE`` (from results.py), ``EV`` (the
logged events, from results.py) and ``AUX`` (an event's variant). The pending events are
declared in events.py, the engine's operations and return codes in engine.py.

The namespaces are named tuples of plain ints: numba reads a global named tuple as a
constant and folds ``S.TAU`` to 3, as it folds an int global. docs/engine.md describes the
rows and the codes; test/core/test_engine_doc.py checks it against these lists.

"""

from collections import namedtuple
from typing import Sequence

from .results import EVENT_TYPES, MOVING_PHASES, TERMINAL_PHASES

Field = namedtuple('Field', 'name width unit meaning')
Field.__doc__ = 'One field of a row: its name, width (floats), unit and meaning.'


def offsets(kind: str, fields: Sequence[Field]):
    """Return a named tuple of the fields' offsets in a row, by upper-case name."""
    starts, at = [], 0
    for field in fields:
        starts.append(at)
        at += field.width
    return namedtuple(kind, [field.name.upper() for field in fields])(*starts)


def width(fields: Sequence[Field]) -> int:
    """Return the width of a row of fields (floats)."""
    return sum(field.width for field in fields)


def codes(kind: str, names: Sequence[str]):
    """Return a named tuple of the codes 0, 1, ... of names, by upper-case name."""
    return namedtuple(kind, [name.upper() for name in names])(*range(len(names)))


# The phases, by code: the moving ones first. A finished member keeps its last moving phase
# (whose rules give the forces of its held sample) and a terminal one.
PHASE_NAMES = MOVING_PHASES + TERMINAL_PHASES
PHASE = codes('Phase', PHASE_NAMES)
NOT_FINISHED = -1.0  # the terminal phase of a member still moving

# The events of the log, by code: results.EVENT_TYPES but the restart, which the Simulator
# logs itself.
EVENT_NAMES = tuple(name for name in EVENT_TYPES if name != 'restart')
EV = codes('Event', EVENT_NAMES)
# An event's variant: which text output.event_detail gives it.
AUX = codes('Aux', ('none', 'onto_wall', 'on_edge', 'underflow', 'painleve', 'on_wall',
                    'edge_arrives'))

# The parameters of one member, in row order: members.Members has an array of each.
PARAM_FIELDS = (
    Field('r', 1, 'm', 'the offset r of the generatrix from the axis, eq. (1); 0: closed'),
    Field('p', 1, 'm/rad', "the screw's parameter p = R tan(beta)"),
    Field('inner_radius', 1, 'm', 'the shaft radius (closed) or the hole radius (open)'),
    Field('outer_radius', 1, 'm', "the blade's outer radius R"),
    Field('u_inner_edge', 1, 'm', 'u at the inner edge'),
    Field('u_max', 1, 'm', 'u at the casing (inf without a casing)'),
    Field('rho_max', 1, 'm', 'the casing radius (inf without a casing)'),
    Field('closed', 1, '', '1 for a closed blade, 0 for an open one'),
    Field('conveyor_height', 1, 'm', 'the top, where a grain is discharged (0: none)'),
    Field('friction', 1, '', 'the blade friction coefficient f'),
    Field('f_static', 1, '', 'the static friction coefficient'),
    Field('f_casing', 1, '', 'the casing friction coefficient'),
    Field('gravity', 1, 'm/s^2', 'the acceleration of gravity'),
    Field('mass', 1, 'kg', "the particle's mass"),
    Field('omega', 1, 'rad/s', "the blade's target speed"),
    Field('omega_accel_limit', 1, 'rad/s^2', 'the ramp toward the target (0: at once)'),
    Field('end_time', 1, 's', "the run's length (0: none)"),
    Field('rtol', 1, '', "the solver's relative tolerance"),
    Field('atol', 1, '', "the solver's absolute tolerance"),
    Field('u0', 1, 'm', 'the start u'),
    Field('a0', 1, 'rad', 'the start alpha'),
    Field('ud0', 1, 'm/s', "the start u'"),
    Field('ad0', 1, 'rad/s', "the start alpha'"),
    Field('z0', 1, 'm', 'the start height p a0: lift is counted from it'),
    Field('tilt', 1, 'rad', "the tilt of the screw's axis from the vertical (model.md §11)"),
    Field('g_axial', 1, 'm/s^2', "gravity's part along the axis, g cos(tilt), along -z"),
    Field('g_cross', 1, 'm/s^2', "gravity's part across the axis, g sin(tilt), along +x"),
)
PARAMS = tuple(field.name for field in PARAM_FIELDS)
P = offsets('Param', PARAM_FIELDS)
PARAM_WIDTH = width(PARAM_FIELDS)

# A snapshot: the state of a member at one time, what output.py turns into samples. Off the
# blade (a flight, the wall alone) u, a, u', a' are those of the sheet below.
SNAP_FIELDS = (
    Field('t', 1, 's', 'the absolute time'),
    Field('phase', 1, '', 'the moving phase, a PHASE code: its rules give the forces'),
    Field('term', 1, '', 'the terminal phase, a PHASE code, or NOT_FINISHED'),
    Field('u', 1, 'm', 'the blade coordinate u'),
    Field('a', 1, 'rad', 'the blade coordinate alpha'),
    Field('ud', 1, 'm/s', "u'"),
    Field('ad', 1, 'rad/s', "alpha'"),
    Field('x', 1, 'm', 'the absolute position x'),
    Field('y', 1, 'm', 'the absolute position y'),
    Field('z', 1, 'm', 'the absolute position z'),
    Field('vx', 1, 'm/s', 'the absolute velocity x'),
    Field('vy', 1, 'm/s', 'the absolute velocity y'),
    Field('vz', 1, 'm/s', 'the absolute velocity z'),
    Field('phi', 1, 'rad', 'the blade angle'),
    Field('omega', 1, 'rad/s', "the blade's speed"),
    Field('s1', 1, '', "on the edge: the sign of alpha' that the blade friction opposes"),
    Field('omega_dot', 1, 'rad/s^2', "the blade's angular acceleration"),
    Field('x0', 1, 'm', "the x of the run's start point, in the screw's frame"),
)
Q = offsets('Snapshot', SNAP_FIELDS)
SNAP_WIDTH = width(SNAP_FIELDS)

# An event record: what happened, then the snapshot just after it (its time is the event's).
EVENT_FIELDS = (
    Field('code', 1, '', 'the event, an EV code'),
    Field('lost', 1, 'J', 'the kinetic energy an impact took'),
    Field('aux', 1, '', 'its variant, an AUX code'),
    Field('value', 1, '', 'a number its text quotes (the step floor of an underflow, s)'),
    Field('snap', SNAP_WIDTH, '', 'the snapshot just after it'),
)
E = offsets('EventRecord', EVENT_FIELDS)
EVENT_WIDTH = width(EVENT_FIELDS)

N_EVENTS = 5  # the events of one phase, at most (events.TABLE)
# The state of a member. Time in a segment is tau = t - T0, from the segment's start. The
# blade angle is phi = PHI0 - OMEGA tau - OMEGA_DOT tau^2 / 2 while the speed ramps (tau <
# RAMP_TAU); then it turns at TARGET (ramp.profile). The solver's state y is (u, alpha, u',
# alpha') in m, rad, m/s, rad/s; on the casing wall alone it is (psi, z, psi', z').
STATE_FIELDS = (
    Field('phase', 1, '', 'the moving phase, a PHASE code'),
    Field('term', 1, '', 'the terminal phase, a PHASE code, or NOT_FINISHED'),
    Field('t0', 1, 's', "the segment's start, absolute"),
    Field('tau', 1, 's', 'how far the segment has got, from T0; at a pending event, its time'),
    Field('tau_bound', 1, 's', "the segment's bound, from T0: the ramp's end or the run's"),
    Field('t_run', 1, 's', "the run's last start, absolute"),
    Field('t_bound', 1, 's', "the run's end, absolute (inf: none)"),
    Field('phi0', 1, 'rad', 'the blade angle at T0, within [-pi, pi]'),
    Field('omega', 1, 'rad/s', "the blade's speed at T0"),
    Field('s1', 1, '', "on the edge: the sign of alpha' that the blade friction opposes"),
    Field('y', 4, 'y', "the solver's state at the end of its last step"),
    Field('f', 4, 'y/s', 'its derivative'),
    Field('h', 1, 's', 'the next step size'),
    Field('has_step', 1, '', '1 once a step was taken in the segment'),
    Field('tau_old', 1, 's', "the last step's start, from T0"),
    Field('tau_new', 1, 's', "the last step's end, from T0"),
    Field('y_old', 4, 'y', 'the state at TAU_OLD'),
    Field('coeffs', 28, 'y', "the last step's interpolant, 7 x 4 (dop853.evaluate)"),
    Field('g', N_EVENTS, '', "the values of the phase's events at the last look"),
    Field('pend', 1, '', 'the pending event, a PEND code, or NO_EVENT'),
    Field('pend_tau', 1, 's', 'its time, from T0'),
    Field('pend_y', 4, 'y', 'the state there'),
    Field('pos0', 3, 'm', 'in flight: the absolute position at T0'),
    Field('vel0', 3, 'm/s', 'in flight: the absolute velocity at T0'),
    Field('a_prev', 1, 'rad', "in flight: alpha of the sheet below at the sub-step's start"),
    Field('a_end', 1, 'rad', "in flight: alpha of the sheet below at the sub-step's end"),
    Field('h_flight', 1, 's', 'the sub-step in flight, or at rest while the blade ramps'),
    Field('turns', 1, '', 'on the wall alone: the turn count of the edge below'),
    Field('events', 1, '', 'the events written to the buffer since it was emptied'),
    Field('omega_dot', 1, 'rad/s^2', "the blade's angular acceleration in the segment's ramp"),
    Field('ramp_tau', 1, 's', 'when the ramp reaches its target, from T0 (0: no ramp)'),
    Field('target', 1, 'rad/s', "the blade's speed after the ramp"),
    Field('chain', 1, '', '1 + the row of the current top in the chain of tops (0: none)'),
    Field('x0', 1, 'm', "the x of the run's start point, in the screw's frame"),
    Field('held', SNAP_WIDTH, '', 'the held snapshot of a finished member (Q fields)'),
)
S = offsets('State', STATE_FIELDS)
STATE_WIDTH = width(STATE_FIELDS)

# A chain of tops: a member that stands for several grains (the node's cloud, stream.py) has
# one top per grain, each grain a screw image of the member. The tops are rows of an array,
# linked in the order the member meets them. The current one is the member's
# conveyor_height.
TOP_FIELDS = (
    Field('z', 1, 'm', "this grain's top, as the member's height"),
    Field('next', 1, '', 'the row of the next top (-1: the last, whose crossing ends the run)'),
    Field('t', 1, 's', 'when the member crossed it, absolute (NaN before)'),
)
TOP = offsets('Top', TOP_FIELDS)
TOP_WIDTH = width(TOP_FIELDS)
