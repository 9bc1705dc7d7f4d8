"""
What the engine's snapshots and event records mean: Sample columns, forces, event texts.

Only output, from the engine's state, outside its hot loop, for both front ends: the contact
forces of each phase, the relative speed, the quaternion, the lift height, the event texts.

"""

import math

import numpy as np

from . import dynamics, geometry
from .layout import AUX, E, EVENT_NAMES, NOT_FINISHED, P, PHASE, PHASE_NAMES, Q
from .results import Event, Trajectory
from .rhs import blade_of, edge_forces, edge_gravity, edge_holding, rest_forces, sliding_forces

_NAMES = np.array(PHASE_NAMES, dtype=object)


def phase_names(phase: np.ndarray, term: np.ndarray) -> np.ndarray:
    """Return the names of phase codes: the terminal phase where the run has ended."""
    return _NAMES[np.where(term != NOT_FINISHED, term, phase).astype(int)]


def on_wall(phase: np.ndarray) -> np.ndarray:
    """Tell where phase codes are on the casing wall alone: sliding there, or at rest."""
    return (phase == PHASE.ON_CASING) | (phase == PHASE.STUCK_ON_CASING)


def columns(snaps: np.ndarray, prm: np.ndarray) -> dict:
    """
    Return each Sample field (results.SAMPLE_FIELDS) over snapshots (n, layout.SNAP_WIDTH).

    prm is the member's parameter row (layout.PARAMS); the lift height is from its z0. The
    engine's positions, velocities and orientations are in the screw's frame: they are
    turned into frame_id (geometry.to_frame_id; the same on a vertical screw), the lift
    height is the vertical rise there and axial_advance the rise along the axis.

    """
    blade = blade_of(prm)
    t, phase, omega, u, a, phi = (snaps[:, q] for q in (Q.T, Q.PHASE, Q.OMEGA, Q.U, Q.A, Q.PHI))
    x, yy, z, vx, vy, vz = (snaps[:, q] for q in (Q.X, Q.Y, Q.Z, Q.VX, Q.VY, Q.VZ))
    y = snaps[:, Q.U:Q.U + 4].T
    off = (phase == PHASE.FLIGHT) | on_wall(phase)
    # Relative to the blade's material point at the same place (off the blade), eq. (3) on it.
    bx, by, _ = geometry.blade_velocity(omega, x, yy)
    off_speed = np.sqrt((vx - bx) ** 2 + (vy - by) ** 2 + vz ** 2)
    speed = np.where(off, off_speed, dynamics.relative_speed(blade, y))
    normal, friction, on_casing = forces(snaps, prm)
    rho = np.where(off, np.hypot(x, yy), np.hypot(blade.r, u))
    tilt, axial = prm[P.TILT], z - prm[P.Z0]
    x, yy, z = geometry.to_frame_id(tilt, x, yy, z)
    vx, vy, vz = geometry.to_frame_id(tilt, vx, vy, vz)
    z0 = geometry.to_frame_id(tilt, snaps[:, Q.X0], 0.0, prm[P.Z0])[2]
    out = {'t': t, 'x': x, 'y': yy, 'z': z, 'vx': vx, 'vy': vy, 'vz': vz, 'u': u, 'alpha': a,
           'u_dot': snaps[:, Q.UD], 'alpha_dot': snaps[:, Q.AD], 'rho': rho,
           'lift_height': z - z0, 'normal_force': normal, 'friction_force': friction,
           'relative_speed': speed, 'casing_force': on_casing, 'axial_advance': axial}
    out['quaternion'] = np.column_stack(geometry.quaternion_to_frame_id(
        tilt, geometry.surface_quaternion(blade, phi, u, a)))
    out['phase'] = phase_names(phase, snaps[:, Q.TERM])
    return out


def frame_id_positions(snaps: np.ndarray, prm: np.ndarray) -> tuple:
    """
    Return (x, y, z, lift_height, axial_advance), m, of members' snapshots in frame_id.

    snaps (n, ..., SNAP_WIDTH) of n members whose parameter rows are prm (n, PARAM_WIDTH);
    each result has the shape of snaps[..., 0]. Turned by each member's tilt as
    geometry.to_frame_id turns them (left as they are on a vertical screw); the lift height
    is the rise of frame_id's z, axial_advance that of the screw's z, from the start point.

    """
    shape = (len(prm),) + (1,) * (snaps.ndim - 2)
    tilt, z0 = prm[:, P.TILT].reshape(shape), prm[:, P.Z0].reshape(shape)
    x, y, z = snaps[..., Q.X], snaps[..., Q.Y], snaps[..., Q.Z]
    c, s, vertical = np.cos(tilt), np.sin(tilt), tilt == 0.0
    x_w = np.where(vertical, x, c * x + s * z)
    z_w = np.where(vertical, z, c * z - s * x)
    z0_w = np.where(vertical, z0, c * z0 - s * snaps[..., Q.X0])
    return x_w, y, z_w, z_w - z0_w, z - z0


