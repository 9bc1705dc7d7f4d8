"""
Power per unit mass of grain: what the blade delivers and where it goes.

Plain functions of the sample columns (results.Sample names, arrays over the output times)
and the parameters, vectorised over the columns. Everything is per unit mass of grain:
power in W/kg, torque in N m/kg, energy in J/kg; multiply by the mass for W, N m, J.

The blade turns at -omega about z, so its material point at the particle moves with
v_b = omega (y, -x, 0) (geometry.blade_velocity). The blade's contact force on the particle
is N n + F, with n the upward unit normal (eq. 11) and F the friction, tangent to the blade.
Its power is

    P_blade = (N n + F) . v_b = omega tau,   tau = N p u / sqrt(p^2 + u^2) - (r F^u + rho^2 F^a)

with F = F^u e_u + F^a P_a in blade coordinates, because n . v_b = omega p u / sqrt(p^2 + u^2)
(for any theta), e_u . v_b = -omega r and P_a . v_b = -omega rho^2 (rho^2 = r^2 + u^2). tau is
the torque (per unit mass) the shaft gives in its turning direction. Writing v = v_b + v_rel,
n . v_rel = 0 and F . v_rel = -f1 N V while sliding (0 at rest), and the casing's force
-N2 e_r - f2 N2 v / |v| does the work -f2 N2 |v| (the casing is still), so

    P_blade = d(KE)/dt + g v_z + f1 N V / m + f2 N2 |v| / m                  (balance)

in every phase: stage 1 sliding and stuck, on_edge and carried at the casing; in flight and
on the casing wall alone the blade does nothing (N = F = 0). ``work.run_work`` checks
the time integral of this against the trajectory itself.

"""

import math

import numpy as np

from ..core import casing, dynamics
from ..core.params import Params
from ..core.results import CARRIED, LIFTING, Sample, sample_columns, SLIDING, STUCK

RPM_PER_RAD_S = 30.0 / math.pi  # 1 rad/s = 60 / (2 pi) revolutions per minute

# The columns add_power_columns adds, with their units.
POWER_COLUMNS = {
    'omega_rpm': 'rpm',
    'froude': '-',
    'shaft_torque': 'N m/kg',
    'blade_power': 'W/kg',
    'lift_power': 'W/kg',
    'blade_friction_power': 'W/kg',
    'casing_friction_power': 'W/kg',
    'kinetic_power': 'W/kg',
    'specific_energy': 'J/(kg m)',
    'lift_efficiency': '-',
    'volumetric_efficiency': '-',
}


def rpm(omega):
    """Return a blade speed omega (rad/s) in revolutions per minute."""
    return omega * RPM_PER_RAD_S


def rad_per_s(speed_rpm):
    """Return a blade speed given in revolutions per minute in rad/s."""
    return speed_rpm / RPM_PER_RAD_S


def froude_number(params: Params, omega=None):
    """Return R omega^2 / g (-): centrifugal over gravitational acceleration at the casing."""
    omega, gravity = params.omega if omega is None else omega, params.particle.gravity
    if np.ndim(gravity) == 0 and gravity != 0.0:
        return params.blade.outer_radius * omega * omega / gravity
    # Infinite without gravity, nan standing still too (gravity an array: design/batch.py).
    gravity = np.asarray(gravity, dtype=float)
    with np.errstate(divide='ignore', invalid='ignore'):
        return np.where(gravity == 0.0, np.where(np.asarray(omega) == 0.0, np.nan, np.inf),
                        params.blade.outer_radius * omega * omega / gravity)[()]


def _phase_masks(columns) -> dict:
    """Return {phase: boolean array} of the phases on the blade."""
    phase = np.asarray(columns['phase'])
    return {name: phase == name for name in (SLIDING, STUCK, LIFTING, CARRIED)}


