"""
Parameters of a helicoid simulation: one table of names, and frozen dataclasses built from it.

The flat names in ``PARAMETERS`` are the ones a user types, in the CLI (``-p name:=value``), in
a params file (``helicoid_sim: ros__parameters: ...``) and as ROS parameters of the node. Every
value is SI (m, s, rad, kg, N) except ``helix_angle_deg``, whose unit is in its name.

"""

from dataclasses import dataclass, field, fields, replace
from functools import cached_property
import math
from typing import Any, Mapping, Optional, Tuple


class ParameterError(ValueError):
    """
    A parameter value, or a combination of values, that the model cannot use.

    The message names the parameter and the problem, in one line.

    """


HELICOID_TYPES = ('closed', 'open')
AXIS_TOL = 1e-9  # m: a closed blade without a shaft ends this close to its axis


@dataclass(frozen=True)
class ParameterSpec:
    """
    One user-facing parameter: its name, type, default, unit, range and meaning.

    ``live`` is True when a change applies to the running particle where it is; False when the
    change alters the blade or the start, so the particle restarts from its start.

    """

    name: str
    type: type  # noqa: A003 (the parameter's type, as in ROS)
    default: Any
    description: str
    unit: str = ''
    low: Optional[float] = None
    high: Optional[float] = None
    live: bool = False
    choices: Tuple[str, ...] = ()


PARAMETERS = (
    ParameterSpec('helicoid_type', str, 'closed',
                  'closed: the blade reaches the axis (eq. 1 with r = 0), inner_radius is the '
                  'shaft; open: a hole of radius inner_radius around the axis',
                  choices=HELICOID_TYPES),
    ParameterSpec('inner_radius', float, 0.03,
                  'shaft radius (closed) or hole radius r (open)', 'm', 0.0, 10.0),
    ParameterSpec('outer_radius', float, 0.1,
                  'outer radius R of the blade, where the casing is', 'm', 1e-6, 10.0),
    ParameterSpec('helix_angle_deg', float, 15.0,
                  'helix (lift) angle beta of the outer edge, at R', 'deg', 0.0, 89.9),
    ParameterSpec('axis_tilt_deg', float, 0.0,
                  "tilt gamma of the screw's axis from the vertical, in the x-z plane of "
                  'frame_id: the axis points along (sin gamma, 0, cos gamma); 0 is a vertical '
                  'screw, 90 a horizontal one (docs/model.md §11; above 0 it needs casing '
                  'false for now)', 'deg', 0.0, 90.0),
    ParameterSpec('omega', float, 10.0,
                  'angular speed of the blade (turning clockwise seen from above, which lifts)',
                  'rad/s', -1000.0, 1000.0, live=True),
    ParameterSpec('omega_accel_limit', float, 0.0,
                  'largest angular acceleration of the blade when omega changes (the motor '
                  'ramps the actual speed to the target omega); 0 means at once',
                  'rad/s^2', 0.0, 1e6, live=True),
    ParameterSpec('friction', float, 0.3,
                  'coefficient of sliding friction f between particle and blade', '',
                  0.0, 10.0, live=True),
    ParameterSpec('static_friction', float, -1.0,
                  'coefficient of static friction; -1 (any negative) means equal to friction',
                  '', -1.0, 10.0, live=True),
    ParameterSpec('mass', float, 1.0,
                  'mass of the particle (scales the forces, not the motion)', 'kg',
                  1e-12, 1e6, live=True),
    ParameterSpec('gravity', float, 9.81,
                  'gravitational acceleration, downwards along -z', 'm/s^2', 0.0, 100.0,
                  live=True),
    ParameterSpec('start_radius', float, 0.03,
                  'distance of the start point from the axis', 'm', 0.0, 10.0),
    ParameterSpec('start_angle', float, 0.0,
                  'start angle alpha of the generatrix (eq. 1)', 'rad', -1000.0, 1000.0),
    ParameterSpec('start_u_dot', float, 0.0,
                  'start speed along the generatrix, relative to the blade', 'm/s',
                  -100.0, 100.0),
    ParameterSpec('start_alpha_dot', float, 0.0,
                  'start rate of alpha, relative to the blade', 'rad/s', -1000.0, 1000.0),
    ParameterSpec('casing', bool, True,
                  'true: a fixed cylinder at R; the particle reaching it slides on blade and '
                  'casing at once (stage 2); false: the blade runs on past R without bound '
                  '(the paper, Fig. 5)'),
    ParameterSpec('casing_friction', float, -1.0,
                  'coefficient of sliding friction f2 between particle and casing; -1 (any '
                  'negative) means equal to friction', '', -1.0, 10.0, live=True),
    ParameterSpec('conveyor_height', float, 0.0,
                  "height z of the discharge at the top, along the screw's axis (the "
                  'absolute height of a vertical screw): reaching it ends the run (phase '
                  'discharged); 0 means no top', 'm', 0.0, 1e6),
    ParameterSpec('end_time', float, 0.0,
                  'the run ends this long after the start or the last restart (phase ended; '
                  'it then stays ended until a reset); 0 means no end',
                  's', 0.0, 1e9, live=True),
    ParameterSpec('bulk_density', float, 750.0,
                  'bulk density of the grain in the screw, for the throughput (not the '
                  'motion); wheat is about 750', 'kg/m^3', 1e-3, 2e4, live=True),
    ParameterSpec('fill_factor', float, 0.3,
                  'share of the annulus between shaft and casing that the grain fills, for '
                  'the throughput (not the motion)', '', 0.0, 1.0, live=True),
    ParameterSpec('shaft_diameter', float, -1.0,
                  'diameter of the shaft, the inner edge of the conveyed annulus, for the '
                  'throughput (not the motion); -1 (any negative) means 2 inner_radius',
                  'm', -1.0, 20.0, live=True),
    ParameterSpec('rtol', float, 1e-10,
                  'relative tolerance of the integrator', '', 1e-14, 1e-3, live=True),
    ParameterSpec('atol', float, 1e-12,
                  'absolute tolerance of the integrator (m, rad, m/s, rad/s)', '',
                  1e-16, 1e-3, live=True),
)

