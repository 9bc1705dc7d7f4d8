"""
The one table of helicoid_sim's parameters: the model's, the node's and the standard ROS ones.

Each row gives a name, a type, a default, a unit, a range or choices, a meaning, where it
applies and what a change does while the node runs. Everything else reads this table. The
core's frozen dataclasses take their defaults and checks from it (core/params.py), the node
declares its parameters from it (ros/rclpy_parameters.py), the params-file reader checks names
and types against it (files.py), and ``helicoid-sim params --markdown`` renders it as
docs/parameters.md.

Every value is SI (m, s, rad, kg, N) except ``helix_angle_deg``, whose unit is in its name.
This module imports the standard library only.

"""

from dataclasses import dataclass, field
import math
import re
from typing import Any, Callable, Optional, Tuple


class ParameterError(ValueError):
    """
    A parameter value, or a combination of values, that the model cannot use.

    The message names the parameter and the problem, in one line.

    """


# Where a parameter applies.
MODEL = 'model'
"""The physics core's: the node and every offline command take it."""
NODE = 'node'
"""The ROS node's own: the offline commands accept it in a params file and ignore it."""
ROS = 'ros'
"""A standard parameter of every rclpy node, declared by rclpy; a params file may set it."""

# What a change does while the node runs.
LIVE = 'live'
"""The change applies at once; the particle carries on where it is."""
RESTART = 'restart'
"""The change alters the blade or the start: the particle restarts from its start."""
READ_ONLY = 'read_only'
"""Fixed at start-up (``--ros-args -p`` or a params file)."""

NODE_NAME = 'helicoid_sim'
"""The node's name: its parameter services and its params-file section."""

HELICOID_TYPES = ('closed', 'open')
ON_END_CHOICES = ('hold', 'restart')

_FRAME_ID = re.compile(r'[A-Za-z0-9_]+(/[A-Za-z0-9_]+)*')


def check_frame_id(frame_id: str) -> None:
    """
    Raise ParameterError unless frame_id is a frame name tf2 and RViz take.

    Name tokens of letters, digits and ``_`` joined by single ``/``, without the leading
    ``/`` that tf2 strips (and warns about). An empty frame_id would send every message with
    no frame, which RViz drops.

    """
    if not isinstance(frame_id, str) or _FRAME_ID.fullmatch(frame_id) is None:
        raise ParameterError(f'frame_id must be a frame name (letters, digits and _, joined by '
                             f"single '/', no leading '/'), got {frame_id!r}")


@dataclass(frozen=True)
class ParameterSpec:
    """
    One parameter: its name, type, default, meaning, unit, range, change and place.

    ``low`` and ``high`` bound a number (both or neither); ``choices`` lists a string's
    values; ``check`` is a rule beyond those, raising ParameterError. ``change`` is LIVE,
    RESTART or READ_ONLY; ``applies`` is MODEL, NODE or ROS.

    """

    name: str
    type: type  # noqa: A003 (the parameter's type, as in ROS)
    default: Any
    description: str
    unit: str = ''
    low: Optional[float] = None
    high: Optional[float] = None
    change: str = RESTART
    applies: str = MODEL
    choices: Tuple[str, ...] = ()
    check: Optional[Callable[[Any], None]] = field(default=None, compare=False)

    @property
    def live(self) -> bool:
        """Tell whether a change applies at once, the particle carrying on."""
        return self.change == LIVE

    @property
    def read_only(self) -> bool:
        """Tell whether the parameter is fixed at start-up."""
        return self.change == READ_ONLY


def _model(name, kind, default, description, unit='', low=None, high=None, change=RESTART,
           choices=()):
    return ParameterSpec(name, kind, default, description, unit, low, high, change, MODEL,
                         choices)


def _node(name, kind, default, description, unit='', low=None, high=None, change=LIVE,
          choices=(), check=None):
    return ParameterSpec(name, kind, default, description, unit, low, high, change, NODE,
                         choices, check)


