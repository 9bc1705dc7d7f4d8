"""
The node as a user meets it: the colcon-built sim_node in its own process, over DDS.

One node runs for the whole module (config/closed.yaml without the casing, so the particle
keeps moving); the tests talk to it in order, and every pose it ever published is checked
against the core run offline with the same parameters and the same changes at the same
simulated times, to 1e-9 m.

"""

import math
import re
import signal

from geometry_msgs.msg import PoseStamped, TwistStamped
import node_harness as harness
import pytest
from rcl_interfaces.msg import ParameterType
from std_msgs.msg import Float64, String
from std_srvs.srv import SetBool, Trigger
import yaml

NODE = '/helicoid_sim'
START_ARGS = ['--params-file', 'config/closed.yaml', '-p', 'casing:=false']
TOL = harness.TOL


closed_unbounded = harness.closed_unbounded


@pytest.fixture(scope='module')
def node(env, tester, tmp_path_factory):
    yield from harness.running_node(env, START_ARGS, tmp_path_factory)


def poses(tester):
    return tester.received['/pose']


def assert_poses_match_offline(node, tester):
    return harness.assert_poses_match_offline(poses(tester), closed_unbounded(), node.changes)


def logged_time_ns(node, tester, pattern: str) -> int:
    """Wait for a log line matching ``pattern`` (with a group for t in s); return t in ns."""
    return harness.logged_times_ns(node, pattern, 1, tester=tester)[0]


def assert_restarted_at(node, tester, t_ns: int, start_radius: float) -> None:
    """
    Assert that the particle restarted from its start at t_ns, the last of node.changes.

    The first pose after t_ns may come late on a loaded machine, the particle well on its
    way: so it is compared with the offline core from the start state at t_ns (to TOL), and
    with the offline run without the restart (far from it).

    """
    first = tester.wait_for_stamp_after('/pose', t_ns)
    start = harness.replay(closed_unbounded(), node.changes, [t_ns + 1])[0]
    assert abs(math.hypot(start.x, start.y) - start_radius) < 1e-6, 'not from the start'
    t_first = harness.stamp_ns(first.header.stamp)
    carried_on = harness.replay(closed_unbounded(), node.changes[:-1], [t_first])[0]
    p = first.pose.position
    assert max(abs(p.x - carried_on.x), abs(p.y - carried_on.y)) > 1e-3, 'no restart'
    assert_poses_match_offline(node, tester)


def test_every_topic_with_its_type_increasing_stamps_and_frame(node, tester):
    tester.wait_for_messages('/pose', 50, timeout=20.0)
    for topic in harness.Tester.TOPICS:
        tester.wait_for_messages('/' + topic, 5)
    types = dict(tester.node.get_topic_names_and_types())
    assert types['/pose'] == ['geometry_msgs/msg/PoseStamped']
    assert types['/velocity'] == ['geometry_msgs/msg/TwistStamped']
    assert types['/normal_force'] == ['std_msgs/msg/Float64']
    assert types['/lift_height'] == ['std_msgs/msg/Float64']
    assert types['/phase'] == ['std_msgs/msg/String']
    assert types['/clock'] == ['rosgraph_msgs/msg/Clock']
    services = dict(tester.node.get_service_names_and_types())
    assert services['/reset'] == ['std_srvs/srv/Trigger']
    assert services['/pause'] == ['std_srvs/srv/SetBool']
    assert services[NODE + '/set_parameters'] == ['rcl_interfaces/srv/SetParameters']
    for info in tester.node.get_publishers_info_by_topic('/pose'):
        assert info.node_name == 'helicoid_sim'
        assert info.qos_profile.reliability.name == 'RELIABLE'
        assert info.qos_profile.durability.name == 'VOLATILE'

    for topic in ('/pose', '/velocity'):
        msgs = tester.received[topic]
        assert all(m.header.frame_id == 'world' for m in msgs)
        stamps = [harness.stamp_ns(m.header.stamp) for m in msgs]
        assert all(b > a for a, b in zip(stamps, stamps[1:])), f'{topic} stamps not increasing'
    clock = [harness.stamp_ns(m.clock) for m in tester.clock]
    assert all(b > a for a, b in zip(clock, clock[1:]))
    # Each tick publishes /clock first, then the state with the same stamp. Compare from the
    # first /clock received on (the subscriptions matched one by one), and allow for what a
    # loaded machine drops: keep last 10 is allowed to lose samples to a slow reader.
    pose_stamps = {harness.stamp_ns(m.header.stamp) for m in poses(tester)}
    in_range = {t for t in pose_stamps if clock[0] <= t <= clock[-1]}
    assert len(in_range) >= 40  # the 50 poses waited for, less those before the first /clock
    assert len(in_range & set(clock)) >= 0.9 * len(in_range)
    for topic in ('/normal_force', '/lift_height'):
        assert all(math.isfinite(m.data) for m in tester.received[topic])
    assert {m.data for m in tester.received['/phase']} <= {'sliding', 'stuck', 'flight'}
    assert isinstance(poses(tester)[0], PoseStamped)
    assert isinstance(tester.received['/velocity'][0], TwistStamped)
    assert isinstance(tester.received['/lift_height'][0], Float64)
    assert isinstance(tester.received['/phase'][0], String)


