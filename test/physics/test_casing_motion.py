"""
Stage 2 by integration: invariants through the casing, the steady state, the critical speed.

Everything is computed from the simulator's public samples and compared with integrals of the
motion (f = 0), with the closed forms of design/steady.py (f > 0), or with a power balance.

"""

import math

from helicoid_sim.core import ParameterError, Params, Simulator
from helicoid_sim.design import steady
import helpers
from helpers import G, MASS, P_SCREW, TIGHT
import numpy as np
import pytest

PAPER = dict(helpers.PAPER, mass=MASS)
KINDS = ('closed', 'open')


def columns(trajectory, *names):
    return {name: trajectory.column(name) for name in names}


def invariants(trajectory, omega):
    """Return (Jacobi, K, their scales) per unit mass over the samples."""
    c = columns(trajectory, 't', 'x', 'y', 'z', 'vx', 'vy', 'vz', 'rho', 'relative_speed')
    kinetic, potential = 0.5 * c['relative_speed'] ** 2, G * c['z']
    centrifugal = -0.5 * omega ** 2 * c['rho'] ** 2
    l_z = c['x'] * c['vy'] - c['y'] * c['vx']
    jacobi = kinetic + potential + centrifugal
    screw = l_z + P_SCREW * c['vz'] + P_SCREW * G * c['t']
    scales = (max(np.max(np.abs(v)) for v in (kinetic, potential, centrifugal)),
              max(np.max(np.abs(v)) for v in (l_z, P_SCREW * c['vz'], P_SCREW * G * c['t'])))
    return jacobi, screw, scales


def assert_constant_between_events(trajectory, omega, expected_phases):
    """Check both integrals between the events (impacts change them) to 1e-9 relative."""
    jacobi, screw, (s_j, s_k) = invariants(trajectory, omega)
    t, phase = trajectory.column('t'), trajectory.column('phase')
    cuts = [0.0] + [e.t for e in trajectory.events] + [np.inf]
    seen = set()
    for lo, hi in zip(cuts[:-1], cuts[1:]):
        inside = (t > lo) & (t < hi)
        if inside.sum() < 3:
            continue
        seen |= set(phase[inside])
        assert np.ptp(jacobi[inside]) < 1e-9 * s_j, f'Jacobi drifts in ({lo}, {hi})'
        assert np.ptp(screw[inside]) < 1e-9 * s_k, f'K drifts in ({lo}, {hi})'
    assert seen == set(expected_phases)


@pytest.mark.parametrize('kind', KINDS)
@pytest.mark.parametrize('omega', [10.0, 20.0])
def test_integrals_hold_through_both_stages_without_friction(kind, omega):
    start = {'closed': {'start_radius': 0.05, 'start_alpha_dot': -1.0},
             'open': {'start_radius': 0.06, 'start_alpha_dot': -1.0}}[kind]
    params = Params.from_flat(dict(PAPER, helicoid_type=kind, omega=omega, friction=0.0,
                                   casing_friction=0.0, **start, **TIGHT))
    run = Simulator(params).run(1.0, np.linspace(0.0, 1.0, 4001))
    entry = [e for e in run.events if e.type == 'at_casing']
    assert len(entry) == 1 and entry[0].t < 0.6
    assert_constant_between_events(run, omega, {'sliding', 'on_edge'})
    # Frictionless on the edge: alpha'' = -g p / L^2, whatever omega.
    after = run.column('t') > entry[0].t
    a_dot = run.column('alpha_dot')[after]
    slope = np.polyfit(run.column('t')[after], a_dot, 1)[0]
    assert slope == pytest.approx(-G * P_SCREW / (0.1 ** 2 + P_SCREW ** 2), rel=1e-9)