TABLE = (
    _model('helicoid_type', str, 'closed',
           'closed: the blade reaches the axis (eq. 1 with r = 0), inner_radius is the '
           'shaft; open: a hole of radius inner_radius around the axis',
           choices=HELICOID_TYPES),
    _model('inner_radius', float, 0.03,
           'shaft radius (closed) or hole radius r (open)', 'm', 0.0, 10.0),
    _model('outer_radius', float, 0.1,
           'outer radius R of the blade, where the casing is', 'm', 1e-6, 10.0),
    _model('helix_angle_deg', float, 15.0,
           'helix (lift) angle beta of the outer edge, at R', 'deg', 0.0, 89.9),
    _model('axis_tilt_deg', float, 0.0,
           "tilt gamma of the screw's axis from the vertical, in the x-z plane of "
           'frame_id: the axis points along (sin gamma, 0, cos gamma); 0 is a vertical '
           'screw, 90 a horizontal one (docs/model.md §11). Above 0 the node runs one '
           'particle (particles 1)', 'deg', 0.0, 90.0),
    _model('omega', float, 10.0,
           'angular speed of the blade (turning clockwise seen from above, which lifts)',
           'rad/s', -1000.0, 1000.0, LIVE),
    _model('omega_accel_limit', float, 0.0,
           'largest angular acceleration of the blade when omega changes (the motor '
           'ramps the actual speed to the target omega); 0 means at once',
           'rad/s^2', 0.0, 1e6, LIVE),
    _model('friction', float, 0.3,
           'coefficient of sliding friction f between particle and blade', '',
           0.0, 10.0, LIVE),
    _model('static_friction', float, -1.0,
           'coefficient of static friction; -1 (any negative) means equal to friction',
           '', -1.0, 10.0, LIVE),
    _model('mass', float, 1.0,
           'mass of the particle (scales the forces, not the motion)', 'kg',
           1e-12, 1e6, LIVE),
    _model('gravity', float, 9.81,
           'gravitational acceleration, downwards along -z', 'm/s^2', 0.0, 100.0, LIVE),
    _model('start_radius', float, 0.03,
           'distance of the start point from the axis', 'm', 0.0, 10.0),
    _model('start_angle', float, 0.0,
           'start angle alpha of the generatrix (eq. 1)', 'rad', -1000.0, 1000.0),
    _model('start_u_dot', float, 0.0,
           'start speed along the generatrix, relative to the blade', 'm/s', -100.0, 100.0),
    _model('start_alpha_dot', float, 0.0,
           'start rate of alpha, relative to the blade', 'rad/s', -1000.0, 1000.0),
    _model('casing', bool, True,
           'true: a fixed cylinder at R; the particle reaching it slides on blade and '
           'casing at once (stage 2); false: the blade runs on past R without bound '
           '(the paper, Fig. 5)'),
    _model('casing_friction', float, -1.0,
           'coefficient of sliding friction f2 between particle and casing; -1 (any '
           'negative) means equal to friction', '', -1.0, 10.0, LIVE),
    _model('conveyor_height', float, 0.0,
           "height z of the discharge at the top, along the screw's axis (the "
           'absolute height of a vertical screw): reaching it ends the run (phase '
           'discharged); 0 means no top', 'm', 0.0, 1e6),
    _model('end_time', float, 0.0,
           'the run ends this long after the start or the last restart (phase ended; '
           'it then stays ended until a reset); 0 means no end', 's', 0.0, 1e9, LIVE),
    _model('bulk_density', float, 750.0,
           'bulk density of the grain in the screw, for the throughput (not the '
           'motion); wheat is about 750', 'kg/m^3', 1e-3, 2e4, LIVE),
    _model('fill_factor', float, 0.3,
           'share of the annulus between shaft and casing that the grain fills, for '
           'the throughput (not the motion)', '', 0.0, 1.0, LIVE),
    _model('shaft_diameter', float, -1.0,
           'diameter of the shaft, the inner edge of the conveyed annulus, for the '
           'throughput (not the motion); -1 (any negative) means 2 inner_radius',
           'm', -1.0, 20.0, LIVE),
    _model('rtol', float, 1e-10,
           'relative tolerance of the integrator', '', 1e-14, 1e-3, LIVE),
    _model('atol', float, 1e-12,
           'absolute tolerance of the integrator (m, rad, m/s, rad/s)', '', 1e-16, 1e-3, LIVE),
    _node('rate_hz', float, 100.0,
          'rate of the simulation timer; every topic is published once per tick',
          'Hz', 1.0, 10000.0, READ_ONLY),
    _node('real_time_factor', float, 1.0,
          'simulated seconds per wall-clock second; 0 stands time still', '', 0.0, 100.0),
    _node('frame_id', str, 'world',
          "frame_id of every published message (set RViz's Fixed Frame to it)",
          change=READ_ONLY, check=check_frame_id),
    _node('on_end', str, 'hold',
          'when a terminal event ends the run: hold keeps publishing the final '
          'state; restart starts the particle again from its start', choices=ON_END_CHOICES),
    _node('particles', int, 1,
          'number of grains: particle 0 is the one of the single-particle topics, '
          'all of them are on cloud; the others are fed at the inner edge at random '
          'start angles and fed again when their run ends', '', 1, 100000, READ_ONLY),
    _node('publish_clock', bool, True,
          'publish the simulated time on /clock (rosgraph_msgs/Clock), as simulators '
          'do; give other nodes use_sim_time:=true to follow it', change=READ_ONLY),
    _node('path_length', int, 500,
          'most poses in the path topic (nav_msgs/Path): the recent trajectory',
          'poses', 1, 100000),
    _node('path_rate_hz', float, 10.0,
          'how often path is published, per simulated second (every state joins it)',
          'Hz', 0.1, 1000.0),
    _node('markers_rate_hz', float, 1.0,
          'how often markers (RViz: blade mesh, casing, shaft or hole, particle) is '
          'published, per simulated second; also at once when the blade changes',
          'Hz', 0.1, 100.0),
    _node('blade_turns', float, 2.0,
          'turns of the blade drawn in markers, centred on the start angle',
          'turns', 0.25, 10.0),
    ParameterSpec('use_sim_time', bool, False,
                  'standard ROS parameter: take time from /clock', change=LIVE, applies=ROS),
    ParameterSpec('start_type_description_service', bool, True,
                  'standard ROS parameter of every Jazzy node', change=READ_ONLY, applies=ROS),
)
"""Every parameter, the model's first, then the node's, then rclpy's standard ones."""