def test_poses_match_the_offline_core_and_pause_holds_the_last_tick(node, tester):
    response = tester.call(SetBool, '/pause', SetBool.Request(data=True))
    assert response.success and response.message.startswith('paused at t = ')
    t_pause = round(float(response.message.split('=')[1].split()[0]) * 1e9)
    # /clock keeps going while paused, at the paused time: wait for 10 such ticks, after
    # which every state message of the last tick has arrived.
    n = len(tester.clock)

    def paused_ticks():
        return [harness.stamp_ns(m.clock) for m in tester.clock[n:]
                if harness.stamp_ns(m.clock) >= t_pause]

    assert tester.spin_until(lambda: len(paused_ticks()) >= 10)
    assert set(paused_ticks()) == {t_pause}
    count = len(poses(tester))
    assert harness.stamp_ns(poses(tester)[-1].header.stamp) == t_pause
    offline = assert_poses_match_offline(node, tester)
    last = offline[-1]
    assert abs(tester.received['/lift_height'][-1].data - last.lift_height) < TOL
    assert abs(tester.received['/normal_force'][-1].data - last.normal_force) < 1e-9 * max(
        1.0, abs(last.normal_force))
    assert tester.received['/phase'][-1].data == last.phase
    v = tester.received['/velocity'][-1]
    assert harness.stamp_ns(v.header.stamp) == t_pause
    assert max(abs(v.twist.linear.x - last.vx), abs(v.twist.linear.y - last.vy),
               abs(v.twist.linear.z - last.vz)) < 1e-9

    n = len(tester.clock)
    assert tester.spin_until(lambda: len(tester.clock) >= n + 10)
    assert len(poses(tester)) == count, 'state published while paused'
    assert {harness.stamp_ns(m.clock) for m in tester.clock[n:]} == {t_pause}
    again = tester.call(SetBool, '/pause', SetBool.Request(data=True))
    assert again.success and again.message == 'already paused'

    resumed = tester.call(SetBool, '/pause', SetBool.Request(data=False))
    assert resumed.success and resumed.message.startswith('resumed at t = ')
    after = tester.wait_for_messages('/pose', 20)
    first = harness.stamp_ns(after[0].header.stamp)
    # Simulated time carries on from the pause, it does not jump over the paused wall time.
    assert t_pause < first < t_pause + 100_000_000
    assert_poses_match_offline(node, tester)


def test_omega_change_applies_at_once_and_the_particle_carries_on(node, tester):
    results = tester.set_parameters(NODE, {'omega': 20})  # an INTEGER for a DOUBLE
    assert results[0].successful, results[0].reason
    t_ns = logged_time_ns(
        node, tester, r'omega = 20\.0: applied at t = ([0-9.]+) s, the particle carries on')
    node.changes.append((t_ns, 'params', {'omega': 20.0}))
    values = tester.get_parameters(NODE, ['omega'])
    assert values['omega'] == (ParameterType.PARAMETER_DOUBLE, 20.0)
    tester.wait_for_messages('/pose', 20)
    assert 'restarts' not in node.output()
    assert_poses_match_offline(node, tester)


