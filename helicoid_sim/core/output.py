"""
What the engine's snapshots and event records mean: Sample columns, forces, event texts.

Only output, from the engine's state, outside its hot loop, for both front ends: the contact
forces of each phase, the relative speed, the quaternion, the lift height, the event texts.

"""

import math

import numpy as np

from . import casing, dynamics, geometry, ramp
from .layout import AUX_ON_EDGE, AUX_ONTO_WALL, AUX_PAINLEVE, AUX_UNDERFLOW, CARRIED, E_AUX, \
    E_CODE, E_LOST, E_SNAP, E_VALUE, EVENT_NAMES, FLIGHT, LIFTING, NOT_FINISHED, ON_CASING, \
    PHASE_NAMES, Q_A, Q_AD, Q_OMEGA, Q_OMEGA_DOT, Q_PHASE, Q_PHI, Q_S1, Q_T, Q_TERM, Q_U, Q_UD, \
    Q_VX, Q_VY, Q_VZ, Q_X, Q_Y, Q_Z, STUCK
from .params import Params
from .results import Event, Trajectory

_NAMES = np.array(PHASE_NAMES, dtype=object)


def phase_names(phase: np.ndarray, term: np.ndarray) -> np.ndarray:
    """Return the names of phase codes: the terminal phase where the run has ended."""
    return _NAMES[np.where(term != NOT_FINISHED, term, phase).astype(int)]


def columns(snaps: np.ndarray, params: Params, z0: float) -> dict:
    """Return each Sample field (results.SAMPLE_FIELDS) over snapshots (n, layout.SNAP_WIDTH)."""
    blade = params.blade
    t, phase, omega, u, a, phi = (snaps[:, q] for q in (Q_T, Q_PHASE, Q_OMEGA, Q_U, Q_A, Q_PHI))
    x, yy, z, vx, vy, vz = (snaps[:, q] for q in (Q_X, Q_Y, Q_Z, Q_VX, Q_VY, Q_VZ))
    y = snaps[:, Q_U:Q_U + 4].T
    off = (phase == FLIGHT) | (phase == ON_CASING)
    # Relative to the blade's material point at the same place (off the blade), eq. (3) on it.
    bx, by, _ = geometry.blade_velocity(omega, x, yy)
    off_speed = np.sqrt((vx - bx) ** 2 + (vy - by) ** 2 + vz ** 2)
    speed = np.where(off, off_speed, dynamics.relative_speed(blade, y))
    normal, friction, on_casing = forces(snaps, params)
    rho = np.where(off, np.hypot(x, yy), np.hypot(blade.r, u))
    out = {'t': t, 'x': x, 'y': yy, 'z': z, 'vx': vx, 'vy': vy, 'vz': vz, 'u': u, 'alpha': a,
           'u_dot': snaps[:, Q_UD], 'alpha_dot': snaps[:, Q_AD], 'rho': rho,
           'lift_height': z - z0, 'normal_force': normal, 'friction_force': friction,
           'relative_speed': speed, 'casing_force': on_casing}
    out['quaternion'] = np.column_stack(geometry.surface_quaternion(blade, phi, u, a))
    out['phase'] = phase_names(phase, snaps[:, Q_TERM])
    return out


