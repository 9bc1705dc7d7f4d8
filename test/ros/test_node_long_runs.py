"""
The node reset after 1e3 s of simulated time behaves as at t = 0 (issue 10).

With the issue's parameters (helix_angle_deg 5, omega 5: the particle slides and sticks),
the node with the old engine published ``error`` after a ``/reset`` at 35 s: the step floor
was 10 ulp of the absolute time. The node here runs at real_time_factor 100 up to 1e3 s,
is reset, and must stick again 0.662 s later, as from t = 0, never in error. (1e6 s would take
hours of wall time at the largest real_time_factor; the core's test covers it.)

"""

import re

import node_harness as harness
import pytest

T_RESET = 1000.0  # s of simulated time
ARGS = ['--params-file', 'config/closed.yaml', '-p', 'helix_angle_deg:=5.0', '-p', 'omega:=5.0',
        '-p', 'real_time_factor:=100.0']


@pytest.fixture(scope='module')
def node(env, tester, tmp_path_factory):
    yield from harness.running_node(env, ARGS, tmp_path_factory)


@pytest.mark.slow
def test_a_reset_at_1e3_s_slides_and_sticks_again(node, tester):
    from std_srvs.srv import Trigger
    assert tester.spin_until(lambda: len(tester.clock) > 0 and harness.stamp_ns(
        tester.clock[-1].clock) > T_RESET * 1e9, 60.0), node.output()
    phases = tester.received['/phase']
    assert phases and phases[-1].data == 'stuck'
    response = tester.call(Trigger, '/reset', Trigger.Request())
    assert response.success, response.message
    t_reset = float(re.search(r't = ([0-9.]+) s', response.message).group(1))
    assert t_reset >= T_RESET
    before = len(phases)

    def stick_after_reset():
        times = [float(t) for t in re.findall(r'stick at t = ([0-9.]+) s', node.output())]
        return next((t for t in times if t > t_reset), None)

    # At 100 s per wall second the slide to rest (0.662 s, as from t = 0) fits in one tick.
    assert tester.spin_until(lambda: stick_after_reset() is not None, 20.0), node.output()
    assert abs(stick_after_reset() - t_reset - 0.661952) < 2e-6  # the log's 6 decimals
    assert tester.spin_until(lambda: len(phases) > before + 2, 10.0)
    after = [m.data for m in phases[before:]]
    assert 'error' not in after and after[-1] == 'stuck', after
