"""Design answers (design/throughput.py, ``helicoid-sim design``) against fine scans."""

import json
import math
import random

from helicoid_sim.core import Params
from helicoid_sim.design import steady, throughput
import helpers
from helpers import REPO, run_cli as cli
import numpy as np
import pytest

PAPER = dict(helpers.PAPER, casing_friction=0.3, bulk_density=750.0, fill_factor=0.3,
             shaft_diameter=0.06)
CASES = [dict(PAPER), dict(PAPER, helicoid_type='open', casing_friction=0.5),
         dict(PAPER, friction=0.45, helix_angle_deg=20.0, shaft_diameter=0.0)]


def scan(params, low, high, count):
    omegas = np.linspace(low, high, count)
    return omegas, [throughput.figures(params, w) for w in omegas]


def test_throughput_is_the_fill_of_the_annulus_at_the_lift_speed():
    params = Params.from_flat(dict(PAPER, omega=25.0))
    found = throughput.figures(params)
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


@pytest.mark.slow
@pytest.mark.parametrize('flat', CASES)
def test_the_throughput_speed_lies_where_a_fine_scan_crosses_the_target(flat):
    params = Params.from_flat(flat)
    omegas, rows = scan(params, 0.0, 100.0, 1001)
    flows = np.array([row['mass_flow'] for row in rows])
    target = 0.5 * flows[-1]
    lift = throughput.lift_speed_for_throughput(params, target)
    omega = throughput.speed_for_lift_speed(params, lift)
    assert throughput.figures(params, omega)['mass_flow'] == pytest.approx(target, rel=1e-9)
    i = np.nonzero(flows >= target)[0][0]
    assert omegas[i - 1] < omega <= omegas[i]


@pytest.mark.slow
@pytest.mark.parametrize('flat', CASES)
def test_the_least_energy_speed_is_the_minimum_of_a_fine_scan(flat):
    params = Params.from_flat(flat)
    critical = steady.critical_speed(params)
    omega = throughput.least_energy_speed(params, 0.0, 200.0)
    omegas, rows = scan(params, critical * 1.0001, 200.0, 1201)
    energy = np.array([row['specific_energy'] for row in rows])
    best = int(np.argmin(energy))
    assert 0 < best < len(omegas) - 1          # an interior minimum
    assert abs(omega - omegas[best]) <= omegas[1] - omegas[0]
    assert throughput.figures(params, omega)['specific_energy'] <= energy[best] * (1 + 1e-12)


def test_no_speed_below_omega_cr_or_above_the_range():
    params = Params.from_flat(PAPER)
    critical = steady.critical_speed(params)
    with pytest.raises(throughput.DesignError, match='omega_cr'):
        throughput.speed_for_lift_speed(params, 0.1, 0.0, 0.9 * critical)
    with pytest.raises(throughput.DesignError, match='omega_cr'):
        throughput.least_energy_speed(params, 0.0, 0.9 * critical)
    with pytest.raises(throughput.DesignError, match='needs more than 30'):
        throughput.speed_for_lift_speed(params, 5.0, 0.0, 30.0)
    with pytest.raises(throughput.DesignError, match='infinite'):
        throughput.speed_for_lift_speed(params.with_values(casing_friction=0.0), 0.1)


@pytest.mark.slow
def test_design_cli_finds_the_throughput_speed_and_writes_the_plot(tmp_path):
    result = cli('design', '--throughput', 5, '--json', '--plot', 'design.png', cwd=tmp_path)
    assert result.returncode == 0 and result.stderr == ''
    out = json.loads(result.stdout)
    params = Params.from_flat({})
    assert out['omega'] == pytest.approx(
        throughput.speed_for_lift_speed(
            params, throughput.lift_speed_for_throughput(params, 5.0)), rel=1e-12)
    assert out['figures']['mass_flow'] == pytest.approx(5.0, rel=1e-9)
    assert (tmp_path / 'design.png').read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'


@pytest.mark.slow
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


def test_the_worked_example_in_docs_is_what_the_command_prints(capsys):
    from helicoid_sim.cli import main
    text = (REPO / 'docs' / 'design.md').read_text()
    command = '--params-file config/closed.yaml --throughput 5'
    assert main(['design', '--params-file', str(REPO / 'config' / 'closed.yaml'),
                 '--throughput', '5']) == 0
    assert f'$ helicoid-sim design {command} --plot docs/design.png\n' + \
        capsys.readouterr().out in text


# Targets and parameters at the ends of their ranges (issue 21): an answer or one line.
def run_design(*args):
    """Return (exit code, stdout, stderr) of ``helicoid-sim design`` (helpers.run_cli)."""
    done = cli('design', *args)  # a warning shows on stderr, which the tests check
    return done.returncode, done.stdout, done.stderr


@pytest.mark.parametrize('target', [
    ('--lift-speed', 1e-17), ('--lift-speed', 1e-20), ('--lift-speed', 5e-324),
    ('--throughput', 1e-300)])
