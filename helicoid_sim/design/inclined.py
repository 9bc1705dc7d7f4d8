"""
The design answers of a tilted screw, from the periodic state at the casing (periodic.py).

On a tilted screw (axis_tilt_deg gamma > 0) the grain at the casing has no steady state but
a periodic one, and its means over a revolution take the place of the steady values:

- the throughput assumes that the bulk moves along the axis at the single grain's mean
  axial speed, with the user's fill factor: mass flow = bulk_density x fill_factor x
  pi (R^2 - r_shaft^2) x mean axial speed (throughput.py, whose vertical lift speed is the
  axial speed at gamma = 0);
- a lift-speed target is one of the mean vertical speed, cos(gamma) times the axial one;
- the power terms are the means over a revolution per unit mass, the torque their blade
  power over omega, d(KE)/dt 0 (the kinetic energy is periodic), and the specific energy
  the blade's mean power over the mean lift speed (J per kg and metre of vertical lift).

A grain resting at the bottom of the casing while the blade slides under it (regime
'resting') is conveyed at p omega: periodic.py says when. Where there is neither (the grain
sticks to the blade over part of a revolution, or leaves the edge) the figures are nan and
no speed is found there. Every periodic state is a shooting solve of several revolutions, so
the root finders here start from the vertical screw's answer and shoot each speed from the
Omega of the speeds already solved.

"""

import math

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from . import periodic
from .bulk import DesignError, flows
from .power import froude_number, rpm, specific_energy
from ..core.params import Params

AXIAL, LIFT = 'mean_axial_speed', 'mean_lift_speed'
# What figures() gives beside those of the vertical screw, with units.
TILT_COLUMNS = {'axial_speed': 'm/s', 'period': 's'}
SCAN_POINTS = 11  # blade speeds of the scan before the least-energy minimisation
ENERGY_XTOL = 1e-6  # rad/s, the least-energy speed's tolerance
SPEED_XTOL, SPEED_RTOL = 1e-12, 1e-10  # rad/s and relative: a target speed's tolerances
FIRST_STEP = 0.05  # of the vertical screw's speed: the first step of the bracket search
RESOLVED = 1e-6  # relative: a mean this close to its target meets it
_SOLVED = {}  # (params, omega) -> (PeriodicState, Omega at psi = 0): periodic.solve's answers
_SOLVED_MAX = 4096


class Shooting:
    """The periodic states of one screw at the speeds asked, each shot from its neighbours'."""

    def __init__(self, params: Params):
        """Hold params (gamma > 0); the states solved so far are kept by speed."""
        self.params = params
        self.known = {}  # omega (rad/s) -> Omega at psi = 0 (rad/s), finite ones only

    def state(self, omega: float) -> periodic.PeriodicState:
        """Return the periodic state at omega (rad/s)."""
        omega = float(omega)
        key = (self.params, omega)
        if key not in _SOLVED:
            if len(_SOLVED) >= _SOLVED_MAX:
                _SOLVED.clear()
            _SOLVED[key] = periodic.solve(self.params, omega, self._guess(omega))
        state, start = _SOLVED[key]
        if math.isfinite(start):
            self.known[omega] = start
        return state

    def mean(self, name: str, omega: float) -> float:
        """Return the periodic state's mean ``name`` (m/s) at omega (rad/s); 0 where none."""
        value = getattr(self.state(omega), name)
        return value if math.isfinite(value) else 0.0

    def _guess(self, omega: float):
        """Return Omega at psi = 0 (rad/s) by the line through the two nearest speeds solved."""
        near = sorted(self.known.items(), key=lambda item: abs(item[0] - omega))[:2]
        if not near:
            return None
        if len(near) == 1:  # it changes little with omega: 0.07 rad/s per rad/s at 30 deg
            return near[0][1]
        (w0, s0), (w1, s1) = near
        return s0 + (s1 - s0) * (omega - w0) / (w1 - w0)


def figures(params: Params, omega: float, state: periodic.PeriodicState = None) -> dict:
    """Return throughput.figures of a tilted screw at omega (rad/s), from its periodic state."""
    state = Shooting(params).state(omega) if state is None else state
    power = state.blade_power
    out = {'omega': omega, 'regime': state.regime, 'omega_rpm': rpm(omega),
           'froude': float(froude_number(params, omega)),
           'shaft_torque': power / omega if omega > 0.0 else math.nan,
           'blade_power': power, 'lift_power': state.lift_power,
           'blade_friction_power': state.blade_friction_power,
           'casing_friction_power': state.casing_friction_power,
           'kinetic_power': 0.0 if math.isfinite(power) else math.nan,
           'specific_energy': float(specific_energy(power, state.mean_lift_speed)),
           'lift_efficiency': state.lift_efficiency,
           'volumetric_efficiency': state.volumetric_efficiency,
           'lift_speed': state.mean_lift_speed, 'axial_speed': state.mean_axial_speed,
           'period': state.period}
    out.update(flows(params, state.mean_axial_speed, power))
    return out


