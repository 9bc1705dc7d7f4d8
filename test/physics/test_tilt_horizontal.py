"""
A horizontal screw (gamma 90) conveys at any blade speed, at the periodic state's mean speed.

On the paper's closed compartment design/periodic.py finds, at gamma 90, a grain resting near
the bottom of the casing below omega = 131.66 rad/s (pushed along at p omega: a nut on a
turning screw), and the grain going round the casing above. Run long from the paper's start
at rest at the shaft, the Simulator's grain advances along the axis at that mean speed, from
a low speed through the paper's 10 to 40 rad/s to a high one: it conveys at any omega > 0.
Flung round the casing faster than the blade turns, the grain stays on the casing over its
top only from the speed of the periodic state on: below it gravity pulls it off near the
top (leave_casing).

"""

from helicoid_sim.core import Params, Simulator
from helicoid_sim.design import periodic
import numpy as np
import pytest

BASE = {'helicoid_type': 'closed', 'axis_tilt_deg': 90.0, 'rtol': 1e-11, 'atol': 1e-13}
# rad/s: from here on the grain goes round the casing (the periodic state); below it rests.
ROUND_SPEED = 131.66
SETTLED = 20.0     # s: the start's transient is over
WINDOW = 10.0      # s


def measured_axial_speed(params, state):
    """Return the Simulator's mean axial speed (m/s) over whole periods after SETTLED."""
    span = WINDOW if state.regime == 'resting' else \
        state.period * np.ceil(WINDOW / state.period)
    run = Simulator(params).run(SETTLED + span, [SETTLED, SETTLED + span])
    assert len(run) == 2, 'the run ended early'
    advance = run.column('axial_advance')
    assert advance[0] > 0.0 and advance[1] > advance[0]
    return np.diff(advance)[0] / span


@pytest.mark.slow
@pytest.mark.parametrize('omega', [1.0, 2.0, 10.0, 20.0, 40.0, 80.0, 150.0, 300.0])
def test_a_horizontal_screw_conveys_at_the_periodic_states_mean_axial_speed(omega):
    params = Params.from_flat(dict(BASE, omega=omega))
    state = periodic.periodic_state(params)
    assert state.regime == ('resting' if omega < ROUND_SPEED else 'periodic')
    if state.regime == 'resting':
        assert state.mean_axial_speed == pytest.approx(params.blade.p * omega, rel=1e-12)
    speed = measured_axial_speed(params, state)
    assert speed == pytest.approx(state.mean_axial_speed, rel=1e-6)


def test_the_periodic_state_goes_round_from_the_speed_named_here():
    params = Params.from_flat(dict(BASE, omega=20.0), check_start=False)
    assert periodic.periodic_state(params, ROUND_SPEED - 0.01).regime == 'resting'
    assert periodic.periodic_state(params, ROUND_SPEED + 0.01).regime == 'periodic'


@pytest.mark.slow
@pytest.mark.parametrize('omega', [20.0, 40.0, 80.0, 120.0, 150.0, 300.0])
def test_a_grain_flung_round_stays_on_the_casing_over_the_top_only_above_that_speed(omega):
    """
    Started on the edge going round at 150 rad/s, it leaves the casing below ROUND_SPEED.

    Where it leaves, it is above the axis (the screw frame's x < 0, frame_id's z > 0 for a
    horizontal screw: x_screw = -z_world), where gravity pulls it inward.

    """
    params = Params.from_flat(dict(BASE, omega=omega, start_radius=0.1,
                                   start_alpha_dot=omega - 150.0))
    events = Simulator(params).run(3.0).events
    leaves = [e for e in events if e.type == 'leave_casing']
    if omega < ROUND_SPEED:
        assert leaves and leaves[0].sample.z > 0.0
    else:
        assert not leaves and [e.type for e in events] == []
