"""
Stage 2 review: regression tests of the defects found in review, against references.

Each test compares the core with something independent of it: a Cartesian integration of
the motion on the casing wall written here, the timer path (advance_to) against one run,
closed forms.

"""

import math
import os
import signal

from helicoid_sim.core import ParameterError, Params, Simulator
from helicoid_sim.core.params import SPECS
from helicoid_sim.design import steady
from helpers import G, run_cli
import numpy as np
import pytest
from scipy.integrate import solve_ivp


def wall_reference(sample, big_r, f2, t0, times):
    """
    Integrate the particle on the casing wall alone in Cartesian coordinates from a sample.

    m a = -N2 e_r - f2 N2 v / |v| - m g e_z with N2 / m = |v_horizontal|^2 / R, the force
    that keeps it on the cylinder x^2 + y^2 = R^2. Return x, y, z (m) at the times (s).

    """
    def rhs(t, s):
        pos, vel = s[:3], s[3:]
        e_r = np.array([pos[0], pos[1], 0.0]) / math.hypot(pos[0], pos[1])
        n2 = (vel[0] ** 2 + vel[1] ** 2) / big_r
        acc = -n2 * e_r - f2 * n2 * vel / np.linalg.norm(vel) - np.array([0.0, 0.0, G])
        return np.concatenate([vel, acc])

    start = [sample.x, sample.y, sample.z, sample.vx, sample.vy, sample.vz]
    sol = solve_ivp(rhs, (t0, times[-1]), start, method='DOP853', t_eval=times,
                    rtol=1e-12, atol=1e-14)
    return sol.y[:3].T


def test_on_casing_output_of_one_run_is_the_wall_motion():
    # A blade turning backwards fast lifts a particle at rest on the edge off the blade:
    # it slides on the wall alone. One run() used to evaluate its output times on the
    # interpolant of the segment's last step, extrapolated (mm wrong); advance_to did not.
    params = Params.from_flat({'omega': -40.0, 'start_radius': 0.1})
    trajectory = Simulator(params).run(0.5)
    lift_off, landing = trajectory.events[0], trajectory.events[1]
    assert (lift_off.type, landing.type) == ('lift_off', 'landing')
    t = trajectory.column('t')
    wall = (trajectory.column('phase') == 'on_casing') & (t < landing.t)
    assert wall.sum() > 50
    got = np.column_stack([trajectory.column(c)[wall] for c in ('x', 'y', 'z')])
    ref = wall_reference(lift_off.sample, 0.1, 0.3, lift_off.t, t[wall])
    assert np.abs(got - ref).max() < 1e-9
    # The timer path gives the same trajectory.
    sim = Simulator(params)
    timer = np.array([[getattr(sim.advance_to(float(s)), c) for c in ('x', 'y', 'z')]
                      for s in t])
    run = np.column_stack([trajectory.column(c) for c in ('x', 'y', 'z')])
    assert np.abs(timer - run).max() < 1e-9


class _Deadline:
    """Raise TimeoutError in the test after seconds: a hang fails instead of blocking."""

    def __init__(self, seconds):
        self.seconds = seconds

    def __enter__(self):
        def expire(*_):
            raise TimeoutError(f'no answer within {self.seconds} s')
        self.old = signal.signal(signal.SIGALRM, expire)
        signal.alarm(self.seconds)

    def __exit__(self, *exc):
        signal.alarm(0)
        signal.signal(signal.SIGALRM, self.old)


def painleve_denominator(sample, params):
    """Return u_c L^2 / (R D) - f2 k R p omega / |v| (m) from a sample's absolute velocity."""
    blade, f2 = params.blade, params.particle.f_casing
    big_r, r, p = blade.outer_radius, blade.r, blade.p
    u_c = math.sqrt(big_r ** 2 - r ** 2)
    d, length2 = math.hypot(p, u_c), big_r ** 2 + p ** 2
    speed = math.sqrt(sample.vx ** 2 + sample.vy ** 2 + sample.vz ** 2)
    return u_c * length2 / (big_r * d) - f2 * (p * r / (big_r * d)) * big_r * p * (
        params.omega / speed)


