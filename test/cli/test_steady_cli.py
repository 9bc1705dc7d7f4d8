"""
Stage 2 on the command line: ``helicoid-sim steady`` and the simulate summary's stage-2 fields.

Run through ``main`` in this process: helpers.run_cli, as a subprocess would run it, or
``main`` alone where only the exit code and the printed text matter.

"""

import json
import math
import os

from helicoid_sim.cli import main
from helicoid_sim.core import CSV_COLUMNS, Params
from helicoid_sim.design import steady
from helicoid_sim.design.power import POWER_COLUMNS
from helpers import CONFIG, REPO, run_cli as cli
import numpy as np
import pytest


@pytest.mark.slow
def test_steady_json_matches_the_core_for_both_blades():
    for kind in ('closed', 'open'):
        result = cli('steady', '--params-file', CONFIG / f'{kind}.yaml', '--omega', 10,
                     '--omega', 20, '--json')
        assert result.returncode == 0 and result.stderr == ''
        out = json.loads(result.stdout)
        params = Params.from_flat({'helicoid_type': kind})
        assert out['critical_speed'] == steady.critical_speed(params)
        assert out['co_rotation_band'] == list(steady.co_rotation_band(params))
        carried, lifting = out['states']
        assert carried['regime'] == 'carried' and carried['lift_speed'] == 0.0
        assert lifting['regime'] == 'lifting'
        assert lifting['lift_speed'] == steady.steady_state(params, 20.0).lift_speed
        assert out['parameters']['helicoid_type'] == kind


def test_steady_table_prints_omega_cr_and_one_row_per_speed(capsys):
    code = main(['steady', '--omega', '10', '--omega', '20', '-p', 'casing_friction:=0.5'])
    out = capsys.readouterr().out.splitlines()
    assert code == 0
    expected = math.sqrt(9.81 * math.tan(math.radians(15.0) + math.atan(0.3)) / (0.5 * 0.1))
    assert f'omega_cr = {expected:.9g} rad/s' in out[1]
    assert out[2].split()[:2] == ['omega', 'rad/s']
    assert [line.split()[1] for line in out[3:5]] == ['carried', 'lifting']


@pytest.mark.parametrize('args,words', [
    (['--omega', 'nan'], '--omega must be a finite'),
    (['-p', 'casing_friction:=20'], 'casing_friction'),
    (['-p', 'conveyor_height:=-1'], 'conveyor_height'),
])
def test_steady_bad_input_exits_2_in_one_line(args, words):
    result = cli('steady', *args)
    assert result.returncode == 2 and result.stdout == ''
    assert len(result.stderr.splitlines()) == 1 and words in result.stderr


def test_steady_takes_a_compartment_whose_default_start_is_off_the_blade():
    # inner_radius 0.05 puts the default start_radius 0.03 inside the shaft: the steady
    # state does not use the start, simulate does.
    result = cli('steady', '-p', 'inner_radius:=0.05', '--omega', 20, '--json')
    assert result.returncode == 0, result.stderr
    out = json.loads(result.stdout)
    expected = Params.from_flat({'inner_radius': 0.05, 'start_radius': 0.05})
    assert out['critical_speed'] == steady.critical_speed(expected)
    assert out['states'][0]['lift_speed'] == steady.steady_state(expected, 20.0).lift_speed
    assert out['parameters']['start_radius'] == 0.03
    refused = cli('simulate', '-p', 'inner_radius:=0.05', '--duration', 0.01, '--output',
                  REPO / 'never.csv')
    assert refused.returncode == 2 and 'start_radius (0.03 m) must be on the blade' in \
        refused.stderr


