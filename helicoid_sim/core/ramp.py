"""
A blade whose speed ramps: the motor's speed profile and the extra terms of the equations.

``Ramp`` is the speed of a motor taking the blade from ``omega_start`` to ``target`` at the
angular acceleration ``accel_limit`` (0: at once), from time ``t_start`` and blade angle
``phi_start``: omega(t), omega'(t) and the blade angle phi(t) = phi_start - int omega dt in
closed form. The blade turns by phi (clockwise seen from above for omega > 0), as in eq. (5).

While omega changes, the blade's frame has an angular acceleration and the equations of
motion relative to the blade (eq. 14, corrected, at omega = omega(t)) gain the Euler force
per unit mass E = omega' e_z x S at a point S of the blade. The functions below return its
terms, derived in docs/model.md §10 (per unit mass; p = R tan(beta)); in flight and on the
casing wall alone the particle moves in the absolute frame and only phi(t) matters.

"""

from dataclasses import dataclass
import math
from typing import Tuple

import numpy as np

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
        return self._at(t)[1]

    def omega_dot(self, t: float) -> float:
        """Return the blade's angular acceleration (rad/s^2) at t (s): +-accel_limit or 0."""
        return self._at(t)[2]

    def phi(self, t: float) -> float:
        """Return the blade angle (rad) at t (s): phi_start minus the integral of omega."""
        return self.phi_start - self._at(t)[0]

    def _at(self, t: float) -> Tuple[float, float, float]:
        return profile(self.omega_start, self.target, self._sign * self.accel_limit,
                       self.t_end - self.t_start, t - self.t_start)

    def towards(self, target: float, t: float) -> 'Ramp':
        """Return the ramp to a new target commanded at t (s), from the speed and angle there."""
        return Ramp(target, self.accel_limit, t, self.omega(t), self.phi(t))


def profile(omega_start: float, target: float, accel: float, duration: float,
            tau: float) -> Tuple[float, float, float]:
    """
    Return (the angle turned, rad; omega, rad/s; omega', rad/s^2) at tau (s) from a ramp start.

    The speed goes from omega_start at tau = 0 to target at tau = duration (s) at the signed
    angular acceleration accel (rad/s^2), then stays at target; before tau = 0 it is
    omega_start. The angle turned is the integral of omega from 0 to tau: omega_start tau +
    accel tau^2 / 2 on the ramp (the blade angle is phi_start minus it, eq. 5).

    """
    if tau < 0.0:
        return omega_start * tau, omega_start, 0.0
    if tau >= duration:
        turned = omega_start * duration + 0.5 * accel * duration * duration
        return turned + target * (tau - duration), target, 0.0
    return omega_start * tau + 0.5 * accel * tau * tau, omega_start + accel * tau, accel


def euler_acceleration(u: float, r: float, p: float, omega_dot: float) -> Tuple[float, float]:
    """
    Return (d u'', d alpha'') of the Euler term (m/s^2, rad/s^2), frictionless part.

    u (m) on the blade of offset r (m) and screw parameter p (m/rad), blade angular
    acceleration omega' (rad/s^2): (omega' r p^2, omega' u^2) / (p^2 + u^2), docs/model.md
    §10. Works element by element on numpy arrays.

    """
    d = p * p + u * u
    return omega_dot * r * p * p / d, omega_dot * u * u / d


def euler_normal_force_per_mass(u: float, p: float, omega_dot: float) -> float:
    """Return dN/m (m/s^2) of the Euler term: omega' p u / sqrt(p^2 + u^2) (docs/model.md §10)."""
    return omega_dot * p * u / (p * p + u * u) ** 0.5


def edge_euler_terms(alpha_dot: float, r: float, p: float, big_r: float, omega: float,
                     omega_dot: float, friction: float, casing_friction: float,
                     s1: float) -> Tuple[float, float, float]:
    """
    Return (d alpha'', dN1/m, dN2/m) of the Euler term on the blade's outer edge (stage 2).

    alpha' (rad/s) on the edge of a blade of offset r, screw parameter p (m/rad) and outer
    radius big_r (m), turning at omega (rad/s) with angular acceleration omega' (rad/s^2);
    friction f1 with the blade (against s1 T, s1 = +-1), casing_friction f2 (against the
    absolute velocity v; at v = 0 against s1 T). Units m/s^2 and rad/s^2. With the edge's
    tangent T = R e_psi + p e_z (L = |T|), b = (p e_psi - R e_z) / L, k = n1 . e_r, as
    derived in docs/model.md §10:

        dN1/m     = -omega' R p / (L (n1 . b - f2 k (v . b) / |v|))
        dN2/m     = k dN1/m                               (0 on a closed blade, r = 0)
        d alpha'' = [omega' R^2 - f1 s1 L dN1/m - f2 (dN2/m) (v . T) / |v|] / L^2

    Works element by element on numpy arrays.

    """
    u2 = big_r * big_r - r * r
    length2 = big_r * big_r + p * p
    length = length2 ** 0.5
    q = (p * p + u2) ** 0.5
    k = p * r / (big_r * q)                        # n1 . e_r
    n1_b = -(u2 ** 0.5) * length / (big_r * q)     # n1 . b
    speed = (alpha_dot * alpha_dot * length2 - 2.0 * alpha_dot * omega * big_r * big_r
             + omega * omega * big_r * big_r) ** 0.5
    # At v = 0 the casing friction is along the start, s1 T / L (as casing.contact_forces):
    # finite, so the terms are exactly 0 at omega' = 0 (arrays of snapshots, output.py).
    # np.maximum, not casing.py's speed + (speed == 0): with that the compiled events look
    # took 35 % longer (bench_batch.py).
    safe = np.maximum(speed, 1e-300)
    v_b = -omega * big_r * p / length
    v_t = alpha_dot * length2 - omega * big_r * big_r
    dn1 = -omega_dot * big_r * p / (length * (n1_b - casing_friction * k * v_b / safe))
    dn2 = k * dn1
    d_alpha = (omega_dot * big_r * big_r - friction * s1 * length * dn1
               - casing_friction * dn2 * v_t / safe
               - casing_friction * dn2 * s1 * length * (speed == 0.0)) / length2
    return d_alpha, dn1, dn2


def carried_euler_terms(r: float, p: float, big_r: float, omega: float, omega_dot: float,
                        casing_friction: float) -> Tuple[float, float, float]:
    """
    Return (dN1/m, dN2/m, d hold/m) of the Euler term for a particle carried on the edge.

    At rest on the edge (alpha' = 0) of the blade (r, p, big_r in m, m/rad, m) turning at
    omega (rad/s) with omega' (rad/s^2): the changes of both reactions, those of
    edge_euler_terms at alpha' = 0, and of the blade's friction needed to hold it, along
    T / L up the edge, d hold/m = -(omega' R^2 + f2 (dN2/m) sign(omega) R) / L (m/s^2;
    docs/model.md §10); 0 at omega = 0. Works element by element on numpy arrays.

    """
    _, dn1, dn2 = edge_euler_terms(0.0, r, p, big_r, omega, omega_dot, 0.0, casing_friction,
                                   1.0)
    length = (big_r * big_r + p * p) ** 0.5
    sign = np.copysign(1.0, omega)  # numpy's: on arrays too (output.py)
    # At omega = 0 both contacts are static and casing.holding_forces's rule alone decides:
    # no Euler term (by arithmetic, exact: the terms are finite there).
    moving = 1.0 * (omega != 0.0)
    return moving * dn1, moving * dn2, moving * (
        -(omega_dot * big_r * big_r + casing_friction * dn2 * sign * big_r) / length)
