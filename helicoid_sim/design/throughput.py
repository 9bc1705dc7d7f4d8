"""
Design figures at the casing's steady state, and the blade speed that meets a target.

The steady state (steady.py) of one grain on the blade's edge and the casing, turned into
what a conveyor is judged by: the power terms of power.py at that state, and the throughput
under the single-grain assumption that every grain of the fill moves as the one at the
casing, with the axial speed v_z of the steady lift:

    volume flow Q = fill_factor pi (R^2 - r_shaft^2) v_z          (m^3/s; x 3600 for m^3/h)
    mass flow     = bulk_density Q                                  (kg/s; x 3.6 for t/h)
    drive power per metre of height = P_blade/m x bulk_density fill_factor pi (R^2 - r_shaft^2)

(W/m: the power per unit mass times the grain's mass per metre of screw). It overestimates:
grains nearer the shaft turn with the blade more and rise slower, which DEM studies of
vertical screws show. v_z <= 0 (carried, or sliding down) gives no flow.

On a tilted screw (axis_tilt_deg > 0) the same answers come from the periodic state's means
(inclined.py): the bulk is taken to move along the axis at the single grain's mean axial
speed, with the user's fill factor, and v_z above is that axial speed.

"""

from dataclasses import replace
import math
import sys

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from . import inclined, steady
# The bulk's flow (bulk.py), which callers also take from this module.
from .bulk import (annulus_area, DesignError, flows, mass_per_height,  # noqa: F401
                   SECONDS_PER_HOUR)
from .power import add_power_columns, POWER_COLUMNS
from ..core import casing
from ..core.params import Params, SPECS
from ..core.results import CARRIED, LIFTING

FLOW_COLUMNS = {
    'lift_speed': 'm/s',
    'volume_flow': 'm^3/h',
    'mass_flow': 't/h',
    'drive_power_per_height': 'W/m',
}
# What figures() returns beside omega and the regime, with units.
FIGURE_UNITS = dict(POWER_COLUMNS, **FLOW_COLUMNS)
SCAN_POINTS = 201  # blade speeds of the scan before the least-energy minimisation
# brentq's steps: halving [5e-324, 1000] rad/s down to a float step takes about 1,100.
MAX_ITERATIONS = 4000


def steady_columns(params: Params, state: steady.SteadyState) -> dict:
    """
    Return the steady state as sample columns of length 1 (results.Sample names).

    At psi = 0 on the edge: x = 0, y = R, v = R Omega e_psi + v_z e_z with e_psi = (1, 0, 0)
    (casing.py). A state with no steady motion (regime none) gives nan.

    """
    blade, part = params.blade, params.particle
    u_c, _, length, _ = casing.edge_terms(blade)
    if state.regime == steady.CARRIED:
        hold = casing.holding_forces(blade, state.omega, part.f_casing, part.gravity)[2]
        phase, friction = CARRIED, part.mass * abs(hold)
    else:
        phase, friction = LIFTING, part.friction * state.normal_force
    values = {'t': 0.0, 'x': 0.0, 'y': blade.outer_radius, 'z': 0.0,
              'vx': blade.outer_radius * state.angular_velocity, 'vy': 0.0,
              'vz': state.lift_speed, 'u': u_c, 'alpha': 0.0, 'u_dot': 0.0,
              'alpha_dot': state.alpha_dot, 'rho': blade.outer_radius, 'lift_height': 0.0,
              'normal_force': state.normal_force, 'friction_force': friction,
              'relative_speed': abs(state.alpha_dot) * length,
              'casing_force': state.casing_force, 'axial_advance': 0.0}
    columns = {name: np.array([value], dtype=float) for name, value in values.items()}
    columns['phase'] = np.array([phase], dtype=object)
    return columns


