"""
The one reader of rosbag2 bags: every command that reads a bag (plot, fit --bag, bag-repair).

Bags are read with the ``rosbags`` library and its Jazzy types, no ROS needed. Whatever
makes a bag unreadable (no rosbags, no metadata.yaml, a cut MCAP file, a bad record) is a
BagError in one line naming the directory. bag.py writes bags and reads them as columns
through this; bag_repair.py reads a repaired bag back with it.

"""

from functools import lru_cache
import pathlib
from typing import Iterable, Optional


class BagError(Exception):
    """A bag that cannot be written or read: the message says which and why, in one line."""


def need_rosbags(what: str) -> None:
    """Raise BagError naming the bag extra when rosbags is missing (what: 'writing a bag')."""
    try:
        import rosbags  # noqa: F401
    except ImportError:
        raise BagError(f"{what} needs the bag extra (rosbags): pip install '.[bag]'") from None


def read_raw(bag_dir, topics: Optional[Iterable[str]] = None):
    """
    Yield (topic, type name, bag timestamp ns, CDR bytes) of a rosbag2 bag, in bag time order.

    The one reader of bags: every command that reads one comes here. Whatever makes the bag
    unreadable (no metadata.yaml, a cut MCAP file, a bad record, no rosbags) is a BagError in
    one line naming the directory. ``topics`` selects topic names (absolute; a namespace
    prefix is matched too).

    """
    path = pathlib.Path(bag_dir)
    need_rosbags('reading a bag')
    if not (path / 'metadata.yaml').is_file():
        raise BagError(f'{path}: not a rosbag2 bag (no metadata.yaml)')
    from rosbags.highlevel import AnyReader
    try:
        with AnyReader([path], default_typestore=_typestore()) as reader:
            connections = [c for c in reader.connections
                           if topics is None or topic_base(c.topic) in set(topics)]
            for connection, t_ns, raw in reader.messages(connections=connections):
                yield connection.topic, connection.msgtype, t_ns, raw
    except Exception as error:  # rosbags' own errors, and struct or key errors of bad bytes
        raise BagError(f'{path}: cannot read the bag: {_one_line(error)}; '
                       f'if it was cut short, try helicoid-sim bag-repair {path}') from None


def read_messages(bag_dir, topics: Optional[Iterable[str]] = None):
    """
    Yield (topic, type name, bag timestamp ns, message) of a rosbag2 bag (see ``read_raw``).

    Messages are deserialized with rosbags' own Jazzy types (no rclpy needed).

    """
    need_rosbags('reading a bag')
    store = _typestore()
    for topic, msgtype, t_ns, raw in read_raw(bag_dir, topics):
        try:
            msg = store.deserialize_cdr(raw, msgtype)
        except Exception as error:
            raise BagError(f'{bag_dir}: a {msgtype} message on {topic} does not decode: '
                           f'{_one_line(error)}') from None
        yield topic, msgtype, t_ns, msg


def count_messages(bag_dir) -> int:
    """Return how many messages a bag holds, reading every one (BagError as ``read_raw``)."""
    return sum(1 for _ in read_raw(bag_dir))


@lru_cache(maxsize=None)
def _typestore():
    from rosbags.typesys import get_typestore, Stores
    return get_typestore(Stores.ROS2_JAZZY)


def _one_line(error: Exception) -> str:
    text = ' '.join(str(error).split()) or type(error).__name__
    return text.rstrip('.')


def topic_base(topic: str) -> str:
    """Return the last part of a topic name: /conveyor1/pose -> pose."""
    return topic.rsplit('/', 1)[-1]
