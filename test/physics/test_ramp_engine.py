"""
The engine through a blade speed ramp, against Newton's law in the absolute frame.

The Simulator is commanded a new omega with omega_accel_limit > 0 and integrates the blade
turning at phi(t) (ramp.Ramp); the reference is reference_models.CartesianModel turning at
the same phi(t), solved piece by piece between the ramp's corners. A particle at rest is
checked against the force the blade must give a point fixed on it (the absolute acceleration
of that point, from the same Cartesian rotation), against static friction.

"""

import math

from helicoid_sim.core import Params, Simulator
from helicoid_sim.core.ramp import Ramp
import numpy as np
import pytest
from reference_models import CartesianModel
from test_equations import constants, INNER

POSITION_TOL = 1e-8  # m
T_END = 0.5  # s

# (blade, the start speed, the commanded one, the limit, when, the start [u, a, u', a']).
RUNS = {
    'closed-up': ('closed', 10.0, 25.0, 60.0, 0.1, [0.05, 0.0, 0.05, 2.0]),
    'open-down': ('open', 12.0, 2.0, 40.0, 0.05, [math.sqrt(0.06 ** 2 - INNER ** 2), 0.0, 0.05,
                                                  2.0]),
}


def commanded(kind, omega, limit, y0, **extra):
    """Return the Simulator's Params for a run on blade kind from state y0 (no casing)."""
    r = INNER if kind == 'open' else 0.0
    return Params().with_values(
        helicoid_type=kind, inner_radius=INNER, casing=False, omega=omega,
        omega_accel_limit=limit, friction=0.3, start_radius=math.hypot(r, y0[0]),
        start_angle=y0[1], start_u_dot=y0[2], start_alpha_dot=y0[3], rtol=1e-12, atol=1e-14,
        **extra)


def reference_positions(model, ramp, y0, times, kind, t0=0.0):
    """Return the reference's absolute positions (m) at times, from y0 at t0 (s) to T_END."""
    # Solved between the ramp's corners (omega' jumps there).
    breaks = [t0] + [c for c in (ramp.t_start, ramp.t_end) if c > t0] + [T_END]
    out, y = [], np.array(y0, float)
    for a, b in zip(breaks, breaks[1:]):
        inside = times[(times >= a) & (times < b)] if b < T_END else times[times >= a]
        if b <= a:
            continue
        piece = model.solve(y, b, t0=a, u_min=0.0 if kind == 'open' else None)
        assert piece.status == 0, 'the reference left sliding: pick another start'
        out.extend(model.position(t, piece.sol(t)) for t in inside)
        y = piece.y[:, -1]
    return np.array(out)


def same_angle(a, b):
    """Tell whether two blade angles (rad) agree to 1e-12 rad, modulo 2 pi."""
    return abs(math.remainder(a - b, 2.0 * math.pi)) < 1e-12


@pytest.mark.slow
@pytest.mark.parametrize('name', sorted(RUNS))
def test_the_engine_through_a_ramp_matches_newton_in_the_absolute_frame(name):
    kind, omega0, target, limit, t_cmd, y0 = RUNS[name]
    params = commanded(kind, omega0, limit, y0)
    sim = Simulator(params)
    sim.advance_to(t_cmd)
    assert sim.blade_speed == omega0
    sim.set_params(params.with_values(omega=target))
    times = np.linspace(t_cmd, T_END, 81)
    run = sim.run(T_END, times)
    assert run.phase == 'sliding' and not [e for e in run.events if e.type != 'end_time']
    ramp = Ramp(target, limit, t_cmd, omega0, -omega0 * t_cmd)  # phi = -omega0 t before
    assert ramp.t_end < T_END
    c = constants(kind, 0.0, 0.3)
    del c['omega']
    model = CartesianModel(**c, omega=0.0, turning=lambda t: (
        ramp.phi(t), -ramp.omega(t), -ramp.omega_dot(t)))
    expected = reference_positions(model, ramp, y0, times, kind)
    got = np.column_stack([run.column('x'), run.column('y'), run.column('z')])
    assert np.max(np.abs(got - expected)) < POSITION_TOL
    # The blade's reaction (mass 1 kg) with the Euler term: Newton's at the engine's state.
    states = np.column_stack([run.column(c) for c in ('u', 'alpha', 'u_dot', 'alpha_dot')])
    newton = np.array([model.accelerations(t, y)[2] for t, y in zip(times, states)])
    off_corner = np.abs(times - ramp.t_end) > 1e-12  # N jumps with omega' there
    assert np.max(np.abs(run.column('normal_force') - newton)[off_corner]) < 1e-9
    assert sim.blade_speed == target
    assert same_angle(sim.blade_angle, ramp.phi(T_END))


