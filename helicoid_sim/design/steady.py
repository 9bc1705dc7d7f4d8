"""
Closed-form steady state of stage 2: steady lift, critical speed, co-rotation band.

The steady sliding on blade and casing (alpha'' = 0) of docs/model.md §7, which derives it
from the e_psi and e_z equations of §6: explicit in the climb angle gamma of the absolute
velocity, a given omega matched by brentq; gamma -> 0 gives the critical speed omega_cr,
above which the particle rises. The co-rotation band is where a particle at rest on the edge
stays there (casing.carried, with the static friction): its edges are omega_cr with +-f_s
for f1. Here s1 = sign alpha' carries the sign of §7's f1 (s1 = -1: sliding down, gamma < 0).

"""

from dataclasses import asdict, dataclass
import math
import sys

import numpy as np
from scipy.optimize import brentq

from ..core import casing
from ..core.params import checked, HELICOID_TYPES, ParameterError, Params, SPECS

# Regimes of the steady state.
LIFTING = 'lifting'
CARRIED = 'carried'
DESCENDING = 'descending'
NONE = 'none'


@dataclass(frozen=True)
class SteadyState:
    """
    The steady motion on the edge at one blade speed.

    Attributes
    ----------
    omega : blade speed, rad/s.
    regime : 'lifting' (rises, or slides round on a flat blade), 'carried' (co-rotates at
        rest on the blade), 'descending' (slides down the edge) or 'none' (omega < 0, or no
        steady state: see ``message``).
    angular_velocity : the particle's absolute angular velocity Omega, rad/s.
    alpha_dot : alpha' = omega - Omega, rad/s, relative to the blade.
    lift_speed : dz/dt = p alpha', m/s.
    climb_angle : gamma, rad.
    normal_force, casing_force : N1 and N2, N.
    message : what the regime means here, in words.

    """

    omega: float
    regime: str
    angular_velocity: float
    alpha_dot: float
    lift_speed: float
    climb_angle: float
    normal_force: float
    casing_force: float
    message: str = ''

    def as_dict(self) -> dict:
        """Return the fields as a dict (for JSON)."""
        return asdict(self)


def edge_coefficients(params: Params, s1: float, f1: float):
    """
    Return (A1, A2, k) for blade friction f1 opposing s1 = sign(alpha').

    A1 = p u_c / (R D) + s1 f1 R / L, A2 = u_c / D - s1 f1 p / L, k = p r / (R D) (m/m, with
    u_c, D, L of casing.edge_terms).

    """
    blade = params.blade
    u_c, d, length, k = casing.edge_terms(blade)
    big_r, p = blade.outer_radius, blade.p
    return (p * u_c / (big_r * d) + s1 * f1 * big_r / length,
            u_c / d - s1 * f1 * p / length, k)


def _edge_speed(params: Params, s1: float, f1: float) -> float:
    """
    Return the blade speed (rad/s) of gamma -> 0 with s1, f1: omega^2 = g (A1 - f2 k) / (f2 R A2).

    When omega^2 <= 0: nan for s1 = -1 (no lower edge), 0 for s1 = +1 (A1 < f2 k: the
    casing's friction pushes the particle up the edge at any positive speed).

    """
    a1, a2, k = edge_coefficients(params, s1, f1)
    f2, g = params.particle.f_casing, params.particle.gravity
    if f2 <= 0.0 or a2 <= 0.0:
        return math.inf if s1 > 0.0 else math.nan
    # Divided by f2 last: f2 R of a denormal f2 would round to 0 (omega_cr is then inf).
    square = g * (a1 - f2 * k) / (params.blade.outer_radius * a2) / f2
    if square > 0.0:
        return math.sqrt(square)
    return 0.0 if s1 > 0.0 else math.nan


def require_vertical(params: Params, what: str) -> None:
    """Raise ParameterError unless the screw is vertical: ``what`` has no tilted form yet."""
    tilt = params.blade.axis_tilt_deg
    if tilt > 0.0:
        raise ParameterError(
            f'{what} needs axis_tilt_deg 0 (got {tilt} deg): on a tilted screw gravity turns '
            'round the casing, and the motion there is periodic, not steady (docs/model.md '
            '§11; design/periodic.py, which helicoid-sim steady prints, gives it)')


def critical_speed(params: Params) -> float:
    """
    Return omega_cr (rad/s): above it a sliding particle rises at a steady speed.

    Sliding friction f1 (``friction``). Infinite without casing friction (f2 = 0) or when the
    blade is too steep for friction to let it slide up (A2 <= 0); 0 when the casing's
    friction drives it up at any positive speed (A1 < f2 k: an open blade, large f2).
    A vertical screw's (require_vertical); periodic.critical_speed gives it at any tilt.

    """
    require_vertical(params, 'the critical speed')
    return _edge_speed(params, 1.0, params.particle.friction)


