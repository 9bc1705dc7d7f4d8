"""
``bag-repair`` on a bag whose MCAP file was cut short, and every bag reader on one it did not.

The bag is ``simulate --bag``'s (the recorder's writer, BagWriter, without DDS): 1 s of the
node's topics (15), about 1.7 MB in two chunks. A cut of 1 to about 12,000 bytes takes part of
the summary or footer, 15,000 the metadata record before the DataEnd, 100,000 part of the
last chunk; a cut into the header leaves nothing to keep.

"""

import re
import shutil

from helicoid_sim.cli import main
from helicoid_sim.ros.bag import node_topics, read_columns
from helicoid_sim.ros.bag_reader import read_raw
import numpy as np
import pytest
import yaml

TOPICS = len(node_topics())  # every one of the node's topics is in the bag


@pytest.fixture(scope='module')
def recorded(tmp_path_factory):
    """Return (bag directory, its message count, the CSV of the same run's x column)."""
    where = tmp_path_factory.mktemp('recorded')
    bag = where / 'bag'
    assert main(['simulate', '--duration', '1', '-q', '--output', str(where / 'run.csv'),
                 '--bag', str(bag)]) == 0
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    x = np.loadtxt(where / 'run.csv', delimiter=',', skiprows=1, usecols=1)
    return bag, info['message_count'], x


def cut_copy(bag, tmp_path, keep_bytes=None, cut=None, metadata=True):
    """Copy bag to tmp_path/cut with its .mcap cut; return the copy and its .mcap."""
    copy = tmp_path / 'cut'
    shutil.copytree(bag, copy)
    mcap = next(copy.glob('*.mcap'))
    data = mcap.read_bytes()
    mcap.write_bytes(data[:keep_bytes if keep_bytes is not None else len(data) - cut])
    if not metadata:
        (copy / 'metadata.yaml').unlink()
    return copy, mcap


def repair(capsys, bag):
    code = main(['bag-repair', str(bag)])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.slow