SPECS = {spec.name: spec for spec in PARAMETERS}


def coerce(name: str, value: Any) -> Any:
    """
    Return ``value`` converted to the type of parameter ``name``, or raise ParameterError.

    Integers are accepted where a float is expected (``3`` for ``3.0``); booleans are not
    numbers here, and strings are not converted to numbers.

    """
    spec = SPECS.get(name)
    if spec is None:
        raise ParameterError(f'unknown parameter {name!r}; known: {", ".join(SPECS)}')
    return _coerce(spec, value)


def checked(spec: ParameterSpec, value: Any) -> Any:
    """Return ``value`` converted to the spec's type and checked against its range or choices."""
    value = _coerce(spec, value)
    _check_range(spec, value)
    return value


def _coerce(spec: ParameterSpec, value: Any) -> Any:
    if spec.type is int and isinstance(value, bool):
        raise ParameterError(f'{spec.name} must be an integer, got {value!r}')
    if spec.type is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParameterError(f'{spec.name} must be a number, got {value!r}')
        return float(value)
    if not isinstance(value, spec.type):
        raise ParameterError(
            f'{spec.name} must be a {spec.type.__name__}, got {type(value).__name__} {value!r}')
    return value


def _check_range(spec: ParameterSpec, value: Any) -> None:
    if spec.type is float and not math.isfinite(value):
        raise ParameterError(f'{spec.name} must be finite, got {value}')
    if spec.type in (int, float) and ((spec.low is not None and value < spec.low) or (
            spec.high is not None and value > spec.high)):
        raise ParameterError(
            f'{spec.name} = {value} is outside [{spec.low}, {spec.high}] {spec.unit}'.strip())
    if spec.choices and value not in spec.choices:
        raise ParameterError(
            f'{spec.name} must be one of {", ".join(spec.choices)}, got {value!r}')


