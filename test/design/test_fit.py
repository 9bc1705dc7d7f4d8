"""
Friction fitted from measurements (design/fit.py, ``helicoid-sim fit``).

Noise-free data the engine made give f1 and f2 back to 1e-6; seeded noisy data give
estimates within their stated standard errors; data that cannot determine a coefficient are
refused.

"""

import json
import warnings

from helicoid_sim.core import Params, Simulator
from helicoid_sim.design import fit, steady
from helpers import run_cli as cli
import numpy as np
import pytest

TRUE = {'friction': 0.35, 'casing_friction': 0.25}
GUESS = {'friction': 0.3, 'casing_friction': 0.3}
OMEGAS = np.array([16.0, 20.0, 25.0, 30.0, 40.0, 50.0])  # rad/s, above omega_cr (~14)
OPEN = {'helicoid_type': 'open', 'inner_radius': 0.03, 'start_radius': 0.03, 'omega': 20.0}


def engine_positions(flat, t):
    run = Simulator(Params.from_flat(flat)).run(float(t[-1]), t)
    return [run.column(name) for name in ('x', 'y', 'z')]


@pytest.mark.parametrize('kind', ['closed', 'open'])
def test_lift_speeds_give_both_coefficients_back(kind):
    data = fit.lift_speed_model(Params.from_flat(dict(TRUE, helicoid_type=kind)), OMEGAS)
    found = fit.fit_lift_speeds(Params.from_flat(dict(GUESS, helicoid_type=kind)), OMEGAS,
                                data)
    assert found.estimates == pytest.approx((0.35, 0.25), abs=1e-6)
    assert np.max(np.abs(found.residuals)) < 1e-9


def test_lift_speeds_measured_on_long_engine_runs_give_the_coefficients_back():
    omegas = OMEGAS[::2]
    data = []
    for omega in omegas:
        params = Params.from_flat(dict(TRUE, omega=float(omega), start_radius=0.1,
                                       rtol=1e-12, atol=1e-14))
        data.append(Simulator(params).run(10.0, [0.0, 10.0]).column('vz')[-1])
    found = fit.fit_lift_speeds(Params.from_flat(GUESS), omegas, data)
    assert found.estimates == pytest.approx((0.35, 0.25), abs=1e-6)


@pytest.mark.parametrize('flat, names, expected', [
    (dict(OPEN, **TRUE), ('friction', 'casing_friction'), (0.35, 0.25)),
    (dict(OPEN, friction=0.35, casing_friction=0.3), ('friction',), (0.35,)),
    (dict(OPEN, friction=0.3, casing_friction=0.25), ('casing_friction',), (0.25,)),
])
def test_a_trajectory_gives_the_coefficients_back(flat, names, expected):
    t = np.linspace(0.0, 0.4, 161)
    found = fit.fit_trajectory(Params.from_flat(dict(OPEN, **GUESS)), t,
                               *engine_positions(flat, t), names)
    assert found.names == names
    assert found.estimates == pytest.approx(expected, abs=1e-6)


def test_noisy_lift_speeds_give_estimates_within_their_standard_errors():
    truth = Params.from_flat(TRUE)
    clean = fit.lift_speed_model(truth, np.repeat(OMEGAS, 2))
    scores = []
    for seed in range(8):
        noisy = clean + np.random.default_rng(seed).normal(0.0, 0.005, clean.size)
        found = fit.fit_lift_speeds(Params.from_flat(GUESS), np.repeat(OMEGAS, 2), noisy)
        assert 0.0025 < found.sigma < 0.01    # 10 degrees of freedom: a loose check
        pairs = zip(found.estimates, (0.35, 0.25), found.standard_errors)
        scores += [(value - truth) / error for value, truth, error in pairs]
    scores = np.array(scores)
    assert np.all(np.abs(scores) < 3.0)
    # Errors neither far too small nor far too large: about 1 in rms.
    assert 0.4 < np.sqrt(np.mean(scores ** 2)) < 1.8


def test_a_noisy_trajectory_gives_estimates_within_their_standard_errors():
    t = np.linspace(0.0, 0.4, 81)
    clean = engine_positions(dict(OPEN, **TRUE), t)
    for seed in range(3):
        rng = np.random.default_rng(seed)
        noisy = [c + rng.normal(0.0, 1e-4, c.size) for c in clean]
        found = fit.fit_trajectory(Params.from_flat(dict(OPEN, **GUESS)), t, *noisy)
        for value, truth, error in zip(found.estimates, (0.35, 0.25), found.standard_errors):
            assert 0.0 < error < 0.05 and abs(value - truth) < 3.0 * error


def test_points_below_omega_cr_cannot_determine_anything():
    params = Params.from_flat(GUESS)
    below = np.array([5.0, 8.0, 10.0])
    assert np.all(below < steady.critical_speed(params))
    with pytest.raises(fit.FitError, match='omega_cr'):
        fit.fit_lift_speeds(params, below, np.zeros(3))
    with pytest.raises(fit.FitError, match='cannot determine'):
        fit.fit_lift_speeds(params, below, [0.01, 0.0, 0.0])