def speed_for_mean(params: Params, name: str, target: float, low: float, high: float,
                   vertical_speed) -> float:
    """
    Return the blade speed (rad/s) in [low, high] whose periodic mean ``name`` is target (m/s).

    name is AXIAL or LIFT. The search starts at the vertical screw's speed for the same axial
    speed, vertical_speed(params, axial, low, high). That is throughput.speed_for_lift_speed,
    passed in since throughput.py builds on this module. It steps away from it doubling the
    step until the target is bracketed, then brentq.
    Where there is no periodic state the mean counts as 0. DesignError when the target is
    beyond [low, high], or lies in a jump of the mean (where the periodic state begins).

    """
    what = 'mean lift speed' if name == LIFT else 'mean axial speed'
    if name == LIFT and params.blade.axis_tilt_deg == 90.0:
        raise DesignError('a horizontal screw (axis_tilt_deg 90) lifts nothing: give a '
                          'throughput target instead')
    shots = Shooting(params)

    def mismatch(omega):
        return shots.mean(name, omega) - target

    words = f'{target:.6g} m/s ({what})'
    top = shots.state(high)
    if mismatch(high) < 0.0:
        why = top.message if top.regime == 'none' else \
            f'{getattr(top, name):.6g} m/s there, {top.regime}'
        raise DesignError(f'{words} needs more than {high:g} rad/s ({why})')
    guess = _vertical_speed(vertical_speed, params, target / _lift_share(params, name),
                            low, high)
    lo, hi = _bracket(shots, mismatch, guess, low, high, words)
    omega = brentq(mismatch, lo, hi, xtol=SPEED_XTOL, rtol=SPEED_RTOL, maxiter=200)
    reached = shots.state(omega)
    if not abs(getattr(reached, name) - target) <= RESOLVED * target:
        below = shots.state(lo)
        raise DesignError(
            f'no periodic state has a {what} of {target:.6g} m/s: it jumps from '
            f'{shots.mean(name, lo):.6g} to {shots.mean(name, hi):.6g} m/s near omega = '
            f'{omega:.6g} rad/s, below which {below.message}')
    return omega


def _lift_share(params: Params, name: str) -> float:
    """Return the mean ``name`` over the mean axial speed: cos(gamma) for LIFT, else 1."""
    return math.cos(params.blade.tilt) if name == LIFT else 1.0


def _vertical_speed(vertical_speed, params: Params, axial: float, low: float,
                    high: float) -> float:
    """Return vertical_speed of the screw made vertical for axial (m/s), or mid-range."""
    try:
        return vertical_speed(params.with_values(axis_tilt_deg=0.0), axial, low, high)
    except DesignError:
        return 0.5 * (low + high)


def _bracket(shots: Shooting, mismatch, guess: float, low: float, high: float, words: str):
    """
    Return (a, b) in [low, high] with mismatch(a) < 0 <= mismatch(b), or DesignError.

    mismatch(high) >= 0 (speed_for_mean checks it first).

    """
    step = FIRST_STEP * max(guess, 1.0)
    if mismatch(guess) < 0.0:
        a = guess
        while True:
            b = min(high, a + step)
            if mismatch(b) >= 0.0:
                return a, b
            a, step = b, 2.0 * step
    b = guess
    while b > low:
        a = max(low, b - step)
        if mismatch(a) < 0.0:
            return a, b
        b, step = a, 2.0 * step
    raise DesignError(f'{words} is reached below {low:g} rad/s (it conveys '
                      f'{shots.mean(AXIAL, low):.6g} m/s along the axis there)')


def least_energy_speed(params: Params, low: float, high: float,
                       points: int = SCAN_POINTS) -> float:
    """
    Return the blade speed (rad/s) in [low, high] of the least mean specific energy.

    A scan of ``points`` speeds finds the best, then a bounded scalar minimisation between its
    neighbours refines it. DesignError where no speed lifts, or the least lies at the lowest
    speed of the scan with a periodic state above one without (it falls towards where the
    state ends, as the vertical screw's falls to omega_cr).

    """
    if params.blade.axis_tilt_deg == 90.0:
        raise DesignError('a horizontal screw (axis_tilt_deg 90) lifts nothing: no specific '
                          'energy per metre of lift to minimise')
    shots = Shooting(params)

    def energy(omega):
        value = figures(params, omega, shots.state(omega))['specific_energy']
        return value if math.isfinite(value) else math.inf

    omegas = np.linspace(low, high, points)
    values = np.array([energy(w) for w in omegas])
    if not np.isfinite(values).any():
        raise DesignError(f'no periodic state lifts in [{low:g}, {high:g}] rad/s: '
                          f'{shots.state(high).message}')
    best = int(np.argmin(values))
    # omega = 0 has no state of its own: a least next to it is refined towards 0.
    if best > 0 and omegas[best - 1] > 0.0 and not np.isfinite(values[best - 1]):
        raise DesignError(f'the mean specific energy falls all the way down to '
                          f'{omegas[best]:.6g} rad/s, the lowest speed of the scan with a '
                          f'periodic state: no least-energy speed in [{low:g}, {high:g}] '
                          'rad/s')
    lo, hi = omegas[max(best - 1, 0)], omegas[min(best + 1, points - 1)]
    found = minimize_scalar(energy, bounds=(lo, hi), method='bounded',
                            options={'xatol': ENERGY_XTOL})
    return float(found.x) if found.fun <= values[best] else float(omegas[best])


def scan(params: Params, omegas) -> list:
    """Return figures() at each of omegas (rad/s), shot one from the other."""
    shots = Shooting(params)
    return [figures(params, float(w), shots.state(w)) for w in omegas]