def figures(params: Params, omega: float = None) -> dict:
    """
    Return the design figures at the steady state at omega (rad/s; default params.omega).

    omega, regime, the POWER_COLUMNS and FLOW_COLUMNS (units in FIGURE_UNITS): per unit mass
    of grain for the power terms, for the whole fill for the flows. nan without a steady
    state (regime none).

    """
    omega = params.omega if omega is None else float(omega)
    if params.blade.axis_tilt_deg > 0.0:
        return inclined.figures(params, omega)
    state = steady.steady_state(params, omega)
    at = replace(params, omega=omega)
    columns = add_power_columns(steady_columns(at, state), at)
    out = {'omega': omega, 'regime': state.regime}
    out.update({name: float(columns[name][0]) for name in POWER_COLUMNS})
    if state.regime == steady.NONE:
        out.update({name: math.nan for name in POWER_COLUMNS if name not in
                    ('omega_rpm', 'froude')})
    out['lift_speed'] = state.lift_speed
    out.update(flows(params, state.lift_speed, out['blade_power']))
    return out


def lift_speed_for_throughput(params: Params, tonnes_per_hour: float) -> float:
    """
    Return the axial speed (m/s) that carries tonnes_per_hour (t/h) of grain.

    The steady lift speed of a vertical screw, the periodic state's mean axial speed of a
    tilted one.

    """
    per_second = tonnes_per_hour * 1000.0 / SECONDS_PER_HOUR  # kg/s
    bulk = params.bulk
    if bulk.fill_factor <= 0.0:
        raise DesignError('fill_factor is 0: no speed carries any throughput')
    return per_second / (bulk.bulk_density * bulk.fill_factor * annulus_area(params))


def speed_for_throughput(params: Params, tonnes_per_hour: float, low: float = 0.0,
                         high: float = None) -> float:
    """Return the blade speed (rad/s) in [low, high] that carries tonnes_per_hour (t/h)."""
    speed = lift_speed_for_throughput(params, tonnes_per_hour)
    if params.blade.axis_tilt_deg > 0.0:
        low, high = omega_range(params, low, high)
        _check_target(speed)
        return inclined.speed_for_mean(params, inclined.AXIAL, speed, low, high,
                                       speed_for_lift_speed)
    return speed_for_lift_speed(params, speed, low, high)


def omega_range(params: Params, low: float = 0.0, high: float = None):
    """Return (low, high) (rad/s), checked against the range of the omega parameter."""
    top = SPECS['omega'].high
    high = top if high is None else high
    if not (math.isfinite(low) and math.isfinite(high) and 0.0 <= low < high <= top):
        raise DesignError(f'the omega range must be 0 <= LO < HI <= {top:g} rad/s, got '
                          f'{low:g} {high:g}')
    return low, high


def speed_for_lift_speed(params: Params, lift_speed: float, low: float = 0.0,
                         high: float = None) -> float:
    """
    Return the blade speed (rad/s) in [low, high] whose steady lift speed is lift_speed (m/s).

    The steady lift speed rises with omega above omega_cr (a test checks it on a fine scan),
    so the root is bracketed by [max(low, omega_cr), high] and found with brentq. A target
    below the lift at the first float above omega_cr (about 5e-17 m/s) gives that speed: no
    blade speed resolves a smaller lift. On a tilted screw the periodic state's mean lift
    speed is the target (inclined.speed_for_mean).

    """
    low, high = omega_range(params, low, high)
    _check_target(lift_speed)
    if params.blade.axis_tilt_deg > 0.0:
        return inclined.speed_for_mean(params, inclined.LIFT, lift_speed, low, high,
                                       speed_for_lift_speed)
    critical = _lifting_from(params, low, high)
    start = max(low, critical)

    def mismatch(omega):
        return steady.steady_state(params, omega).lift_speed - lift_speed

    top = steady.steady_state(params, high)
    if not math.isfinite(top.lift_speed):
        raise DesignError(f'no steady lift at {high:g} rad/s to reach {lift_speed:.6g} m/s: '
                          f'{top.message}')
    if top.lift_speed < lift_speed:
        raise DesignError(f'{lift_speed:.6g} m/s needs more than {high:g} rad/s (it lifts '
                          f'{top.lift_speed:.6g} m/s there)')
    if start > critical and mismatch(start) > 0.0:
        raise DesignError(f'{lift_speed:.6g} m/s is reached below {low:g} rad/s (it lifts '
                          f'{mismatch(start) + lift_speed:.6g} m/s there)')
    if start == critical:  # at omega_cr the lift is 0 (or the state is decided by rounding)
        start = math.nextafter(critical, math.inf)
        if mismatch(start) >= 0.0:  # the target is below the least lift resolved
            return start
    # To a few float steps of omega: near omega_cr a step changes the lift by about 5e-17 m/s.
    # A tiny target above omega_cr = 0 may need a bisection through every binary exponent.
    try:
        return brentq(mismatch, start, high, xtol=1e-300, rtol=4.0 * sys.float_info.epsilon,
                      maxiter=MAX_ITERATIONS)
    except RuntimeError:  # not converged
        raise DesignError(f'no blade speed for {lift_speed:.6g} m/s found in {MAX_ITERATIONS} '
                          f'steps of the root finder in [{start:.6g}, {high:g}] rad/s') from None


