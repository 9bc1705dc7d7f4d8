"""
Power and work (design/power.py, design/work.py) against hand calculations and the trajectory.

The power split at the casing's steady state from the steady forces by hand; the kinetic
power against the finite-difference rate of the trajectory's kinetic energy; the energy
balance of whole runs, through stage 1, flights, landings, the casing wall and stage 2.

"""

import math

from helicoid_sim.core import Params, Simulator
from helicoid_sim.core.phases import STOP_SPEED
from helicoid_sim.design import steady, throughput
from helicoid_sim.design.power import add_power_columns, POWER_COLUMNS, rad_per_s, rpm
from helicoid_sim.design.work import quadrature_sum, quadrature_times, run_work
import helpers
from helpers import G, MASS, TIGHT
import numpy as np
import pytest

PAPER = dict(helpers.PAPER, casing_friction=0.3, mass=MASS)


def test_power_split_at_the_steady_state_matches_the_hand_calculation():
    params = Params.from_flat(dict(PAPER, omega=20.0))
    state = steady.steady_state(params)
    assert state.regime == 'lifting'
    m, big_r, omega, f1, f2 = 2.0, 0.1, 20.0, 0.3, 0.3
    p = big_r * math.tan(math.radians(15.0))
    length = math.hypot(big_r, p)      # |P_a| on the edge; closed blade: u_c = R, D = L
    n1, n2 = state.normal_force / m, state.casing_force / m
    a_dot, big_omega = state.alpha_dot, state.angular_velocity
    # The blade's force N1 n1 - f1 N1 P_a / L on the point moving at R omega e_psi:
    # n1 . e_psi = p / L, P_a . e_psi = -R.
    blade = omega * big_r * n1 * (p / length + f1 * big_r / length)
    lift = G * p * a_dot
    on_blade = f1 * n1 * a_dot * length
    on_casing = f2 * n2 * math.hypot(big_r * big_omega, p * a_dot)
    assert blade == pytest.approx(lift + on_blade + on_casing, rel=1e-12)
    got = throughput.figures(params)
    expected = {'blade_power': blade, 'lift_power': lift, 'blade_friction_power': on_blade,
                'casing_friction_power': on_casing, 'shaft_torque': blade / omega,
                'specific_energy': blade / (p * a_dot), 'lift_efficiency': lift / blade,
                'volumetric_efficiency': 1.0 - big_omega / omega,
                'omega_rpm': 20.0 * 60.0 / (2.0 * math.pi), 'froude': big_r * 400.0 / G}
    for name, value in expected.items():
        assert got[name] == pytest.approx(value, rel=1e-12), name
    assert abs(got['kinetic_power']) < 1e-12 * blade


def test_the_simulated_steady_state_has_the_closed_form_power():
    params = Params.from_flat(dict(PAPER, omega=20.0, **TIGHT))
    run = Simulator(params).run(10.0, [0.0, 10.0])
    columns = add_power_columns(run.columns, params)
    expected = throughput.figures(params)
    assert columns['phase'][-1] == 'on_edge'
    for name in POWER_COLUMNS:
        assert columns[name][-1] == pytest.approx(expected[name], rel=1e-8,
                                                  abs=1e-10), name


@pytest.mark.parametrize('flat', [
    {'helicoid_type': 'open', 'inner_radius': 0.03, 'start_radius': 0.03, 'omega': 20.0},
    {'helicoid_type': 'closed', 'inner_radius': 0.03, 'start_radius': 0.03, 'omega': 10.0},
    {'helicoid_type': 'closed', 'omega': 3.0, 'static_friction': 0.5, 'casing': False},
])
def test_kinetic_power_is_the_rate_of_the_kinetic_energy(flat):
    params = Params.from_flat(dict(PAPER, **flat, **TIGHT))
    t = np.linspace(0.0, 1.0, 20001)
    columns = add_power_columns(Simulator(params).run(1.0, t).columns, params)
    energy = 0.5 * (columns['vx'] ** 2 + columns['vy'] ** 2 + columns['vz'] ** 2)
    rate = np.gradient(energy, t)
    phase = columns['phase']
    # Away from the events (a jump, or a kink of the rate) on either side.
    smooth = np.zeros_like(t, dtype=bool)
    smooth[2:-2] = (phase[:-4] == phase[2:-2]) & (phase[4:] == phase[2:-2])
    scale = np.max(np.abs(columns['blade_power'])) + np.max(np.abs(columns['lift_power']))
    assert len(set(phase[smooth])) >= 2
    assert np.max(np.abs(rate - columns['kinetic_power'])[smooth]) < 1e-5 * scale


def test_the_blade_does_no_work_on_a_grain_it_carries_round():
    params = Params.from_flat(dict(PAPER, omega=3.0, static_friction=0.5, casing=False))
    sim = Simulator(params)
    sim.run(2.0, [0.0, 2.0])
    assert sim.phase == 'stuck'
    columns = add_power_columns(sim.run(3.0, np.linspace(2.0, 3.0, 11)).columns, params)
    assert np.max(np.abs(columns['blade_power'])) < 1e-12
    assert np.all(columns['shaft_torque'] == columns['blade_power'] / 3.0)


def test_rpm_round_trip():
    assert rpm(2.0 * math.pi) == pytest.approx(60.0, rel=1e-15)
    assert rad_per_s(rpm(12.5)) == pytest.approx(12.5, rel=1e-15)


def test_quadrature_integrates_polynomials_on_each_segment_exactly():
    times, weights = quadrature_times([0.0, 0.0123, 0.05], nodes=8, max_interval=1e-2)
    assert np.all((times > 0.0) & (times < 0.05)) and np.all(np.diff(times) > 0.0)
    assert weights @ times ** 15 == pytest.approx(0.05 ** 16 / 16.0, rel=1e-12)
    assert not np.any(times == 0.0123)