def test_closed_to_open_restarts_the_particle_from_its_start(node, tester):
    results = tester.set_parameters(NODE, {'helicoid_type': 'open'})
    assert results[0].successful, results[0].reason
    t_ns = logged_time_ns(
        node, tester, r"helicoid_type = 'open': the blade or the start changed, the particle "
                      r'restarts from its start at t = ([0-9.]+) s')
    node.changes.append((t_ns, 'params', {'helicoid_type': 'open'}))
    assert_restarted_at(node, tester, t_ns, 0.03)


BAD = [
    ({'inner_radius': 0.2}, 'inner_radius (0.2 m) must be less than outer_radius (0.1 m)'),
    ({'helicoid_type': 'spiral'}, 'helicoid_type must be one of closed, open'),
    ({'omega': float('nan')}, 'Parameter omega out of range'),
    ({'omega': float('inf')}, 'Parameter omega out of range'),
    ({'omega': 5000.0}, 'Parameter omega out of range'),
    ({'friction': -0.1}, 'Parameter friction out of range'),
    ({'omega': 'fast'}, 'Wrong parameter type'),
    ({'casing': 1}, 'Wrong parameter type'),
    ({'start_radius': 0.01}, 'start_radius (0.01 m) must be on the blade'),
    ({'static_friction': 0.1}, 'static_friction (0.1) must not be below friction'),
    ({'on_end': 'never'}, 'on_end must be one of hold, restart'),
    ({'rate_hz': 50.0}, 'Trying to set a read-only parameter: rate_hz'),
    ({'frame_id': 'map'}, 'Trying to set a read-only parameter: frame_id'),
    ({'outer_radius': 0.02}, 'inner_radius (0.03 m) must be less than outer_radius (0.02 m)'),
]


def test_bad_values_are_refused_with_their_reason_and_nothing_changes(node, tester):
    names = sorted({name for values, _ in BAD for name in values})
    before = tester.get_parameters(NODE, names)
    for values, reason in BAD:
        results = tester.set_parameters(NODE, values)
        # set_parameters sets each parameter on its own; the first refusal names the problem.
        refused = [r for r in results if not r.successful]
        assert refused, f'{values} was accepted'
        assert reason in refused[0].reason, (values, refused[0].reason)
    assert tester.get_parameters(NODE, names) == before
    tester.wait_for_messages('/pose', 10)  # publishing goes on
    assert_poses_match_offline(node, tester)  # and the simulation is untouched


def test_atomic_set_of_a_consistent_pair(node, tester):
    from rcl_interfaces.msg import Parameter as ParameterMsg
    from rcl_interfaces.srv import SetParametersAtomically
    from rclpy.parameter import Parameter

    def atomically(values):
        msgs = [Parameter(k, value=v).to_parameter_msg() for k, v in values.items()]
        assert all(isinstance(m, ParameterMsg) for m in msgs)
        return tester.call(SetParametersAtomically, NODE + '/set_parameters_atomically',
                           SetParametersAtomically.Request(parameters=msgs)).result

    refused = atomically({'inner_radius': 0.05, 'start_radius': 0.01})
    assert not refused.successful and 'start_radius (0.01 m) must be on the blade' in \
        refused.reason
    result = atomically({'inner_radius': 0.04, 'start_radius': 0.04})
    assert result.successful, result.reason
    t_ns = logged_time_ns(
        node, tester, r'inner_radius = 0\.04, start_radius = 0\.04: the blade or the start '
                      r'changed, the particle restarts from its start at t = ([0-9.]+) s')
    node.changes.append((t_ns, 'params', {'inner_radius': 0.04, 'start_radius': 0.04}))
    tester.wait_for_messages('/pose', 10)
    assert_poses_match_offline(node, tester)


def test_reset_puts_the_particle_back_at_its_start(node, tester):
    response = tester.call(Trigger, '/reset', Trigger.Request())
    assert response.success, response.message
    match = re.match(r'particle back at its start state at t = ([0-9.]+) s', response.message)
    assert match, response.message
    t_ns = round(float(match.group(1)) * 1e9)
    node.changes.append((t_ns, 'reset', None))
    assert_restarted_at(node, tester, t_ns, 0.04)


