"""Contact phases and events of the core simulator: stick, slip, flight, edges, determinism."""

import math
import subprocess
import sys

from helicoid_sim.core import MOVING_PHASES, Params, Simulator, TERMINAL_PHASES
from helpers import PAPER, TIGHT
import node_harness as harness
import numpy as np
import pytest


def jacobi(trajectory, omega, g=9.81):
    """Jacobi integral per unit mass, 1/2 V^2 + g z - 1/2 omega^2 rho^2 (m^2/s^2)."""
    speed, z, rho = (trajectory.column(n) for n in ('relative_speed', 'z', 'rho'))
    return 0.5 * speed ** 2 + g * z - 0.5 * omega ** 2 * rho ** 2


def test_core_does_not_import_ros_or_plotting():
    code = ('import sys, helicoid_sim.core; '
            'bad = [m for m in ("rclpy", "matplotlib") if m in sys.modules]; '
            'sys.exit(1 if bad else 0)')
    assert subprocess.run([sys.executable, '-c', code]).returncode == 0


def test_stationary_blade_slides_down_and_out_then_sticks_for_good():
    params = Params.from_flat(dict(PAPER, omega=0.0, start_radius=0.03, casing=False))
    run = Simulator(params).run(12.0)
    stick = [e for e in run.events if e.type == 'stick']
    assert len(stick) == 1 and run.phase == 'stuck'
    p = params.blade.p
    stop = stick[0].sample
    # Came down and out, to where the steepest slope is below the friction angle ...
    assert stop.lift_height < 0.0 and stop.rho > 0.1
    assert math.atan(p / stop.rho) < math.atan(0.3)
    t = run.column('t')
    after = t >= stick[0].t
    assert t[-1] - stick[0].t > 10.0
    for name in ('u', 'alpha', 'z', 'rho'):
        col = run.column(name)[after]
        assert np.ptp(col) == 0.0, f'{name} creeps while stuck'
    assert np.all(run.column('relative_speed')[after] == 0.0)
    # Static friction holds it: the holding force is within f N.
    assert np.all(run.column('friction_force')[after] <= 0.3 * run.column('normal_force')[after])


def test_stationary_bounded_blade_reaches_the_casing_first():
    # Then it stays on the edge (stage 2) and stops there: tan(beta) < f.
    params = Params.from_flat(dict(PAPER, omega=0.0, start_radius=0.03, casing=True))
    run = Simulator(params).run(12.0)
    assert run.phase == 'carried' and run.status == 0
    assert [e.type for e in run.events] == ['at_casing', 'stick']
    assert run.events[0].t == pytest.approx(0.322, abs=1e-3)
    assert run.column('rho')[-1] == pytest.approx(0.1, abs=1e-12)


def switch_omega(rho, f=0.3, g=9.81, p=0.1 * math.tan(math.radians(15.0))):
    """
    Omega at which a particle at rest on a closed blade (r = 0) at rho starts to slip.

    At rest the Coriolis force vanishes. Along the generatrix the centrifugal force per mass
    is omega^2 rho; along the helix, gravity gives g sin(gamma) with tan(gamma) = p / rho;
    the normal reaction is g cos(gamma) (centrifugal force is horizontal and along the
    generatrix, so it has no normal part). Sticking: omega^4 rho^2 + g^2 sin^2 gamma
    <= f^2 g^2 cos^2 gamma.

    """
    gamma = math.atan(p / rho)
    return (g * g * (f * f * math.cos(gamma) ** 2 - math.sin(gamma) ** 2)) ** 0.25 / \
        math.sqrt(rho)


@pytest.mark.parametrize('rho', [0.095, 0.1])
def test_switch_omega_matches_the_static_balance(rho):
    def first_phase(omega):  # on the blade alone: no casing at R
        params = Params.from_flat(dict(PAPER, omega=omega, start_radius=rho, casing=False))
        return Simulator(params).phase

    low, high = 0.0, 20.0
    assert first_phase(low) == 'stuck' and first_phase(high) == 'sliding'
    while high - low > 1e-9:
        mid = 0.5 * (low + high)
        low, high = (mid, high) if first_phase(mid) == 'stuck' else (low, mid)
    assert low == pytest.approx(switch_omega(rho), rel=1e-6)