def _friction_coordinates(columns, params: Params, masks):
    """
    Return (F^u, F^a): the blade's friction per mass in blade coordinates (m/s^2, 1/s^2).

    Sliding (stage 1): f1 N / m against the relative velocity, (u', a') / V; from rest (V = 0)
    against the frictionless acceleration, as dynamics.sliding_rhs. Stuck: minus the
    frictionless acceleration at rest, which it holds (dynamics.free_acceleration).
    Lifting: f1 N1 / m against s1 P_a / L (s1 the sign of alpha', or of the slip from rest).
    Carried: the holding force along +P_a / L (casing.holding_forces). Otherwise 0.

    """
    blade, part, omega = params.blade, params.particle, params.omega
    u, ud, ad = (np.asarray(columns[name], dtype=float) for name in ('u', 'u_dot', 'alpha_dot'))
    zeros = np.zeros_like(u)
    size = np.asarray(columns['friction_force'], dtype=float) / part.mass
    speed = dynamics.relative_speed(blade, (u, zeros, ud, ad))
    free_ud, free_ad = dynamics.free_acceleration((u, zeros, zeros, zeros), blade, omega,
                                                  part.gravity)
    free = dynamics.metric_norm(blade, u, free_ud, free_ad)
    with np.errstate(divide='ignore', invalid='ignore'):
        from_rest = np.where(free > 0.0, size / free, 0.0)
        slide_u = np.where(speed > 0.0, -size * ud / speed, -from_rest * free_ud)
        slide_a = np.where(speed > 0.0, -size * ad / speed, -from_rest * free_ad)
    _, _, length, _ = casing.edge_terms(blade)
    hold = casing.holding_forces(blade, omega, part.f_casing, part.gravity)[2]
    # casing.slip_sign, for parameters that are arrays too (design/batch.py).
    s1 = np.where(ad != 0.0, np.sign(ad), np.where(hold > 0.0, -1.0, 1.0))
    edge = np.where(masks[LIFTING], -s1 * size / length,
                    np.where(masks[CARRIED], hold / length, 0.0))
    f_u = np.where(masks[SLIDING], slide_u, np.where(masks[STUCK], -free_ud, 0.0))
    f_a = np.where(masks[SLIDING], slide_a, np.where(masks[STUCK], -free_ad, edge))
    return f_u, f_a


def shaft_torque(columns, params: Params):
    """
    Return the torque tau (N m/kg) the shaft gives the grain, in its turning direction.

    tau = N p u / sqrt(p^2 + u^2) - (r F^u + rho^2 F^a) (module docstring); 0 off the blade
    and in the terminal phases.

    """
    blade = params.blade
    masks = _phase_masks(columns)
    u = np.asarray(columns['u'], dtype=float)
    n = np.asarray(columns['normal_force'], dtype=float) / params.particle.mass
    f_u, f_a = _friction_coordinates(columns, params, masks)
    on_blade = masks[SLIDING] | masks[STUCK] | masks[LIFTING] | masks[CARRIED]
    p, r = blade.p, blade.r
    with np.errstate(divide='ignore', invalid='ignore'):
        normal = np.where(on_blade, n * p * u / np.sqrt(p * p + u * u), 0.0)
    return normal - (r * f_u + (r * r + u * u) * f_a)


def lift_power(columns, params: Params):
    """Return the rate of potential energy g v_z (W/kg)."""
    return params.particle.gravity * np.asarray(columns['vz'], dtype=float)


def blade_friction_power(columns, params: Params):
    """Return the power (W/kg) friction on the blade dissipates: f1 N V / m (0 at rest)."""
    return (np.asarray(columns['friction_force'], dtype=float) *
            np.asarray(columns['relative_speed'], dtype=float) / params.particle.mass)


def absolute_speed(columns):
    """Return |v| (m/s), the absolute speed: the sliding speed on the still casing."""
    return np.sqrt(sum(np.asarray(columns[name], dtype=float) ** 2
                       for name in ('vx', 'vy', 'vz')))


def casing_friction_power(columns, params: Params):
    """Return the power (W/kg) friction on the casing dissipates: f2 N2 |v| / m."""
    return (params.particle.f_casing * np.asarray(columns['casing_force'], dtype=float) *
            absolute_speed(columns) / params.particle.mass)


