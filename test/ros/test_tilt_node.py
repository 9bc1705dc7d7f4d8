"""
A tilted screw on the running node: ``axis_tilt_deg`` set live, as ``ros2 param set`` does.

One node runs for the module (config/closed.yaml without the casing). The tests set
axis_tilt_deg through the standard set_parameters service and see the particle restart on
the tilted screw: every pose matches the core run offline with the same change at the same
simulated time, ``axial_advance`` is the advance along (sin gamma, 0, cos gamma), and the
markers lean with the axis (issue 23's convention, docs/model.md section 11). Values out of
range, and the combinations the model or the cloud cannot run, are refused with the reason.

"""

import contextlib
import math

import node_harness as harness
import numpy as np
import pytest
from rcl_interfaces.msg import ParameterType
from std_msgs.msg import Float64
from std_srvs.srv import SetBool
from visualization_msgs.msg import Marker

NODE = '/helicoid_sim'
START_ARGS = ['--params-file', 'config/closed.yaml', '-p', 'casing:=false']
TOL = harness.TOL
GAMMA = 30.0  # deg
AXIS = np.array([math.sin(math.radians(GAMMA)), 0.0, math.cos(math.radians(GAMMA))])


@pytest.fixture(scope='module')
def node(env, tester, tmp_path_factory):
    yield from harness.running_node(env, START_ARGS, tmp_path_factory)


@pytest.fixture(scope='module')
def markers(node, tester):
    """Return the list of every MarkerArray received (transient local, as RViz asks)."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from visualization_msgs.msg import MarkerArray
    received = []
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
    tester.node.create_subscription(MarkerArray, '/markers', received.append, qos)
    return received


def poses(tester):
    return tester.received['/pose']


def last(tester, topic: str) -> float:
    return tester.received[topic][-1].data


def hold(tester) -> int:
    """Pause the node; return the stamp (ns) it holds, once that tick's messages are all in."""
    response = tester.call(SetBool, '/pause', SetBool.Request(data=True))
    assert response.success and response.message.startswith('paused at t = '), response
    t_pause = round(float(response.message.split('=')[1].split()[0]) * 1e9)
    n = len(tester.clock)

    def held_ticks():
        return sum(1 for m in tester.clock[n:] if harness.stamp_ns(m.clock) >= t_pause)

    # /clock goes on at the held time: after 10 such ticks the last state tick is all in.
    assert tester.spin_until(lambda: held_ticks() >= 10)
    assert harness.stamp_ns(poses(tester)[-1].header.stamp) == t_pause
    return t_pause


def resume(tester) -> None:
    response = tester.call(SetBool, '/pause', SetBool.Request(data=False))
    assert response.success, response.message


@contextlib.contextmanager
def held(tester):
    """Pause the node (hold) for the block; resume it after, also when the block fails."""
    # A failure while paused would otherwise leave the module's node paused for the next test.
    t_pause = hold(tester)
    try:
        yield t_pause
    finally:
        resume(tester)


def orientation(marker) -> np.ndarray:
    """Return the rotation matrix of a marker's pose."""
    q = marker.pose.orientation
    x, y, z, w = q.x, q.y, q.z, q.w
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def test_axial_advance_is_published_and_equals_lift_height_on_the_vertical_screw(node, tester):
    tester.wait_for_stamp_after('/pose', 600_000_000, timeout=20.0)  # risen 0.04 m by then
    tester.wait_for_messages('/axial_advance', 5)
    types = dict(tester.node.get_topic_names_and_types())
    assert types['/axial_advance'] == ['std_msgs/msg/Float64']
    for info in tester.node.get_publishers_info_by_topic('/axial_advance'):
        assert info.qos_profile.reliability.name == 'RELIABLE'
        assert info.qos_profile.durability.name == 'VOLATILE'
    assert isinstance(tester.received['/axial_advance'][0], Float64)
    with held(tester) as t_held:
        sample = harness.assert_poses_match_offline(poses(tester),
                                                    harness.closed_unbounded())[-1]
        assert sample.t == t_held / 1e9
        assert last(tester, '/lift_height') > 0.01  # it has risen: the equality says something
        assert last(tester, '/axial_advance') == last(tester, '/lift_height')
        assert abs(last(tester, '/axial_advance') - sample.axial_advance) < TOL


def test_axis_tilt_set_live_restarts_the_particle_on_the_tilted_screw(node, tester, markers):
    results = tester.set_parameters(NODE, {'axis_tilt_deg': 30})  # an INTEGER, as ros2 param set
    assert results[0].successful, results[0].reason
    t_ns = harness.logged_times_ns(
        node, r'axis_tilt_deg = 30\.0: the blade or the start changed, the particle restarts '
              r'from its start at t = ([0-9.]+) s', 1, tester=tester)[0]
    node.changes.append((t_ns, 'params', {'axis_tilt_deg': GAMMA}))
    assert tester.get_parameters(NODE, ['axis_tilt_deg'])['axis_tilt_deg'] == (
        ParameterType.PARAMETER_DOUBLE, GAMMA)
    # 0.1 s on the tilted screw: by then the grain is 1 mm or more from where a restart on
    # the vertical screw puts it, from any angle of the blade at the restart.
    # (A count of poses would be met by those from before the change.)
    tester.wait_for_stamp_after('/pose', t_ns + 100_000_000)
    with held(tester) as t_held:
        _check_the_tilted_run(node, tester, markers, t_ns, t_held)