@pytest.mark.parametrize('cut', [1, 20, 5000, 15000, 100000])
def test_a_cut_end_is_rebuilt_and_says_what_it_kept_and_lost(recorded, tmp_path, capsys, cut):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    bag, total, x = recorded
    copy, mcap = cut_copy(bag, tmp_path, cut=cut)
    code, out, err = repair(capsys, copy)
    assert code == 0 and err == '', err
    found = re.search(rf'kept (\d+) messages on {TOPICS} topics, lost (\d+);', out)
    assert found, out
    kept, lost = int(found[1]), int(found[2])
    assert kept + lost == total and (lost > 0) == (cut == 100000), out
    # rosbags (the one reader) and the mcap library read every kept message, with a summary.
    assert sum(1 for _ in read_raw(copy)) == kept
    with open(mcap, 'rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        assert reader.get_summary().statistics.message_count == kept
        poses = [m.pose.position.x for _, c, _, m in reader.iter_decoded_messages()
                 if c.topic == '/pose']
    assert poses == x[:len(poses)].tolist() and len(poses) > 0.75 * len(x)
    columns = read_columns(copy)
    assert columns['x'].tolist() == x[:len(columns['x'])].tolist()
    info = yaml.safe_load((copy / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['message_count'] == kept
    # Repaired, it is complete: a second repair changes nothing.
    before = mcap.read_bytes()
    code, out, _ = repair(capsys, copy)
    assert code == 0 and f'{kept} messages on {TOPICS} topics (complete)' in out
    assert mcap.read_bytes() == before


def test_without_metadata_the_loss_is_a_lower_bound(recorded, tmp_path, capsys):
    bag, total, _ = recorded
    copy, _ = cut_copy(bag, tmp_path, cut=100000, metadata=False)
    code, out, _ = repair(capsys, copy)
    found = re.search(rf'kept (\d+) messages on {TOPICS} topics, lost at least (\d+) ', out)
    assert code == 0 and found, out
    assert 0 < int(found[2]) <= total - int(found[1])
    assert sum(1 for _ in read_raw(copy)) == int(found[1])


@pytest.mark.parametrize('keep_bytes', [5, 30, 600_000], ids=['magic', 'header', 'chunk'])
def test_a_bag_with_nothing_whole_is_refused_and_left_as_it_was(recorded, tmp_path, capsys,
                                                                keep_bytes):
    copy, mcap = cut_copy(recorded[0], tmp_path, keep_bytes=keep_bytes)
    metadata = (copy / 'metadata.yaml').read_bytes()
    code, out, err = repair(capsys, copy)
    assert code == 2 and out == '' and err.count('\n') == 1, err
    assert 'not an MCAP file' in err or 'no whole message' in err
    assert len(mcap.read_bytes()) == keep_bytes
    assert (copy / 'metadata.yaml').read_bytes() == metadata


@pytest.mark.parametrize('command', [
    ['plot', '{bag}', '--output', '{tmp}/a.png'],
    ['fit', '--bag', '{bag}'],
    ['bag-repair', '{bag}'],
], ids=['plot', 'fit', 'bag-repair'])
@pytest.mark.parametrize('keep_bytes', [None, 30], ids=['cut-end', 'cut-header'])
def test_every_bag_reader_refuses_an_unreadable_bag_in_one_line(recorded, tmp_path, capsys,
                                                                command, keep_bytes):
    if command[0] == 'bag-repair' and keep_bytes is None:
        pytest.skip('bag-repair repairs a cut end (above)')
    copy, _ = cut_copy(recorded[0], tmp_path, keep_bytes=keep_bytes, cut=20)
    code = main([a.format(bag=copy, tmp=tmp_path) for a in command])
    out, err = capsys.readouterr()
    assert code == 2 and out == '', err
    assert err.count('\n') == 1 and str(copy) in err and 'Traceback' not in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ['cut']


def test_a_damaged_qos_profile_is_refused_and_the_file_left_as_it_was(recorded, tmp_path,
                                                                      capsys):
    # rosbags' reader parses each channel's offered QoS profiles, so no cut can fix these.
    copy, mcap = cut_copy(recorded[0], tmp_path, cut=20)
    damaged = mcap.read_bytes().replace(b'depth', b'de:th')  # same length: records stay whole
    mcap.write_bytes(damaged)
    code, out, err = repair(capsys, copy)
    assert code == 2 and out == '' and err.count('\n') == 1, err
    assert 'QoS profiles of /' in err and 'not repairable' in err
    assert mcap.read_bytes() == damaged


@pytest.mark.parametrize('metadata', ['rosbag2', None, b'\xff not UTF-8'])
def test_a_repair_that_does_not_read_back_puts_the_files_back(recorded, tmp_path, capsys,
                                                              monkeypatch, metadata):
    # Fuzz findings: a mutated bag read back 346 of its 377 messages, and the refusal left
    # the file cut and closed; later, the refusal left the bytes but not the directory's
    # time. The reader is made to disagree here, as it did there.
    from helicoid_sim.ros import bag_reader
    copy, mcap = cut_copy(recorded[0], tmp_path, cut=5000, metadata=metadata is not None)
    if isinstance(metadata, bytes):
        (copy / 'metadata.yaml').write_bytes(metadata)
    files = sorted(copy.iterdir())
    before = {path: path.read_bytes() for path in files}
    times = {path: path.stat().st_mtime_ns for path in files + [copy]}
    monkeypatch.setattr(bag_reader, 'count_messages', lambda path: 346)
    code, out, err = repair(capsys, copy)
    assert code == 2 and out == '' and err.count('\n') == 1, err
    assert 'not readable after the repair: 346 of its' in err
    assert sorted(copy.iterdir()) == files
    assert {path: path.read_bytes() for path in files} == before
    assert {path: path.stat().st_mtime_ns for path in files + [copy]} == times


def test_a_damaged_record_is_refused_and_the_file_left_as_it_was(recorded, tmp_path, capsys):
    # A fuzz finding: a byte of a schema's name that is not UTF-8 was a traceback.
    copy, mcap = cut_copy(recorded[0], tmp_path, cut=20)
    name = b'geometry_msgs/msg/PoseStamped'
    damaged = mcap.read_bytes().replace(name, b'\xd3' + name[1:], 1)
    mcap.write_bytes(damaged)
    code, out, err = repair(capsys, copy)
    assert code == 2 and out == '' and err.count('\n') == 1, err
    assert 'is damaged, not cut short: not repairable' in err
    assert mcap.read_bytes() == damaged