def test_the_blade_speed_follows_the_ramp_and_a_new_command_ramps_from_where_it_is():
    params = commanded('closed', 10.0, 50.0, [0.05, 0.0, 0.05, 2.0])
    sim = Simulator(params)
    sim.advance_to(0.1)
    sim.set_params(params.with_values(omega=30.0))
    sim.advance_to(0.2)
    assert sim.blade_speed == pytest.approx(15.0, abs=1e-12)
    sim.set_params(params.with_values(omega=0.0))  # mid-ramp: back down from 15 rad/s
    sim.advance_to(0.3)
    assert sim.blade_speed == pytest.approx(10.0, abs=1e-12)
    sim.advance_to(0.6)
    assert sim.blade_speed == 0.0
    down = Ramp(30.0, 50.0, 0.1, 10.0, -1.0).towards(0.0, 0.2)  # phi(0.1) = -10 * 0.1
    assert same_angle(sim.blade_angle, down.phi(0.6))


@pytest.mark.slow
def test_a_reset_mid_ramp_keeps_the_blade_ramping_and_the_particle_follows_newton():
    # The motor does not care that the particle restarted: the blade goes on from its angle
    # and speed, reaches the target when it would have without the reset, and the particle
    # restarted from its start state moves on that blade as Newton's law says.
    kind, omega0, target, limit, t_cmd, y0 = RUNS['closed-up']
    params = commanded(kind, omega0, limit, y0)
    ramp = Ramp(target, limit, t_cmd, omega0, -omega0 * t_cmd)  # to 25 rad/s at 0.35 s
    t_reset = 0.2
    sim = Simulator(params)
    sim.advance_to(t_cmd)
    sim.set_params(params.with_values(omega=target))
    sim.advance_to(t_reset)
    before = sim.blade_angle, sim.blade_speed
    assert before[1] == pytest.approx(ramp.omega(t_reset), abs=1e-12) and before[1] < target
    sim.reset()
    assert (sim.blade_angle, sim.blade_speed) == before  # continuous through the reset
    times = np.linspace(t_reset, T_END, 61)
    got, blade = [], []
    for t in times:
        sample = sim.advance_to(t)
        got.append((sample.x, sample.y, sample.z))
        blade.append((sim.blade_angle, sim.blade_speed))
    assert sim.phase == 'sliding' and [e.type for e in sim.events] == ['restart']
    for t, (phi, omega) in zip(times, blade):
        assert same_angle(phi, ramp.phi(t)), t
        assert omega == pytest.approx(ramp.omega(t), abs=1e-12), t
    # The ramp ends when it would have: still ramping just before, at the target just after.
    again = Simulator(params)
    again.advance_to(t_cmd)
    again.set_params(params.with_values(omega=target))
    again.advance_to(t_reset)
    again.reset()
    again.advance_to(ramp.t_end - 1e-9)
    assert again.blade_speed == pytest.approx(target - limit * 1e-9, abs=1e-11)
    again.advance_to(ramp.t_end + 1e-9)
    assert again.blade_speed == target
    c = constants(kind, 0.0, 0.3)
    del c['omega']
    model = CartesianModel(**c, omega=0.0, turning=lambda t: (
        ramp.phi(t), -ramp.omega(t), -ramp.omega_dot(t)))
    expected = reference_positions(model, ramp, y0, times, kind, t0=t_reset)
    assert np.max(np.abs(np.array(got) - expected)) < POSITION_TOL


def test_with_no_limit_the_speed_changes_at_once():
    params = commanded('closed', 10.0, 0.0, [0.05, 0.0, 0.05, 2.0])
    sim = Simulator(params)
    sim.advance_to(0.1)
    sim.set_params(params.with_values(omega=20.0))
    assert sim.blade_speed == 20.0


