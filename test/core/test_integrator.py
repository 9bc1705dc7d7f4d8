"""The float DOP853 integrator against scipy's DOP853: same steps, states and dense output."""

import math

from helicoid_sim.core.integrator import Dop853
import numpy as np
from scipy.integrate import DOP853

Y0 = [1.0, 0.0, 0.5, -0.2]


def forced_pendulum(t, y):
    return [y[1], -math.sin(y[0]) - 0.1 * y[1], y[3], -y[2] + math.cos(t)]


def both(t_bound=20.0):
    ours = Dop853(forced_pendulum, 0.0, Y0, t_bound, rtol=1e-10, atol=1e-12)
    ref = DOP853(lambda t, y: np.array(forced_pendulum(t, y)), 0.0, np.array(Y0), t_bound,
                 rtol=1e-10, atol=1e-12)
    return ours, ref


def test_first_step_and_its_interpolant_equal_scipys():
    ours, ref = both()
    assert ours.h_abs == ref.h_abs
    step = ours.step()
    ref.step()
    assert step.t_new == ref.t
    assert np.allclose(step.y_new, ref.y, rtol=1e-14, atol=1e-16)
    dense = ref.dense_output()
    times = np.linspace(step.t_old, step.t_new, 7)
    for t in times:
        assert np.allclose(step(t), dense(t), rtol=1e-13, atol=1e-16)
    assert np.allclose(step.many(times), dense(times).T, rtol=1e-13, atol=1e-16)


def test_whole_run_takes_the_same_steps_to_rounding():
    # The error estimate cancels heavily, so summation order moves step sizes by ~1e-9
    # relative; the step count and the solution must not move beyond that.
    ours, ref = both()
    count = 0
    while ours.t < 20.0:
        ours.step()
        count += 1
    ref_count = 0
    while ref.status == 'running':
        ref.step()
        ref_count += 1
    assert abs(count - ref_count) <= 1
    assert np.allclose(ours.y, ref.y, rtol=0.0, atol=1e-9)
    assert count > 50
