"""
The casing wall alone on a tilted screw against Newton's law on the cylinder, in the test.

A grain flung off the blade reaches the casing in flight and goes on on the wall alone. From
the Simulator's state there, turned into the screw's frame, Newton's law with the cylinder
x^2 + y^2 = R^2 as the one constraint (written below from the parametrisation: gravity
(g sin gamma, 0, -g cos gamma), the wall's push N2 inward, its friction f2 N2 against the
velocity) follows it as it slides and is stopped by the wall's friction. The positions agree
with the Simulator's to 1e-8 m, the grain comes to rest where Newton's law says, and the
wall's static friction holds it there (|gravity along the wall| <= f2 N2), in the phase
stuck_on_casing. The blade's edge, turning at omega, reaches it at the time the blade's
parametrisation gives (landing), and the grain goes on on the edge with the part of its
relative velocity along it. At gamma 30, 60 and 90 degrees, for both blades (docs/model.md
§11). A grain flung over the top leaves the wall where Newton's N2 falls to 0.

"""

import math

from helicoid_sim.core import Params, Simulator
import helpers
from helpers import G, TIGHT
import numpy as np
import pytest
from scipy.integrate import solve_ivp

PAPER = dict(helpers.PAPER, **TIGHT)
POSITION_TOL = 1e-8   # m
TIME_TOL = 1e-8       # s
# Newton's law is followed to this speed (m/s); the engine's stop is at 1e-7 m/s: the
# distance between the two is below 1e-14 m at the decelerations here.
REST_SPEED = 1e-9
F2 = 2.5              # casing friction: held on the wall from gamma = atan(1 / f2) = 21.8 deg
OMEGA = 2.0           # rad/s
# Flung off the blade (N < 0 at the start): it flies to the casing and lands on the wall.
START = {'start_radius': 0.05, 'start_u_dot': 1.0, 'start_alpha_dot': 50.0}
ANGLE = {'closed': 3.0, 'open': 4.5}   # rad, the start's alpha: it comes to rest on the wall


def turned(gamma, v):
    """Return the vector v of frame_id in the screw's frame: R_y(-gamma) v."""
    c, s = math.cos(gamma), math.sin(gamma)
    return np.array([c * v[0] - s * v[2], v[1], s * v[0] + c * v[2]])


def unturned(gamma, v):
    """Return the vector v (3, ...) of the screw's frame in frame_id: R_y(gamma) v."""
    return turned(-gamma, v)


def wall_forces(state, gravity, f2):
    """
    Return (the acceleration, m/s^2; N2/m) on the cylinder x^2 + y^2 = R^2, in the screw's frame.

    m a = m gravity - N2 e_r - f2 N2 v / |v|, and the constraint's second derivative,
    x a_x + y a_y + v_x^2 + v_y^2 = 0, gives a . e_r = -(v_x^2 + v_y^2) / rho, so
    N2 (1 + f2 v_r / |v|) = gravity . e_r + (v_x^2 + v_y^2) / rho.

    """
    pos, vel = state[:3], state[3:]
    rho = math.hypot(pos[0], pos[1])
    e_r = np.array([pos[0], pos[1], 0.0]) / rho
    along = vel / np.linalg.norm(vel)
    n2 = (gravity @ e_r + (vel[0] ** 2 + vel[1] ** 2) / rho) / (1.0 + f2 * along @ e_r)
    return gravity - n2 * e_r - f2 * n2 * along, n2


def edge_alpha(blade, omega, t, pos):
    """
    Return alpha (rad) of the blade's outer edge at the polar angle of pos at t (s).

    The blade point (r cos a - u sin a, r sin a + u cos a, p a) turned by phi = -omega t
    about the axis (docs/model.md §1, §2), with u = u_c = sqrt(R^2 - r^2); within a turn.

    """
    phi = -omega * t
    bx = math.cos(phi) * pos[0] + math.sin(phi) * pos[1]
    by = -math.sin(phi) * pos[0] + math.cos(phi) * pos[1]
    u_c = math.sqrt(bx * bx + by * by - blade.r ** 2)
    return math.atan2(by, bx) - math.atan2(u_c, blade.r)


def newton_on_the_wall(start, t0, t_end, gravity, f2, times):
    """Follow the grain on the wall from state start at t0 until it stops; (solution, t)."""
    def stopped(t, state):
        return np.linalg.norm(state[3:]) - REST_SPEED
    stopped.terminal, stopped.direction = True, -1.0

    def rhs(t, state):
        return np.concatenate([state[3:], wall_forces(state, gravity, f2)[0]])

    solution = solve_ivp(rhs, (t0, t_end), start, method='DOP853', t_eval=times,
                         events=stopped, rtol=1e-12, atol=1e-14, dense_output=True)
    assert solution.success and solution.t_events[0].size == 1, 'it does not stop'
    return solution, solution.t_events[0][0]