@dataclass(frozen=True)
class Blade:
    """
    The helicoid of eq. (1): X = r cos a - u sin a, Y = r sin a + u cos a, Z = R a tan(beta).

    Attributes: helicoid_type ('closed' | 'open'); inner_radius (m): the shaft of a closed
    blade or the hole r of an open one, so switching type keeps the compartment;
    outer_radius R (m); helix_angle_deg beta (deg); casing: whether the blade ends at R, in
    a fixed cylinder; conveyor_height (m): the z of the discharge along the axis, 0 for
    none; axis_tilt_deg gamma (deg): the axis's tilt from the vertical (docs/model.md §11).

    """

    helicoid_type: str = 'closed'
    inner_radius: float = 0.03
    outer_radius: float = 0.1
    helix_angle_deg: float = 15.0
    casing: bool = True
    conveyor_height: float = 0.0
    axis_tilt_deg: float = 0.0

    def __post_init__(self):
        _validate(self)
        if self.axis_tilt_deg > 0.0 and self.casing:
            raise ParameterError(
                f'axis_tilt_deg ({self.axis_tilt_deg} deg) above 0 needs casing false: the '
                'casing (stage 2) of a tilted screw is not in the model yet')
        if self.inner_radius >= self.outer_radius:
            raise ParameterError(
                f'inner_radius ({self.inner_radius} m) must be less than outer_radius '
                f'({self.outer_radius} m)')
        if self.helicoid_type == 'open' and self.helix_angle_deg == 0.0:
            # The flat annulus is the same surface as a flat closed blade with a shaft, whose
            # radial coordinates are regular at the inner edge; the open ones are not.
            raise ParameterError(
                'an open blade needs helix_angle_deg > 0: at 0 it is a flat annulus; use '
                'helicoid_type closed with the same inner_radius')

    @cached_property
    def r(self) -> float:
        """Offset r of the generatrix from the axis in eq. (1), m: 0 for a closed blade."""
        return self.inner_radius if self.helicoid_type == 'open' else 0.0

    @cached_property
    def tilt(self) -> float:
        """Tilt gamma of the screw's axis from the vertical, rad."""
        return math.radians(self.axis_tilt_deg)

    @cached_property
    def beta(self) -> float:
        """Helix angle beta at R, rad."""
        return math.radians(self.helix_angle_deg)

    @cached_property
    def p(self) -> float:
        """Screw parameter p = R tan(beta), m/rad: the lift per radian of alpha (eq. 1)."""
        return self.outer_radius * math.tan(self.beta)

    @property
    def u_min(self) -> float:
        """Smallest u on the blade, m: the shaft radius (closed) or 0, the hole's edge (open)."""
        return self.inner_radius if self.helicoid_type == 'closed' else 0.0

    @property
    def u_inner_edge(self) -> float:
        """
        Return the u (m) at which the particle leaves the blade inwards.

        That is u_min, or just off the axis for a closed blade without a shaft (on a flat
        disk the axis is a singular point of the coordinates).

        """
        return AXIS_TOL if self.helicoid_type == 'closed' and self.inner_radius == 0.0 \
            else self.u_min

    @property
    def u_max(self) -> float:
        """Largest u on the blade, m: where rho = R; infinite without a casing."""
        if not self.casing:
            return math.inf
        return math.sqrt(self.outer_radius ** 2 - self.r ** 2)

    def u_of_rho(self, rho: float) -> float:
        """Return the generatrix coordinate u (m) of a point rho (m) from the axis."""
        return math.sqrt(max(rho * rho - self.r * self.r, 0.0))


@dataclass(frozen=True)
class Particle:
    """
    The particle and its contact with the blade.

    Attributes: mass (kg), friction f, static_friction (negative: equal to f), gravity g
    (m/s^2), casing_friction f2 with the casing (negative: equal to f).

    """

    mass: float = 1.0
    friction: float = 0.3
    static_friction: float = -1.0
    gravity: float = 9.81
    casing_friction: float = -1.0

    def __post_init__(self):
        _validate(self)
        if 0.0 <= self.static_friction < self.friction:
            raise ParameterError(
                f'static_friction ({self.static_friction}) must not be below friction '
                f'({self.friction}); give a negative value to use friction')

    @property
    def f_static(self) -> float:
        """Coefficient of static friction actually used."""
        return self.friction if self.static_friction < 0.0 else self.static_friction

    @property
    def f_casing(self) -> float:
        """Coefficient of sliding friction with the casing actually used, f2."""
        return self.friction if self.casing_friction < 0.0 else self.casing_friction


@dataclass(frozen=True)
class Start:
    """
    The start state, relative to the blade.

    Attributes: start_radius (m from the axis), start_angle alpha0 (rad), start_u_dot (m/s),
    start_alpha_dot (rad/s).

    """

    start_radius: float = 0.03
    start_angle: float = 0.0
    start_u_dot: float = 0.0
    start_alpha_dot: float = 0.0

    def __post_init__(self):
        _validate(self)


@dataclass(frozen=True)
class Bulk:
    """
    The grain in bulk, for the throughput only: it does not change the particle's motion.

    Attributes: bulk_density (kg/m^3), fill_factor (share of the annulus filled, 0 to 1),
    shaft_diameter (m; negative: twice the blade's inner_radius).

    """

    bulk_density: float = 750.0
    fill_factor: float = 0.3
    shaft_diameter: float = -1.0

    def __post_init__(self):
        _validate(self)