def _check_the_tilted_run(node, tester, markers, t_ns, t_held):
    # Before the change the vertical run, after it the tilted run from its start, to 1e-9 m.
    offline = harness.assert_poses_match_offline(poses(tester), harness.closed_unbounded(),
                                                 node.changes)
    sample = offline[-1]
    p = poses(tester)[-1].pose.position
    # start_angle 0 puts the start at 0 along the axis: the advance is the position along it.
    advance = last(tester, '/axial_advance')
    assert abs(advance - float(np.dot(AXIS, (p.x, p.y, p.z)))) < TOL
    assert abs(advance - sample.axial_advance) < TOL
    assert abs(last(tester, '/lift_height') - sample.lift_height) < TOL
    # The tilt shows: 0.1 s after the change the grain is not where a restart on the vertical
    # screw puts it. (The advance and the lift alone can agree there: from some of the
    # blade's angles at the restart the grain slides down to the shaft at the start's height.)
    vertical = harness.replay(harness.closed_unbounded(),
                              node.changes[:-1] + [(t_ns, 'reset', None)], [t_held])[-1]
    moved = max(abs(a - b) for a, b in zip((p.x, p.y, p.z), (vertical.x, vertical.y, vertical.z)))
    assert moved > 1e-3, f"the tilt does not show: {moved} m from the vertical screw's run"

    # The change published the tilted screw's markers at once.
    assert tester.spin_until(lambda: any(
        harness.stamp_ns(a.markers[0].header.stamp) > t_ns for a in markers))
    array = next(a for a in markers if harness.stamp_ns(a.markers[0].header.stamp) > t_ns)
    assert harness.stamp_ns(array.markers[0].header.stamp) <= t_held
    harness.assert_rviz_accepts(array)
    by_ns = {m.ns: m for m in array.markers}
    for ns in ('blade', 'shaft'):
        assert by_ns[ns].action == Marker.ADD
        assert np.allclose(orientation(by_ns[ns]) @ (0.0, 0.0, 1.0), AXIS, atol=1e-12), ns
    centre = by_ns['shaft'].pose.position
    assert np.allclose(np.cross((centre.x, centre.y, centre.z), AXIS), 0.0, atol=1e-12)
    assert by_ns['casing'].action == Marker.DELETE


BAD = [
    ({'axis_tilt_deg': -1.0}, 'Parameter axis_tilt_deg out of range'),
    ({'axis_tilt_deg': 90.5}, 'Parameter axis_tilt_deg out of range'),
    ({'axis_tilt_deg': float('nan')}, 'Parameter axis_tilt_deg out of range'),
    ({'axis_tilt_deg': 'steep'}, 'Wrong parameter type'),
]


def test_bad_tilts_are_refused_with_their_reason(node, tester):
    for values, reason in BAD:
        results = tester.set_parameters(NODE, values)
        assert not results[0].successful, f'{values} was accepted'
        assert reason in results[0].reason, (values, results[0].reason)
    assert tester.get_parameters(NODE, ['axis_tilt_deg', 'casing']) == {
        'axis_tilt_deg': (ParameterType.PARAMETER_DOUBLE, GAMMA),
        'casing': (ParameterType.PARAMETER_BOOL, False)}
    tester.wait_for_messages('/pose', 10)  # publishing goes on, the run untouched
    harness.assert_poses_match_offline(poses(tester), harness.closed_unbounded(), node.changes)


@pytest.mark.slow
def test_a_tilt_at_start_up_runs_and_a_cloud_refuses_any_tilt(env, tester, tmp_path):
    # Namespaced, so that none of them is the module's /helicoid_sim; the defaults, which
    # are config/closed.yaml's, as the file's section would not match the namespace.
    exe = harness.find_executable(env)
    unbounded = ['-p', 'casing:=false']
    tilted = harness.NodeProcess(exe, env, unbounded + ['-p', 'axis_tilt_deg:=30', '-r',
                                                        '__ns:=/tilted'], tmp_path)
    cloud = harness.NodeProcess(exe, env, unbounded + ['-p', 'particles:=5', '-r',
                                                       '__ns:=/cloud'], tmp_path)
    bad_starts = {
        'grains': (unbounded + ['-p', 'particles:=5', '-p', 'axis_tilt_deg:=30'],
                   'axis_tilt_deg (30.0 deg) above 0 needs particles 1 (the node runs 5)'),
    }
    started = {name: harness.NodeProcess(exe, env, args + ['-r', f'__ns:=/{name}'], tmp_path)
               for name, (args, _) in bad_starts.items()}
    try:
        for name, process in started.items():
            process.process.wait(timeout=harness.deadline(60.0))
            out = process.output()
            assert process.process.returncode == 2, (name, out)
            assert 'Traceback' not in out
            assert f'cannot start: {bad_starts[name][1]}' in out, (name, out)

        # -p axis_tilt_deg:=30, an integer as ros2 run passes it: the tilted run from t = 0.
        tilted.wait_until_started()
        assert 'closed helicoid on an axis tilted 30 deg, omega' in tilted.output()
        tester.watch('/tilted')
        tester.wait_for_messages('/tilted/pose', 20)
        harness.assert_poses_match_offline(tester.received['/tilted/pose'],
                                           {'casing': False, 'axis_tilt_deg': GAMMA})

        cloud.wait_until_started()
        results = tester.set_parameters('/cloud' + NODE, {'axis_tilt_deg': 30.0})
        assert not results[0].successful
        assert 'axis_tilt_deg (30.0 deg) above 0 needs particles 1 (the node runs 5)' in \
            results[0].reason
        assert tester.get_parameters('/cloud' + NODE, ['axis_tilt_deg']) == {
            'axis_tilt_deg': (ParameterType.PARAMETER_DOUBLE, 0.0)}
        assert cloud.process.poll() is None and 'Traceback' not in cloud.output()
        tester.watch('/cloud')
        tester.wait_for_messages('/cloud/pose', 5)  # it goes on
    finally:
        for process in (tilted, cloud, *started.values()):
            process.kill()
