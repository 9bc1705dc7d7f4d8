"""
``record`` as a user runs it: beside the colcon-built node, over DDS, stopped by a signal.

Two recorders run beside one node for a few seconds; one is stopped with SIGINT, the other
with SIGTERM. Each bag is opened with rosbags' AnyReader and with the mcap library's ROS 2
decoder, and every recorded state is compared with the core run offline at its stamp.

"""

import signal
import subprocess

from helicoid_sim.ros.bag import node_topics, read_columns
from helicoid_sim.ros.record import RecordError, resolve_topics
from helicoid_sim.ros.topics import TOPICS
import node_harness as harness
import pytest
import yaml

START_ARGS = ['--params-file', 'config/closed.yaml', '-p', 'casing:=false',
              '-p', 'markers_rate_hz:=2.0']
TOL = harness.TOL


closed_unbounded = harness.closed_unbounded


def start_recorder(env, output, log_dir, *args):
    log = open(log_dir / f'{output.name}.log', 'w')
    exe = harness.find_executable(env, executable='record')
    process = subprocess.Popen([exe, '-o', str(output), *args], env=env, cwd=log_dir,
                               stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
    process.log_path = log.name
    return process


def output_of(process) -> str:
    with open(process.log_path) as f:
        return f.read()


def wait_for_line(process, text: str, timeout: float = 30.0) -> bool:
    """Wait until the recorder's output holds text; False after timeout (s)."""
    return harness.wait_until(lambda: text in output_of(process), timeout=timeout)


@pytest.fixture(scope='module')
def bags(env, tmp_path_factory):
    """Record a running node with two recorders; stop one by SIGINT, one by SIGTERM."""
    work = tmp_path_factory.mktemp('record')
    node = harness.NodeProcess(harness.find_executable(env), env, START_ARGS, work)
    tester = harness.Tester()
    recorders = {}
    try:
        node.wait_until_started()
        tester.wait_for_messages('/pose', 10, timeout=30.0)
        for sig in (signal.SIGINT, signal.SIGTERM):
            recorders[sig] = start_recorder(env, work / f'bag_{sig.name}', work)
        for process in recorders.values():
            assert harness.wait_until(lambda: f'recording {len(node_topics())} topics' in
                                      output_of(process),
                                      timeout=20.0), output_of(process)

        # Discovery takes a while on a busy machine: wait until the graph shows both
        # recorders' subscriptions on every topic, then record 3 s of the node.
        def subscribed():
            return all(sum(info.node_name == 'helicoid_sim_record' for info in
                           tester.node.get_subscriptions_info_by_topic(topic)) == 2
                       for topic in node_topics())

        assert tester.spin_until(subscribed, timeout=30.0), 'the recorders never subscribed'
        # The graph shows a subscription before the node's publisher has matched it.
        for process in recorders.values():
            assert wait_for_line(process, 'receiving /pose'), output_of(process)
        tester.wait_for_messages('/pose', 300, timeout=20.0)
        results = {}
        for sig, process in recorders.items():
            process.send_signal(sig)
        for sig, process in recorders.items():
            try:
                code = process.wait(timeout=10.0)
            except subprocess.TimeoutExpired:
                code = None
            results[sig] = (code, output_of(process), work / f'bag_{sig.name}')
        yield results
    finally:
        for process in recorders.values():
            if process.poll() is None:
                process.kill()
                process.wait(timeout=10)
        node.kill()  # first: no publisher left while the tester's readers are destroyed
        tester.close()


@pytest.mark.slow
@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM], ids=['SIGINT', 'SIGTERM'])
def test_a_signal_stops_record_with_exit_0_and_a_finished_bag(bags, sig):
    code, output, bag = bags[sig]
    assert code == 0, output
    assert 'Traceback' not in output and 'WARN' not in output, output
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['version'] == 9 and info['storage_identifier'] == 'mcap'
    counts = {t['topic_metadata']['name']: t['message_count']
              for t in info['topics_with_message_count']}
    assert sum(counts.values()) == info['message_count']
    assert f'{info["message_count"]} messages in {bag}' in output
    # Of the 300 published while both recorded. A recorder that a loaded machine slows falls
    # behind the node, and a reliable writer that keeps its last 10 messages drops those it
    # missed (125 seen with Ubuntu 24.04's versions).
    assert counts['/pose'] >= 100, counts


