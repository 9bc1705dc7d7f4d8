"""
``record`` when things go wrong: bad namespaces, kill -9 then bag-repair, a full disk.

One node publishes fast (the path 50 times a simulated second: about 2 MB/s of bag) in its
own namespace; recorders write onto a 3 MB tmpfs (when the test can mount one: root) or are
killed with SIGKILL (recording a fast node of their own), and what they leave is repaired
and read with rosbags' AnyReader and ``bag.read_columns``. A full disk is also simulated
in-process (ENOSPC from the file).

"""

import contextlib
import errno
import os
import signal
import subprocess
import sys

from helicoid_sim.ros.bag import BagError, BagWriter, read_columns, read_messages
import node_harness as harness
import pytest
from test_record import output_of, start_recorder, wait_for_line

NAMESPACE = '/failures'


@contextlib.contextmanager
def running_fast_node(env, work, namespace=NAMESPACE):
    """Run a node in namespace whose bag grows by about 2 MB/s, once it publishes."""
    node = harness.NodeProcess(harness.find_executable(env), env,
                               ['-r', f'__ns:={namespace}', '-p', 'path_rate_hz:=50.0',
                                '-p', 'casing:=false', '-p', 'publish_clock:=false'], work)
    tester = harness.Tester(namespace=namespace)
    node.tester = tester
    try:
        node.wait_until_started()
        tester.wait_for_messages(f'{namespace}/pose', 10, timeout=30.0)
        yield node
    finally:
        node.kill()  # first: no publisher left while the tester's readers are destroyed
        tester.close()


@pytest.fixture(scope='module')
def fast_node(env, tmp_path_factory):
    """Run the fast node of the tests that leave it as they found it."""
    with running_fast_node(env, tmp_path_factory.mktemp('failures')) as node:
        yield node


# Fast DDS's participant profile for a recorder that the test kills: the others drop a
# participant that left without a word when its lease runs out, 20 s by default.
SHORT_LEASE = """\
<?xml version="1.0" encoding="UTF-8" ?>
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="short_lease" is_default_profile="true">
    <rtps><builtin><discovery_config>
      <leaseDuration><sec>2</sec></leaseDuration>
      <leaseAnnouncement><sec>0</sec><nanosec>500000000</nanosec></leaseAnnouncement>
    </discovery_config></builtin></rtps>
  </participant>
</profiles>
"""


def short_lease(env, work) -> dict:
    """Return env with a participant lease of 2 s (Fast DDS's default profile file)."""
    (work / 'short_lease.xml').write_text(SHORT_LEASE)
    return {**env, 'FASTRTPS_DEFAULT_PROFILES_FILE': str(work / 'short_lease.xml')}


def recording(env, bag, work, node, namespace=NAMESPACE):
    """Start a recorder of the fast node into bag; return it once its data arrives."""
    recorder = start_recorder(env, bag, work, '--namespace', namespace)
    assert wait_for_line(recorder, f'receiving {namespace}/path', timeout=40.0), \
        f'{output_of(recorder)}\nthe node:\n{node.output()[-2000:]}'
    return recorder


@pytest.mark.slow
def test_invalid_namespaces_are_refused_in_one_line_before_anything_is_created(env, tmp_path):
    exe = harness.find_executable(env, executable='record')
    cases = {'/a b': "not contain characters other than alphanumerics, '_', or '/'",
             '/../x': "not contain characters other than alphanumerics, '_', or '/'",
             '//x': "must not contain repeated '/'",
             '/1abc': 'must not have a token that starts with a number',
             'conveyor1': 'must be absolute'}
    started = {ns: subprocess.Popen([exe, '-o', str(tmp_path / f'bag{i}'), '--namespace', ns],
                                    env=env, text=True, cwd=tmp_path, stdout=subprocess.PIPE,
                                    stderr=subprocess.PIPE)
               for i, ns in enumerate(cases)}
    for ns, process in started.items():
        _, err = process.communicate(timeout=60)
        assert process.returncode == 2, (ns, err)
        assert err.count('\n') == 1 and err.startswith(f'record: error: --namespace {ns!r}')
        assert cases[ns] in err, err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_kill_9_then_bag_repair_then_rosbags_and_read_columns_open_it(env, tmp_path):
    # A node of its own: its publishers go on sending to the killed recorder's readers until
    # discovery declares that participant gone, which the other tests should not wait out.
    bag = tmp_path / 'killed'
    with running_fast_node(env, tmp_path, '/killed') as node:
        recorder = recording(short_lease(env, tmp_path), bag, tmp_path, node, '/killed')
        mcap = bag / 'killed.mcap'
        try:  # a first chunk (1 MiB) on disk, and some of the next one
            assert harness.wait_until(lambda: mcap.stat().st_size > 1_200_000, timeout=30.0)
        finally:
            recorder.send_signal(signal.SIGKILL)
            recorder.wait(timeout=10)
        assert not (bag / 'metadata.yaml').exists()
        done = harness.run_cli('bag-repair', str(bag), cwd=tmp_path)
        assert done.returncode == 0, done.stderr
        assert 'metadata.yaml written' in done.stdout and 'cut after byte' in done.stdout
        topics = {topic for topic, *_ in read_messages(bag)}  # rosbags' AnyReader
        assert '/killed/pose' in topics and '/killed/path' in topics
        columns = read_columns(bag)
        assert len(columns['t']) >= 10 and all(columns['t'][1:] > columns['t'][:-1])
        again = harness.run_cli('bag-repair', str(bag), cwd=tmp_path)  # complete: no harm
        assert again.returncode == 0 and '(complete)' in again.stdout, again.stdout
        assert len(read_columns(bag)['t']) == len(columns['t'])
        # The killed recorder leaves discovery when its lease runs out: here, not in the
        # middle of a later test's teardown (see NodeProcess.kill).
        assert node.tester.spin_until(
            lambda: 'helicoid_sim_record' not in node.tester.node.get_node_names(), 40.0)


