"""``helicoid-sim simulate --bag``: the offline run as a rosbag2 bag, read back as the CSV."""

import csv
import subprocess
import sys

from helicoid_sim.cli import main
from helicoid_sim.core import CSV_COLUMNS
from helicoid_sim.ros.bag import node_topics, read_columns
from helicoid_sim.ros.topics import TOPICS
from helpers import CONFIG
import node_harness as harness
import numpy as np
import pytest
import yaml


def read_csv(path):
    with open(path, newline='') as f:
        rows = list(csv.DictReader(f))
    return {name: np.array([row[name] for row in rows],
                           dtype=object if name == 'phase' else float) for name in CSV_COLUMNS}


def simulate(tmp_path, *args):
    code = main(['simulate', '--output', str(tmp_path / 'run.csv'), '--bag',
                 str(tmp_path / 'bag'), '-q', *args])
    return code, tmp_path / 'run.csv', tmp_path / 'bag'


TILTED = ['--params-file', str(CONFIG / 'unbounded.yaml'), '-p', 'axis_tilt_deg:=30']


@pytest.mark.slow
@pytest.mark.parametrize('args, tilt_deg', [
    (['--params-file', str(CONFIG / 'closed.yaml'), '--duration', '1'], 0.0),  # the casing
    (['--params-file', str(CONFIG / 'open.yaml'), '-p', 'omega:=20', '--duration', '0.3',
      '--dt', '0.0007'], 0.0),  # flies off the inner edge first
    (TILTED + ['--duration', '0.5'], 30.0),
], ids=['closed-casing', 'open-flight', 'tilted'])
def test_the_bag_reads_back_as_the_csv_columns(tmp_path, args, tilt_deg):
    code, csv_path, bag = simulate(tmp_path, *args)
    assert code == 0
    expected, got = read_csv(csv_path), read_columns(bag, np.radians(tilt_deg))
    assert len(got['t']) == len(expected['t']) > 100
    if tilt_deg:
        assert np.ptp(got['axial_advance'] - got['lift_height']) > 1e-3
    for name in CSV_COLUMNS:
        if name == 't':  # stamps are integer nanoseconds; an event's time is not
            assert np.max(np.abs(got['t'] - expected['t'])) <= 0.5e-9
            on_grid = np.round(expected['t'] * 1e9) == expected['t'] * 1e9
            assert np.array_equal(got['t'][on_grid[:-1].nonzero()],
                                  expected['t'][on_grid[:-1].nonzero()])
        elif name == 'rho':  # hypot(x, y) of the pose; the core's sqrt(r^2 + u^2) on the blade
            # (tilted: of the pose turned back into the screw's frame, a few more roundings)
            assert np.allclose(got['rho'], expected['rho'], rtol=1e-14 if tilt_deg else 4e-16,
                               atol=0.0)
        else:
            assert np.array_equal(got[name], expected[name]), name
    # Nothing but the bag was left beside it.
    assert sorted(p.name for p in tmp_path.iterdir()) == ['bag', 'run.csv']


@pytest.mark.slow
def test_the_bag_is_a_jazzy_rosbag2_bag_of_the_node_topics_in_simulated_time(tmp_path):
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import get_typestore, Stores
    code, _, bag = simulate(tmp_path, '--params-file', str(CONFIG / 'unbounded.yaml'),
                            '-p', 'end_time:=0.0', '--duration', '2.5', '--dt', '0.002')
    assert code == 0
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['version'] == 9 and info['storage_identifier'] == 'mcap'
    qos = {t['topic_metadata']['name']: t['topic_metadata']['offered_qos_profiles'][0]
           for t in info['topics_with_message_count']}
    assert qos['/markers']['durability'] == 'transient_local' and qos['/markers']['depth'] == 1
    assert qos['/pose']['durability'] == 'volatile' and qos['/pose']['reliability'] == 'reliable'
    counts, stamps = {}, {}
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        assert types == {topic: msgtype for topic, (msgtype, _) in node_topics().items()}
        for connection, t_ns, raw in reader.messages():
            msg = reader.deserialize(raw, connection.msgtype)
            counts[connection.topic] = counts.get(connection.topic, 0) + 1
            header = getattr(msg, 'header', None)
            stamp = msg.clock if connection.topic == '/clock' else header.stamp if header \
                else None
            if stamp is not None:
                # The bag's timestamp is the simulated time of the header stamp.
                assert t_ns == stamp.sec * 1_000_000_000 + stamp.nanosec
                stamps.setdefault(connection.topic, []).append(t_ns)
            if connection.topic == '/path':
                assert 1 <= len(msg.poses) <= 500
                assert msg.poses[-1].header.stamp == msg.header.stamp
    rows = 1251
    for topic in TOPICS:
        expected = {'path': 26, 'markers': 3}.get(topic.name, rows)  # 10 Hz, 1 Hz: 0..2.5 s
        assert counts['/' + topic.name] == expected, topic.name
    assert counts['/clock'] == rows
    for topic, times in stamps.items():
        assert all(b > a for a, b in zip(times, times[1:])), topic