def read_bag(bag):
    """Return {topic: [(bag time ns, message type, raw bytes, rosbags message)]}."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import get_typestore, Stores
    out = {}
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        for connection, t_ns, raw in reader.messages():
            out.setdefault(connection.topic, []).append(
                (t_ns, connection.msgtype, bytes(raw), reader.deserialize(raw,
                                                                          connection.msgtype)))
    return out


@pytest.mark.slow
@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM], ids=['SIGINT', 'SIGTERM'])
def test_every_topic_with_its_type_increasing_stamps_and_the_offline_values(bags, sig):
    from rclpy.serialization import deserialize_message
    from visualization_msgs.msg import MarkerArray
    bag = bags[sig][2]
    messages = read_bag(bag)
    expected_types = {topic: msgtype for topic, (msgtype, _) in node_topics().items()}
    assert {topic: entries[0][1] for topic, entries in messages.items()} == expected_types
    for topic, entries in messages.items():
        times = [t for t, *_ in entries]
        assert times == sorted(times), f'{topic}: bag times (receive times) go back'
        if topic == '/clock':
            stamps = [harness.stamp_ns(m.clock) for *_, m in entries]
        else:
            stamps = [harness.stamp_ns(m.header.stamp) for *_, m in entries
                      if hasattr(m, 'header')]
        assert all(b > a for a, b in zip(stamps, stamps[1:])), f'{topic}: stamps'
    poses = [m for *_, m in messages['/pose']]
    offline = harness.assert_poses_match_offline(poses, closed_unbounded())
    by_stamp = {round(s.t * 1e9): s for s in offline}
    for *_, v in messages['/velocity']:
        s = by_stamp.get(harness.stamp_ns(v.header.stamp))
        if s is not None:
            assert max(abs(v.twist.linear.x - s.vx), abs(v.twist.linear.y - s.vy),
                       abs(v.twist.linear.z - s.vz)) < TOL
    for *_, c in messages['/blade_coordinates']:
        s = by_stamp.get(harness.stamp_ns(c.header.stamp))
        if s is not None:
            assert list(c.name) == ['u', 'alpha']
            assert max(abs(c.position[0] - s.u), abs(c.position[1] - s.alpha)) < TOL
            assert max(abs(c.velocity[0] - s.u_dot), abs(c.velocity[1] - s.alpha_dot)) < TOL
    # The unstamped topics, paired with their tick by read_columns, match offline too.
    columns = read_columns(bag)
    # A row needs every state topic at its tick. A loaded recorder loses a few messages of
    # a reliable topic whose writer keeps only its last 10 (204 rows of 215 poses seen).
    assert len(columns['t']) >= 0.8 * len(poses)
    replayed = harness.replay(closed_unbounded(), (), [round(t * 1e9) for t in columns['t']])
    for i, s in enumerate(replayed):
        assert abs(columns['lift_height'][i] - s.lift_height) < TOL
        assert abs(columns['axial_advance'][i] - s.axial_advance) < TOL
        assert abs(columns['normal_force'][i] - s.normal_force) < TOL * max(
            1.0, s.normal_force)
        assert columns['phase'][i] == s.phase
        assert columns['casing_force'][i] == s.casing_force
        assert columns['rho'][i] == pytest.approx(s.rho, abs=TOL)
    # markers: the first one recorded at once (transient local), then at 2 Hz; RViz's rules.
    markers = messages['/markers']
    assert len(markers) >= 3
    for _, _, raw, _ in markers:
        harness.assert_rviz_accepts(deserialize_message(raw, MarkerArray))
    for *_, path in messages['/path']:
        assert 1 <= len(path.poses) <= 500
        assert harness.stamp_ns(path.poses[-1].header.stamp) == harness.stamp_ns(
            path.header.stamp)

    # An independent reader: the mcap library with its ROS 2 decoder, same messages.
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    with open(next(bag.glob('*.mcap')), 'rb') as f:
        decoded = {}
        for _, channel, message, msg in make_reader(
                f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            decoded.setdefault(channel.topic, []).append((message.log_time, msg))
    assert {t: len(e) for t, e in decoded.items()} == {t: len(e) for t, e in messages.items()}
    assert [m.pose.position.z for _, m in decoded['/pose']] == [
        p.pose.position.z for p in poses]
    assert [t for t, _ in decoded['/pose']] == [t for t, *_ in messages['/pose']]


@pytest.mark.slow
def test_bad_input_is_one_line_exit_2_and_no_bag(env, tmp_path):
    existing = tmp_path / 'taken'
    existing.mkdir()
    exe = harness.find_executable(env, executable='record')
    cases = [(['-o', str(existing)], 'already exists'),
             (['-o', str(tmp_path / 'a'), '--topics', 'pose', 'speed'], "unknown topic 'speed'"),
             (['-o', str(tmp_path / 'b'), '--namespace', 'conveyor1'], 'absolute namespace'),
             (['-o', str(tmp_path / 'no' / 'c')], 'no such directory'),
             (['--frobnicate'], 'unrecognized arguments')]
    for args, message in cases:
        done = subprocess.run([exe, *args], env=env, capture_output=True, text=True,
                              timeout=60, cwd=tmp_path)
        assert done.returncode == 2, (args, done.stderr)
        assert done.stderr.count('\n') == 1 and message in done.stderr, done.stderr
        assert done.stderr.startswith('record: error: ')
    assert sorted(p.name for p in tmp_path.iterdir()) == ['taken']
    assert list(existing.iterdir()) == []


def test_topics_and_namespace_resolve_like_ros_names():
    every = resolve_topics('')
    assert every == node_topics()
    assert set(every) == {'/' + t.name for t in TOPICS} | {'/clock'}
    assert every['/markers'] == ('visualization_msgs/msg/MarkerArray', 'latched')
    chosen = resolve_topics('/conveyor1', ['pose', '/conveyor1/markers', '/clock', 'pose'])
    assert list(chosen) == ['/conveyor1/pose', '/conveyor1/markers', '/clock']
    with pytest.raises(RecordError, match='unknown topic'):
        resolve_topics('/conveyor1', ['/other/pose'])


@pytest.mark.slow
def test_a_namespaced_node_and_a_choice_of_topics(env, tmp_path):
    from helicoid_sim.ros.bag import BagError
    node = harness.NodeProcess(harness.find_executable(env), env,
                               ['-r', '__ns:=/conveyor1', '-p', 'publish_clock:=false'],
                               tmp_path)
    tester = harness.Tester(namespace='/conveyor1')
    recorder = None
    try:
        node.wait_until_started()
        tester.wait_for_messages('/conveyor1/pose', 10, timeout=30.0)
        recorder = start_recorder(env, tmp_path / 'ns_bag', tmp_path, '--namespace',
                                  '/conveyor1', '--topics', 'pose', 'markers')

        def subscribed():
            return all(any(info.node_name == 'helicoid_sim_record' for info in
                           tester.node.get_subscriptions_info_by_topic(topic))
                       for topic in ('/conveyor1/pose', '/conveyor1/markers'))

        assert tester.spin_until(subscribed, timeout=30.0), output_of(recorder)
        # The graph shows a subscription before the node's publisher has matched it.
        for topic in ('/conveyor1/pose', '/conveyor1/markers'):
            assert wait_for_line(recorder, f'receiving {topic}'), output_of(recorder)
        tester.wait_for_messages('/conveyor1/pose', 100, timeout=20.0)
        recorder.send_signal(signal.SIGINT)
        assert recorder.wait(timeout=10.0) == 0, output_of(recorder)
    finally:
        if recorder is not None and recorder.poll() is None:
            recorder.kill()
        node.kill()  # first: no publisher left while the tester's readers are destroyed
        tester.close()
    messages = read_bag(tmp_path / 'ns_bag')
    assert set(messages) == {'/conveyor1/pose', '/conveyor1/markers'}
    assert len(messages['/conveyor1/pose']) >= 20
    assert len(messages['/conveyor1/markers']) >= 1  # the kept one, at least
    harness.assert_poses_match_offline([m for *_, m in messages['/conveyor1/pose']], {})
    with pytest.raises(BagError, match='no complete state'):
        read_columns(tmp_path / 'ns_bag')


def test_the_requested_qos_adapts_to_the_offers_as_rosbag2_does():
    from rclpy.qos import DurabilityPolicy as D, QoSProfile, ReliabilityPolicy as R
    from helicoid_sim.ros.record import subscription_qos
    from helicoid_sim.ros.topics import LATCHED, STATE

    def offer(reliability, durability):
        return QoSProfile(depth=10, reliability=reliability, durability=durability)

    def asked(kind, *offers):
        qos = subscription_qos(kind, offers)
        return qos.reliability, qos.durability

    assert asked(STATE) == (R.RELIABLE, D.VOLATILE)
    assert asked(LATCHED) == (R.RELIABLE, D.TRANSIENT_LOCAL)
    assert asked(STATE, offer(R.RELIABLE, D.VOLATILE)) == (R.RELIABLE, D.VOLATILE)
    assert asked(STATE, offer(R.BEST_EFFORT, D.VOLATILE)) == (R.BEST_EFFORT, D.VOLATILE)
    assert asked(LATCHED, offer(R.RELIABLE, D.TRANSIENT_LOCAL)) == (R.RELIABLE,
                                                                    D.TRANSIENT_LOCAL)
    # Some, but not all, publishers reliable or transient local: what matches them all.
    assert asked(LATCHED, offer(R.RELIABLE, D.TRANSIENT_LOCAL),
                 offer(R.BEST_EFFORT, D.VOLATILE)) == (R.BEST_EFFORT, D.VOLATILE)
    # A deep queue for both kinds: the latched phase comes every tick, like a state.
    assert subscription_qos(STATE).depth == 1000 and subscription_qos(LATCHED).depth == 1000


@pytest.mark.slow
def test_a_recorder_started_first_waits_for_the_node_and_adapts_to_a_best_effort_pose(
        env, tmp_path):
    # As ros2 bag record: topics are subscribed as they appear, with the offered QoS. In a
    # namespace of its own: the module's other node (reliable) may still be running.
    recorder = start_recorder(env, tmp_path / 'be_bag', tmp_path, '--namespace', '/be',
                              '--topics', 'pose', 'velocity', 'markers')
    node = tester = None
    try:
        assert harness.wait_until(lambda: 'recording 3 topics' in output_of(recorder),
                                  timeout=20.0), output_of(recorder)
        node = harness.NodeProcess(
            harness.find_executable(env), env,
            ['-r', '__ns:=/be', '-p', 'qos_overrides./pose.publisher.reliability:=best_effort',
             '-p', 'publish_clock:=false'], tmp_path)
        tester = harness.Tester(namespace='/be')

        def subscribed():
            return all(any(info.node_name == 'helicoid_sim_record' for info in
                           tester.node.get_subscriptions_info_by_topic(topic))
                       for topic in ('/be/pose', '/be/velocity', '/be/markers'))

        assert tester.spin_until(subscribed, timeout=30.0), output_of(recorder)
        tester.wait_for_messages('/be/velocity', 200, timeout=20.0)
        recorder.send_signal(signal.SIGINT)
        assert recorder.wait(timeout=10.0) == 0, output_of(recorder)
    finally:
        if recorder.poll() is None:
            recorder.kill()
        if node is not None:  # first: no publisher left while the tester's readers go
            node.kill()
        if tester is not None:
            tester.close()
    output = output_of(recorder)
    assert 'WARN' not in output and 'incompatible' not in output, output
    messages = read_bag(tmp_path / 'be_bag')
    poses, velocities = messages['/be/pose'], messages['/be/velocity']
    assert len(velocities) >= 150
    # Best effort on one machine loses little or nothing; a reliable request gets nothing.
    assert len(poses) >= 0.9 * len(velocities), (len(poses), len(velocities))
    assert len(messages['/be/markers']) >= 1
    harness.assert_poses_match_offline([m for *_, m in poses], {})