ALL_SPECS = {spec.name: spec for spec in TABLE}
PARAMETERS = tuple(spec for spec in TABLE if spec.applies == MODEL)
"""The model's parameters: what the core, the node and every offline command take."""
SPECS = {spec.name: spec for spec in PARAMETERS}
NODE_PARAMETERS = tuple(spec for spec in TABLE if spec.applies == NODE)
"""The node's own parameters, which it declares beside the model's."""
ROS_PARAMETERS = tuple(spec for spec in TABLE if spec.applies == ROS)
"""The standard parameters rclpy declares on every node."""
DEFAULTS = {spec.name: spec.default for spec in TABLE}
"""Every parameter's default, by name."""


def coerce(name: str, value: Any) -> Any:
    """
    Return ``value`` converted to the type of model parameter ``name``, or raise ParameterError.

    Integers are accepted where a float is expected (``3`` for ``3.0``); booleans are not
    numbers here, and strings are not converted to numbers.

    """
    spec = SPECS.get(name)
    if spec is None:
        raise ParameterError(f'unknown parameter {name!r}; known: {", ".join(SPECS)}')
    return as_type(spec, value)


def checked(spec: ParameterSpec, value: Any) -> Any:
    """Return ``value`` converted to the spec's type and checked: range, choices, rule."""
    value = as_type(spec, value)
    if spec.type is float and not math.isfinite(value):
        raise ParameterError(f'{spec.name} must be finite, got {value}')
    if spec.type in (int, float) and spec.low is not None and not (
            spec.low <= value <= spec.high):
        raise ParameterError(
            f'{spec.name} = {value} is outside [{spec.low}, {spec.high}] {spec.unit}'.strip())
    if spec.choices and value not in spec.choices:
        raise ParameterError(
            f'{spec.name} must be one of {", ".join(spec.choices)}, got {value!r}')
    if spec.check is not None:
        spec.check(value)
    return value


def as_type(spec: ParameterSpec, value: Any) -> Any:
    """Return ``value`` converted to the spec's type (an int for a float), or raise."""
    if spec.type is int and (isinstance(value, bool) or not isinstance(value, int)):
        raise ParameterError(f'{spec.name} must be an integer, got {value!r}')
    if spec.type is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParameterError(f'{spec.name} must be a number, got {value!r}')
        return float(value)
    if not isinstance(value, spec.type):
        raise ParameterError(
            f'{spec.name} must be a {spec.type.__name__}, got {type(value).__name__} {value!r}')
    return value