def forces(snaps: np.ndarray, prm: np.ndarray):
    """
    Return (N, friction, N2) in newtons at the snapshots, by the rules of each phase.

    The rules are the engine's (rhs.py) on arrays: on the blade eq. (14) with the ramp's
    Euler terms (docs/model.md §10), held by static friction when stuck; on the edge eqs.
    (C1)-(C3) or, carried, the holding forces; on the wall N2 = m R psi'^2.

    """
    mass, f1 = prm[P.MASS], prm[P.FRICTION]
    phase, omega, omega_dot = snaps[:, Q.PHASE], snaps[:, Q.OMEGA], snaps[:, Q.OMEGA_DOT]
    y = snaps[:, Q.U:Q.U + 4].T
    phi = snaps[:, Q.PHI]
    normal = mass * sliding_forces(prm, y, phi, omega, omega_dot)[2]
    friction = f1 * normal
    on_casing = np.zeros(len(phase))
    # Each phase's rule on its rows alone, if any: on numpy, even an empty row set costs
    # microseconds a call, and the node takes one snapshot a tick.
    stuck = phase == PHASE.STUCK
    if stuck.any():
        held = rest_forces(prm, y[0, stuck], y[1, stuck], phi[stuck], omega[stuck],
                           omega_dot[stuck])[1]
        friction[stuck] = mass * held
    on_edge = phase == PHASE.ON_EDGE
    if on_edge.any():
        _, n1, n2 = edge_forces(prm, y[3, on_edge], snaps[on_edge, Q.S1], omega[on_edge],
                                omega_dot[on_edge], *edge_gravity(prm, y[1, on_edge],
                                                                  phi[on_edge]))
        normal[on_edge], friction[on_edge], on_casing[on_edge] = \
            mass * n1, f1 * mass * n1, mass * n2
    carried = phase == PHASE.CARRIED
    if carried.any():
        n1, n2, hold = edge_holding(prm, omega[carried], omega_dot[carried],
                                    *edge_gravity(prm, y[1, carried], phi[carried]))
        normal[carried], friction[carried], on_casing[carried] = \
            mass * n1, mass * np.abs(hold), mass * n2
    off = (phase == PHASE.FLIGHT) | on_wall(phase)
    normal[off] = friction[off] = 0.0
    wall = on_wall(phase)
    if wall.any():  # N2 = m R psi'^2, the tangential speed squared over R
        tangential = snaps[wall, Q.VX] ** 2 + snaps[wall, Q.VY] ** 2
        on_casing[wall] = mass * tangential / prm[P.OUTER_RADIUS]
        if prm[P.G_CROSS] != 0.0:  # gravity across a tilted axis, radial sin psi = x / R
            on_casing[wall] += mass * prm[P.G_CROSS] * snaps[wall, Q.X] / prm[P.OUTER_RADIUS]
    return normal, friction, on_casing


def samples(snaps: np.ndarray, prm: np.ndarray) -> list:
    """Return the snapshots as Sample objects (prm: the member's parameter row)."""
    traj = Trajectory(columns(snaps, prm), (), '', 0, '')
    return [traj.sample(i) for i in range(len(traj))]


def events(records: np.ndarray, prm: np.ndarray) -> list:
    """Return event records (n, EVENT_WIDTH) as results.Event objects, with their texts."""
    if not len(records):
        return []
    found = samples(np.ascontiguousarray(records[:, E.SNAP:]), prm)
    return [Event(EVENT_NAMES[int(r[E.CODE])], s.t, s, event_detail(r, s, prm),
                  float(r[E.LOST])) for r, s in zip(records, found)]


def event_detail(record: np.ndarray, sample, prm: np.ndarray) -> str:
    """Return the text of an event record whose sample (just after it) is given."""
    name, aux, lost = EVENT_NAMES[int(record[E.CODE])], int(record[E.AUX]), record[E.LOST]
    if name == 'slip':
        return 'the holding force exceeds static friction'
    if name == 'stick' and aux == AUX.ON_WALL:
        return 'at rest on the casing wall alone, held by its friction'
    if name == 'lift_off':
        return 'onto the casing wall alone' if aux == AUX.ONTO_WALL else ''
    if name == 'at_casing':
        return f'lost {lost:.6g} J at the casing'
    if name == 'landing':
        where = {AUX.ON_EDGE: 'landing on the edge',
                 AUX.EDGE_ARRIVES: 'as the edge reaches it at rest on the wall'}.get(
                     aux, 'of normal impact')
        return f'lost {lost:.6g} J {where}'
    if name == 'discharge':
        speed = math.sqrt(sample.vx ** 2 + sample.vy ** 2 + sample.vz ** 2)
        return f'absolute speed {speed:.9g} m/s'
    if name == 'error' and aux == AUX.PAINLEVE:
        return (f'no consistent contact forces on the edge at t = {sample.t:.9g} s (Painleve: '
                f'casing_friction {prm[P.F_CASING]:g} is too large for this '
                'blade)')
    if name == 'error' and aux == AUX.UNDERFLOW:
        return (f'integration failed: step size fell below {record[E.VALUE]:.3g} s at '
                f't = {sample.t} s')
    return ''