def _check_target(speed: float) -> None:
    """Raise DesignError unless speed (m/s) is a positive number."""
    if not (math.isfinite(speed) and speed > 0.0):
        raise DesignError(f'the target lift speed must be a positive number of m/s, got '
                          f'{speed:g}')


def least_energy_speed(params: Params, low: float, high: float,
                       points: int = SCAN_POINTS) -> float:
    """
    Return the blade speed (rad/s) in [low, high] of the least steady specific energy.

    A scan of ``points`` speeds over the part of the range above omega_cr finds the best,
    then a bounded scalar minimisation between its neighbours refines it. On a tilted
    screw the mean specific energy of the periodic state (inclined.least_energy_speed).

    """
    low, high = omega_range(params, low, high)
    if params.blade.axis_tilt_deg > 0.0:
        return inclined.least_energy_speed(params, low, high)
    critical = _lifting_from(params, low, high)
    start = max(low, math.nextafter(critical, math.inf))
    omegas = np.linspace(start, high, points)
    energy = np.array([_specific_energy(params, w) for w in omegas])
    if not np.isfinite(energy).any():
        raise DesignError(f'no steady lift in [{start:.6g}, {high:g}] rad/s')
    best = int(np.nanargmin(np.where(np.isfinite(energy), energy, np.nan)))
    if best == np.argmax(np.isfinite(energy)) and start > low:  # least at omega_cr's side
        raise DesignError(_falling_to(params, critical, high))
    lo, hi = omegas[max(best - 1, 0)], omegas[min(best + 1, points - 1)]
    found = minimize_scalar(lambda w: _specific_energy(params, w), bounds=(lo, hi),
                            method='bounded', options={'xatol': 1e-10})
    return float(found.x) if found.fun <= energy[best] else float(omegas[best])


def _lifting_from(params: Params, low: float, high: float) -> float:
    """Return omega_cr (rad/s), or raise DesignError when it is not below high (rad/s)."""
    critical = steady.critical_speed(params)
    if math.isinf(critical):
        raise DesignError('it never rises at any blade speed: omega_cr is infinite (no '
                          'casing friction, or a blade too steep for friction f1)')
    if not critical < high:
        raise DesignError(f'it does not rise below {high:g} rad/s: omega_cr = '
                          f'{critical:.6g} rad/s is above the range [{low:g}, {high:g}]')
    return critical


def _falling_to(params: Params, critical: float, high: float) -> str:
    """Return why a specific energy least at omega_cr (rad/s) has no least-energy speed."""
    why = (' (gravity 0: lifting takes no work, and the friction per metre lifted falls '
           'with the speed)' if params.particle.gravity == 0.0 else '')
    return (f'the specific energy falls all the way down to omega_cr = {critical:.6g} '
            f'rad/s, where the lift stops: no least-energy speed up to {high:g} rad/s{why}')


def _specific_energy(params: Params, omega: float) -> float:
    """Return the steady specific energy (J/(kg m)) at omega (rad/s); inf where none."""
    value = figures(params, omega)['specific_energy']
    return value if math.isfinite(value) else math.inf
