"""
The parameters of a helicoid simulation as frozen dataclasses, built from the one table.

The flat names, types, defaults, units and ranges are the table's
(helicoid_sim/parameters/table.py, rendered as docs/parameters.md). Here they are grouped
into the blade, the particle, the start and the bulk grain, validated on construction, and
checked together (a start on the blade, a shaft inside the casing).

"""

from dataclasses import dataclass, field, fields, replace
from functools import cached_property
import math
from typing import Any, Mapping

from ..parameters.table import (checked, coerce, DEFAULTS, HELICOID_TYPES, ParameterError,
                                PARAMETERS, ParameterSpec, SPECS)

__all__ = ['AXIS_TOL', 'Blade', 'Bulk', 'checked', 'coerce', 'HELICOID_TYPES',
           'ParameterError', 'PARAMETERS', 'Params', 'ParameterSpec', 'Particle', 'SPECS',
           'Start']

AXIS_TOL = 1e-9  # m: a closed blade without a shaft ends this close to its axis


@dataclass(frozen=True)
class Blade:
    """
    The helicoid of eq. (1): X = r cos a - u sin a, Y = r sin a + u cos a, Z = R a tan(beta).

    Its fields are the table's rows of the same names (units, ranges, meaning). inner_radius
    is the shaft of a closed blade or the hole r of an open one, so switching type keeps the
    compartment.

    """

    helicoid_type: str = DEFAULTS['helicoid_type']
    inner_radius: float = DEFAULTS['inner_radius']
    outer_radius: float = DEFAULTS['outer_radius']
    helix_angle_deg: float = DEFAULTS['helix_angle_deg']
    casing: bool = DEFAULTS['casing']
    conveyor_height: float = DEFAULTS['conveyor_height']
    axis_tilt_deg: float = DEFAULTS['axis_tilt_deg']  # the axis's tilt, docs/model.md §11

    def __post_init__(self):
        _validate(self)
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

    Its fields are the table's rows of the same names (units, ranges, meaning).

    """

    mass: float = DEFAULTS['mass']
    friction: float = DEFAULTS['friction']
    static_friction: float = DEFAULTS['static_friction']
    gravity: float = DEFAULTS['gravity']
    casing_friction: float = DEFAULTS['casing_friction']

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

    Its fields are the table's rows of the same names (units, ranges, meaning).

    """

    start_radius: float = DEFAULTS['start_radius']
    start_angle: float = DEFAULTS['start_angle']
    start_u_dot: float = DEFAULTS['start_u_dot']
    start_alpha_dot: float = DEFAULTS['start_alpha_dot']

    def __post_init__(self):
        _validate(self)


@dataclass(frozen=True)
class Bulk:
    """
    The grain in bulk, for the throughput only: it does not change the particle's motion.

    Its fields are the table's rows of the same names (units, ranges, meaning).

    """

    bulk_density: float = DEFAULTS['bulk_density']
    fill_factor: float = DEFAULTS['fill_factor']
    shaft_diameter: float = DEFAULTS['shaft_diameter']

    def __post_init__(self):
        _validate(self)


@dataclass(frozen=True)
class Params:
    """
    Everything a simulation needs.

    The blade, the particle, the start, the bulk grain (throughput only), and the table's
    rows omega, omega_accel_limit (see core/ramp.py), end_time, rtol and atol.

    Build one from flat names with ``Params.from_flat``; change it with ``with_values``.
    ``check_start`` False leaves the start state unchecked (a start off the blade is kept as
    given), for what does not use it: the steady state at the casing, a plot of a run.

    """

    blade: Blade = field(default_factory=Blade)
    particle: Particle = field(default_factory=Particle)
    start: Start = field(default_factory=Start)
    omega: float = DEFAULTS['omega']
    omega_accel_limit: float = DEFAULTS['omega_accel_limit']
    end_time: float = DEFAULTS['end_time']
    rtol: float = DEFAULTS['rtol']
    atol: float = DEFAULTS['atol']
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