def test_integrals_hold_through_a_flight_onto_the_casing_wall_and_back():
    # A flight off the blade reaches the casing, slides on the wall alone, lands on the edge.
    params = Params.from_flat(dict(PAPER, helicoid_type='open', omega=30.0, friction=0.0,
                                   casing_friction=0.0, start_radius=0.095, start_u_dot=0.5,
                                   start_alpha_dot=-80.0, **TIGHT))
    hit, land = [e.t for e in Simulator(params).run(0.3).events[1:]]
    assert 0.0 < land - hit < 1e-4      # a short slide on the wall: sample it densely
    times = np.union1d(np.linspace(0.0, 0.3, 3001), np.linspace(hit, land, 201)[1:-1])
    run = Simulator(params).run(0.3, times)
    assert [e.type for e in run.events] == ['lift_off', 'at_casing', 'landing']
    assert_constant_between_events(run, 30.0, {'flight', 'on_casing', 'on_edge'})
    wall = run.column('phase') == 'on_casing'
    assert np.all(np.abs(run.column('rho')[wall] - 0.1) < 1e-12)
    assert np.all(run.column('casing_force')[wall] > 0.0)
    assert np.all(run.column('normal_force')[wall] == 0.0)
    # The wall takes the radial velocity: the energy lost is 1/2 m v_r^2 before the hit.
    hit = run.events[1]
    before = Simulator(params).run(hit.t, [0.0, hit.t]).samples[-1]
    v_r = (before.x * before.vx + before.y * before.vy) / before.rho
    assert hit.energy_lost == pytest.approx(0.5 * MASS * v_r ** 2, rel=1e-9)


@pytest.mark.parametrize('kind', KINDS)
def test_casing_entry_loses_the_energy_it_reports(kind):
    params = Params.from_flat(dict(PAPER, helicoid_type=kind, omega=20.0, **TIGHT))
    run = Simulator(params).run(0.3)
    entry = run.events[[e.type for e in run.events].index('at_casing')]
    before = Simulator(params).run(entry.t, [0.0, entry.t]).samples[-1]
    after = entry.sample
    lost = 0.5 * MASS * (before.relative_speed ** 2 - after.relative_speed ** 2)
    assert entry.energy_lost == pytest.approx(lost, rel=1e-9) and lost > 0.0
    # The impact changes only velocities; the edge rate is the projection (r u' / L^2).
    length2 = 0.1 ** 2 + P_SCREW ** 2
    r = 0.03 if kind == 'open' else 0.0
    assert (after.x, after.y, after.z) == pytest.approx((before.x, before.y, before.z),
                                                        abs=1e-12)
    assert after.alpha_dot == pytest.approx(before.alpha_dot + r * before.u_dot / length2,
                                            rel=1e-9)


def steady_run(kind, omega, t_end=10.0, **extra):
    """Run to t_end (s); return the params and the samples at 0 and over the last 0.5 s."""
    params = Params.from_flat(dict(PAPER, helicoid_type=kind, omega=omega, **extra, **TIGHT))
    times = np.append(0.0, np.linspace(t_end - 0.5, t_end, 1001))
    return params, Simulator(params).run(t_end, times)


@pytest.mark.parametrize('kind', KINDS)
@pytest.mark.parametrize('omega', [16.0, 20.0, 30.0])
def test_integration_reaches_the_closed_form_steady_state(kind, omega):
    params, run = steady_run(kind, omega)
    assert omega > steady.critical_speed(params)
    expected = steady.steady_state(params)
    s = run.samples[-1]
    assert s.phase == 'on_edge' and expected.regime == 'lifting'
    turned = -np.unwrap(np.arctan2(run.column('y')[1:], run.column('x')[1:]))
    measured = {
        'angular_velocity': omega - s.alpha_dot,
        'lift_speed': s.vz,
        'normal_force': s.normal_force,
        'casing_force': s.casing_force,
    }
    for name, value in measured.items():
        assert value == pytest.approx(getattr(expected, name), rel=1e-9), name
    # Steady: the last half second climbs at the lift speed and turns at Omega.
    z = run.column('z')
    assert (z[-1] - z[1]) / 0.5 == pytest.approx(expected.lift_speed, rel=1e-9)
    assert (turned[-1] - turned[0]) / 0.5 == pytest.approx(expected.angular_velocity,
                                                           rel=1e-9)