def test_slowly_turning_blade_carries_the_particle_round():
    omega = 0.9 * switch_omega(0.095)
    params = Params.from_flat(dict(PAPER, omega=omega, start_radius=0.095))
    run = Simulator(params).run(2.0)
    assert set(run.column('phase')) == {'stuck'}
    # Co-rotating: constant radius and height, turning at omega.
    assert np.ptp(run.column('rho')) < 1e-15 and np.ptp(run.column('z')) == 0.0
    angle = np.unwrap(np.arctan2(run.column('y'), run.column('x')))
    assert angle[-1] - angle[0] == pytest.approx(-omega * 2.0, rel=1e-12)


def test_fast_blade_slides_the_particle_off_outward():
    omega = 1.1 * switch_omega(0.095)
    params = Params.from_flat(dict(PAPER, omega=omega, start_radius=0.095))
    sim = Simulator(params)
    assert sim.phase == 'sliding'
    run = sim.run(2.0)
    assert run.events[0].type == 'at_casing' and run.phase == 'carried'
    assert np.all(np.diff(run.column('rho')) >= 0.0)


def test_static_friction_above_kinetic_holds_longer():
    omega = 1.1 * switch_omega(0.095)
    base = dict(PAPER, omega=omega, start_radius=0.095)
    assert Simulator(Params.from_flat(base)).phase == 'sliding'
    assert Simulator(Params.from_flat(dict(base, static_friction=0.4))).phase == 'stuck'


def test_open_start_lifts_off_at_once_lands_and_slides():
    params = Params.from_flat(dict(PAPER, helicoid_type='open', omega=10.0, start_radius=0.03,
                                   **TIGHT))
    sim = Simulator(params)
    start = sim.sample()
    assert start.phase == 'flight'
    run = sim.run(0.2, np.linspace(0.0, 0.2, 4001))
    types = [e.type for e in run.events]
    assert types[:2] == ['lift_off', 'landing'] and run.events[0].t == 0.0
    landing = run.events[1]
    assert landing.sample.phase == 'sliding' and landing.sample.normal_force > 0.0
    # N at the start would have been -m r omega^2 (docs/model.md §5): the blade cannot pull.
    j = jacobi(run, 10.0)
    phase = run.column('phase')
    t = run.column('t')
    in_flight = (phase == 'flight') & (t < landing.t)
    assert in_flight.sum() > 100
    assert np.ptp(j[in_flight]) <= 1e-9 * np.max(np.abs(j[in_flight]))
    # At landing the Jacobi integral drops by exactly the normal impact energy.
    before = Simulator(params).run(landing.t, [0.0, landing.t]).samples[-1]
    j_before = 0.5 * before.relative_speed ** 2 + 9.81 * before.z - 50.0 * before.rho ** 2
    after = landing.sample
    j_after = 0.5 * after.relative_speed ** 2 + 9.81 * after.z - 50.0 * after.rho ** 2
    assert landing.energy_lost > 0.0
    assert (j_before - j_after) * params.particle.mass == pytest.approx(
        landing.energy_lost, rel=1e-9)
    assert after.rho == pytest.approx(before.rho, abs=1e-12)


def test_normal_force_is_never_negative_and_phases_are_known():
    for kind in ('closed', 'open'):
        for omega in (0.0, 10.0, 20.0):
            params = Params.from_flat(dict(PAPER, helicoid_type=kind, omega=omega))
            run = Simulator(params).run(1.0)
            assert np.all(run.column('normal_force') >= -1e-9)
            assert set(run.column('phase')) <= set(MOVING_PHASES + TERMINAL_PHASES)


def test_end_time_ends_the_run():
    params = Params.from_flat(dict(PAPER, omega=20.0, casing=False, end_time=0.5))
    run = Simulator(params).run(1.0)
    assert run.phase == 'ended' and run.events[-1].type == 'end_time'
    assert run.column('t')[-1] == pytest.approx(0.5)


@pytest.mark.timeout(harness.deadline(60))
@pytest.mark.parametrize('end_time', [2.220446049250313e-16, 1e-300])
def test_an_end_time_inside_the_first_flight_step_ends_it_there(end_time):
    # Found by `make fuzz`: the open blade's start lifts off at once, and with an end time
    # of an ulp the flight landed at the bound and lifted off again there, forever.
    params = Params.from_flat(dict(PAPER, helicoid_type='open', omega=10.0, start_radius=0.03,
                                   end_time=end_time))
    run = Simulator(params).run(0.2)
    assert [(e.type, e.t) for e in run.events] == [('lift_off', 0.0), ('end_time', end_time)]
    assert run.phase == 'ended' and run.column('t')[-1] == end_time


