"""
The periodic state at the casing of a tilted screw (docs/model.md §11, "The periodic state").

On the edge at a constant blade speed omega the forces depend on where the grain is round
the casing, its polar angle psi in the screw's frame (gravity's parts g_r = h sin psi and
g_psi = h cos psi), and on its absolute angular velocity Omega = omega - alpha' (§6). So its
motion there is autonomous in (psi, Omega): psi' = Omega, Omega' = -alpha'' of (C1). The
periodic state is the grain going round the casing once a period T with the same Omega
where it started. It is found by shooting on one revolution: from psi = 0 with Omega0, the
revolution's end Omega(2 pi) is a map of Omega0, and its fixed point is found by the secant
method, started from the vertical screw's steady Omega. Over that revolution, per unit mass:
the mean axial speed p (omega - 2 pi / T), the mean lift speed cos(gamma) times it (the
radial oscillation of frame_id's z averages to 0 over a revolution), the blade's mean power
as the mean of what the two frictions dissipate plus g times the mean lift speed (the kinetic
energy is periodic), its split, and the efficiencies of design/power.py.

Where the grain cannot go round (Omega falls to 0, or N1 or N2 falls through 0 on the way)
it may rest in the casing's frame instead: Omega = 0 at a psi* where Omega' = 0 and falls
with psi (a stable rest), N1 and N2 positive. The blade then slides under it at alpha' =
omega and it advances p omega along the axis (regime 'resting': a nut on a turning screw,
the grain at the bottom of a tilted casing). There is none when neither is found, or the
grain rides with the blade over part of the revolution (alpha' reaches 0: carried).

"""

from dataclasses import asdict, dataclass
import math

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from . import steady
from ..core import casing
from ..core.params import Params, SPECS

RTOL, ATOL = 1e-11, 1e-13
FIXED_POINT_TOL = 1e-10  # rad/s, the shooting's tolerance on Omega
MAX_SHOTS = 40


@dataclass(frozen=True)
class PeriodicState:
    """
    The periodic motion round the casing at one blade speed, or why there is none.

    Attributes
    ----------
    omega : blade speed, rad/s.
    regime : 'periodic', 'resting' or 'none' (see ``message``).
    period : T, s, of one revolution of the grain round the casing (inf when resting).
    mean_angular_velocity : 2 pi / T, rad/s.
    mean_axial_speed : along the screw's axis, m/s.
    mean_lift_speed : vertical, m/s (frame_id's z).
    blade_power, blade_friction_power, casing_friction_power, lift_power : means, W/kg.
    lift_efficiency : g v_lift / P; volumetric_efficiency : v_axial / (p omega).
    message : what the regime means here, in words.

    """

    omega: float
    regime: str
    period: float = math.nan
    mean_angular_velocity: float = math.nan
    mean_axial_speed: float = math.nan
    mean_lift_speed: float = math.nan
    blade_power: float = math.nan
    blade_friction_power: float = math.nan
    casing_friction_power: float = math.nan
    lift_power: float = math.nan
    lift_efficiency: float = math.nan
    volumetric_efficiency: float = math.nan
    message: str = ''

    def as_dict(self) -> dict:
        """Return the fields as a dict (for JSON)."""
        return asdict(self)


class _Stop(Exception):
    """The revolution cannot be completed: the reason, in words."""


def _edge(params: Params, omega: float):
    """Return f(psi, Omega) -> (Omega', N1/m, N2/m, alpha') on the edge at blade speed omega."""
    blade, part = params.blade, params.particle
    h, g_a = part.gravity * math.sin(blade.tilt), part.gravity * math.cos(blade.tilt)

    def forces(psi, big_omega):
        a_dot = omega - big_omega
        s1 = 1.0 if a_dot >= 0.0 else -1.0
        a_dd, n1, n2 = casing.contact_forces(a_dot, blade, omega, part.friction, part.f_casing,
                                             g_a, s1, h * math.sin(psi), h * math.cos(psi))
        return -a_dd, n1, n2, a_dot
    return forces