@pytest.mark.slow
@pytest.mark.parametrize('gamma_deg', [30.0, 60.0, 90.0])
@pytest.mark.parametrize('kind', ['closed', 'open'])
def test_the_wall_alone_follows_newtons_law_to_rest_and_the_edge_takes_it(kind, gamma_deg):
    omega = OMEGA
    params = Params.from_flat(dict(PAPER, helicoid_type=kind, omega=omega, casing_friction=F2,
                                   axis_tilt_deg=gamma_deg, start_angle=ANGLE[kind], **START))
    gamma, blade = math.radians(gamma_deg), params.blade
    gravity = np.array([G * math.sin(gamma), 0.0, -G * math.cos(gamma)])
    events = Simulator(params).run(4.0).events
    names = [(e.type, e.sample.phase) for e in events]
    at_wall = names.index(('at_casing', 'on_casing'))
    assert names[at_wall + 1:at_wall + 3] == [('stick', 'stuck_on_casing'),
                                              ('landing', 'on_edge')], names
    entry, rest, landing = events[at_wall:at_wall + 3]
    times = np.linspace(entry.t, rest.t, 401)[1:-1]
    run = Simulator(params).run(rest.t, np.append(0.0, times))
    assert set(run.column('phase')[1:]) == {'on_casing'}

    s = entry.sample
    start = np.concatenate([turned(gamma, (s.x, s.y, s.z)), turned(gamma, (s.vx, s.vy, s.vz))])
    newton, t_rest = newton_on_the_wall(start, entry.t, rest.t + 1.0, gravity, F2, times)
    simulated = np.column_stack([run.column(n)[1:] for n in ('x', 'y', 'z')])
    error = np.max(np.linalg.norm(unturned(gamma, newton.y[:3]).T - simulated, axis=1))
    assert error < POSITION_TOL, f'sliding on the wall: positions differ by {error:.2e} m'

    # At rest where Newton's law stops it, and held there by the wall's static friction.
    assert abs(rest.t - t_rest) < 1e-6   # s: the speed falls linearly, the stop at 1e-7 m/s
    at_rest = newton.sol(t_rest)[:3]
    r = rest.sample
    assert np.linalg.norm(unturned(gamma, at_rest) - (r.x, r.y, r.z)) < POSITION_TOL
    e_r = np.array([at_rest[0], at_rest[1], 0.0]) / math.hypot(at_rest[0], at_rest[1])
    push = gravity @ e_r
    pull = np.linalg.norm(gravity - push * e_r)
    assert push > 0.0 and pull <= F2 * push
    assert r.casing_force == pytest.approx(params.particle.mass * push, rel=1e-9)

    # The edge comes round: alpha of the edge at the grain's place rises at omega, and the
    # sheet below the grain (z - p alpha, modulo a turn) reaches it.
    gap = (at_rest[2] - blade.p * edge_alpha(blade, omega, rest.t, at_rest)) % (
        2.0 * math.pi * blade.p)
    t_land = rest.t + gap / (blade.p * omega)
    assert abs(landing.t - t_land) < TIME_TOL
    l_ = landing.sample
    assert np.linalg.norm(unturned(gamma, at_rest) - (l_.x, l_.y, l_.z)) < POSITION_TOL
    length2 = blade.outer_radius ** 2 + blade.p ** 2
    assert l_.alpha_dot == pytest.approx(blade.outer_radius ** 2 * omega / length2, rel=1e-9)
    lost = 0.5 * params.particle.mass * (blade.outer_radius * omega * blade.p) ** 2 / length2
    assert landing.energy_lost == pytest.approx(lost, rel=1e-9)


@pytest.mark.slow
def test_gravity_pulls_a_grain_off_the_wall_alone_where_newtons_n2_falls_to_zero():
    """
    Flung over the top of the casing at 60 degrees, the grain leaves the wall for a flight.

    It leaves where Newton's N2 on the cylinder falls through 0, with the wall's velocity there.

    """
    gamma = math.radians(60.0)
    params = Params.from_flat(dict(PAPER, helicoid_type='closed', omega=OMEGA,
                                   casing_friction=F2, axis_tilt_deg=60.0,
                                   start_angle=0.0, **START))
    gravity = np.array([G * math.sin(gamma), 0.0, -G * math.cos(gamma)])
    events = Simulator(params).run(0.2).events
    assert [(e.type, e.sample.phase) for e in events][:3] == [
        ('lift_off', 'flight'), ('at_casing', 'on_casing'), ('leave_casing', 'flight')]
    entry, leave = events[1:3]
    s = entry.sample
    start = np.concatenate([turned(gamma, (s.x, s.y, s.z)), turned(gamma, (s.vx, s.vy, s.vz))])

    def off(t, state):
        return wall_forces(state, gravity, F2)[1]
    off.terminal, off.direction = True, -1.0

    newton = solve_ivp(lambda t, state: np.concatenate(
        [state[3:], wall_forces(state, gravity, F2)[0]]), (entry.t, leave.t + 0.1), start,
        method='DOP853', events=off, rtol=1e-12, atol=1e-14)
    assert newton.t_events[0].size == 1
    assert abs(newton.t_events[0][0] - leave.t) < TIME_TOL
    at = newton.y_events[0][0]
    l_ = leave.sample
    assert np.linalg.norm(unturned(gamma, at[:3]) - (l_.x, l_.y, l_.z)) < POSITION_TOL
    assert np.linalg.norm(unturned(gamma, at[3:]) - (l_.vx, l_.vy, l_.vz)) < 1e-7   # m/s