def forces(snaps: np.ndarray, params: Params):
    """Return (N, friction, N2) in newtons at the snapshots, by the rules of each phase."""
    blade, part = params.blade, params.particle
    mass, g, f1, f2 = part.mass, part.gravity, part.friction, part.f_casing
    phase, omega, y = snaps[:, Q_PHASE], snaps[:, Q_OMEGA], snaps[:, Q_U:Q_U + 4].T
    omega_dot = snaps[:, Q_OMEGA_DOT]
    # On the blade (sliding, stuck): eq. (14) with the ramp's Euler terms (docs/model.md
    # §10); held by static friction when stuck: the frictionless acceleration at rest.
    du, da = ramp.euler_acceleration(y[0], blade.r, blade.p, omega_dot)
    normal = mass * (dynamics.normal_force_per_mass(y, blade, omega, g)
                     + ramp.euler_normal_force_per_mass(y[0], blade.p, omega_dot))
    u_dd, a_dd = dynamics.free_acceleration((y[0], y[1], 0.0 * y[0], 0.0 * y[0]), blade,
                                            omega, g)
    hold = dynamics.metric_norm(blade, y[0], u_dd + du, a_dd + da)
    friction = np.where(phase == STUCK, mass * hold, f1 * normal)
    on_casing = np.zeros(len(phase))
    lifting = phase == LIFTING
    if lifting.any():  # eqs. (C1)-(C3)
        _, n1, n2 = casing.contact_forces(y[3, lifting], blade, omega[lifting], f1, f2, g,
                                          snaps[lifting, Q_S1])
        ramping = lifting & (omega_dot != 0.0)
        if ramping.any():
            _, dn1, dn2 = ramp.edge_euler_terms(
                y[3, ramping], blade.r, blade.p, blade.outer_radius, omega[ramping],
                omega_dot[ramping], f1, f2, snaps[ramping, Q_S1])
            n1[ramping[lifting]] += dn1
            n2[ramping[lifting]] += dn2
        normal[lifting], friction[lifting], on_casing[lifting] = \
            mass * n1, f1 * mass * n1, mass * n2
    carried = phase == CARRIED
    if carried.any():  # at rest on the edge: the holding forces
        n1, n2, hold = casing.holding_forces(blade, omega[carried], f2, g)
        ramping = carried & (omega_dot != 0.0) & (omega != 0.0)
        if ramping.any():
            dn1, dn2, d_hold = ramp.carried_euler_terms(
                blade.r, blade.p, blade.outer_radius, omega[ramping], omega_dot[ramping], f2)
            which = ramping[carried]
            n1[which], n2[which], hold[which] = n1[which] + dn1, n2[which] + dn2, \
                hold[which] + d_hold
        normal[carried], friction[carried], on_casing[carried] = \
            mass * n1, mass * np.abs(hold), mass * n2
    off = (phase == FLIGHT) | (phase == ON_CASING)
    normal[off] = friction[off] = 0.0
    wall = phase == ON_CASING
    if wall.any():  # N2 = m R psi'^2, the tangential speed squared over R
        tangential = snaps[wall, Q_VX] ** 2 + snaps[wall, Q_VY] ** 2
        on_casing[wall] = mass * tangential / blade.outer_radius
    return normal, friction, on_casing


def samples(snaps: np.ndarray, params: Params, z0: float) -> list:
    """Return the snapshots as Sample objects."""
    traj = Trajectory(columns(snaps, params, z0), (), '', 0, '')
    return [traj.sample(i) for i in range(len(traj))]


def events(records: np.ndarray, params: Params, z0: float) -> list:
    """Return event records (n, EVENT_WIDTH) as results.Event objects, with their texts."""
    if not len(records):
        return []
    found = samples(np.ascontiguousarray(records[:, E_SNAP:]), params, z0)
    return [Event(EVENT_NAMES[int(r[E_CODE])], s.t, s, event_detail(r, s, params),
                  float(r[E_LOST])) for r, s in zip(records, found)]


def event_detail(record: np.ndarray, sample, params: Params) -> str:
    """Return the text of an event record whose sample (just after it) is given."""
    name, aux, lost = EVENT_NAMES[int(record[E_CODE])], int(record[E_AUX]), record[E_LOST]
    if name == 'slip':
        return 'the holding force exceeds static friction'
    if name == 'lift_off':
        return 'onto the casing wall alone' if aux == AUX_ONTO_WALL else ''
    if name == 'at_casing':
        return f'lost {lost:.6g} J at the casing'
    if name == 'landing':
        where = 'landing on the edge' if aux == AUX_ON_EDGE else 'of normal impact'
        return f'lost {lost:.6g} J {where}'
    if name == 'discharge':
        speed = math.sqrt(sample.vx ** 2 + sample.vy ** 2 + sample.vz ** 2)
        return f'absolute speed {speed:.9g} m/s'
    if name == 'error' and aux == AUX_PAINLEVE:
        return (f'no consistent contact forces on the edge at t = {sample.t:.9g} s (Painleve: '
                f'casing_friction {params.particle.f_casing:g} is too large for this '
                'blade)')
    if name == 'error' and aux == AUX_UNDERFLOW:
        return (f'integration failed: step size fell below {record[E_VALUE]:.3g} s at '
                f't = {sample.t} s')
    return ''