def _revolution(params: Params, omega: float, big_omega0: float):
    """
    Return (Omega at the revolution's end, T s, the means of (P_blade_friction, P_casing)).

    Integrates in psi: dOmega/dpsi = Omega'/Omega, dt/dpsi = 1/Omega, and the two frictions'
    dissipation over time. Raises _Stop where there is no revolution.

    """
    blade, part = params.blade, params.particle
    length = math.hypot(blade.outer_radius, blade.p)
    forces = _edge(params, omega)

    def rhs(psi, y):
        # Python floats: casing.py's scalar arithmetic takes twice as long on numpy's.
        psi, big_omega = float(psi), float(y[0])
        if big_omega <= 0.0:
            raise _Stop('the grain stops going round the casing (Omega falls to 0)')
        acc, n1, n2, a_dot = forces(psi, big_omega)
        if a_dot * (omega - big_omega0) <= 0.0:
            raise _Stop("alpha' reaches 0 on the way round: the grain rides with the blade "
                        'over part of the revolution (carried; not computed)')
        if n1 < 0.0:
            raise _Stop('N1 falls through 0 on the way round: the grain leaves the edge')
        if n2 < 0.0:
            raise _Stop('N2 falls through 0 on the way round: gravity pulls the grain off the '
                        'casing')
        speed = math.hypot(blade.outer_radius * big_omega, blade.p * a_dot)
        return (acc / big_omega, 1.0 / big_omega,
                part.friction * n1 * length * abs(a_dot) / big_omega,
                part.f_casing * n2 * speed / big_omega)

    sol = solve_ivp(rhs, (0.0, 2.0 * math.pi), (big_omega0, 0.0, 0.0, 0.0), method='DOP853',
                    rtol=RTOL, atol=ATOL)
    if not sol.success:
        raise _Stop(f'the revolution could not be integrated ({sol.message})')
    end, period, blade_loss, casing_loss = sol.y[:, -1]
    return end, period, blade_loss / period, casing_loss / period


def periodic_state(params: Params, omega: float = None) -> PeriodicState:
    """Return the periodic state at blade speed omega (rad/s; default params.omega)."""
    return solve(params, omega)[0]


def solve(params: Params, omega: float = None, start: float = None):
    """
    Return (the periodic state at omega (rad/s), its Omega at psi = 0 (rad/s) or nan).

    The shooting starts from ``start`` (rad/s), or from the vertical screw's steady Omega
    when it is None: a root finder over omega passes the Omega of a nearby speed, which
    saves revolutions of the shooting.

    """
    omega = params.omega if omega is None else float(omega)
    if omega <= 0.0:
        return PeriodicState(omega, 'none', message='omega <= 0: no lift to compute'), math.nan
    try:
        big_omega, (_, period, blade_loss, casing_loss) = _fixed_point(params, omega, start)
    except _Stop as stop:
        return _resting(params, omega, str(stop)), math.nan
    return _state(params, omega, 'periodic', period, blade_loss, casing_loss,
                  'the grain slides round the casing once a period, the same each '
                  'revolution'), float(big_omega)


def _state(params, omega, regime, period, blade_loss, casing_loss, message) -> PeriodicState:
    """Return the PeriodicState of a revolution of period T (s) and its mean losses (W/kg)."""
    blade, part = params.blade, params.particle
    axial = blade.p * (omega - 2.0 * math.pi / period)
    # cos(radians(90)) is 6e-17, not 0: a horizontal screw lifts nothing.
    lift = 0.0 if blade.axis_tilt_deg == 90.0 else axial * math.cos(blade.tilt)
    lift_power = part.gravity * lift
    power = blade_loss + casing_loss + lift_power
    return PeriodicState(
        omega, regime, period, 2.0 * math.pi / period, axial, lift, power, blade_loss,
        casing_loss, lift_power, lift_power / power if power > 0.0 else math.nan,
        axial / (blade.p * omega) if blade.p > 0.0 else math.nan, message)


def _resting(params: Params, omega: float, why: str) -> PeriodicState:
    """Return the resting state at blade speed omega (rad/s), or 'none' with why it has none."""
    forces = _edge(params, omega)
    psi = np.linspace(0.0, 2.0 * math.pi, 721)
    acc = np.array([forces(x, 0.0)[0] for x in psi])
    for i in np.flatnonzero((acc[:-1] > 0.0) & (acc[1:] <= 0.0)):  # Omega' falls: stable
        rest = brentq(lambda x: forces(x, 0.0)[0], psi[i], psi[i + 1], xtol=1e-14)
        _, n1, n2, _ = forces(rest, 0.0)
        if n1 > 0.0 and n2 > 0.0:
            blade, part = params.blade, params.particle
            length = math.hypot(blade.outer_radius, blade.p)
            losses = (part.friction * n1 * length * omega, part.f_casing * n2 * blade.p * omega)
            return _state(params, omega, 'resting', math.inf, *losses,
                          f'{why}; it rests at psi = {rest:.6g} rad in the casing, the blade '
                          'sliding under it (it advances p omega)')
    return PeriodicState(omega, 'none', message=why)