def test_an_existing_bag_directory_is_refused_and_nothing_is_written(tmp_path, capfd):
    (tmp_path / 'bag').mkdir()
    (tmp_path / 'bag' / 'keep').write_text('mine')
    code, csv_path, bag = simulate(tmp_path, '--duration', '0.1')
    err = capfd.readouterr().err
    assert code == 2
    assert err.count('\n') == 1 and 'already exists' in err and 'Traceback' not in err
    assert not csv_path.exists()
    assert [p.name for p in bag.iterdir()] == ['keep']
    assert sorted(p.name for p in tmp_path.iterdir()) == ['bag']


def test_the_bag_decodes_with_the_mcap_ros2_decoder_too(tmp_path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    code, csv_path, bag = simulate(tmp_path, '--duration', '0.2')
    assert code == 0
    expected = read_csv(csv_path)
    with open(next(bag.glob('*.mcap')), 'rb') as f:
        decoded = list(make_reader(f, decoder_factories=[DecoderFactory()])
                       .iter_decoded_messages(topics=['/pose', '/blade_coordinates']))
    poses = [m for _, c, _, m in decoded if c.topic == '/pose']
    coords = [m for _, c, _, m in decoded if c.topic == '/blade_coordinates']
    assert [p.pose.position.x for p in poses] == expected['x'].tolist()
    assert [c.position[0] for c in coords] == expected['u'].tolist()
    assert list(coords[0].name) == ['u', 'alpha']


def test_the_blade_state_is_the_blade_angle_and_its_rate_at_the_pose_stamp(tmp_path):
    code, csv_path, bag = simulate(tmp_path, '-p', 'omega:=7.5', '--duration', '0.2')
    assert code == 0
    from helicoid_sim.ros.bag import read_messages
    by_topic = {}
    for topic, _, _, msg in read_messages(bag, ['pose', 'blade_state']):
        by_topic.setdefault(topic, []).append(msg)
    poses, blades = by_topic['/pose'], by_topic['/blade_state']
    assert [b.header.stamp for b in blades] == [p.header.stamp for p in poses]
    t = np.array([harness.stamp_ns(b.header.stamp) for b in blades]) / 1e9
    assert all(list(b.name) == ['blade_joint'] for b in blades)
    # phi = -omega t (the blade turns clockwise seen from above) and dphi/dt = -omega.
    assert np.array([b.position[0] for b in blades]) == pytest.approx(-7.5 * t, abs=1e-12)
    assert {b.velocity[0] for b in blades} == {-7.5}


@pytest.mark.slow
def test_simulate_without_bag_never_imports_rclpy(tmp_path):
    code = ('import sys\nfrom helicoid_sim.cli import main\n'
            f'assert main(["simulate", "--duration", "0.01", "-q", "--output", '
            f'"{tmp_path / "a.csv"}"]) == 0\n'
            'assert "rclpy" not in sys.modules, "rclpy imported"\n'
            'assert "rosbags" not in sys.modules, "rosbags imported"\n')
    done = subprocess.run([sys.executable, '-c', code], cwd=harness.REPO, capture_output=True,
                          text=True, timeout=60)
    assert done.returncode == 0, done.stderr


@pytest.mark.parametrize('params_file, overrides', [
    ('closed.yaml', []),  # a casing and a shaft: cylinders; hole deleted
    ('open.yaml', ['omega:=20']),  # a hole's line strip; casing and shaft deleted; flight
    ('unbounded.yaml', ['axis_tilt_deg:=30']),  # tilted markers
], ids=['closed-casing', 'open', 'tilted'])
def test_rosbags_serializes_every_topic_as_rclpy_does(params_file, overrides):
    from helicoid_sim.cli.common import resolve_params
    from helicoid_sim.core import Simulator
    from helicoid_sim.ros.bag import serialized_run_messages
    from helicoid_sim.ros.msgtypes import rclpy_types, rosbags_types
    from rosbags.typesys import get_typestore, Stores
    store = get_typestore(Stores.ROS2_JAZZY)
    params, _ = resolve_params([str(CONFIG / params_file)], overrides)
    trajectory = Simulator(params).run(0.3, t_eval=np.linspace(0.0, 0.3, 301))
    ours = list(serialized_run_messages(params, trajectory, 'world', rosbags_types()))
    theirs = list(serialized_run_messages(params, trajectory, 'world', rclpy_types()))
    assert len(ours) == len(theirs) > 1000
    types = node_topics()
    for (topic, t_ns, data), (rclpy_topic, rclpy_t_ns, rclpy_data) in zip(ours, theirs):
        assert (topic, t_ns) == (rclpy_topic, rclpy_t_ns)
        assert len(data) == len(rclpy_data), topic
        # Fast CDR leaves the alignment padding uninitialized (it varies from run to run);
        # rosbags writes zeros there. Every other byte is rclpy's: rclpy's bytes, read and
        # written again by rosbags, are ours exactly, and they differ only where ours are 0.
        again = bytes(store.serialize_cdr(store.deserialize_cdr(rclpy_data, types[topic][0]),
                                          types[topic][0]))
        assert again == data, topic
        assert all(a == 0 for a, b in zip(data, rclpy_data) if a != b), topic
    assert {topic for topic, _, _ in ours} == set(types)


@pytest.mark.slow
def test_simulate_bag_needs_no_rclpy_and_without_rosbags_refuses_before_the_run(tmp_path):
    bag = tmp_path / 'bag'
    code = ('import sys\nfrom helicoid_sim.cli import main\n'
            f'assert main(["simulate", "--duration", "0.05", "-q", "--output", '
            f'"{tmp_path / "a.csv"}", "--bag", "{bag}"]) == 0\n'
            'assert "rclpy" not in sys.modules, "rclpy imported"\n')
    done = subprocess.run([sys.executable, '-c', code], cwd=harness.REPO, capture_output=True,
                          text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert (bag / 'metadata.yaml').is_file()
    # With rosbags missing (None in sys.modules: its import fails), one line, exit 2.
    code = ('import sys\nsys.modules["rosbags"] = None\nfrom helicoid_sim.cli import main\n'
            f'sys.exit(main(["simulate", "--duration", "0.05", "--output", '
            f'"{tmp_path / "b.csv"}", "--bag", "{tmp_path / "b"}"]))\n')
    done = subprocess.run([sys.executable, '-c', code], cwd=harness.REPO, capture_output=True,
                          text=True, timeout=60)
    assert done.returncode == 2 and done.stdout == ''
    assert done.stderr.count('\n') == 1 and "pip install '.[bag]'" in done.stderr, done.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ['a.csv', 'bag']
    # Reading one needs it too: fit --bag (as plot and bag-repair, one reader) says so.
    code = ('import sys\nsys.modules["rosbags"] = None\nfrom helicoid_sim.cli import main\n'
            f'sys.exit(main(["fit", "--bag", "{bag}"]))\n')
    done = subprocess.run([sys.executable, '-c', code], cwd=harness.REPO, capture_output=True,
                          text=True, timeout=60)
    assert done.returncode == 2 and done.stderr.count('\n') == 1
    assert "reading a bag needs the bag extra (rosbags): pip install '.[bag]'" in done.stderr


def write_bag(path, params, trajectory, leave_out=()):
    """Write the run's bag as simulate --bag does, without the topics named in leave_out."""
    from helicoid_sim.ros.bag import NewBag, serialized_run_messages
    topics = {t: kind for t, kind in node_topics().items() if t not in leave_out}
    bag = NewBag(path)
    try:
        bag.write(topics, (m for m in serialized_run_messages(params, trajectory)
                           if m[0] not in leave_out))
        return bag.commit()
    finally:
        bag.discard()


@pytest.mark.slow
@pytest.mark.parametrize('leave_out', [(), ('/axial_advance',)], ids=['with', 'without'])
def test_plot_and_bag_repair_take_a_bag_with_or_without_axial_advance(tmp_path, capsys,
                                                                      leave_out):
    # Without: a bag recorded before the topic existed, or with record --topics.
    from helicoid_sim.cli.common import resolve_params
    from helicoid_sim.core import Simulator
    params, _ = resolve_params([str(CONFIG / 'unbounded.yaml')], ['axis_tilt_deg:=30'])
    trajectory = Simulator(params).run(0.5, t_eval=np.linspace(0.0, 0.5, 501))
    bag = write_bag(tmp_path / 'bag', params, trajectory, leave_out)
    columns = read_columns(bag, params.blade.tilt)
    assert ('axial_advance' in columns) == (not leave_out)
    assert np.allclose(columns['rho'], trajectory.column('rho'), rtol=1e-14, atol=0.0)
    if not leave_out:
        assert np.array_equal(columns['axial_advance'], trajectory.column('axial_advance'))
    assert main(['plot', str(bag), '--params-file', str(CONFIG / 'unbounded.yaml'), '-p',
                 'axis_tilt_deg:=30', '--output', str(tmp_path / 'run.png'), '-q']) == 0
    assert (tmp_path / 'run.png').stat().st_size > 10_000
    mcap = next(bag.glob('*.mcap'))
    mcap.write_bytes(mcap.read_bytes()[:-5000])  # the summary and footer cut off
    assert main(['bag-repair', str(bag)]) == 0
    out, err = capsys.readouterr()
    assert err == '' and 'Traceback' not in out
    repaired = read_columns(bag, params.blade.tilt)
    assert ('axial_advance' in repaired) == (not leave_out)
    assert np.array_equal(repaired['x'], columns['x'][:len(repaired['x'])])
