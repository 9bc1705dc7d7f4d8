"""
The design answers at a tilt (design/inclined.py), ``helicoid-sim design`` and ``fit`` there.

At gamma = 0 the answers are the vertical screw's as before (digests taken from the code
before the tilt was designed for); at 30 deg the throughput is the fill moving at the
periodic state's mean axial speed; at small gamma the answers tend to gamma 0's; what has no
periodic state is refused in one line.

"""

import hashlib
import json
import math

from helicoid_sim.core import Params, Simulator
from helicoid_sim.design import fit, periodic, throughput
from helicoid_sim.design.batch import designs_from_values, sweep_figures
from helicoid_sim.design.power import add_power_columns
from helpers import REPO, run_cli as cli
import numpy as np
import pytest

DESIGN = {'casing_friction': 0.3, 'bulk_density': 750.0, 'fill_factor': 0.3,
          'shaft_diameter': 0.06}
AREA = math.pi * (0.1 ** 2 - 0.03 ** 2)  # m^2, the annulus of config/closed.yaml
# SHA-256 of the target, omega and figures of ``design --json`` on config/closed.yaml, from
# the code before design took a tilt (main at aa24848).
VERTICAL = {
    ('--throughput', '5'): 'c6eace3652eb25b856ca199b4b9b9ed4a25d3208d2f8d785e76445698a7d3309',
    ('--lift-speed', '0.2'): '2d03d065e28f8d58b40f02d1dd72e06655971494e41dcd986552b7b679bdde6d',
    ('--min-energy',): '37fd042a2d5e6162df1a6a411866bb27d15ce7f8900dcb5a4bd13528035f3678',
}


def tilted(gamma, **values):
    return Params.from_flat(dict(DESIGN, axis_tilt_deg=gamma, **values), check_start=False)


@pytest.mark.parametrize('target', list(VERTICAL))
def test_at_no_tilt_every_answer_is_the_one_before(target):
    result = cli('design', '--params-file', REPO / 'config' / 'closed.yaml', *target,
                 '--json')
    assert result.returncode == 0
    out = json.loads(result.stdout)
    kept = json.dumps({key: out[key] for key in ('target', 'omega', 'figures')})
    assert hashlib.sha256(kept.encode()).hexdigest() == VERTICAL[target]


def test_at_30_deg_the_throughput_is_the_fill_at_the_mean_axial_speed():
    params = tilted(30.0)
    omega = throughput.speed_for_throughput(params, 5.0, 0.0, 100.0)
    state = periodic.periodic_state(params, omega)
    assert state.regime == 'periodic'
    assert 750.0 * 0.3 * AREA * state.mean_axial_speed * 3.6 == pytest.approx(5.0, rel=1e-6)
    # figures() at the speed found is the root finder's own shot, which started from the
    # Omega of a nearby speed: the same state to the shooting's tolerance.
    found = throughput.figures(params, omega)
    axial = found['axial_speed']
    assert axial == pytest.approx(state.mean_axial_speed, rel=1e-9)
    assert found['mass_flow'] == pytest.approx(750.0 * 0.3 * AREA * axial * 3.6, rel=1e-14)
    assert found['lift_speed'] == pytest.approx(axial * math.cos(math.radians(30.0)),
                                                rel=1e-14)
    assert found['blade_power'] == pytest.approx(state.blade_power, rel=1e-9)
    assert found['kinetic_power'] == 0.0
    assert found['shaft_torque'] * omega == pytest.approx(found['blade_power'], rel=1e-14)
    assert found['volumetric_efficiency'] == pytest.approx(
        axial / (params.blade.p * omega), rel=1e-14)


def test_a_lift_speed_target_is_the_mean_vertical_speed():
    params = tilted(30.0)
    omega = throughput.speed_for_lift_speed(params, 0.2, 0.0, 100.0)
    assert periodic.periodic_state(params, omega).mean_lift_speed == pytest.approx(
        0.2, rel=1e-6)


def test_at_small_tilts_the_answers_tend_to_the_vertical_ones():
    vertical = tilted(0.0)
    omega0 = throughput.speed_for_throughput(vertical, 5.0, 0.0, 100.0)
    figures0 = throughput.figures(vertical, omega0)
    gaps = []
    for gamma in (1e-1, 1e-2, 1e-3):
        params = tilted(gamma)
        omega = throughput.speed_for_throughput(params, 5.0, 0.0, 100.0)
        found = throughput.figures(params, omega)
        gaps.append([abs(omega - omega0)] + [
            abs(found[name] - figures0[name]) / abs(figures0[name])
            for name in ('blade_power', 'casing_friction_power', 'specific_energy',
                         'volumetric_efficiency')])
    gaps = np.array(gaps)
    assert np.all(np.diff(gaps, axis=0) < 0.0)
    assert gaps[-1, 0] < 1e-6 and np.all(gaps[-1, 1:] < 1e-6)


def test_a_horizontal_screw_conveys_the_grain_resting_at_the_bottom_at_p_omega():
    params = tilted(90.0)
    omega = throughput.speed_for_throughput(params, 5.0, 0.0, 100.0)
    found = throughput.figures(params, omega)
    assert found['regime'] == 'resting'
    assert found['axial_speed'] == pytest.approx(params.blade.p * omega, rel=1e-12)
    assert found['mass_flow'] == pytest.approx(5.0, rel=1e-9)
    assert math.isnan(found['specific_energy'])  # it lifts nothing
    with pytest.raises(throughput.DesignError, match='horizontal screw .* lifts nothing'):
        throughput.speed_for_lift_speed(params, 0.1, 0.0, 100.0)
    with pytest.raises(throughput.DesignError, match='horizontal screw .* lifts nothing'):
        throughput.least_energy_speed(params, 0.0, 100.0)


