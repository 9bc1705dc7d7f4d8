"""Design answers (design/design.py, ``helicoid-sim design``) against fine scans."""

import json
import math
import os
from pathlib import Path
import subprocess
import sys

from helicoid_sim.core import Params
from helicoid_sim.design import design, steady
import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
PAPER = {'outer_radius': 0.1, 'helix_angle_deg': 15.0, 'friction': 0.3, 'casing_friction': 0.3,
         'bulk_density': 750.0, 'fill_factor': 0.3, 'shaft_diameter': 0.06}
CASES = [dict(PAPER), dict(PAPER, helicoid_type='open', casing_friction=0.5),
         dict(PAPER, friction=0.45, helix_angle_deg=20.0, shaft_diameter=0.0)]


def cli(*args, cwd=None):
    env = dict(os.environ, PYTHONPATH=str(REPO))
    return subprocess.run([sys.executable, '-m', 'helicoid_sim.cli'] + [str(a) for a in args],
                          cwd=cwd, env=env, capture_output=True, text=True, timeout=300)


def scan(params, low, high, count):
    omegas = np.linspace(low, high, count)
    return omegas, [design.figures(params, w) for w in omegas]


def test_throughput_is_the_fill_of_the_annulus_at_the_lift_speed():
    params = Params.from_flat(dict(PAPER, omega=25.0))
    found = design.figures(params)
    area = math.pi * (0.1 ** 2 - 0.03 ** 2)
    volume = 0.3 * area * found['lift_speed'] * 3600.0
    assert found['volume_flow'] == pytest.approx(volume, rel=1e-14)
    assert found['mass_flow'] == pytest.approx(volume * 0.75, rel=1e-14)
    assert found['drive_power_per_height'] == pytest.approx(
        found['blade_power'] * 750.0 * 0.3 * area, rel=1e-14)
    # The bulk parameters change the throughput only, never the particle's motion.
    assert not params.needs_restart(params.with_values(bulk_density=900.0, fill_factor=0.5,
                                                       shaft_diameter=0.05))


def test_shaft_diameter_defaults_to_the_inner_edge_and_must_fit_the_casing():
    assert Params.from_flat({'inner_radius': 0.02}).shaft_radius == 0.02
    with pytest.raises(ValueError, match='shaft_diameter'):
        Params.from_flat({'shaft_diameter': 0.25})


@pytest.mark.parametrize('flat', CASES)
def test_steady_lift_speed_rises_with_omega_above_omega_cr(flat):
    params = Params.from_flat(flat)
    critical = steady.critical_speed(params)
    omegas = np.linspace(critical * 1.0001, 150.0, 300)
    lift = [steady.steady_state(params, w).lift_speed for w in omegas]
    assert np.all(np.diff(lift) > 0.0)


@pytest.mark.parametrize('flat', CASES)
def test_the_throughput_speed_lies_where_a_fine_scan_crosses_the_target(flat):
    params = Params.from_flat(flat)
    omegas, rows = scan(params, 0.0, 100.0, 1001)
    flows = np.array([row['mass_flow'] for row in rows])
    target = 0.5 * flows[-1]
    omega = design.speed_for_lift_speed(params, design.lift_speed_for_throughput(params,
                                                                                 target))
    assert design.figures(params, omega)['mass_flow'] == pytest.approx(target, rel=1e-9)
    i = np.nonzero(flows >= target)[0][0]
    assert omegas[i - 1] < omega <= omegas[i]


@pytest.mark.parametrize('flat', CASES)
def test_the_least_energy_speed_is_the_minimum_of_a_fine_scan(flat):
    params = Params.from_flat(flat)
    critical = steady.critical_speed(params)
    omega = design.least_energy_speed(params, 0.0, 200.0)
    omegas, rows = scan(params, critical * 1.0001, 200.0, 1201)
    energy = np.array([row['specific_energy'] for row in rows])
    best = int(np.argmin(energy))
    assert 0 < best < len(omegas) - 1          # an interior minimum
    assert abs(omega - omegas[best]) <= omegas[1] - omegas[0]
    assert design.figures(params, omega)['specific_energy'] <= energy[best] * (1 + 1e-12)