def balance(flat, t_end):
    params = Params.from_flat(dict(PAPER, **flat, **TIGHT))
    events = Simulator(params).run(t_end, [0.0, t_end]).events
    return params, events, run_work(params, t_end)


def test_the_quadrature_sum_does_not_depend_on_the_order_of_its_terms():
    # BLAS threads split a dot product, which sums the terms in another order: the work's
    # last bit must not follow (it did: a summary differed between two machines).
    rng = np.random.default_rng(7)
    weights, values = rng.random(20000), rng.standard_normal(20000) * 10.0 ** rng.integers(
        -8, 8, 20000)
    order = rng.permutation(weights.size)
    assert weights @ values != weights[order] @ values[order]  # so the check can fail
    assert quadrature_sum(weights, values) == quadrature_sum(weights[order], values[order])


def test_energy_balance_closes_through_stage_1_flight_landing_and_stage_2():
    params, events, work = balance({'helicoid_type': 'open', 'inner_radius': 0.03,
                                    'start_radius': 0.03, 'omega': 20.0}, 0.5)
    assert [e.type for e in events] == ['lift_off', 'landing', 'at_casing']
    assert [e.sample.phase for e in events] == ['flight', 'sliding', 'on_edge']
    assert work.impact_losses > 0.0 and work.blade_impulses > 0.0
    assert work.casing_friction > 0.0 and work.blade_friction > 0.0
    assert abs(work.residual) < 1e-8 * work.scale
    assert work.lift == pytest.approx(work.potential_change, rel=1e-10)
    # Without the blade's impulses at the landings the balance is far from closing.
    assert abs(work.residual - work.blade_impulses) > 1e-3 * work.scale


def test_energy_balance_closes_through_the_casing_wall_and_a_reversal_on_the_edge():
    # A throw onto the wall, a landing on the edge, then alpha' through 0 with no event.
    params, events, work = balance({'helicoid_type': 'open', 'inner_radius': 0.03,
                                    'omega': 30.0, 'start_radius': 0.095,
                                    'start_u_dot': 0.5, 'start_alpha_dot': -80.0}, 0.3)
    assert [(e.type, e.sample.phase) for e in events] == [
        ('lift_off', 'flight'), ('at_casing', 'on_casing'), ('landing', 'on_edge')]
    assert abs(work.residual) < 1e-8 * work.scale


def test_energy_balance_with_a_stick_is_off_by_the_stopped_speed_at_most():
    # The engine sets a relative speed below STOP_SPEED to 0 at a stick, unreported: the
    # absolute kinetic energy moves by up to rho omega STOP_SPEED (J/kg) there.
    params, events, work = balance({'omega': 3.0, 'static_friction': 0.5, 'casing': False,
                                    'start_radius': 0.03}, 2.0)
    sticks = [e for e in events if e.type == 'stick']
    assert len(sticks) == 1
    assert abs(work.residual) < 1e-12 * work.scale + 3.0 * sticks[0].sample.rho * STOP_SPEED


def test_energy_balance_of_a_still_blade_has_no_blade_work():
    params, events, work = balance({'omega': 0.0, 'start_radius': 0.03}, 1.0)
    assert work.blade == 0.0 and work.blade_impulses == 0.0
    assert abs(work.residual) < 1e-10 * work.scale


def test_simulate_writes_the_power_columns_and_the_work_block(tmp_path):
    import csv
    import json
    from helicoid_sim.cli import main
    from helicoid_sim.cli.simulate import csv_header
    assert main(['simulate', '-p', 'helicoid_type:=open', '-p', 'omega:=20', '--duration',
                 '0.3', '--output', str(tmp_path / 'run.csv'), '--summary',
                 str(tmp_path / 'run.json'), '-q']) == 0
    with open(tmp_path / 'run.csv', newline='') as stream:
        rows = list(csv.DictReader(stream))
    assert tuple(rows[0]) == csv_header()
    params = Params.from_flat({'helicoid_type': 'open', 'omega': 20.0})
    run = Simulator(params).run(0.3, [0.3])
    expected = add_power_columns(run.columns, params)
    for name in POWER_COLUMNS:
        assert float(rows[-1][name]) == pytest.approx(expected[name][-1], rel=1e-9), name
    work = json.loads((tmp_path / 'run.json').read_text())['work']
    assert abs(work['residual']) < 1e-8 * work['scale']
    assert work == pytest.approx(run_work(params, 0.3).as_dict(), rel=1e-12, abs=1e-15)


def test_a_blade_speed_near_the_least_double_gives_ratios_or_nan_and_no_warning(tmp_path):
    # Found by `make fuzz`: with omega near 1e-308 the blade's power is as small, and g v_z / P
    # overflowed with a RuntimeWarning and an inf in the CSV.
    import csv
    done = helpers.run_cli('simulate', '-p', 'omega:=2.779383008376935e-308', '-p', 'casing:=true',
                           '--duration', '0.05', '--dt', '1e-3', '--output',
                           tmp_path / 'run.csv', '--summary', tmp_path / 'run.json', '-q')
    assert done.returncode == 0 and done.stderr == '', done.stderr
    with open(tmp_path / 'run.csv', newline='') as stream:
        rows = list(csv.DictReader(stream))
    for name in ('specific_energy', 'lift_efficiency', 'volumetric_efficiency'):
        values = np.array([float(row[name]) for row in rows])
        assert not np.isinf(values).any(), name
