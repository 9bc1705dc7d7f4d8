"""
A blade whose speed ramps: the motor's speed profile and the extra terms of the equations.

``Ramp`` is the speed of a motor taking the blade from ``omega_start`` to ``target`` at the
angular acceleration ``accel_limit`` (0: at once), from time ``t_start`` and blade angle
``phi_start``: omega(t), omega'(t) and the blade angle phi(t) = phi_start - int omega dt in
closed form. The blade turns by phi (clockwise seen from above for omega > 0), as in eq. (5).

While omega changes, the blade's frame has an angular acceleration and the equations of
motion relative to the blade (eq. 14, corrected) gain the Euler term. Per unit mass, the
frame turns at Omega = phi' e_z = -omega e_z, and a point S = (X, Y, Z) of the blade feels,
besides the centrifugal and Coriolis forces already in eq. (14) (with omega = omega(t)),

    E = -Omega' x S = omega' e_z x S = omega' (-Y, X, 0).

Projected on the blade (tangents S_u = (-sin a, cos a, 0), S_a = (-r sin a - u cos a,
r cos a - u sin a, p), unit normal n = (p cos a, p sin a, u) / sqrt(p^2 + u^2)):

    E . S_u = omega' r,   E . S_a = omega' (r^2 + u^2),   E . n = -omega' p u / sqrt(p^2 + u^2).

The normal reaction balances the normal part, and the metric G = [[1, r], [r, r^2 + u^2 +
p^2]] (det p^2 + u^2) turns the tangential parts into accelerations; with B^2 = cos^2(beta)
(p^2 + u^2) and p = R tan(beta) as in eq. (14):

    dN/m      = omega' p u / sqrt(p^2 + u^2) = omega' R u sin(beta) / B  (A gains R u omega' sin b)
    d alpha'' = omega' u^2 / (p^2 + u^2)     = omega' u^2 cos^2(beta) / B^2
    d u''     = omega' r p^2 / (p^2 + u^2)   = omega' r R^2 sin^2(beta) / B^2

and friction, f N against the relative velocity, grows with N: sliding,

    u''     = [eq. 14 at omega(t)] + d u''     - f (dN/m) u' / V
    alpha'' = [eq. 14 at omega(t)] + d alpha'' - f (dN/m) alpha' / V
    N/m     = [eq. 14 at omega(t)] + dN/m.

A particle at rest on the blade needs the holding force of the frictionless acceleration
(eq. 14 at u' = alpha' = 0) plus (d u'', d alpha''), against f_s (N/m + dN/m). In flight the
particle moves in the absolute frame and only the blade angle phi(t) matters. Checked against
a sympy derivation with phi(t) any function and Newton's law in the absolute frame with the
blade turning at phi(t) (test/physics/test_ramp.py). The casing phases (stage 2) are not
derived here.

"""

from dataclasses import dataclass
import math
from typing import Tuple

from .params import ParameterError


@dataclass(frozen=True)
class Ramp:
    """
    The blade speed of a motor ramping to a target at a bounded angular acceleration.

    Attributes
    ----------
    target : the speed reached at the end of the ramp, rad/s.
    accel_limit : the angular acceleration of the ramp, rad/s^2 (>= 0); 0 means the speed is
        target at once from t_start on.
    t_start : when the ramp starts, s.
    omega_start : the speed at t_start, rad/s (before the ramp: the speed until then).
    phi_start : the blade angle at t_start, rad.

    """

    target: float
    accel_limit: float = 0.0
    t_start: float = 0.0
    omega_start: float = 0.0
    phi_start: float = 0.0

    def __post_init__(self):
        for name in ('target', 'accel_limit', 't_start', 'omega_start', 'phi_start'):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or \
                    not math.isfinite(value):
                raise ParameterError(f'ramp {name} must be a finite number, got {value!r}')
            object.__setattr__(self, name, float(value))
        if self.accel_limit < 0.0:
            raise ParameterError(
                f'ramp accel_limit must be >= 0 rad/s^2, got {self.accel_limit}')

    @property
    def t_end(self) -> float:
        """Return the time (s) the target is reached: t_start + |target - omega_start| / a."""
        if self.accel_limit == 0.0:
            return self.t_start
        return self.t_start + abs(self.target - self.omega_start) / self.accel_limit

    @property
    def _sign(self) -> float:
        return math.copysign(1.0, self.target - self.omega_start)

    def omega(self, t: float) -> float:
        """Return the blade speed (rad/s) at t (s): omega_start, then linear, then target."""
        if t < self.t_start:
            return self.omega_start
        if t >= self.t_end:
            return self.target
        return self.omega_start + self._sign * self.accel_limit * (t - self.t_start)

    def omega_dot(self, t: float) -> float:
        """Return the blade's angular acceleration (rad/s^2) at t (s): +-accel_limit or 0."""
        if self.t_start <= t < self.t_end:
            return self._sign * self.accel_limit
        return 0.0

    def phi(self, t: float) -> float:
        """
        Return the blade angle (rad) at t (s): phi_start minus the integral of omega.

        At constant speed the angle turns at -omega (eq. 5); on the ramp, tau = t - t_start,
        the angle is phi_start - omega_start tau - sign accel_limit tau^2 / 2.

        """
        if t <= self.t_start:
            return self.phi_start - self.omega_start * (t - self.t_start)
        tau = min(t, self.t_end) - self.t_start  # 0 with accel_limit 0: target at once
        ramped = self.omega_start * tau + 0.5 * self._sign * self.accel_limit * tau * tau
        return self.phi_start - ramped - self.target * max(t - self.t_end, 0.0)

    def towards(self, target: float, t: float) -> 'Ramp':
        """Return the ramp to a new target commanded at t (s), from the speed and angle there."""
        return Ramp(target, self.accel_limit, t, self.omega(t), self.phi(t))


def euler_acceleration(u: float, r: float, p: float, omega_dot: float) -> Tuple[float, float]:
    """
    Return (d u'', d alpha'') of the Euler term (m/s^2, rad/s^2), frictionless part.

    u (m) on the blade of offset r (m) and screw parameter p (m/rad), blade angular
    acceleration omega' (rad/s^2): (omega' r p^2, omega' u^2) / (p^2 + u^2), see the module
    docstring. Works element by element on numpy arrays.

    """
    d = p * p + u * u
    return omega_dot * r * p * p / d, omega_dot * u * u / d


def euler_normal_force_per_mass(u: float, p: float, omega_dot: float) -> float:
    """Return dN/m (m/s^2) of the Euler term: omega' p u / sqrt(p^2 + u^2) (module docstring)."""
    return omega_dot * p * u / (p * p + u * u) ** 0.5