@pytest.mark.slow
def test_simulate_summary_reports_the_casing_the_steady_lift_and_the_discharge(tmp_path):
    result = cli('simulate', '--params-file', CONFIG / 'closed.yaml', '-p', 'omega:=20',
                 '-p', 'conveyor_height:=0.5', '--duration', 10, '--dt', 0.01,
                 '--output', 'traj.csv', '--summary', 'summary.json', cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    summary = json.loads((tmp_path / 'summary.json').read_text())
    stage2 = summary['stage2']
    entry = next(e for e in summary['events'] if e['type'] == 'at_casing')
    top = next(e for e in summary['events'] if e['type'] == 'discharge')
    assert stage2['casing_time'] == entry['t'] and 0.1 < entry['t'] < 0.2
    assert stage2['casing_height'] == entry['state']['lift_height']
    assert stage2['steady_regime'] == 'lifting'
    params = Params.from_flat({'omega': 20.0})
    assert stage2['steady_lift_speed'] == steady.steady_state(params).lift_speed
    assert stage2['discharge_time'] == top['t'] == summary['end_time']
    state = top['state']
    assert stage2['discharge_speed'] == pytest.approx(
        math.sqrt(state['vx'] ** 2 + state['vy'] ** 2 + state['vz'] ** 2), rel=1e-15)
    assert summary['end_phase'] == 'discharged' and state['z'] == pytest.approx(0.5)
    header = (tmp_path / 'traj.csv').read_text().splitlines()[0].split(',')
    assert header[len(CSV_COLUMNS) - 1] == 'casing_force'
    assert header[len(CSV_COLUMNS):] == list(POWER_COLUMNS)


@pytest.mark.slow
def test_simulate_summary_without_a_casing_has_no_stage2_values(tmp_path):
    result = cli('simulate', '--params-file', CONFIG / 'unbounded.yaml', '--duration', 0.1,
                 '--output', 'traj.csv', '--summary', 'summary.json', cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    stage2 = json.loads((tmp_path / 'summary.json').read_text())['stage2']
    assert stage2['casing_time'] is None and stage2['discharge_time'] is None
    assert stage2['steady_lift_speed'] is None


@pytest.mark.slow
def test_steady_plot_writes_a_png_and_nothing_else(tmp_path):
    result = cli('steady', '--plot', 'lift.png', '--omega-max', 30, cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert (tmp_path / 'lift.png').read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    assert sorted(os.listdir(tmp_path)) == ['lift.png']
    bad = cli('steady', '--plot', 'lift2.png', '--omega-max', 0, cwd=tmp_path)
    assert bad.returncode == 2 and '--omega-max' in bad.stderr
    assert sorted(os.listdir(tmp_path)) == ['lift.png']


def test_steady_curves_are_zero_below_and_rising_above_omega_cr():
    from helicoid_sim.design.steady import lift_speed_curves
    omegas = np.linspace(0.0, 40.0, 81)
    for kind, (speeds, omega_cr) in lift_speed_curves(Params(), omegas).items():
        assert np.all(speeds[omegas < omega_cr] == 0.0)
        above = speeds[omegas > omega_cr]
        assert np.all(above > 0.0) and np.all(np.diff(above) > 0.0)


def test_steady_plot_draws_the_closed_form():
    from helicoid_sim.design.steady import critical_speed, steady_state
    from helicoid_sim.viz.plotting import plotted_lines, steady_lift
    lines = plotted_lines(steady_lift(Params(), omega_max=30.0))
    for kind in ('closed', 'open'):
        blade = Params().with_values(helicoid_type=kind)
        omegas, speeds = lines[('steady lift', f'{kind} blade')][:2]
        assert omegas[0] == 0.0 and omegas[-1] == 30.0
        expected = [steady_state(blade, w).lift_speed for w in omegas]
        np.testing.assert_array_equal(speeds, expected)
        assert np.all(lines[('steady lift', f'{kind} cr')][0] == critical_speed(blade))


def test_steady_curves_of_a_flat_disk_have_the_closed_blade_alone():
    # An open blade at beta = 0 is no blade (ParameterError): the plot of a disk once gave a
    # traceback (found by the fuzz harness).
    from helicoid_sim.design.steady import lift_speed_curves
    disk = Params().with_values(helix_angle_deg=0.0, helicoid_type='closed')
    assert list(lift_speed_curves(disk, np.linspace(0.0, 40.0, 5))) == ['closed']


def test_a_figure_with_no_value_is_a_dash_and_said_so(capsys):
    # A flat disk does not lift: e = P / v_z and eta_vol = v_z / (p omega) have no value.
    assert main(['steady', '-p', 'helix_angle_deg:=0', '--omega', '10']) == 0
    out = capsys.readouterr().out
    assert 'nan' not in out
    row = out.splitlines()[3].split()
    assert row[9] == '-' and row[11] == '-'
    assert out.splitlines()[-1].startswith('-: not defined there')


def test_steady_prints_the_periodic_state_of_a_tilted_screw(capsys):
    from helicoid_sim.design.periodic import periodic_state
    code = main(['steady', '-p', 'axis_tilt_deg:=30', '--omega', '20', '--omega', '1'])
    out = capsys.readouterr().out
    assert code == 0
    state = periodic_state(Params.from_flat({'axis_tilt_deg': 30.0}, check_start=False), 20.0)
    rows = [line.split() for line in out.splitlines()]
    row = next(cells for cells in rows if cells[:2] == ['20', 'periodic'])
    assert float(row[2]) == pytest.approx(state.period, rel=1e-8)
    assert float(row[4]) == pytest.approx(state.mean_axial_speed, rel=1e-8)
    assert 'omega 1 rad/s, ' in out   # resting or none, and why


def test_steady_json_of_a_tilted_screw_and_no_plot(capsys):
    assert main(['steady', '-p', 'axis_tilt_deg:=30', '--omega', '0', '--json']) == 0
    states = json.loads(capsys.readouterr().out)['periodic_states']
    assert states[0]['regime'] == 'none' and states[0]['period'] is None
    assert main(['steady', '-p', 'axis_tilt_deg:=30', '--plot', 'x.png']) == 2
    assert 'needs axis_tilt_deg 0' in capsys.readouterr().err