@pytest.mark.parametrize('kind', KINDS)
@pytest.mark.parametrize('omega', [16.0, 30.0])
def test_blade_power_feeds_lift_and_both_frictions_at_steady_state(kind, omega):
    params, run = steady_run(kind, omega, casing_friction=0.4)
    s = run.samples[-1]
    f1, f2 = 0.3, 0.4
    n1, n2 = s.normal_force / MASS, s.casing_force / MASS
    # The blade's contact force: the particle's m a minus gravity and the casing's forces.
    # At steady state a = -R Omega^2 e_r (uniform circular motion plus a steady climb).
    pos = np.array([s.x, s.y, s.z])
    vel = np.array([s.vx, s.vy, s.vz])
    e_r = np.array([s.x, s.y, 0.0]) / s.rho
    big_omega = (s.vx * s.y - s.vy * s.x) / s.rho ** 2      # clockwise, as the blade
    accel = -s.rho * big_omega ** 2 * e_r
    speed = np.linalg.norm(vel)
    casing_force = -n2 * e_r - f2 * n2 * vel / speed
    blade_force = accel - np.array([0.0, 0.0, -G]) - casing_force
    blade_point_velocity = np.array([omega * pos[1], -omega * pos[0], 0.0])
    power_in = blade_force @ blade_point_velocity
    power_out = G * s.vz + f1 * n1 * s.relative_speed + f2 * n2 * speed
    assert power_in == pytest.approx(power_out, rel=1e-9)
    assert G * s.vz > 0.0


@pytest.mark.parametrize('kind', KINDS)
def test_below_the_critical_speed_the_particle_is_carried_round_without_creep(kind):
    params = Params.from_flat(dict(PAPER, helicoid_type=kind, omega=10.0))
    assert 10.0 < steady.critical_speed(params)
    sim = Simulator(params)
    sim.run(1.0)
    assert sim.phase == 'carried'
    run = sim.run(11.0, np.linspace(1.0, 11.0, 2001))
    assert set(run.column('phase')) == {'carried'} and not run.events
    assert np.max(np.abs(run.column('vz'))) < 1e-12
    assert np.ptp(run.column('z')) == 0.0 and np.ptp(run.column('lift_height')) == 0.0
    angle = np.unwrap(np.arctan2(run.column('y'), run.column('x')))
    assert angle[-1] - angle[0] == pytest.approx(-10.0 * 10.0, rel=1e-12)   # co-rotates
    state = steady.steady_state(params)
    assert state.regime == 'carried'
    assert run.column('casing_force')[-1] == pytest.approx(state.casing_force, rel=1e-12)


def rises(kind, omega):
    """Tell whether a particle set at rest on the edge climbs within 2 s at omega."""
    params = Params.from_flat(dict(PAPER, helicoid_type=kind, omega=omega, start_radius=0.1))
    run = Simulator(params).run(2.0, [0.0, 2.0])
    return run.column('z')[-1] > run.column('z')[0]


@pytest.mark.parametrize('kind', KINDS)
def test_critical_speed_from_integration_brackets_the_formula(kind):
    params = Params.from_flat(dict(PAPER, helicoid_type=kind))
    formula = steady.critical_speed(params)
    low, high = 10.0, 20.0
    assert not rises(kind, low) and rises(kind, high)
    while high - low > 1e-7:
        mid = 0.5 * (low + high)
        low, high = (low, mid) if rises(kind, mid) else (mid, high)
    assert low <= formula + 1e-9 and high >= formula - 1e-9
    assert abs(0.5 * (low + high) - formula) < 1e-6