FACTOR_LINE = (r'\[INFO\] \[([0-9.]+)\] \[helicoid_sim\]: real_time_factor = ([0-9.e+-]+) '
               r'from t = ([0-9.]+) s')


def test_real_time_factor_changes_the_pace_not_the_trajectory(node, tester):
    # The pace is simulated over wall time between two changes of the factor, both read in
    # the node: its log line's wall time and the t it gives. Arrival times at this tester
    # measure the tester too: beside a busy machine it falls behind 900 messages a second,
    # and their median slope gave 4.16 for 3.
    factors = (3, 1.0, 2.0)  # 3 an INTEGER; 2.0 ends the second interval
    for count, factor in enumerate(factors, start=1):
        results = tester.set_parameters(NODE, {'real_time_factor': factor})
        assert results[0].successful, results[0].reason
        lines = harness.logged_lines(node, FACTOR_LINE, count, tester=tester)
        if count < len(factors):
            tester.wait_for_messages('/pose', 100)  # 1 s of ticks at the new pace
    changes = [(float(wall), float(rtf), float(t)) for wall, rtf, t in lines]
    assert [rtf for _, rtf, _ in changes] == [3.0, 1.0, 2.0]
    for (wall0, rtf, t0), (wall1, _, t1) in zip(changes, changes[1:]):
        assert abs((t1 - t0) / (wall1 - wall0) - rtf) < 0.05 * rtf, (changes, rtf)  # 5 %
    assert harness.stamp_ns(poses(tester)[-1].header.stamp) > changes[0][2] * 1e9
    assert_poses_match_offline(node, tester)


def test_received_messages_round_trip_through_a_rosbag2_mcap_bag(node, tester, tmp_path):
    from rclpy.serialization import deserialize_message, serialize_message
    from rosbags.highlevel import AnyReader
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import get_typestore, Stores

    typestore = get_typestore(Stores.ROS2_JAZZY)
    topics = {'/pose': 'geometry_msgs/msg/PoseStamped',
              '/velocity': 'geometry_msgs/msg/TwistStamped',
              '/normal_force': 'std_msgs/msg/Float64', '/lift_height': 'std_msgs/msg/Float64',
              '/phase': 'std_msgs/msg/String', '/clock': 'rosgraph_msgs/msg/Clock'}
    received = dict(tester.received, **{'/clock': tester.clock})
    bag = tmp_path / 'run'
    written = {}
    with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        for topic, msgtype in topics.items():
            connection = writer.add_connection(topic, msgtype, typestore=typestore)
            written[topic] = [serialize_message(m) for m in received[topic]]
            for i, data in enumerate(written[topic]):
                writer.write(connection, 1_000_000_000 + i, data)
    metadata = yaml.safe_load((bag / 'metadata.yaml').read_text())
    assert metadata['rosbag2_bagfile_information']['version'] == 9
    assert metadata['rosbag2_bagfile_information']['storage_identifier'] == 'mcap'

    read = {topic: [] for topic in topics}
    with AnyReader([bag], default_typestore=typestore) as reader:
        for connection, _, data in reader.messages():
            read[connection.topic].append(bytes(data))
            if connection.topic == '/pose' and len(read['/pose']) == 1:
                pose = reader.deserialize(data, connection.msgtype)
                assert pose.header.frame_id == 'world'
    assert read == written
    first = deserialize_message(read['/pose'][0], PoseStamped)
    assert first == tester.received['/pose'][0]

    # An independent reader: the mcap library with its ROS 2 decoder.
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    with open(next(bag.glob('*.mcap')), 'rb') as f:
        decoded = [(channel.topic, message) for _, channel, _, message in
                   make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(
                       topics=['/pose'])]
    assert len(decoded) == len(tester.received['/pose'])
    assert decoded[-1][1].pose.position.x == tester.received['/pose'][-1].pose.position.x


@pytest.mark.slow
def test_sigint_ends_it_with_exit_0_within_2_s(node):
    node.assert_stops(signal.SIGINT, within=2.0)