def test_a_trajectory_that_never_reaches_the_casing_cannot_give_f2():
    t = np.linspace(0.0, 0.08, 41)      # the open start reaches the casing after 0.1 s
    data = engine_positions(dict(OPEN, **TRUE), t)
    with pytest.raises(fit.FitError, match='casing_friction'):
        fit.fit_trajectory(Params.from_flat(dict(OPEN, **GUESS)), t, *data)
    found = fit.fit_trajectory(Params.from_flat(dict(OPEN, **GUESS)), t, *data, ['friction'])
    assert found.estimates == pytest.approx((0.35,), abs=1e-6)


def test_too_few_data_are_refused():
    with pytest.raises(fit.FitError, match='need more'):
        fit.fit_lift_speeds(Params.from_flat(GUESS), [20.0, 30.0], [0.1, 0.3])


@pytest.mark.slow
def test_fit_cli_from_a_lift_speed_table_and_a_simulate_csv(tmp_path):
    data = fit.lift_speed_model(Params.from_flat(TRUE), OMEGAS)
    rows = ['omega,v_z'] + [f'{float(w)!r},{float(v)!r}'
                            for w, v in zip(OMEGAS * 30.0 / np.pi, data)]
    (tmp_path / 'lift.csv').write_text('\n'.join(rows) + '\n')
    result = cli('fit', '--lift-speeds', 'lift.csv', '--rpm', '--json', '--plot', 'fit.png',
                 cwd=tmp_path)
    assert result.returncode == 0 and result.stderr == ''
    out = json.loads(result.stdout)
    assert out['estimates']['friction'] == pytest.approx(0.35, abs=1e-6)
    assert out['estimates']['casing_friction'] == pytest.approx(0.25, abs=1e-6)
    assert (tmp_path / 'fit.png').read_bytes()[:4] == b'\x89PNG'
    simulated = cli('simulate', '-p', 'helicoid_type:=open', '-p', 'friction:=0.35', '-p',
                    'casing_friction:=0.3', '--duration', 0.3, '--dt', 0.005, '--output',
                    'traj.csv', '-q', cwd=tmp_path)
    assert simulated.returncode == 0
    result = cli('fit', '-p', 'helicoid_type:=open', '--trajectory', 'traj.csv', '--fit',
                 'friction', '-p', 'casing_friction:=0.3', cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith('friction = 0.35')


@pytest.mark.slow
def test_fit_cli_refuses_undetermined_data_in_one_line(tmp_path):
    (tmp_path / 'slow.csv').write_text('omega,v_z\n5,0\n8,0\n10,0\n')
    (tmp_path / 'bad.csv').write_text('omega,speed\n5,0\n')
    for name, words in (('slow.csv', 'omega_cr'), ('bad.csv', 'no column v_z')):
        result = cli('fit', '--lift-speeds', name, '--plot', 'no.png', cwd=tmp_path)
        assert result.returncode == 2 and result.stdout == ''
        assert len(result.stderr.splitlines()) == 1 and words in result.stderr
        assert not (tmp_path / 'no.png').exists()


def test_fit_cli_from_a_bag_of_the_node_topics(tmp_path, capsys):
    from helicoid_sim.cli import main
    flat = ['-p', 'helicoid_type:=open', '-p', 'omega:=20']
    assert main(['simulate', *flat, '-p', 'friction:=0.35', '-p', 'casing_friction:=0.25',
                 '--duration', '0.3', '--dt', '0.005', '--output', str(tmp_path / 'run.csv'),
                 '--bag', str(tmp_path / 'bag'), '-q']) == 0
    assert main(['fit', *flat, '--bag', str(tmp_path / 'bag'), '--json']) == 0
    out = json.loads(capsys.readouterr().out)
    assert out['estimates']['friction'] == pytest.approx(0.35, abs=1e-6)
    assert out['estimates']['casing_friction'] == pytest.approx(0.25, abs=1e-6)
    assert out['count'] == 3 * 61


def test_lift_speeds_at_one_blade_speed_cannot_tell_f1_from_f2():
    data = fit.lift_speed_model(Params.from_flat(TRUE), [30.0] * 5) + np.array(
        [0.001, -0.002, 0.0, 0.002, -0.001])
    with pytest.raises(fit.FitError, match='cannot tell friction and casing_friction apart'):
        fit.fit_lift_speeds(Params.from_flat(GUESS), [30.0] * 5, data)
    # With f1 known, the one speed gives f2.
    found = fit.fit_lift_speeds(Params.from_flat(dict(GUESS, friction=0.35)), [30.0] * 5, data,
                                ['casing_friction'])
    assert abs(found.estimates[0] - 0.25) < 3.0 * found.standard_errors[0]


# Data no friction in the range explains (issue 21): refused in one line, never a number.
BEYOND = 'omega,v_z\n20,50\n25,60\n30,80\n40,100\n'       # m/s: 100 times what the blade lifts


def test_lift_speeds_beyond_the_model_are_refused_with_the_best_fit_on_its_bounds():
    with pytest.raises(fit.FitError) as refused:
        fit.fit_lift_speeds(Params.from_flat({}), [20.0, 25.0, 30.0, 40.0],
                            [50.0, 60.0, 80.0, 100.0])
    words = str(refused.value)
    assert 'no friction in the range gives these lift speeds' in words
    assert 'on the bound of the range' in words and 'casing_friction = 10' in words
    assert 'the model gives 0 to 0.96 m/s here' in words


def test_lift_speeds_that_ask_for_a_coefficient_outside_its_range_are_refused():
    clean = fit.lift_speed_model(Params.from_flat(TRUE), OMEGAS)
    with pytest.raises(fit.FitError, match='the data ask for friction below 0'):
        fit.fit_lift_speeds(Params.from_flat(GUESS), OMEGAS, 1.5 * clean)


def test_a_standard_error_wider_than_the_range_is_refused():
    # f2 = 8 barely changes the lift speeds: with 5 cm/s of scatter any f2 is possible.
    flat = {'friction': 0.35, 'casing_friction': 8.0}
    noisy = fit.lift_speed_model(Params.from_flat(flat), OMEGAS) + \
        np.random.default_rng(1).normal(0.0, 0.05, OMEGAS.size)
    with pytest.raises(fit.FitError, match=r'cannot determine casing_friction \(\+/- 15.7 on'):
        fit.fit_lift_speeds(Params.from_flat(dict(flat, casing_friction=1.0)), OMEGAS, noisy)


def test_overflowing_lift_speeds_are_refused_without_a_warning():
    with warnings.catch_warnings():
        warnings.simplefilter('error')
        for speeds in ([0.5, 0.6, 0.8, 1e300], [1e300] * 4, [1e100] * 4):
            with pytest.raises(fit.FitError, match='lift speeds'):
                fit.fit_lift_speeds(Params.from_flat({}), [20.0, 25.0, 30.0, 40.0], speeds)


@pytest.mark.slow
def test_fit_cli_refuses_lift_speeds_no_friction_gives_in_one_line(tmp_path):
    (tmp_path / 'beyond.csv').write_text(BEYOND)
    (tmp_path / 'huge.csv').write_text(BEYOND.replace('100\n', '1e300\n'))
    (tmp_path / 'all_huge.csv').write_text('omega,v_z\n20,1e300\n25,1e300\n30,1e300\n')
    for name, words in (('beyond.csv', 'casing_friction = 10, on the bound'),
                        ('huge.csv', 'overflow'), ('all_huge.csv', 'overflow')):
        result = cli('fit', '--lift-speeds', name, '--plot', 'no.png', cwd=tmp_path)
        assert result.returncode == 2 and result.stdout == '', result.stdout
        assert len(result.stderr.splitlines()) == 1 and words in result.stderr
        assert not (tmp_path / 'no.png').exists()


def test_fit_cli_refuses_a_trajectory_with_z_times_100_in_one_line(tmp_path, capsys):
    from helicoid_sim.cli import main
    t = np.linspace(0.0, 0.3, 61)
    x, y, z = engine_positions(dict(OPEN, **TRUE), t)
    rows = ['t,x,y,z'] + [','.join(repr(float(v)) for v in (a, b, c, 100.0 * d))
                          for a, b, c, d in zip(t, x, y, z)]
    (tmp_path / 'scaled.csv').write_text('\n'.join(rows) + '\n')
    assert main(['fit', *sum((['-p', f'{k}:={v}'] for k, v in OPEN.items()), []),
                 '--trajectory', str(tmp_path / 'scaled.csv')]) == 2
    out = capsys.readouterr()
    assert out.out == '' and len(out.err.splitlines()) == 1
    assert 'no friction in the range gives these positions' in out.err


@pytest.mark.slow
def test_fit_cli_refuses_more_rows_than_max_rows_while_reading(tmp_path):
    from helicoid_sim.cli import fit as fit_cli
    # A default-sized table and one row more, then a row that is no number: reading it all
    # would report that row; the guard stops before it.
    rows = 'omega,v_z\n' + '20,0.1\n' * (fit_cli.MAX_ROWS + 1) + 'twenty,0.1\n'
    (tmp_path / 'long.csv').write_text(rows)
    for args, limit in (((), fit_cli.MAX_ROWS), (('--max-rows', 3), 3)):
        result = cli('fit', '--lift-speeds', 'long.csv', *args, cwd=tmp_path)
        assert result.returncode == 2 and result.stdout == ''
        assert result.stderr.splitlines() == [
            f'helicoid-sim: error: long.csv: more than {limit} rows, the most --max-rows '
            'allows; give a larger --max-rows to read it']
    result = cli('fit', '--lift-speeds', 'long.csv', '--max-rows', 0, cwd=tmp_path)
    assert result.returncode == 2 and '--max-rows must be a positive' in result.stderr