def test_advance_to_in_uneven_ticks_gives_the_same_trajectory_as_run():
    for kind in ('closed', 'open'):
        params = Params.from_flat(dict(PAPER, helicoid_type=kind))
        times = np.cumsum(np.random.default_rng(1).uniform(0.0, 0.02, 60))
        times = times[times < 0.3]
        offline = Simulator(params).run(times[-1], times)
        live = Simulator(params)
        n = len(offline)
        got = np.array([[s.x, s.y, s.z] for s in (live.advance_to(t) for t in times[:n])])
        want = np.column_stack([offline.column(c) for c in 'xyz'])
        assert np.max(np.abs(got[:n] - want)) < 1e-12


@pytest.mark.parametrize('kind', ['closed', 'open'])
@pytest.mark.parametrize('omega', [0.0, 10.0, 20.0])
def test_default_accuracy_is_within_1e9_m_of_a_tight_reference(kind, omega):
    base = dict(PAPER, helicoid_type=kind, omega=omega, casing=False)
    times = np.linspace(0.0, 1.0, 201)
    default = Simulator(Params.from_flat(base)).run(1.0, times)
    tight = Simulator(Params.from_flat(dict(base, **TIGHT))).run(1.0, times)
    assert [e.type for e in default.events] == [e.type for e in tight.events]
    n = min(len(default), len(tight))
    for c in 'xyz':
        assert np.max(np.abs(default.column(c)[:n] - tight.column(c)[:n])) < 1e-9


def test_omega_change_carries_on_and_blade_change_restarts():
    params = Params.from_flat(dict(PAPER))
    sim = Simulator(params)
    before = sim.advance_to(0.05)
    assert sim.set_params(params.with_values(omega=20.0)) is False
    same = sim.sample()
    assert (same.x, same.y, same.z) == pytest.approx((before.x, before.y, before.z), abs=1e-15)
    sim.advance_to(0.1)
    assert sim.set_params(sim.params.with_values(helicoid_type='open')) is True
    restarted = sim.sample()
    assert restarted.rho == pytest.approx(0.03) and restarted.lift_height == 0.0
    at_change = [e.type for e in sim.events if e.t == 0.1]
    assert at_change[0] == 'restart' and at_change[1:] == ['lift_off']


def test_changes_at_one_time_give_one_run_with_or_without_an_advance_between():
    # The twin node's case: omega 10 -> 14.5 at t1, then the limit and the ramp's target at
    # one t2 (> 2 t1, so that t1 + (t2 - t1) misses t2 by an ulp). An advance to t2 between
    # the two changes then took a step from just before t2, which the outward slide grew to
    # 3e-9 m by 4.8 s; the node, which makes no advance between them, disagreed with a replay.
    t1, t2 = 1.44463867, 3.98032474
    times = np.linspace(t2, 4.8, 41)

    def run(advance_between: bool):
        sim = Simulator(Params.from_flat(dict(PAPER, casing=False)))
        sim.advance_to(t1)
        sim.set_params(sim.params.with_values(omega=14.5))
        sim.advance_to(t2)
        sim.set_params(sim.params.with_values(omega_accel_limit=20.0))
        if advance_between:
            sim.advance_to(t2)
        sim.set_params(sim.params.with_values(omega=20.5))
        return [sim.advance_to(t) for t in times]

    assert t1 + (t2 - t1) != t2
    assert run(True) == run(False)  # every field of every sample, exactly


def test_reset_returns_to_the_start_and_keeps_time():
    sim = Simulator(Params.from_flat(dict(PAPER, end_time=0.25)))
    sim.advance_to(0.3)
    assert sim.finished
    sim.reset()
    assert not sim.finished and sim.t == 0.3
    s = sim.sample()
    assert s.rho == pytest.approx(0.03) and s.lift_height == 0.0 and s.phase == 'sliding'