def test_painleve_at_the_start_on_the_edge_ends_in_error_not_a_hang():
    # u_c L^2/(R D) - f2 k p < 0 at rest on the edge: N1 from (C2) is negative, yet no
    # motion on the wall alone is consistent either; the simulator used to loop for ever.
    params = Params.from_flat({'helicoid_type': 'open', 'inner_radius': 0.06,
                               'helix_angle_deg': 45.0, 'casing_friction': 5.0,
                               'omega': 20.0, 'start_radius': 0.1})
    blade = params.blade
    u_c = math.sqrt(0.1 ** 2 - 0.06 ** 2)
    d = math.hypot(blade.p, u_c)
    assert u_c * (0.01 + blade.p ** 2) / (0.1 * d) - 5.0 * blade.p * 0.06 / (0.1 * d) * \
        blade.p < 0.0
    with _Deadline(20):
        trajectory = Simulator(params).run(0.1)
    assert trajectory.phase == 'error'
    assert 'Painleve' in trajectory.events[-1].detail


def test_painleve_reached_on_the_edge_is_reported_as_such():
    # Sliding up the edge, alpha' drives q = R p omega/|v| up until the denominator of N1
    # vanishes (N1 without bound): the run ends there with the Painleve error, not with the
    # integrator's failure.
    params = Params.from_flat({'helicoid_type': 'open', 'inner_radius': 0.0516649959928102,
                               'helix_angle_deg': 17.183137235753076,
                               'casing_friction': 7.541946470346503,
                               'friction': 0.31095778433338944, 'omega': 4.242584771952217,
                               'start_radius': 0.09864181869653946})
    with _Deadline(60):
        trajectory = Simulator(params).run(1.0)
    types = [e.type for e in trajectory.events]
    assert types[0] == 'at_casing' and types[-1] == 'error', types
    error = trajectory.events[-1]
    assert 'Painleve' in error.detail
    blade = params.blade
    u_c = math.sqrt(blade.outer_radius ** 2 - blade.r ** 2)
    frictionless = u_c * (blade.outer_radius ** 2 + blade.p ** 2) / (
        blade.outer_radius * math.hypot(blade.p, u_c))
    assert 0.0 < painleve_denominator(error.sample, params) / frictionless < 1e-5


@pytest.mark.parametrize('args', [['--omega', '1e20'], ['--omega', '-2000'],
                                  ['--plot', 'x.png', '--omega-max', '1e20']])
def test_steady_blade_speed_outside_the_omega_range_exits_2_in_one_line(args, tmp_path):
    # --omega 1e20 used to end in brentq's traceback (exit 1): no climb angle in the
    # bracket reaches that speed. The range is that of the omega parameter.
    result = run_cli('steady', *args, cwd=tmp_path)
    assert result.returncode == 2 and result.stdout == ''
    assert len(result.stderr.splitlines()) == 1 and '--omega' in result.stderr
    assert os.listdir(tmp_path) == []


def test_steady_state_refuses_a_blade_speed_outside_the_omega_range():
    with pytest.raises(ParameterError, match='omega'):
        steady.steady_state(Params(), 1e20)
    high = SPECS['omega'].high
    assert steady.steady_state(Params(), high).regime == 'lifting'


def test_co_rotation_band_without_casing_friction_follows_the_friction_angle():
    # f2 = 0: at rest on the closed blade's edge N1 = g cos(beta) and the friction needed is
    # g sin(beta), whatever omega: held for tan(beta) <= f_s at every speed, else never.
    # The band used to be (0, inf) on any blade.
    for beta, held in ((10.0, True), (30.0, False)):
        params = Params.from_flat({'helix_angle_deg': beta, 'casing_friction': 0.0,
                                   'friction': 0.3, 'start_radius': 0.1, 'omega': 10.0})
        assert (math.tan(math.radians(beta)) <= 0.3) is held
        low, high = steady.co_rotation_band(params)
        if held:
            assert (low, high) == (0.0, math.inf)
        else:
            assert math.isnan(low) and math.isnan(high)
            state = steady.steady_state(params)
            assert state.regime == 'none' and 'casing friction' in state.message
        phases = set(Simulator(params).run(0.5).column('phase'))
        assert ('carried' in phases) is held, phases


def test_co_rotation_band_is_empty_where_the_edge_is_painleve_at_rest():
    params = Params.from_flat({'helicoid_type': 'open', 'inner_radius': 0.06,
                               'helix_angle_deg': 45.0, 'casing_friction': 5.0,
                               'start_radius': 0.1})
    low, high = steady.co_rotation_band(params)
    assert math.isnan(low) and math.isnan(high)
    assert steady.steady_state(params, 10.0).regime != 'carried'


def test_steady_state_exactly_at_the_critical_speed_is_at_rest_not_none():
    # At omega = omega_cr (f_s = f1) the holding test is decided by rounding; the steady
    # state there is alpha' = 0: no lift. It used to be 'none' for the closed blade.
    for kind in ('closed', 'open'):
        params = Params.from_flat({'helicoid_type': kind})
        omega_cr = steady.critical_speed(params)
        for omega in (math.nextafter(omega_cr, 0.0), omega_cr):
            state = steady.steady_state(params, omega)
            assert state.regime == 'carried', (kind, omega, state)
            assert state.lift_speed == 0.0
        above = steady.steady_state(params, math.nextafter(omega_cr, 100.0))
        assert above.regime == 'lifting' and 0.0 <= above.lift_speed < 1e-6