def test_no_speed_below_omega_cr_or_above_the_range():
    params = Params.from_flat(PAPER)
    critical = steady.critical_speed(params)
    with pytest.raises(design.DesignError, match='omega_cr'):
        design.speed_for_lift_speed(params, 0.1, 0.0, 0.9 * critical)
    with pytest.raises(design.DesignError, match='omega_cr'):
        design.least_energy_speed(params, 0.0, 0.9 * critical)
    with pytest.raises(design.DesignError, match='needs more than 30'):
        design.speed_for_lift_speed(params, 5.0, 0.0, 30.0)
    with pytest.raises(design.DesignError, match='infinite'):
        design.speed_for_lift_speed(params.with_values(casing_friction=0.0), 0.1)


def test_design_cli_finds_the_throughput_speed_and_writes_the_plot(tmp_path):
    result = cli('design', '--throughput', 5, '--json', '--plot', 'design.png', cwd=tmp_path)
    assert result.returncode == 0 and result.stderr == ''
    out = json.loads(result.stdout)
    params = Params.from_flat({})
    assert out['omega'] == pytest.approx(
        design.speed_for_lift_speed(params, design.lift_speed_for_throughput(params, 5.0)),
        rel=1e-12)
    assert out['figures']['mass_flow'] == pytest.approx(5.0, rel=1e-9)
    assert (tmp_path / 'design.png').read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'


def test_design_cli_in_rpm_and_its_errors(tmp_path):
    result = cli('design', '--min-energy', '--rpm', '--omega-range', 0, 955, '--json')
    assert result.returncode == 0
    out = json.loads(result.stdout)
    assert out['omega_range'][1] == pytest.approx(955 * math.pi / 30.0, rel=1e-15)
    assert out['figures']['omega_rpm'] == pytest.approx(out['omega'] * 30.0 / math.pi)
    for args, words in [(('--throughput', 5, '--omega-range', 0, 10), 'omega_cr'),
                        (('--lift-speed', 50), 'needs more than 100'),
                        (('--lift-speed', 0.1, '-p', 'casing_friction:=0'), 'never rises')]:
        failed = cli('design', *args, '--plot', 'never.png', cwd=tmp_path)
        assert failed.returncode == 2 and failed.stdout == ''
        lines = failed.stderr.splitlines()
        assert len(lines) == 1 and words in lines[0] and 'Traceback' not in failed.stderr
        assert not (tmp_path / 'never.png').exists()


def test_speeds_in_rpm_on_the_command_line(capsys):
    from helicoid_sim.cli import main
    assert main(['steady', '--rpm', '--omega', '300', '--json']) == 0
    state = json.loads(capsys.readouterr().out)['states'][0]
    assert state['omega'] == pytest.approx(10.0 * math.pi, rel=1e-15)
    assert state['omega_rpm'] == pytest.approx(300.0, rel=1e-15)
    # --rpm without a range keeps the default range, in rad/s.
    assert main(['design', '--throughput', '5', '--json']) == 0
    plain = json.loads(capsys.readouterr().out)
    assert main(['design', '--throughput', '5', '--rpm', '--json']) == 0
    assert json.loads(capsys.readouterr().out)['omega_range'] == plain['omega_range']


@pytest.mark.parametrize('page', ['docs/design.md', 'README.md'])
def test_the_worked_example_in_docs_is_what_the_command_prints(capsys, page):
    from helicoid_sim.cli import main
    text = (REPO / page).read_text()
    command = '--params-file config/closed.yaml --throughput 5'
    assert main(['design', '--params-file', str(REPO / 'config' / 'closed.yaml'),
                 '--throughput', '5']) == 0
    assert f'$ helicoid-sim design {command} --plot docs/design.png\n' + \
        capsys.readouterr().out in text