# -- At rest on the blade while it spins up ---------------------------------------------------

AT_REST = [0.05, 0.3, 0.0, 0.0]  # u (m), alpha (rad): on the closed blade, held at omega = 0


def holding(ramp, t, y):
    """
    Return (N, |F|), m/s^2, for a point fixed on the blade at y: Newton, absolute frame.

    The blade must give the point its absolute acceleration less gravity; N is that force's
    part along the normal, F the rest.

    """
    c = constants('closed', 0.0, 0.3)
    del c['omega']
    model = CartesianModel(**c, omega=0.0, turning=lambda s: (
        ramp.phi(s), -ramp.omega(s), -ramp.omega_dot(s)))
    surface = model._surface(y[0], y[1])[0]
    force = model._rotations(t)[2] @ surface - np.array([0.0, 0.0, -9.81])
    normal = model.normal(t, y)
    n = force @ normal
    return n, np.linalg.norm(force - n * normal)


def holding_margin(ramp, t, y):
    """Return f_s N - |F| (m/s^2), f_s = 0.8: >= 0 while static friction holds."""
    n, hold = holding(ramp, t, y)
    return 0.8 * n - hold


def stuck_then(target, limit):
    """Return (the Simulator, its run) of a particle stuck at omega = 0 commanded to target."""
    params = commanded('closed', 0.0, limit, AT_REST, static_friction=0.8)
    sim = Simulator(params)
    assert sim.phase == 'stuck'
    sim.advance_to(0.1)
    sim.set_params(params.with_values(omega=target))
    return sim, sim.run(1.0, np.linspace(0.1, 1.0, 91))


def test_a_stuck_particle_slips_where_static_friction_stops_holding_on_the_ramp():
    sim, run = stuck_then(30.0, 20.0)
    slips = [e for e in run.events if e.type == 'slip']
    assert len(slips) == 1
    t_slip = slips[0].t
    ramp = Ramp(30.0, 20.0, 0.1, 0.0)
    assert 0.1 < t_slip < ramp.t_end  # mid-ramp: the speed, not the jump of omega', did it
    assert abs(holding_margin(ramp, t_slip, AT_REST)) < 1e-9
    assert holding_margin(ramp, t_slip - 1e-3, AT_REST) > 0.0
    assert sim.blade_speed == pytest.approx(ramp.omega(1.0), abs=1e-12)


def test_a_stuck_particle_stays_stuck_through_a_gentle_ramp():
    sim, run = stuck_then(3.0, 5.0)
    ramp = Ramp(3.0, 5.0, 0.1, 0.0)
    times = np.linspace(0.1, 1.0, 91)
    assert min(holding_margin(ramp, t, AT_REST) for t in times) > 0.0
    assert run.phase == 'stuck' and not [e for e in run.events if e.type == 'slip']
    assert np.ptp(run.column('u')) == 0.0 and sim.blade_speed == 3.0
    # The reactions published (mass 1 kg): the blade's normal force and its holding force.
    n, hold = np.array([holding(ramp, t, AT_REST) for t in times]).T
    assert np.max(np.abs(run.column('normal_force') - n)) < 1e-9
    assert np.max(np.abs(run.column('friction_force') - hold)) < 1e-9


# -- Reaching the casing during a ramp (stage 2 on the edge) ----------------------------------