def test_casing_friction_that_drives_the_particle_up_at_any_speed():
    # Open blade, f2 = 10: A1 < f2 k, so omega_cr^2 = g (A1 - f2 k)/(f2 R A2) < 0: at rest on
    # the edge the casing's friction pushes the particle up at any positive speed. The
    # critical speed is 0, not nan, and the steady lift exists: the closed form used to say
    # 'none' while the integration rises to it.
    params = Params.from_flat({'helicoid_type': 'open', 'omega': 10.0, 'casing_friction': 10.0,
                               'start_radius': 0.1, 'rtol': 1e-12, 'atol': 1e-14})
    blade = params.blade
    u_c = math.sqrt(blade.outer_radius ** 2 - blade.r ** 2)
    d, length = math.hypot(blade.p, u_c), math.hypot(blade.outer_radius, blade.p)
    a1 = blade.p * u_c / (blade.outer_radius * d) + 0.3 * blade.outer_radius / length
    assert a1 < 10.0 * blade.p * blade.r / (blade.outer_radius * d)
    assert steady.critical_speed(params) == 0.0
    assert steady.co_rotation_band(params) == (0.0, 0.0)
    state = steady.steady_state(params)
    assert state.regime == 'lifting'
    sim = Simulator(params)
    end = sim.advance_to(20.0)
    assert end.phase == 'on_edge'
    assert end.vz == pytest.approx(state.lift_speed, rel=1e-9)
    assert params.omega - end.alpha_dot == pytest.approx(state.angular_velocity, rel=1e-9)
    assert end.normal_force == pytest.approx(state.normal_force, rel=1e-9)
    assert end.casing_force == pytest.approx(state.casing_force, rel=1e-9)
    # Where no climb angle reaches the blade speed there is no steady state, not an error.
    params = Params.from_flat({'helicoid_type': 'open', 'inner_radius': 0.0555,
                               'helix_angle_deg': 37.0, 'friction': 0.127,
                               'casing_friction': 4.07, 'start_radius': 0.1, 'omega': 46.0})
    assert steady.critical_speed(params) == 0.0
    assert steady.steady_state(params).regime == 'none'


def test_still_blade_held_by_the_casing_friction_comes_to_rest_not_a_stall():
    # omega = 0, f1 = 0, f2 = 10, open blade: sliding down the edge, the casing's friction
    # (f2 N2 along the edge, N2 = R alpha'^2 + k N1) stops the particle, and at rest it can
    # hold it: g p / L <= f2 k N1 (N1 = g R^2 D / (u_c L^2) from eq. C2 at v = 0). The old
    # rule (at omega = 0 the casing holds nothing) let it slip, but sliding down is then
    # impossible too: the integrator stalled near alpha' = 0 for ever.
    params = Params.from_flat({'helicoid_type': 'open', 'omega': 0.0, 'friction': 0.0,
                               'casing_friction': 10.0, 'start_radius': 0.05})
    blade = params.blade
    big_r, r, p = blade.outer_radius, blade.r, blade.p
    u_c = math.sqrt(big_r ** 2 - r ** 2)
    d, length = math.hypot(p, u_c), math.hypot(big_r, p)
    n1 = G * big_r ** 2 * d / (u_c * length ** 2)
    assert G * p / length <= 10.0 * (p * r / (big_r * d)) * n1
    with _Deadline(30):
        trajectory = Simulator(params).run(1.0)
    assert [e.type for e in trajectory.events] == ['at_casing', 'stick']
    assert trajectory.phase == 'carried'
    stuck = trajectory.column('phase') == 'carried'
    assert np.all(trajectory.column('vz')[stuck] == 0.0)
    assert trajectory.column('normal_force')[stuck][0] == pytest.approx(n1, rel=1e-12)
    # The blade holds nothing there: the casing holds it all.
    assert trajectory.column('friction_force')[stuck][0] == 0.0


@pytest.mark.slow
def test_simulate_says_why_a_run_at_the_casing_failed(tmp_path):
    args = ['-p', 'helicoid_type:=open', '-p', 'inner_radius:=0.06', '-p', 'helix_angle_deg:=45',
            '-p', 'casing_friction:=5', '-p', 'omega:=20', '-p', 'start_radius:=0.07']
    result = run_cli('simulate', *args, '--duration', '0.5', '--output', 'traj.csv',
                     cwd=tmp_path)
    assert result.returncode == 1
    assert len(result.stderr.splitlines()) == 1 and 'Painleve' in result.stderr
    assert (tmp_path / 'traj.csv').exists()