def test_below_the_band_the_particle_slides_down_at_the_steady_descent():
    params, run = steady_run('closed', 0.0, helix_angle_deg=30.0, start_radius=0.1)
    expected = steady.steady_state(params)
    assert expected.regime == 'descending'
    s = run.samples[-1]
    assert s.phase == 'on_edge' and s.vz < 0.0
    assert s.vz == pytest.approx(expected.lift_speed, rel=1e-9)
    assert s.casing_force == pytest.approx(expected.casing_force, rel=1e-9)


def test_the_top_of_the_conveyor_ends_the_run_with_the_discharge():
    params = Params.from_flat(dict(PAPER, omega=20.0, conveyor_height=0.3))
    run = Simulator(params).run(5.0)
    assert run.phase == 'discharged' and run.status == 1
    event = run.events[-1]
    assert event.type == 'discharge' and event.sample.z == pytest.approx(0.3, abs=1e-12)
    assert run.column('t')[-1] == event.t
    speed = math.sqrt(event.sample.vx ** 2 + event.sample.vy ** 2 + event.sample.vz ** 2)
    words = event.detail.split()
    assert words[-1] == 'm/s' and float(words[-2]) == pytest.approx(speed, rel=1e-8)
    assert speed > 0.0


def test_a_backward_blade_throws_the_particle_onto_the_wall_and_it_lands_again():
    # omega < 0: the casing's friction pushes the particle down the edge harder than the
    # blade can hold it on (N1 < 0 in casing.py's (C2)): it slides on the wall alone.
    params = Params.from_flat(dict(PAPER, omega=-50.0, start_radius=0.1))
    run = Simulator(params).run(1.0)
    types = [e.type for e in run.events]
    assert types[:2] == ['lift_off', 'landing']
    wall = run.column('phase') == 'on_casing'
    assert wall.sum() > 10
    assert np.all(np.abs(run.column('rho') - 0.1) < 1e-12)
    assert np.all(run.column('normal_force') >= 0.0)


def test_slowing_the_blade_on_the_edge_brings_the_particle_to_co_rotation():
    params = Params.from_flat(dict(PAPER, omega=20.0))
    sim = Simulator(params)
    sim.advance_to(2.0)
    assert sim.phase == 'on_edge' and not sim.params.needs_restart(
        params.with_values(omega=10.0, casing_friction=0.5))
    assert sim.set_params(params.with_values(omega=10.0, casing_friction=0.5)) is False
    run = sim.run(4.0)
    assert run.phase == 'carried' and [e.type for e in run.events] == ['stick']
    stuck = run.column('phase') == 'carried'
    assert np.ptp(run.column('z')[stuck]) == 0.0
    expected = steady.steady_state(sim.params)
    assert run.column('casing_force')[-1] == pytest.approx(expected.casing_force, rel=1e-12)
    # Speeding it up again: it slips and lifts.
    sim.set_params(sim.params.with_values(omega=20.0))
    run = sim.run(5.0)
    assert [e.type for e in run.events] == ['slip'] and run.phase == 'on_edge'
    assert run.column('vz')[-1] > 0.1


@pytest.mark.parametrize('flat,words', [
    ({'conveyor_height': 0.05, 'start_angle': 2.0}, 'conveyor_height (0.05 m) must be above'),
    ({'casing_friction': 11.0}, 'casing_friction = 11.0 is outside'),
    ({'conveyor_height': -0.5}, 'conveyor_height = -0.5 is outside'),
])
def test_stage2_parameters_are_validated(flat, words):
    with pytest.raises(ParameterError, match=words.replace('(', r'\(').replace(')', r'\)')):
        Params.from_flat(flat)


def test_casing_friction_defaults_to_the_blade_friction():
    assert Params.from_flat({'friction': 0.4}).particle.f_casing == 0.4
    assert Params.from_flat({'friction': 0.4, 'casing_friction': 0.1}).particle.f_casing == 0.1
    assert Params.from_flat({'casing_friction': 0.0}).particle.f_casing == 0.0