def specific_energy(power, vz):
    """
    Return the blade's energy per unit mass and unit lift height, P / v_z (J/(kg m)).

    nan where the grain does not rise (v_z <= 0).

    """
    vz = np.asarray(vz, dtype=float)
    return ratio(power, vz, vz > 0.0)


def lift_efficiency(power, vz, gravity):
    """Return g v_z / P (-): the share of the blade's power that lifts; nan where P <= 0."""
    power = np.asarray(power, dtype=float)
    return ratio(gravity * np.asarray(vz, dtype=float), power, power > 0.0)


def axial_speed(columns, params: Params):
    """
    Return the velocity along the screw's axis (m/s): v . (sin gamma, 0, cos gamma).

    The axis in frame_id (docs/model.md §11); v_z itself on a vertical screw, to the bit.

    """
    vz = np.asarray(columns['vz'], dtype=float)
    tilt = params.blade.tilt  # one number, or one per member (design/batch.py)
    if not np.any(tilt):
        return vz
    return np.sin(tilt) * np.asarray(columns['vx'], dtype=float) + np.cos(tilt) * vz


def volumetric_efficiency(v_axial, params: Params, omega=None):
    """
    Return v_axial / (p omega) (-): the axial speed over that of a grain turning not at all.

    A grain that does not turn advances p omega along the axis (a nut on a screw); at the
    casing v_axial = p alpha' = p (omega - Omega), so this is 1 - Omega / omega. On a
    vertical screw v_axial is the lift speed v_z. nan at p omega = 0.

    """
    omega = params.omega if omega is None else omega
    screw = params.blade.p * np.asarray(omega, dtype=float)
    return ratio(v_axial, screw, screw != 0.0)


def ratio(numerator, denominator, defined):
    """
    Return numerator / denominator where ``defined``, and nan elsewhere.

    Also nan where the quotient overflows. A denominator of 1e-308 or so, as at a blade speed
    that small, gives no figure worth printing, and no warning either.

    """
    with np.errstate(divide='ignore', invalid='ignore', over='ignore'):
        quotient = np.asarray(numerator, dtype=float) / np.asarray(denominator, dtype=float)
    return np.where(defined & np.isfinite(quotient), quotient, np.nan)


def add_power_columns(columns, params: Params) -> dict:
    """
    Return a copy of columns with the POWER_COLUMNS added (units there), at params.omega.

    kinetic_power, d(KE)/dt per mass, is the balance P_blade - g v_z - the frictions.

    """
    out = dict(columns)
    n = len(np.asarray(columns['u']))
    vz = np.asarray(columns['vz'], dtype=float)
    out['omega_rpm'] = np.full(n, rpm(params.omega))
    out['froude'] = np.full(n, froude_number(params))
    out['shaft_torque'] = shaft_torque(columns, params)
    # The blade's power omega tau = (N n + F) . v_blade (module docstring).
    out['blade_power'] = params.omega * out['shaft_torque']
    out['lift_power'] = lift_power(columns, params)
    out['blade_friction_power'] = blade_friction_power(columns, params)
    out['casing_friction_power'] = casing_friction_power(columns, params)
    out['kinetic_power'] = (out['blade_power'] - out['lift_power'] -
                            out['blade_friction_power'] - out['casing_friction_power'])
    out['specific_energy'] = specific_energy(out['blade_power'], vz)
    out['lift_efficiency'] = lift_efficiency(out['blade_power'], vz, params.particle.gravity)
    out['volumetric_efficiency'] = volumetric_efficiency(axial_speed(columns, params), params)
    return out


def sample_figures(sample: Sample, params: Params) -> dict:
    """Return the POWER_COLUMNS of one Sample, as floats (units in POWER_COLUMNS)."""
    columns = add_power_columns(sample_columns(sample), params)
    return {name: float(columns[name][0]) for name in POWER_COLUMNS}