@pytest.mark.slow
def test_on_the_edge_during_a_ramp_the_engine_matches_newton_with_both_contacts():
    # The engine's state just after the impact with the casing, then Newton's law in the
    # absolute frame with both contacts (test_ramp.two_contacts) turning at phi(t).
    from scipy.integrate import solve_ivp
    from test_ramp import two_contacts
    params = Params().with_values(helicoid_type='closed', inner_radius=INNER, omega=20.0,
                                  omega_accel_limit=40.0, friction=0.3, casing_friction=0.3,
                                  start_radius=INNER, rtol=1e-12, atol=1e-14)
    sim = Simulator(params)
    sim.advance_to(0.05)
    sim.set_params(params.with_values(omega=30.0))
    ramp = Ramp(30.0, 40.0, 0.05, 20.0, -20.0 * 0.05)  # to 30 rad/s at 0.3 s
    run = sim.run(0.45, np.linspace(0.05, 0.45, 401))
    assert [e.type for e in run.events] == ['at_casing'], run.events
    entry = run.events[0].sample
    assert 0.05 < entry.t < ramp.t_end - 0.1 and run.phase == 'on_edge'
    p = 0.1 * math.tan(math.radians(15.0))

    def newton(t, s):
        accel = two_contacts(s[:3], s[3:], ramp.phi(t), -ramp.omega(t), -ramp.omega_dot(t),
                             0.0, p, 0.3, 0.3)[0]
        return np.concatenate((s[3:], accel))

    state = np.array([entry.x, entry.y, entry.z, entry.vx, entry.vy, entry.vz])
    times = run.column('t')
    later = times > entry.t
    expected = []
    for a, b in ((entry.t, ramp.t_end), (ramp.t_end, 0.45)):
        inside = times[later & (times > a) & ((times <= b) if b < 0.45 else True)]
        piece = solve_ivp(newton, (a, b), state, method='DOP853', rtol=1e-12, atol=1e-14,
                          dense_output=True)
        assert piece.success, piece.message
        expected.extend(piece.sol(t)[:3] for t in inside)
        state = piece.y[:, -1]
    got = np.column_stack([run.column(c)[later] for c in ('x', 'y', 'z')])
    assert np.max(np.abs(got - np.array(expected))) < POSITION_TOL
    assert np.all(np.hypot(got[:, 0], got[:, 1]) == pytest.approx(0.1, abs=1e-12))


def carried_holding(ramp, t, alpha):
    """
    Return f_s N1 - |F| (m/s^2), f_s = 0.3, at rest on the closed blade's edge at alpha.

    Newton's law for the point turning with the blade (test_ramp's carried check): the
    reactions N1 (blade normal), N2 (casing, with its friction against v) and the blade's
    holding force F along the edge give the point's absolute acceleration against gravity.

    """
    big_r, p, f2 = 0.1, 0.1 * math.tan(math.radians(15.0)), 0.3
    omega, omega_dot = ramp.omega(t), ramp.omega_dot(t)
    c, s = math.cos(alpha), math.sin(alpha)
    point = np.array([-big_r * s, big_r * c, p * alpha])  # in blade axes: r = 0, u = R
    tangent = np.array([-big_r * c, -big_r * s, p])
    normal = np.array([p * c, p * s, big_r]) / math.hypot(p, big_r)
    spin = np.array([-point[1], point[0], 0.0])
    e_r = np.array([point[0], point[1], 0.0]) / big_r
    v_hat = -math.copysign(1.0, omega) * spin / big_r
    accel = -omega_dot * spin - omega ** 2 * np.array([point[0], point[1], 0.0])
    matrix = np.column_stack([normal, -(e_r + f2 * v_hat), tangent / np.linalg.norm(tangent)])
    n1, _, hold = np.linalg.solve(matrix, accel + np.array([0.0, 0.0, 9.81]))
    return 0.3 * n1 - abs(hold)


def test_carried_on_the_edge_it_slips_where_the_spin_up_breaks_the_hold():
    # Below omega_cr (14.2 rad/s) the grain rides round at the casing; spun up to 20 rad/s
    # it slips mid-ramp and lifts on the edge. Blade axes: the angle is taken at phi = 0.
    params = Params().with_values(helicoid_type='closed', inner_radius=INNER, omega=10.0,
                                  omega_accel_limit=10.0, friction=0.3, casing_friction=0.3,
                                  start_radius=INNER, rtol=1e-12, atol=1e-14)
    sim = Simulator(params)
    sim.advance_to(0.4)
    assert sim.phase == 'carried'
    sim.set_params(params.with_values(omega=20.0))
    ramp = Ramp(20.0, 10.0, 0.4, 10.0)
    run = sim.run(1.5, np.linspace(0.4, 1.5, 111))
    slips = [e for e in run.events if e.type == 'slip']
    assert len(slips) == 1 and run.phase == 'on_edge'
    t_slip, alpha = slips[0].t, slips[0].sample.alpha
    assert 0.4 < t_slip < ramp.t_end
    assert abs(carried_holding(ramp, t_slip, alpha)) < 1e-9
    assert carried_holding(ramp, t_slip - 1e-3, alpha) > 0.0