def random_flat_params(rng) -> dict:
    """Return random stage-2 parameters: both blades, omega in [-30, 60], f2 up to 10."""
    kind = str(rng.choice(['closed', 'open']))
    inner = rng.uniform(0.005, 0.06)
    friction = rng.uniform(0.0, 0.8)
    values = {'helicoid_type': kind, 'inner_radius': inner,
              'helix_angle_deg': rng.uniform(1.0, 45.0),
              'omega': float(rng.choice([0.0, rng.uniform(-30.0, 60.0)])),
              'friction': friction,
              'static_friction': float(rng.choice([-1.0, friction + rng.uniform(0.0, 0.3)])),
              'casing_friction': float(rng.choice([-1.0, rng.uniform(0.0, 1.0),
                                                   rng.uniform(0.0, 10.0)])),
              'start_radius': float(rng.choice([0.1, rng.uniform(inner + 1e-3, 0.1)])),
              'start_angle': rng.uniform(-1.0, 1.0),
              'start_u_dot': float(rng.choice([0.0, rng.uniform(-1.0, 1.0)])),
              'start_alpha_dot': float(rng.choice([0.0, rng.uniform(-5.0, 5.0)]))}
    if rng.random() < 0.5:
        p = 0.1 * math.tan(math.radians(values['helix_angle_deg']))
        values['conveyor_height'] = max(p * values['start_angle'], 0.0) + rng.uniform(0.01, 0.3)
    return values


@pytest.mark.slow
def test_random_runs_keep_the_stage2_invariants():
    # Seeded: rho = R on the casing, N1, N2 >= 0 in contact, above the edge on the wall,
    # events in order, and the timer path (advance_to at uneven times) equal to one run.
    rng = np.random.default_rng(2026)
    on_casing = 0
    for _ in range(24):
        params = Params.from_flat(random_flat_params(rng))
        with _Deadline(30):
            trajectory = Simulator(params).run(1.0)
        columns, phase = trajectory.columns, trajectory.column('phase')
        assert trajectory.phase != 'error' or 'Painleve' in trajectory.message
        for name, column in columns.items():
            assert name == 'phase' or np.all(np.isfinite(np.asarray(column, dtype=float)))
        edge = np.isin(phase, ['on_edge', 'carried', 'on_casing'])
        assert np.all(np.abs(columns['rho'][edge] - 0.1) <= 1e-12)
        contact = np.isin(phase, ['on_edge', 'carried', 'sliding', 'stuck'])
        assert np.all(columns['normal_force'][contact] >= -1e-9)
        assert np.all(columns['casing_force'][edge] >= -1e-9)
        wall = phase == 'on_casing'
        on_casing += wall.any()
        gap = columns['z'][wall] - params.blade.p * columns['alpha'][wall]
        assert np.all(gap >= -1e-9)
        times = [e.t for e in trajectory.events]
        assert times == sorted(times)
        sim = Simulator(params)
        extra = set(np.sort(rng.uniform(0.0, 1.0, 20)).tolist())
        timer = {}
        for t in sorted(extra | set(columns['t'].tolist())):
            sample = sim.advance_to(t)
            timer[t] = (sample.x, sample.y, sample.z)
        got = np.array([timer[t] for t in columns['t'].tolist()])
        run = np.column_stack([columns[c] for c in ('x', 'y', 'z')])
        assert np.abs(got - run).max() < 1e-9
        assert [e.type for e in sim.events] == [e.type for e in trajectory.events]
    assert on_casing > 0  # the wall phase is exercised


def test_the_top_is_not_passed_while_the_particle_stops_at_its_highest_point():
    # Frictionless casing: the step sizes are set by rounding alone and grow long; z rose over
    # the top and fell back within one interval between looks, while the stop at the highest
    # point was found, so the particle went over the top with no discharge (review of issue 6).
    params = Params.from_flat({'helicoid_type': 'open', 'start_radius': 0.03, 'omega': 30.0,
                               'helix_angle_deg': 3.0, 'casing_friction': 0.0,
                               'conveyor_height': 0.05})
    trajectory = Simulator(params).run(1.5)
    assert trajectory.phase == 'discharged'
    assert abs(trajectory.events[-1].t - 0.783833387) < 1e-8
    assert trajectory.column('z').max() <= 0.05 + 1e-12