def test_the_least_energy_speed_at_30_deg_is_a_minimum_of_the_periodic_means():
    params = tilted(30.0)
    omega = throughput.least_energy_speed(params, 0.0, 100.0)
    energy = [throughput.figures(params, w)['specific_energy']
              for w in (0.98 * omega, omega, 1.02 * omega)]
    assert energy[1] < energy[0] and energy[1] < energy[2]


@pytest.mark.parametrize('tonnes, high, words', [
    (0.01, 100.0, 'jumps from 0 to'),        # below the least axial speed of any state
    (500.0, 30.0, 'needs more than 30 rad/s'),
])
def test_what_has_no_periodic_state_is_refused(tonnes, high, words):
    with pytest.raises(throughput.DesignError, match=words):
        throughput.speed_for_throughput(tilted(30.0), tonnes, 0.0, high)


def test_no_periodic_state_gives_no_figures_and_says_so():
    found = throughput.figures(tilted(30.0), 5.0)  # below the tilted omega_cr
    assert found['regime'] == 'none'
    assert all(math.isnan(found[name]) for name in ('mass_flow', 'blade_power',
                                                    'axial_speed', 'specific_energy'))


def test_design_cli_at_30_deg_states_the_assumption_and_refuses_in_one_line():
    result = cli('design', '--throughput', 5, '-p', 'axis_tilt_deg:=30')
    assert result.returncode == 0 and result.stderr == ''
    assert 'mean axial speed, with the fill factor given' in result.stdout
    assert '(periodic)' in result.stdout and 'mean axial speed' in result.stdout
    for args, words in [(('--throughput', 0.01), 'jumps from 0 to'),
                        (('--lift-speed', 0.1, '-p', 'axis_tilt_deg:=90'), 'lifts nothing')]:
        failed = cli('design', '-p', 'axis_tilt_deg:=30', *args)
        assert failed.returncode == 2 and failed.stdout == ''
        lines = failed.stderr.splitlines()
        assert len(lines) == 1 and words in lines[0] and 'Traceback' not in failed.stderr


def test_volumetric_efficiency_is_the_axial_speed_over_p_omega():
    params = Params.from_flat({'axis_tilt_deg': 30.0, 'omega': 20.0})
    run = Simulator(params).run(0.3, np.linspace(0.0, 0.3, 7))
    columns = add_power_columns(run.columns, params)
    axial = 0.5 * run.column('vx') + math.cos(math.radians(30.0)) * run.column('vz')
    assert columns['volumetric_efficiency'] == pytest.approx(axial / (params.blade.p * 20.0),
                                                             rel=1e-12, abs=1e-15)
    assert not np.allclose(columns['volumetric_efficiency'],
                           run.column('vz') / (params.blade.p * 20.0))


def test_the_sweep_leaves_the_steady_columns_of_tilted_members_empty():
    base = Params.from_flat(DESIGN)
    values = {'axis_tilt_deg': np.array([0.0, 30.0]), 'omega': np.array([20.0, 20.0])}
    found = sweep_figures(designs_from_values(base, values),
                          ('omega_rpm', 'steady_lift_speed', 'steady_mass_flow'))
    vertical = throughput.figures(base, 20.0)
    assert found['steady_lift_speed'][0] == vertical['lift_speed']
    assert found['steady_mass_flow'][0] == vertical['mass_flow']
    assert np.isnan(found['steady_lift_speed'][1]) and np.isnan(found['steady_mass_flow'][1])
    assert found['omega_rpm'][1] == found['omega_rpm'][0]


def test_a_trajectory_at_30_deg_gives_the_friction_back():
    flat = {'helicoid_type': 'open', 'inner_radius': 0.03, 'start_radius': 0.03,
            'omega': 20.0, 'axis_tilt_deg': 30.0, 'casing_friction': 0.25}
    t = np.linspace(0.0, 0.3, 61)
    run = Simulator(Params.from_flat(dict(flat, friction=0.35))).run(0.3, t)
    found = fit.fit_trajectory(Params.from_flat(dict(flat, friction=0.3)), t,
                               *(run.column(name) for name in 'xyz'), ('friction',))
    assert found.estimates == pytest.approx((0.35,), abs=1e-6)


def test_fit_cli_refuses_a_lift_speed_table_at_a_tilt_in_one_line(tmp_path):
    (tmp_path / 'speeds.csv').write_text('omega,v_z\n20,0.14\n25,0.26\n30,0.4\n')
    failed = cli('fit', '--lift-speeds', 'speeds.csv', '-p', 'axis_tilt_deg:=30',
                 cwd=tmp_path)
    assert failed.returncode == 2 and failed.stdout == ''
    lines = failed.stderr.splitlines()
    assert len(lines) == 1 and 'vertical screw' in lines[0] and '--trajectory' in lines[0]


def test_fit_cli_gives_both_frictions_back_from_a_simulate_csv_at_30_deg(tmp_path):
    tilt = ('-p', 'helicoid_type:=open', '-p', 'axis_tilt_deg:=30', '-p', 'omega:=20')
    made = cli('simulate', *tilt, '-p', 'friction:=0.35', '-p', 'casing_friction:=0.25',
               '--duration', 0.3, '--output', 'traj.csv', cwd=tmp_path)
    assert made.returncode == 0
    result = cli('fit', *tilt, '--trajectory', 'traj.csv', '--json', cwd=tmp_path)
    assert result.returncode == 0
    found = json.loads(result.stdout)['estimates']
    assert found == pytest.approx({'friction': 0.35, 'casing_friction': 0.25}, abs=1e-6)