def test_time_cannot_go_back():
    sim = Simulator(Params())
    sim.advance_to(0.1)
    with pytest.raises(ValueError, match='cannot advance'):
        sim.advance_to(0.05)


def test_open_blade_at_rest_lets_the_particle_slide_off_its_vertical_edge():
    # At u = 0 the open blade is vertical and N = 0; below the edge the blade curves out
    # under the particle, which slides down and out, pressed on (not falling into the hole).
    params = Params.from_flat(dict(PAPER, helicoid_type='open', omega=0.0))
    run = Simulator(params).run(1.0)
    assert run.events[0].type == 'at_casing' and run.events[-1].type == 'stick'
    assert run.column('phase')[0] == 'sliding'
    assert np.all(run.column('normal_force')[1:] > 0.0)
    assert np.all(np.diff(run.column('rho')) >= 0.0) and run.column('lift_height')[-1] < 0.0


def test_closed_blade_sliding_inward_meets_the_shaft():
    params = Params.from_flat(dict(PAPER, omega=0.0, start_radius=0.05, start_u_dot=-1.0))
    run = Simulator(params).run(1.0)
    assert run.phase == 'at_shaft'
    assert run.column('rho')[-1] == pytest.approx(0.03, abs=1e-11)


def test_flat_disk_without_shaft_ends_at_the_axis():
    params = Params.from_flat(dict(PAPER, inner_radius=0.0, helix_angle_deg=0.0, omega=0.0,
                                   start_radius=0.02, start_u_dot=-0.5))
    run = Simulator(params).run(1.0)
    assert run.phase == 'at_shaft' and run.column('rho')[-1] < 1e-8
    assert np.all(np.isfinite(run.column('alpha')))


def test_a_dip_of_n_inside_one_step_still_lifts_off():
    # Found by a random sweep: N goes negative for about 6 ms, inside one natural step.
    params = Params.from_flat({
        'helicoid_type': 'closed', 'inner_radius': 0.0205, 'outer_radius': 0.1224,
        'helix_angle_deg': 52.27, 'omega': -12.95, 'friction': 0.734, 'start_radius': 0.0538,
        'start_angle': 1.615, 'start_u_dot': 0.01367, 'start_alpha_dot': -2.495})
    run = Simulator(params).run(0.3)
    assert 'lift_off' in [e.type for e in run.events]
    assert run.column('normal_force').min() >= 0.0


def test_end_time_counts_from_each_restart():
    params = Params.from_flat({'omega': 20.0, 'casing': False, 'end_time': 0.3})
    for kind in ('closed', 'open'):
        sim = Simulator(params.with_values(helicoid_type=kind))
        sim.advance_to(0.5)
        assert sim.phase == 'ended'
        sim.reset()
        assert sim.advance_to(0.6).phase in ('sliding', 'flight')
        sim.advance_to(0.9)
        times = [e.t for e in sim.events]
        assert times == sorted(times) and sim.phase == 'ended'
        assert [e.t for e in sim.events if e.type == 'end_time'] == pytest.approx([0.3, 0.8])
        assert sim.events[[e.type for e in sim.events].index('restart')].t == 0.5


def test_a_contact_starting_at_n_zero_and_rising_slides():
    # Without gravity N(0) = 0 on the closed blade at rest; the Coriolis force presses the
    # particle on as soon as it moves out, so it slides: no flight through the blade.
    run = Simulator(Params.from_flat({'gravity': 0.0})).run(0.4)
    assert [e.type for e in run.events] == ['at_casing']
    assert set(run.column('phase')) == {'sliding', 'on_edge'}
    assert np.all(run.column('normal_force') >= 0.0)


def test_after_a_terminal_event_the_held_particle_stands_still():
    sim = Simulator(Params.from_flat(dict(PAPER, omega=20.0, conveyor_height=0.05)))
    sim.advance_to(0.5)
    event = sim.events[-1]
    assert event.type == 'discharge' and event.sample.relative_speed > 0.0
    assert event.sample.z == pytest.approx(0.05, abs=1e-12)
    held = sim.advance_to(0.6)
    assert (held.x, held.y, held.z) == (event.sample.x, event.sample.y, event.sample.z)
    assert (held.vx, held.vy, held.vz, held.relative_speed) == (0.0, 0.0, 0.0, 0.0)
    assert held.phase == 'discharged' and held.t == 0.6
