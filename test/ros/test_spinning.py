"""spin_until_shutdown: a signal's shutdown ends it quietly, even mid-wait; real errors don't."""

import node_harness as harness
import pytest

rclpy = pytest.importorskip('rclpy')


@pytest.fixture
def node():
    rclpy.init(domain_id=1 + (harness.DOMAIN_ID + 70) % 100)
    node = rclpy.create_node('spinning_test')
    yield node
    node.destroy_node()
    rclpy.try_shutdown()


def test_shutdown_between_ok_and_wait_is_a_shutdown(node, monkeypatch):
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.impl.implementation_singleton import rclpy_implementation
    from helicoid_sim.ros.spinning import spin_until_shutdown
    calls = []

    def spin_once(self, timeout_sec=None):
        calls.append(timeout_sec)
        rclpy.shutdown()  # the signal handler runs here, then the wait fails
        raise rclpy_implementation.RCLError('context is not valid')

    monkeypatch.setattr(SingleThreadedExecutor, 'spin_once', spin_once)
    spin_until_shutdown(node)
    assert calls == [0.1]


def test_an_error_while_running_is_raised(node, monkeypatch):
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.impl.implementation_singleton import rclpy_implementation
    from helicoid_sim.ros.spinning import spin_until_shutdown

    def spin_once(self, timeout_sec=None):
        raise rclpy_implementation.RCLError('something else broke')

    monkeypatch.setattr(SingleThreadedExecutor, 'spin_once', spin_once)
    with pytest.raises(rclpy_implementation.RCLError, match='something else'):
        spin_until_shutdown(node)


def test_the_spin_serves_callbacks_until_a_shutdown_and_none_after(node):
    from helicoid_sim.ros.spinning import spin_until_shutdown
    ticks = []

    def tick():
        ticks.append(len(ticks))
        if len(ticks) == 3:
            rclpy.shutdown()  # as the SIGINT handler does, from inside a callback

    node.create_timer(0.01, tick)
    spin_until_shutdown(node)
    # It ran the node's callbacks (a spin that never served them would return on the
    # shutdown all the same) and returned at the shutdown, before a fourth tick was due.
    assert ticks == [0, 1, 2]