def _fixed_point(params: Params, omega: float, start: float = None):
    """
    Return (Omega0 (rad/s) at psi = 0 whose revolution ends with it, _revolution of it).

    The secant method on Omega(2 pi) - Omega0, from start (rad/s) where it lies in (0,
    omega), else from _start.

    """
    usable = start is not None and 0.0 < start < omega
    x0 = start if usable else _start(params, omega)
    f0 = _revolution(params, omega, x0)[0] - x0
    x1 = x0 + f0
    for _ in range(MAX_SHOTS):
        revolution = _revolution(params, omega, x1)
        f1 = revolution[0] - x1
        if abs(f1) < FIXED_POINT_TOL:
            return x1, revolution
        if f1 == f0:
            break
        x0, f0, x1 = x1, f1, x1 - f1 * (x1 - x0) / (f1 - f0)
        if not x1 > 0.0:
            break
    raise _Stop(f'no periodic state found in {MAX_SHOTS} revolutions of the shooting')


def _start(params: Params, omega: float) -> float:
    """Return the vertical screw's steady Omega (rad/s) at omega, or omega / 2 where none."""
    state = steady.steady_state(params.with_values(axis_tilt_deg=0.0), omega)
    value = state.angular_velocity
    lifting = state.regime == 'lifting' and np.isfinite(value) and 0.0 < value < omega
    return value if lifting else 0.5 * omega


# The critical speed of a tilted screw: where the grain slides round the casing's edge.
LOWEST_SPEED = 1e-3  # rad/s: a grain that slides here slides at any omega > 0 (omega_cr 0)
SPEED_XTOL = 1e-12  # rad/s, with a relative tolerance of the same size


class NoCriticalSpeed(ValueError):
    """There is no critical speed in the range of the ``omega`` parameter: the reason."""


def slides(params: Params, omega: float) -> bool:
    """Return whether the grain on the edge slides on the blade all the way round at omega."""
    return periodic_state(params, omega).regime != 'none'


def critical_speed(params: Params) -> float:
    """
    Return omega_cr (rad/s) of a screw at any tilt: above it the grain slides up the edge.

    The vertical screw's definition (steady.critical_speed) carried over: the lowest blade
    speed from which the grain on the edge slides on the blade over the whole revolution,
    going round the casing (the periodic state) or resting in the casing's frame (resting).
    Below it the grain sticks to the blade over part of each revolution. At gamma = 0 it then
    rides with the blade and does not rise; at gamma > 0 it sticks and slips once a
    revolution and may still advance (not computed here). Found by brentq on the sign of
    ``slides`` between LOWEST_SPEED and the top of the ``omega`` range, to SPEED_XTOL: at
    gamma = 0 it is steady.critical_speed to 1e-12 relative. 0 where the grain slides at
    LOWEST_SPEED (it rests near the bottom of the casing). NoCriticalSpeed where it slides at
    no speed up to the top of the range.

    """
    top = SPECS['omega'].high
    if slides(params, LOWEST_SPEED):
        return 0.0
    if not slides(params, top):
        raise NoCriticalSpeed(
            f'the grain on the edge slides round at no blade speed up to {top:g} rad/s: '
            f'{periodic_state(params, top).message}')

    def side(omega):
        return 1.0 if slides(params, omega) else -1.0

    return brentq(side, LOWEST_SPEED, top, xtol=SPEED_XTOL, rtol=SPEED_XTOL, maxiter=200)


def resting_tilt(params: Params) -> float:
    """
    Return the lowest tilt (deg) at which the grain slides at LOWEST_SPEED: omega_cr is 0 from it.

    Found by brentq on the tilt to 1e-9 deg, between 0 and 90 deg; nan where it does not
    slide at LOWEST_SPEED at 90 deg, or already at 0 deg.

    """
    def side(tilt):
        return 1.0 if slides(params.with_values(axis_tilt_deg=tilt), LOWEST_SPEED) else -1.0

    if side(0.0) > 0.0 or side(90.0) < 0.0:
        return math.nan
    return brentq(side, 0.0, 90.0, xtol=1e-9)


def tilt_curves(params: Params, tilts_deg, omegas) -> dict:
    """
    Return omega_cr (rad/s) and the mean axial speeds (m/s) against the tilt, degrees.

    {'tilt_deg': the tilts, 'critical_speed': omega_cr at each (nan where NoCriticalSpeed),
    'mean_axial_speed': one row per blade speed of ``omegas`` (rad/s), nan where the
    periodic state has none, 'resting_tilt': resting_tilt}, on the compartment of
    ``params`` at each tilt.

    """
    tilts = np.asarray(tilts_deg, dtype=float)
    critical = np.full(tilts.shape, math.nan)
    axial = np.full((len(omegas), tilts.size), math.nan)
    for j, tilt in enumerate(tilts):
        tilted = params.with_values(axis_tilt_deg=float(tilt))
        try:
            critical[j] = critical_speed(tilted)
        except NoCriticalSpeed:
            pass
        for i, omega in enumerate(omegas):
            axial[i, j] = periodic_state(tilted, float(omega)).mean_axial_speed
    return {'tilt_deg': tilts, 'critical_speed': critical, 'mean_axial_speed': axial,
            'resting_tilt': resting_tilt(params)}