def test_a_target_below_the_resolved_lift_is_answered_with_omega_cr(target):
    params = Params.from_flat({})
    code, out, err = run_design(*target, '--json')
    assert code == 0 and err == ''
    found = json.loads(out)
    critical = steady.critical_speed(params)
    assert found['omega'] == math.nextafter(critical, math.inf)
    assert 'the nearest lift speed resolved, just above omega_cr, is 4.76e-17 m/s' in \
        found['target']
    assert 0.0 < found['figures']['lift_speed'] < 1e-16


def test_a_small_target_the_root_finder_resolves_is_met():
    params = Params.from_flat({})
    for lift in (1e-15, 1e-13, 1e-9):
        omega = throughput.speed_for_lift_speed(params, lift)
        reached = steady.steady_state(params, omega).lift_speed
        assert reached == pytest.approx(lift, rel=0.1, abs=0.0)
    # omega_cr = 0 (an open blade, f2 = 10): 1e-240 m/s lies 800 halvings below 100 rad/s.
    params = Params.from_flat({'helicoid_type': 'open', 'casing_friction': 10.0})
    assert steady.critical_speed(params) == 0.0
    omega = throughput.speed_for_lift_speed(params, 1e-240)
    reached = steady.steady_state(params, omega).lift_speed
    assert reached == pytest.approx(1e-240, rel=1e-12, abs=0.0)


def test_without_gravity_the_lift_is_proportional_to_omega_and_has_no_least_energy():
    params = Params.from_flat({'gravity': 0.0})
    # The steady state the engine settles into after 40 s at 20 rad/s (0.45980762 m/s).
    assert steady.steady_state(params, 20.0).lift_speed == pytest.approx(0.45980762, abs=1e-8)
    lift = [steady.steady_state(params, w).lift_speed for w in (1.0, 10.0, 100.0, 1e-300)]
    assert lift == pytest.approx([0.022990381056766578 * w for w in (1.0, 10.0, 100.0, 1e-300)],
                                 rel=1e-12, abs=0.0)
    code, out, err = run_design('--min-energy', '-p', 'gravity:=0')
    assert code == 2 and out == '' and len(err.splitlines()) == 1
    assert 'no least-energy speed' in err and 'gravity 0' in err
    code, out, err = run_design('--throughput', 5, '-p', 'gravity:=0')
    assert code == 0 and err == '' and 'nan' not in out
    assert 'throughput 5 t/h: omega = 9.39177 rad/s (lifting)' in out


def random_design_args(rng):
    """Return a random argument list for design: a target, maybe a range, parameters."""
    numbers = [5e-324, 1e-300, 1e-20, 1e-17, 1e-9, 1e-3, 0.1, 1.0, 5.0, 50.0, 1e4, 1e300,
               0.0, -1.0, math.nan, math.inf, -math.inf]
    pick = rng.random()
    value = rng.choice(numbers + [10.0 ** rng.uniform(-320.0, 308.0)] * 6)
    args = (['--min-energy'] if pick < 0.3 else
            [f'{rng.choice(["--lift-speed", "--throughput"])}={value!r}'])
    if rng.random() < 0.4:
        ends = sorted(rng.choice([0.0, 1e-300, 1.0, 10.0, 14.0, 20.0, 100.0, 1000.0, 2000.0,
                                  rng.uniform(0.0, 200.0)]) for _ in range(2))
        args += ['--omega-range', *ends] + (['--rpm'] if rng.random() < 0.3 else [])
    for name in rng.sample(sorted(FUZZED), rng.randint(0, 4)):
        args += ['-p', f'{name}:={rng.choice(FUZZED[name])}']
    return args + (['--json'] if rng.random() < 0.3 else [])


FUZZED = {'gravity': [0.0, 1e-300, 0.01, 9.81, 100.0], 'friction': [0.0, 1e-9, 0.3, 2.0, 10.0],
          'casing_friction': [-1.0, 0.0, 1e-9, 0.3, 5.0, 10.0],
          'static_friction': [-1.0, 0.0, 0.3, 10.0],
          'helix_angle_deg': [0.0, 1e-9, 15.0, 45.0, 89.9], 'outer_radius': [1e-6, 0.1, 10.0],
          'inner_radius': [0.0, 0.03, 0.099], 'helicoid_type': ['closed', 'open'],
          'bulk_density': [0.001, 750.0, 20000.0], 'fill_factor': [0.0, 1e-9, 0.3, 1.0],
          'shaft_diameter': [-1.0, 0.0, 0.06, 0.19], 'mass': [1e-12, 1.0, 1e6]}


@pytest.mark.slow
def test_design_is_total_over_its_options():
    """Seeded random option lists: exit 0 with finite figures, or exit 2 with one line."""
    rng = random.Random(21)
    outcomes = {0: 0, 2: 0}
    for _ in range(FUZZ_CASES):
        args = random_design_args(rng)
        code, out, err = run_design(*args)
        assert code in outcomes, (args, code, err)
        outcomes[code] += 1
        if code == 2:
            assert out == '' and len(err.splitlines()) == 1, (args, err)
            continue
        assert err == '' and 'nan' not in out.lower() and 'infinity' not in out.lower(), \
            (args, out)
        if '--json' in args:
            assert math.isfinite(json.loads(out)['omega'])
    assert min(outcomes.values()) > FUZZ_CASES // 10    # both outcomes were tried


FUZZ_CASES = 150