def co_rotation_band(params: Params):
    """
    Return (low, high) (rad/s): between them a particle at rest on the edge stays at rest.

    Static friction f_s. ``low`` is 0 when the blade holds the particle even at rest. Without
    casing friction (f2 = 0) holding does not depend on omega: the band is (0, inf) or, on a
    blade too steep for f_s, empty: (nan, nan). Empty too where the edge has no consistent
    contact forces at rest (Painleve, casing.painleve_margin; it does not depend on omega > 0),
    and (0, 0) or empty where the casing's friction drives the particle up at any positive
    speed (critical_speed 0).

    """
    f_s = params.particle.f_static
    if casing.painleve_margin(0.0, params.blade, 1.0, params.particle.f_casing) <= 0.0:
        return math.nan, math.nan
    if params.particle.f_casing <= 0.0:
        held = casing.carried(params.blade, 1.0, 0.0, params.particle.gravity, f_s)
        return (0.0, math.inf) if held else (math.nan, math.nan)
    low, high = _edge_speed(params, -1.0, f_s), _edge_speed(params, 1.0, f_s)
    if high == 0.0:  # pushed up the edge at any positive speed: held at most standing still
        held = casing.carried(params.blade, 0.0, params.particle.f_casing,
                              params.particle.gravity, f_s)
        return (0.0, 0.0) if held else (math.nan, math.nan)
    return (0.0 if math.isnan(low) else low), high


def _state_of_gamma(params: Params, gamma: float, s1: float):
    """
    Return (omega, Omega, N1/m, N2/m) of the steady sliding with climb angle gamma (rad).

    N1 = g cos(gamma) / (A2 cos(gamma) - A1 sin(gamma)), N2 = N1 A1 / (f2 cos(gamma)),
    R Omega^2 = N2 - k N1, omega = Omega (1 + R tan(gamma) / p); rad/s and m/s^2.

    """
    a1, a2, k = edge_coefficients(params, s1, params.particle.friction)
    g, f2 = params.particle.gravity, params.particle.f_casing
    big_r, p = params.blade.outer_radius, params.blade.p
    n1 = g * math.cos(gamma) / (a2 * math.cos(gamma) - a1 * math.sin(gamma))
    n2 = n1 * a1 / (f2 * math.cos(gamma))
    big_omega = math.sqrt(max(n2 - k * n1, 0.0) / big_r)
    return big_omega * (1.0 + big_r * math.tan(gamma) / p), big_omega, n1, n2


def blade_speed_of_climb(params: Params, gamma: float) -> float:
    """Return the blade speed omega (rad/s) whose steady state has climb angle gamma (rad)."""
    return _state_of_gamma(params, gamma, 1.0 if gamma >= 0.0 else -1.0)[0]


def climb_range(params: Params, s1: float):
    """Return the open interval of climb angles (rad) with s1 = sign(alpha') and N1 > 0."""
    if s1 < 0.0:
        return -params.blade.beta, 0.0
    a1, a2, _ = edge_coefficients(params, 1.0, params.particle.friction)
    return 0.0, (math.atan2(a2, a1) if a1 > 0.0 else 0.5 * math.pi)


def steady_state(params: Params, omega: float = None) -> SteadyState:
    """
    Return the steady state at blade speed omega (rad/s; default params.omega).

    omega must be within the range of the ``omega`` parameter (ParameterError otherwise), and
    the screw vertical (require_vertical).

    """
    require_vertical(params, 'the steady state')
    omega = params.omega if omega is None else checked(SPECS['omega'], omega)
    blade, part = params.blade, params.particle
    mass, f2, g = part.mass, part.f_casing, part.gravity
    if omega < 0.0:
        return _none(omega, 'omega < 0 turns the blade against the lift: not computed')
    low_s, high_s = co_rotation_band(params)
    # The band's edges by their closed form too: at omega = omega_cr the holding test is
    # decided by rounding (at omega = 0 by the rule of casing.holding_forces alone).
    if casing.carried(blade, omega, f2, g, part.f_static) or (
            omega > 0.0 and low_s <= omega <= high_s):
        n1, n2, _ = casing.holding_forces(blade, omega, f2, g)
        return SteadyState(omega, CARRIED, omega, 0.0, 0.0, 0.0, float(mass * n1),
                           float(mass * n2),
                           'co-rotates at rest on the blade: no lift')
    if f2 <= 0.0:
        return _none(omega, 'no casing friction: it slides down the edge ever faster, no '
                            'steady state')
    high, low = critical_speed(params), _edge_speed(params, -1.0, part.friction)
    if omega >= high:
        return _lifting(params, omega)
    if not math.isnan(low) and omega <= low:
        return _sliding(params, omega, -1.0, DESCENDING, 'slides down the edge')
    return _none(omega, 'between the sliding and static limits: no steady sliding')