@dataclass(frozen=True)
class Params:
    """
    Everything a simulation needs.

    The blade, the particle, the start, the blade's angular speed omega (rad/s), the largest
    angular acceleration omega_accel_limit (rad/s^2, 0 = a change of omega at once; see
    core/ramp.py), end_time (s, 0 = none), the integrator's rtol and atol, and the bulk grain
    (throughput only).

    Build one from flat names with ``Params.from_flat``; change it with ``with_values``.
    ``check_start`` False leaves the start state unchecked (a start off the blade is kept as
    given), for what does not use it: the steady state at the casing, a plot of a run.

    """

    blade: Blade = field(default_factory=Blade)
    particle: Particle = field(default_factory=Particle)
    start: Start = field(default_factory=Start)
    omega: float = 10.0
    omega_accel_limit: float = 0.0
    end_time: float = 0.0
    rtol: float = 1e-10
    atol: float = 1e-12
    bulk: Bulk = field(default_factory=Bulk)
    check_start: bool = field(default=True, compare=False, repr=False)

    def __post_init__(self):
        _validate(self)
        if self.shaft_radius >= self.blade.outer_radius:
            raise ParameterError(
                f'shaft_diameter ({2.0 * self.shaft_radius} m) must be less than the casing '
                f'diameter, 2 outer_radius ({2.0 * self.blade.outer_radius} m)')
        if self.check_start:
            self._check_start()

    def _check_start(self) -> None:
        """Raise ParameterError unless the start is on the blade and below the top."""
        rho0, blade = self.start.start_radius, self.blade
        if blade.helicoid_type == 'closed' and rho0 <= blade.inner_radius + AXIS_TOL \
                and blade.inner_radius == 0.0:
            raise ParameterError(
                f'start_radius ({rho0} m) must be more than {AXIS_TOL} m on a closed blade '
                'without a shaft (inner_radius 0): the axis is its inner edge')
        rho_max = blade.outer_radius if blade.casing else math.inf
        # The smallest distance from the axis on the blade is inner_radius (shaft or hole).
        if not blade.inner_radius <= rho0 <= rho_max:
            where = f'[{blade.inner_radius}, {blade.outer_radius}]' if blade.casing else \
                f'[{blade.inner_radius}, inf)'
            raise ParameterError(
                f'start_radius ({rho0} m) must be on the blade, in {where} m for a '
                f'{blade.helicoid_type} helicoid with inner_radius {blade.inner_radius} m')
        z0 = blade.p * self.start.start_angle
        if blade.conveyor_height > 0.0 and z0 >= blade.conveyor_height:
            raise ParameterError(
                f'conveyor_height ({blade.conveyor_height} m) must be above the start height '
                f'z0 = p start_angle ({z0:.6g} m), or 0 for no top')

    @classmethod
    def from_flat(cls, values: Mapping[str, Any] = None, check_start: bool = True) -> 'Params':
        """Build Params from flat names (see PARAMETERS); missing names take their defaults."""
        return cls(check_start=check_start).with_values(**dict(values or {}))

    def with_values(self, **values: Any) -> 'Params':
        """Return a copy with the flat-named values changed, validated as a whole."""
        flat = self.flat()
        for name, value in values.items():
            flat[name] = coerce(name, value)
        groups = {}
        for group in (Blade, Particle, Start, Bulk):
            groups[group] = group(**{f.name: flat[f.name] for f in fields(group)})
        return replace(self, blade=groups[Blade], particle=groups[Particle],
                       start=groups[Start], omega=flat['omega'],
                       omega_accel_limit=flat['omega_accel_limit'], end_time=flat['end_time'],
                       rtol=flat['rtol'], atol=flat['atol'], bulk=groups[Bulk])

    def flat(self) -> dict:
        """Return the parameters as a dict of flat names to values."""
        out = {}
        for part in (self.blade, self.particle, self.start):
            out.update({f.name: getattr(part, f.name) for f in fields(part)})
        out.update(omega=self.omega, omega_accel_limit=self.omega_accel_limit,
                   end_time=self.end_time, rtol=self.rtol, atol=self.atol)
        out.update({f.name: getattr(self.bulk, f.name) for f in fields(self.bulk)})
        return out

    @property
    def shaft_radius(self) -> float:
        """Return the radius (m) of the shaft, the inner edge of the conveyed annulus."""
        diameter = self.bulk.shaft_diameter
        return self.blade.inner_radius if diameter < 0.0 else 0.5 * diameter

    def needs_restart(self, other: 'Params') -> bool:
        """Tell whether going from self to other changes the blade or the start."""
        old, new = self.flat(), other.flat()
        return any(old[s.name] != new[s.name] for s in PARAMETERS if not s.live)


def _validate(obj) -> None:
    """Check type and range of every field of obj that is a flat parameter (int -> float)."""
    for f in fields(obj):
        spec = SPECS.get(f.name)
        if spec is not None:
            object.__setattr__(obj, f.name, checked(spec, getattr(obj, f.name)))
