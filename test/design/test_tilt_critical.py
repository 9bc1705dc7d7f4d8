"""
The critical speed of a tilted screw (design/periodic.critical_speed) and its figure.

At gamma = 0 it is the vertical screw's closed form; at 30 deg the Simulator's grain slides
round the casing just above it and sticks and slips once a revolution just below it; from
the resting tilt it is 0, and ``steady --tilt-plot`` draws it.

"""

from helicoid_sim.cli import main
from helicoid_sim.core import Params, Simulator
from helicoid_sim.design import periodic, steady
from helpers import run_cli as cli
import numpy as np
import pytest

BASE = {'helicoid_type': 'closed', 'rtol': 1e-11, 'atol': 1e-13}


@pytest.mark.parametrize('kind', ['closed', 'open'])
def test_at_no_tilt_it_is_the_vertical_critical_speed(kind):
    params = Params.from_flat(dict(BASE, helicoid_type=kind), check_start=False)
    assert periodic.critical_speed(params) == pytest.approx(steady.critical_speed(params),
                                                            rel=1e-9, abs=0.0)


@pytest.mark.slow
def test_it_rises_with_the_tilt_until_the_grain_rests_at_the_bottom():
    params = Params.from_flat(BASE, check_start=False)
    rest = periodic.resting_tilt(params)
    assert 30.0 < rest < 35.0
    speeds = [periodic.critical_speed(params.with_values(axis_tilt_deg=g))
              for g in (0.0, 10.0, 20.0, 30.0, rest - 1e-6)]
    assert np.all(np.diff(speeds) > 0.0) and speeds[0] > 14.0
    for tilt in (rest + 1e-6, 60.0, 90.0):
        assert periodic.critical_speed(params.with_values(axis_tilt_deg=tilt)) == 0.0


@pytest.mark.parametrize('tilt', [35.0, 90.0])
def test_from_the_resting_tilt_the_grain_slides_at_every_speed(tilt):
    params = Params.from_flat(dict(BASE, axis_tilt_deg=tilt), check_start=False)
    assert periodic.critical_speed(params) == 0.0
    for omega in (0.01, 0.5, 5.0, 15.0, 50.0, 500.0):
        assert periodic.slides(params, omega)


def test_the_figure_does_not_join_the_critical_speed_across_the_resting_tilt():
    from helicoid_sim.viz.plotting import tilt_curves
    params = Params.from_flat(BASE, check_start=False)
    tilts = np.array([0.0, 30.0, 60.0, 90.0])
    curves = {'tilt_deg': tilts, 'critical_speed': np.array([14.2, 16.0, 0.0, 0.0]),
              'mean_axial_speed': np.array([[0.14, 0.18, 0.54, 0.54]]), 'resting_tilt': 31.7}
    fig = tilt_curves(params, curves, [20.0])
    lines = {line.get_gid(): line for ax in fig.axes for line in ax.lines}
    assert list(lines['critical speed'].get_xdata()) == [0.0, 30.0]
    assert list(lines['critical speed resting'].get_xdata()) == [60.0, 90.0]
    assert list(lines['resting tilt'].get_xdata()) == [31.7, 31.7]
    assert list(lines['axial 20 rad/s'].get_ydata()) == [0.14, 0.18, 0.54, 0.54]


@pytest.mark.slow
def test_at_30_deg_the_simulators_grain_slides_round_above_and_sticks_below():
    params = Params.from_flat(dict(BASE, axis_tilt_deg=30.0))
    critical = periodic.critical_speed(params)
    for omega, sticks in ((0.99 * critical, True), (1.01 * critical, False)):
        run = Simulator(params.with_values(omega=omega)).run(12.0, [8.0, 12.0])
        assert set(run.column('phase')) == {'on_edge'}
        late = {e.type for e in run.events if e.t > 8.0}
        assert late == ({'stick', 'slip'} if sticks else set())
        assert (periodic.periodic_state(params, omega).regime == 'none') == sticks


def test_without_casing_friction_there_is_none_and_it_says_why():
    params = Params.from_flat(dict(BASE, casing_friction=0.0), check_start=False)
    with pytest.raises(periodic.NoCriticalSpeed, match='at no blade speed up to'):
        periodic.critical_speed(params)


def test_tilt_plot_writes_a_png(tmp_path):
    path = tmp_path / 'tilt.png'
    assert main(['steady', '--omega', '20', '--tilt-plot', str(path), '--tilt-points',
                 '3']) == 0
    assert path.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'


def test_tilt_curves_hold_the_critical_speeds_and_the_periodic_means():
    params = Params.from_flat(BASE, check_start=False)
    curves = periodic.tilt_curves(params, [0.0, 90.0], [20.0])
    assert curves['critical_speed'][0] == periodic.critical_speed(params)
    assert curves['critical_speed'][1] == 0.0
    assert curves['mean_axial_speed'][0, 0] == pytest.approx(
        steady.steady_state(params, 20.0).lift_speed, rel=1e-9)
    assert curves['mean_axial_speed'][0, 1] == pytest.approx(params.blade.p * 20.0)


@pytest.mark.parametrize('points', ['1', '500', 'x'])
def test_tilt_plot_bad_points_exit_2_in_one_line_and_write_nothing(tmp_path, points):
    path = tmp_path / 'tilt.png'
    result = cli('steady', '--tilt-plot', path, '--tilt-points', points)
    assert result.returncode == 2 and result.stdout == ''
    assert len(result.stderr.splitlines()) == 1 and '--tilt-points' in result.stderr
    assert not path.exists() and list(tmp_path.iterdir()) == []
