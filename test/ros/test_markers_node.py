"""
The node's ``markers`` and ``path`` as RViz meets them, over DDS; the shipped RViz config.

The node publishes markers every 10 s of simulated time here, so a markers message that
arrives at once can only be the one kept for late subscribers (transient local), or the one
a blade change publishes at once.

"""

from helicoid_sim.ros.topics import BY_NAME
import node_harness as harness
import pytest
import yaml

NODE = '/helicoid_sim'
START_ARGS = ['-p', 'casing:=false', '-p', 'path_length:=20', '-p', 'path_rate_hz:=50.0',
              '-p', 'markers_rate_hz:=0.1']


@pytest.fixture(scope='module')
def running(env, tmp_path_factory):
    node = harness.NodeProcess(harness.find_executable(env), env, START_ARGS,
                               tmp_path_factory.mktemp('markers'))
    node.wait_until_started()
    tester = harness.Tester(watch=False)
    yield node, tester
    node.kill()  # first: no publisher left while the tester's readers are destroyed
    tester.close()


def subscribe(tester, topic, durability):
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from helicoid_sim.ros.topics import message_class
    received = []
    qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                     durability=getattr(DurabilityPolicy, durability))
    tester.node.create_subscription(message_class(BY_NAME[topic].type), '/' + topic,
                                    received.append, qos)
    return received


def test_path_grows_to_path_length_and_stays_bounded(running):
    _, tester = running
    paths = subscribe(tester, 'path', 'VOLATILE')
    assert tester.spin_until(lambda: len(paths) >= 30, timeout=30.0)
    lengths = [len(p.poses) for p in paths]
    assert max(lengths) == 20 and lengths[-1] == 20
    assert lengths == sorted(lengths)  # it grows (from the first one received), then stays
    for path in paths:
        stamps = [harness.stamp_ns(p.header.stamp) for p in path.poses]
        assert all(b > a for a, b in zip(stamps, stamps[1:]))
        assert stamps[-1] == harness.stamp_ns(path.header.stamp)
        assert all(p.header.frame_id == 'world' for p in path.poses)
        assert path.header.frame_id == 'world'
    # Consecutive paths overlap: the window slides by the ticks between them.
    for first, second in zip(paths[-10:], paths[-9:]):
        old = [harness.stamp_ns(p.header.stamp) for p in first.poses]
        new = [harness.stamp_ns(p.header.stamp) for p in second.poses]
        common = [t for t in new if t <= old[-1]]
        assert common and common == old[len(old) - len(common):]


def test_a_late_subscriber_gets_the_markers_at_once_and_a_blade_change_republishes(running):
    node, tester = running
    clock = []
    from rosgraph_msgs.msg import Clock
    tester.node.create_subscription(Clock, '/clock', clock.append, 10)
    assert tester.spin_until(lambda: clock and harness.stamp_ns(clock[-1].clock) > 1e9,
                             timeout=30.0)
    markers = subscribe(tester, 'markers', 'TRANSIENT_LOCAL')
    assert tester.spin_until(lambda: markers, timeout=5.0), 'no markers for a late subscriber'
    kept = markers[0]
    harness.assert_rviz_accepts(kept)
    # Published at the first tick, long before this subscription: the transient local copy.
    assert harness.stamp_ns(kept.markers[0].header.stamp) < 0.5e9
    by_ns = {m.ns: m for m in kept.markers}
    assert by_ns['blade'].action == 0 and by_ns['hole'].action == 2  # closed: no hole
    assert by_ns['casing'].action == 2  # casing:=false: no casing to draw

    results = tester.set_parameters(NODE, {'helicoid_type': 'open'})
    assert results[0].successful, results[0].reason
    assert tester.spin_until(lambda: len(markers) >= 2, timeout=5.0), \
        'a blade change did not republish the markers'
    new = markers[-1]
    harness.assert_rviz_accepts(new)
    by_ns = {m.ns: m for m in new.markers}
    assert by_ns['hole'].action == 0 and by_ns['shaft'].action == 2
    assert harness.stamp_ns(new.markers[0].header.stamp) > 1e9
    assert len(by_ns['blade'].points) == len(kept.markers[0].points)


def test_path_length_applies_at_once(running):
    _, tester = running
    results = tester.set_parameters(NODE, {'path_length': 5})
    assert results[0].successful, results[0].reason
    paths = subscribe(tester, 'path', 'VOLATILE')
    assert tester.spin_until(lambda: len(paths) >= 10, timeout=10.0)
    assert [len(p.poses) for p in paths[-5:]] == [5] * 5
    refused = tester.set_parameters(NODE, {'path_length': 0})
    assert not refused[0].successful and 'path_length' in refused[0].reason


@pytest.mark.slow
def test_the_rviz_config_is_installed_and_shows_markers_path_and_pose_in_world():
    base = harness.install_base()
    installed = base / 'helicoid_sim' / 'share' / 'helicoid_sim' / 'rviz' / 'helicoid_sim.rviz'
    source = harness.REPO / 'rviz' / 'helicoid_sim.rviz'
    assert installed.read_text() == source.read_text()
    config = yaml.safe_load(source.read_text())['Visualization Manager']
    assert config['Global Options']['Fixed Frame'] == 'world'
    displays = {d['Class']: d for d in config['Displays']}
    topics = {cls.rsplit('/', 1)[1]: d['Topic'] for cls, d in displays.items() if 'Topic' in d}
    assert topics['MarkerArray']['Value'] == '/markers'
    assert topics['MarkerArray']['Durability Policy'] == 'Transient Local'
    assert topics['Path']['Value'] == '/path'
    assert topics['Pose']['Value'] == '/pose'
    assert all(t['Reliability Policy'] == 'Reliable' for t in topics.values())
    assert all(d['Enabled'] for d in displays.values())