def _lifting(params: Params, omega: float) -> SteadyState:
    if params.blade.p == 0.0:  # a flat blade: the particle slides round at omega_cr
        big_omega = critical_speed(params)
        _, n1, n2 = casing.contact_forces(omega - big_omega, params.blade, omega,
                                          params.particle.friction, params.particle.f_casing,
                                          params.particle.gravity, 1.0)
        mass = params.particle.mass
        return SteadyState(omega, LIFTING, big_omega, omega - big_omega, 0.0, 0.0,
                           mass * n1, mass * n2, 'flat blade: slides round, no lift')
    if params.particle.gravity == 0.0:
        return _weightless(params, omega)
    return _sliding(params, omega, 1.0, LIFTING, 'rises at a steady speed')


def _weightless(params: Params, omega: float) -> SteadyState:
    """
    Return the steady lift at omega (rad/s) without gravity, at the top of climb_range.

    With g = 0, N1 (A2 cos gamma - A1 sin gamma) = 0 holds with N1 > 0 only at tan gamma =
    A2 / A1, the climb angle that the lift approaches as omega grows when g > 0. Then Omega =
    omega / (1 + R tan gamma / p), and R Omega^2 = N2 - k N1 with N2 = N1 A1 / (f2 cos gamma)
    gives N1: everything scales with omega, so the lift speed is proportional to it.

    """
    a1, _, k = edge_coefficients(params, 1.0, params.particle.friction)
    gamma, f2 = climb_range(params, 1.0)[1], params.particle.f_casing
    big_r, p, mass = params.blade.outer_radius, params.blade.p, params.particle.mass
    grip = a1 / (f2 * math.cos(gamma)) - k  # R Omega^2 / N1
    if not (grip > 0.0 and a1 > 0.0):
        return _none(omega, 'no steady sliding without gravity (large casing friction)')
    big_omega = omega / (1.0 + big_r * math.tan(gamma) / p)
    n1 = big_r * big_omega ** 2 / grip
    return SteadyState(omega, LIFTING, big_omega, omega - big_omega, p * (omega - big_omega),
                       gamma, mass * n1, mass * n1 * a1 / (f2 * math.cos(gamma)),
                       'rises at a steady speed')


def _sliding(params: Params, omega: float, s1: float, regime: str, message: str):
    lo, hi = climb_range(params, s1)
    # Lifting: omega(gamma) grows without bound towards hi (N1 -> infinity). Descending:
    # gamma = lo = -beta is the still blade (the particle follows the fixed helix down).
    hi = hi - 1e-12 * (hi - lo) if s1 > 0.0 else hi

    def mismatch(x):
        return _state_of_gamma(params, x, s1)[0] - omega

    if omega == 0.0 and s1 < 0.0:
        gamma = lo
    else:
        ends = (mismatch(lo), mismatch(hi))
        if not all(map(math.isfinite, ends)):
            # A casing friction near zero (f2 of 1e-308) puts N2 = N1 A1 / (f2 cos gamma)
            # past the largest float: the speed that would balance gravity has no float.
            return _none(omega, TOO_FAST)
        if np.sign(ends[0]) * np.sign(ends[1]) > 0.0:  # (the product underflows)
            # R Omega^2 = N2 - k N1 < 0 over the whole range (A1 < f2 k cos gamma: an open
            # blade, a large f2): no steady sliding has this blade speed.
            return _none(omega, 'no steady sliding at this blade speed (large casing '
                                'friction)')
        gamma = brentq(mismatch, lo, hi, xtol=1e-15, rtol=4 * sys.float_info.epsilon,
                       maxiter=200)
    _, big_omega, n1, n2 = _state_of_gamma(params, gamma, s1)
    if not all(map(math.isfinite, (big_omega, n1, n2))):
        return _none(omega, TOO_FAST)
    a_dot = omega - big_omega
    mass = params.particle.mass
    return SteadyState(omega, regime, big_omega, a_dot, params.blade.p * a_dot, gamma,
                       mass * n1, mass * n2, message)


TOO_FAST = ('no steady sliding: the casing friction is too small for any float speed to '
            'balance gravity')


def _none(omega: float, message: str) -> SteadyState:
    nan = math.nan
    return SteadyState(omega, NONE, nan, nan, nan, nan, nan, nan, message)


def lift_speed_curves(params: Params, omegas) -> dict:
    """
    Return {blade type: (steady lift speeds (m/s) at omegas (rad/s), omega_cr (rad/s))}.

    Both blade types on the compartment of ``params`` (same inner_radius, R, beta, f1, f2),
    or the closed one alone where the compartment has no open blade (a flat disk, beta 0).

    """
    out = {}
    for kind in HELICOID_TYPES:
        try:
            blade = params.with_values(helicoid_type=kind)
        except ParameterError:  # an open blade at beta = 0 would be a flat annulus
            continue
        speeds = [steady_state(blade, float(w)).lift_speed for w in omegas]
        out[kind] = (np.array(speeds, dtype=float), critical_speed(blade))
    return out