@pytest.fixture
def small_disk(tmp_path):
    """Mount a 3 MB tmpfs at tmp_path/disk, or skip where the test cannot."""
    disk = tmp_path / 'disk'
    disk.mkdir()
    mounted = subprocess.run(['mount', '-t', 'tmpfs', '-o', 'size=3m', 'tmpfs', str(disk)],
                             capture_output=True)
    if mounted.returncode != 0:
        pytest.skip('cannot mount a tmpfs here; see the simulated ENOSPC test')
    try:
        yield disk
    finally:
        subprocess.run(['umount', '-l', str(disk)], capture_output=True)


@pytest.mark.slow
def test_a_full_disk_stops_record_in_one_line_exit_1_keeping_a_readable_bag(
        env, fast_node, small_disk):
    bag = small_disk / 'full'
    recorder = recording(env, bag, small_disk.parent, fast_node)
    try:
        code = recorder.wait(timeout=60)
    finally:
        if recorder.poll() is None:
            recorder.kill()
    output = output_of(recorder)
    errors = [line for line in output.splitlines() if 'error' in line.lower()]
    assert code == 1 and 'Traceback' not in output, output
    assert len(errors) == 1 and errors[0].startswith('record: error: cannot write'), output
    assert 'No space left on device' in errors[0]
    assert 'with metadata.yaml' in errors[0]
    kept = int(errors[0].split('kept ')[1].split()[0])
    assert kept > 0
    assert sum(1 for _ in read_messages(bag)) == kept
    assert len(read_columns(bag)['t']) >= 10


class FullDisk:
    """A file wrapper whose writes fail with ENOSPC once budget bytes are written."""

    def __init__(self, stream, budget: int):
        self._stream, self._left = stream, budget

    def write(self, data) -> int:
        if len(data) > self._left:
            self._stream.write(bytes(data[:self._left]))
            self._left = 0
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        self._left -= len(data)
        return self._stream.write(data)

    def __getattr__(self, name):
        return getattr(self._stream, name)


def test_a_simulated_enospc_keeps_what_reached_the_disk_with_metadata(tmp_path):
    from rclpy.serialization import serialize_message
    from std_msgs.msg import String
    writer = BagWriter(tmp_path / 'bag', {'/phase': ('std_msgs/msg/String', 'state')})
    storage = writer._writer.storage  # rosbags' MCAP storage: its file runs out of space
    storage.bio = FullDisk(storage.bio, 2_500_000)
    data = serialize_message(String(data='x' * 100))
    written = 0
    with pytest.raises(OSError) as excinfo:
        for t_ns in range(10 ** 6):
            writer.write('/phase', t_ns, data)
            written += 1
    assert excinfo.value.errno == errno.ENOSPC
    writer.close()
    assert writer.write_error == os.strerror(errno.ENOSPC)
    kept = writer.salvage.message_count
    assert 0 < kept < written
    messages = list(read_messages(tmp_path / 'bag'))
    assert len(messages) == kept and messages[-1][3].data == 'x' * 100
    assert [t for _, _, t, _ in messages] == list(range(kept))


def test_a_disk_full_before_any_whole_chunk_is_one_bag_error(tmp_path):
    from rclpy.serialization import serialize_message
    from std_msgs.msg import String
    writer = BagWriter(tmp_path / 'bag', {'/phase': ('std_msgs/msg/String', 'state')})
    storage = writer._writer.storage
    storage.bio = FullDisk(storage.bio, 1000)  # the header fits, the first chunk does not
    data = serialize_message(String(data='x' * 100))
    with pytest.raises(OSError):
        for t_ns in range(10 ** 6):
            writer.write('/phase', t_ns, data)
    with pytest.raises(BagError, match='nothing kept: .*no whole message in it'):
        writer.close()
    assert writer.salvage is None and not (tmp_path / 'bag' / 'metadata.yaml').exists()


STUCK = """
import sys, time
import helicoid_sim.ros.record as record
record.TEARDOWN = {teardown}


class Node:
    def destroy_node(self):
        time.sleep({sleep})


class Rclpy:
    def try_shutdown(self):
        print('shut down', flush=True)


record._tear_down(Node(), Rclpy())
print('returned', flush=True)
"""


@pytest.mark.slow
@pytest.mark.parametrize('sleep, code, said', [(0.0, 0, 'shut down\nreturned'),
                                               (60.0, 1, 'in destroy_node')])
def test_a_teardown_that_never_returns_prints_every_stack_and_exits_1(sleep, code, said):
    # The bag is closed before (record()); here, what follows when rclpy's teardown hangs.
    done = subprocess.run([sys.executable, '-c', STUCK.format(teardown=1.0, sleep=sleep)],
                          capture_output=True, text=True, timeout=30.0)
    assert done.returncode == code, done.stderr
    assert said in done.stdout + done.stderr
    if code:
        assert 'Timeout (0:00:01)!' in done.stderr and 'returned' not in done.stdout
