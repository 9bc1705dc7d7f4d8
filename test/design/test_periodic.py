"""
The periodic state at the casing of a tilted screw (design/periodic.py).

Its means over one revolution are the Simulator's over whole periods once the motion has
settled; at gamma -> 0 they tend to the vertical screw's steady state; where the grain
cannot go round the casing on the edge it says so.

"""

from helicoid_sim.core import Params, Simulator
from helicoid_sim.design import periodic, steady
import numpy as np
import pytest

BASE = {'helicoid_type': 'closed', 'omega': 20.0, 'rtol': 1e-11, 'atol': 1e-13}


@pytest.mark.slow
@pytest.mark.parametrize('kind', ['closed', 'open'])
def test_the_means_are_the_simulators_over_whole_periods(kind):
    params = Params.from_flat(dict(BASE, helicoid_type=kind, axis_tilt_deg=30.0))
    state = periodic.periodic_state(params)
    assert state.regime == 'periodic'
    t1, k = 6.0, 8
    run = Simulator(params).run(t1 + k * state.period, [t1, t1 + k * state.period])
    assert set(run.column('phase')) == {'on_edge'}
    axial, lift = (np.diff(run.column(name))[0] / (k * state.period)
                   for name in ('axial_advance', 'lift_height'))
    assert axial == pytest.approx(state.mean_axial_speed, abs=1e-9)
    assert lift == pytest.approx(state.mean_lift_speed, abs=1e-9)
    assert state.blade_power == pytest.approx(
        state.blade_friction_power + state.casing_friction_power + state.lift_power)


def test_at_small_tilts_the_means_tend_to_the_steady_state():
    params = Params.from_flat(BASE, check_start=False)
    vertical = steady.steady_state(params)
    gaps = []
    for gamma in (1.0, 0.1, 0.01, 0.001):
        state = periodic.periodic_state(params.with_values(axis_tilt_deg=gamma))
        gaps.append((abs(state.mean_lift_speed - vertical.lift_speed),
                     abs(state.mean_angular_velocity - vertical.angular_velocity)))
    gaps = np.array(gaps)
    assert np.all(np.diff(gaps, axis=0) < 0.0)
    assert gaps[-1, 0] < 1e-9 and gaps[-1, 1] < 1e-6


@pytest.mark.parametrize('omega', [0.5, 2.0, 5.0, 20.0])
def test_a_horizontal_screw_conveys_a_grain_resting_at_the_bottom_at_any_speed(omega):
    params = Params.from_flat(dict(BASE, axis_tilt_deg=90.0), check_start=False)
    state = periodic.periodic_state(params, omega)
    assert state.regime == 'resting' and 'falls through 0' in state.message
    assert state.mean_axial_speed == pytest.approx(params.blade.p * omega, rel=1e-12)
    assert state.mean_angular_velocity == 0.0 and state.blade_power > 0.0


@pytest.mark.slow
def test_the_resting_grain_is_the_simulators_at_the_bottom_of_a_horizontal_casing():
    params = Params.from_flat(dict(BASE, axis_tilt_deg=90.0, omega=5.0, start_radius=0.1))
    state = periodic.periodic_state(params)
    run = Simulator(params).run(6.0, [4.0, 6.0])
    assert [e.type for e in run.events] == ['lift_off', 'landing']
    assert np.diff(run.column('axial_advance'))[0] / 2.0 == pytest.approx(
        state.mean_axial_speed, abs=1e-9)


def test_no_lift_to_compute_at_a_still_blade():
    params = Params.from_flat(dict(BASE, axis_tilt_deg=30.0), check_start=False)
    state = periodic.periodic_state(params, 0.0)
    assert state.regime == 'none' and np.isnan(state.mean_axial_speed)
