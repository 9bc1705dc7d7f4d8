"""
``/diagnostics`` as monitors read it: the rate rule and the status's shape, without DDS.

The node publishes one DiagnosticStatus a second (helicoid_sim/ros/diagnostics.py); the
node's own tests (test_node_unit.py, test_twin_node.py) show it WARN and ERROR in a node.

"""

from diagnostic_msgs.msg import DiagnosticStatus
from helicoid_sim.ros.diagnostics import diagnostic_array, simulation_status, TickCount, Window
import pytest

S = 1_000_000_000  # ns


def window(calls, skipped=0, seconds=1.0, sim_s=1.0, rate_hz=100.0):
    return Window.between(TickCount(5 * S, 100, 2, 7 * S),
                          TickCount(5 * S + round(seconds * S), 100 + calls, 2 + skipped,
                                    7 * S + round(sim_s * S)), rate_hz)


def test_a_window_measures_the_tick_rate_skips_and_real_time_factor():
    w = window(calls=50, skipped=3, seconds=0.5, sim_s=0.25)
    assert w.seconds == 0.5 and w.tick_rate_hz == 100.0 and w.skipped == 3
    assert w.real_time_factor == 0.5 and w.ticks_due == 50.0


@pytest.mark.parametrize('calls, skipped, rate_hz, keeps', [
    (100, 0, 100.0, True),
    (89, 0, 100.0, True),     # 90 % of the ticks due, less the one a window may cut
    (88, 0, 100.0, False),
    (100, 1, 100.0, False),   # a skipped tick is never keeping the rate
    (0, 0, 1.0, True),        # 1 Hz: a 1 s window may hold no tick at all
    (9000, 0, 10000.0, True),
    (5000, 0, 10000.0, False),
])
def test_the_rate_is_kept_with_nothing_skipped_and_the_ticks_due_run(calls, skipped, rate_hz,
                                                                     keeps):
    assert window(calls, skipped, rate_hz=rate_hz).keeps_rate() is keeps


def values(status):
    return {kv.key: kv.value for kv in status.values}


def test_the_status_is_ok_warn_or_error_with_its_key_values():
    ok = simulation_status('helicoid_sim', '/conveyor1/helicoid_sim', window(100), 100.0, 1.0,
                           False, 'sliding', 2)
    assert (ok.level, ok.message) == (DiagnosticStatus.OK, 'running')
    assert ok.name == 'helicoid_sim: simulation' and ok.hardware_id == '/conveyor1/helicoid_sim'
    assert values(ok) == {'rate_hz': '100', 'tick_rate_hz': '100.000', 'skipped_ticks': '0',
                          'skipped_ticks_total': '2', 'real_time_factor': '1',
                          'real_time_factor_achieved': '1.0000', 'paused': 'false',
                          'phase': 'sliding'}

    paused = simulation_status('helicoid_sim', 'h', window(100, sim_s=0.0), 100.0, 1.0, True,
                               'sliding', 0)
    assert (paused.level, paused.message) == (DiagnosticStatus.OK, 'paused')
    assert values(paused)['real_time_factor_achieved'] == '0.0000'

    slow = simulation_status('helicoid_sim', 'h', window(40, skipped=60), 100.0, 1.0, False,
                             'on_edge', 62)
    assert slow.level == DiagnosticStatus.WARN
    assert slow.message == 'not keeping rate_hz: 40.0 of 100 Hz, 60 ticks skipped in 1.00 s'

    failed = simulation_status('helicoid_sim', 'h', window(40, skipped=60), 100.0, 1.0, False,
                               'error', 62, 'the state stopped being finite')
    assert failed.level == DiagnosticStatus.ERROR
    assert failed.message == 'physics failed: the state stopped being finite'

    array = diagnostic_array(ok, 1_500_000_000)
    assert (array.header.stamp.sec, array.header.stamp.nanosec) == (1, 500_000_000)
    assert list(array.status) == [ok]
