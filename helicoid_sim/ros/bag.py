"""
rosbag2 bags of helicoid_sim runs, written and read with the ``rosbags`` library (no rosbag2).

A bag is what ``ros2 bag record`` writes on Jazzy: a directory with metadata.yaml (version 9)
and one MCAP file of CDR messages. ``BagWriter`` writes one from serialized messages (the
``record`` executable, from what it receives); ``NewBag`` with ``serialized_run_messages``
writes an offline run, stamped and timed with simulated time, into a new directory
atomically (``helicoid-sim simulate --bag``), with rosbags' message classes and no ROS;
``read_columns`` reads either kind back as the CSV's columns, through the one reader of
bags (bag_reader.py).

"""

import os
import pathlib
import shutil
import tempfile
from typing import Dict, Iterable, Mapping, Tuple

from helicoid_sim.parameters.table import DEFAULTS
from helicoid_sim.ros.bag_reader import BagError, need_rosbags, read_messages, topic_base
import numpy as np


def _qos(kind: str):
    """
    Return the rosbags Qos offered by the node's publishers of a QoS kind (topics.QOS).

    ros2 bag play offers the recorded profile again, so a replayed markers is transient local.

    """
    from helicoid_sim.ros.topics import QOS
    from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness,
                                    QosReliability, QosTime)
    never = QosTime(sec=0, nsec=0)
    qos = QOS[kind]
    return Qos(history=QosHistory.KEEP_LAST, depth=qos.depth,
               reliability=(QosReliability.RELIABLE if qos.reliable
                            else QosReliability.BEST_EFFORT),
               durability=(QosDurability.TRANSIENT_LOCAL if qos.transient_local
                           else QosDurability.VOLATILE),
               deadline=never, lifespan=never, liveliness=QosLiveliness.AUTOMATIC,
               liveliness_lease_duration=never, avoid_ros_namespace_conventions=False)


def check_new_bag_dir(path) -> pathlib.Path:
    """
    Return path as an absolute Path if a bag can be created there; else raise BagError.

    Like ``ros2 bag record -o``, an existing path is refused rather than overwritten; so is
    any path when the rosbags package is missing.

    """
    need_rosbags('writing a bag')
    path = pathlib.Path(path).absolute()
    if path.exists() or path.is_symlink():
        raise BagError(f'{path}: already exists; give a new directory for the bag')
    if not path.parent.is_dir():
        raise BagError(f'{path.parent}: no such directory')
    if not os.access(path.parent, os.W_OK):
        raise BagError(f'{path.parent}: not writable')
    return path


class BagWriter:
    """
    A rosbag2 bag (MCAP storage, metadata version 9) being written.

    ``topics`` maps each absolute topic name to (type name, QoS kind), e.g.
    ``{'/pose': ('geometry_msgs/msg/PoseStamped', 'state')}``. ``write`` takes CDR bytes (from
    ``rclpy.serialization.serialize_message`` or a raw subscription) and a timestamp in ns;
    ``close`` finalizes metadata.yaml. A message is on disk when ``write`` returns... once
    the MCAP chunk holding it is flushed, at the latest at ``close``. When the disk is full
    (``write`` or the close raised OSError), ``close`` keeps what reached the disk instead:
    the MCAP cut after its last whole chunk and closed, and metadata.yaml (bag_repair.py);
    ``salvage`` then says what was kept, and ``write_error`` why.

    """

    def __init__(self, path, topics: Mapping[str, Tuple[str, str]]):
        from rosbags.rosbag2 import StoragePlugin, Writer
        from rosbags.typesys import get_typestore, Stores
        self.path = pathlib.Path(path)
        self.counts = dict.fromkeys(topics, 0)
        self.salvage = self.write_error = None
        typestore = get_typestore(Stores.ROS2_JAZZY)
        self._writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        self._writer.open()
        try:
            self._connections = {
                topic: self._writer.add_connection(topic, msgtype, typestore=typestore,
                                                   offered_qos_profiles=[_qos(kind)])
                for topic, (msgtype, kind) in topics.items()}
        except Exception:
            self.close()
            raise

    def write(self, topic: str, t_ns: int, data: bytes) -> None:
        """Write one serialized message on topic with timestamp t_ns (ns)."""
        self._writer.write(self._connections[topic], int(t_ns), bytes(data))
        self.counts[topic] += 1

    def close(self) -> None:
        """
        Finish the MCAP file and write metadata.yaml, or keep what is on disk (see above).

        Raises BagError when not even that could be written (the disk still full), or when
        nothing whole reached the disk.

        """
        if self._writer is None:
            return
        writer, self._writer = self._writer, None
        try:
            writer.close()
            return
        except OSError as error:
            self.write_error = error.strerror or str(error)
            try:
                writer.abort()
            except OSError:
                pass  # the buffer it could not write either: cut off below
        from helicoid_sim.ros.bag_repair import repair_bag, RepairError
        try:
            self.salvage = repair_bag(self.path)
        except RepairError as error:  # nothing whole reached the disk, say
            raise BagError(f'nothing kept: {error}') from None
        except OSError as error:
            raise BagError(f'{self.path}: metadata.yaml not written: '
                           f'{error.strerror or error}; run helicoid-sim bag-repair '
                           f'{self.path} once there is space') from None

    def __enter__(self) -> 'BagWriter':
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class NewBag:
    """
    A bag directory created all or nothing.

    It is written in a temporary directory beside target and renamed onto target by
    ``commit``; ``discard`` (always call it, e.g. in a finally) removes what was not
    committed.

    Raises BagError at construction when target exists or its directory cannot be written.

    """

    def __init__(self, target):
        self.target = check_new_bag_dir(target)
        self._temp = pathlib.Path(tempfile.mkdtemp(
            prefix=f'.{self.target.name}.', suffix='.tmp', dir=self.target.parent))

    def write(self, topics: Mapping[str, Tuple[str, str]],
              messages: Iterable[Tuple[str, int, bytes]]) -> Dict[str, int]:
        """Write (topic, t_ns, CDR bytes) messages; return the count per topic."""
        with BagWriter(self._temp / self.target.name, topics) as writer:
            for topic, t_ns, data in messages:
                writer.write(topic, t_ns, data)
        return writer.counts

    def commit(self) -> pathlib.Path:
        """Rename the finished bag onto target; return target."""
        os.rename(self._temp / self.target.name, self.target)
        self.discard()
        return self.target

    def discard(self) -> None:
        """Remove the temporary directory and anything left in it."""
        shutil.rmtree(self._temp, ignore_errors=True)


def node_topics(namespace: str = '', clock: bool = True) -> Dict[str, Tuple[str, str]]:
    """Return {absolute name: (type name, QoS kind)} of the node's topics (topics.py)."""
    from helicoid_sim.ros.topics import CLOCK, TOPICS
    prefix = namespace.rstrip('/') + '/'
    out = {prefix + topic.name: (topic.type, topic.qos) for topic in TOPICS}
    if clock:
        out[CLOCK.name] = (CLOCK.type, CLOCK.qos)
    return out


STAMPED = ('pose', 'velocity', 'blade_coordinates')
UNSTAMPED = ('normal_force', 'casing_force', 'lift_height', 'phase')
OPTIONAL = ('axial_advance',)
"""Unstamped topics read when the bag has them: bags recorded before them do not."""


def read_columns(bag_dir, tilt: float = 0.0) -> Dict[str, np.ndarray]:
    """
    Return the run in a bag as columns named as the CSV's (core CSV_COLUMNS), plus vx, vy, vz.

    One row per simulated time (header stamp, s) at which every state topic is in the bag:
    ``pose`` (x, y, z), ``velocity`` (vx, vy, vz), ``blade_coordinates``
    (u, alpha, u_dot, alpha_dot), and ``normal_force``, ``casing_force``, ``lift_height``,
    ``phase`` and, when the bag has it, ``axial_advance``, which carry no stamp (see
    ``_align``). rho, which no topic holds, is the distance from the screw's axis, tilted by
    ``tilt`` (rad) as the run's was: hypot(x, y) on a vertical screw, which may differ from
    the core's sqrt(r^2 + u^2) in the last bit. t is exact to the nanosecond of the stamps.
    Topics in a namespace (/ns/pose) are read as well; a bag with more than one run is
    refused.

    """
    stamped = {name: {} for name in STAMPED}  # name -> {stamp ns: message}
    poses = []  # (bag time ns, stamp ns) of each pose, in order
    unstamped = {name: [] for name in UNSTAMPED + OPTIONAL}  # name -> [(bag time ns, message)]
    seen_topics = {}
    from helicoid_sim.ros.topics import BY_NAME
    for topic, msgtype, t_bag, msg in read_messages(bag_dir, STAMPED + UNSTAMPED + OPTIONAL):
        name = topic_base(topic)
        if msgtype != BY_NAME[name].type:
            raise BagError(f"{bag_dir}: {topic} holds {msgtype}, not the node's "
                           f'{BY_NAME[name].type}')
        seen_topics.setdefault(name, set()).add(topic)
        if name in STAMPED:
            t_ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
            stamped[name][t_ns] = msg
            if name == 'pose':
                poses.append((t_bag, t_ns))
        else:
            unstamped[name].append((t_bag, msg))
    several = [name for name, found in seen_topics.items() if len(found) > 1]
    if several:
        raise BagError(f'{bag_dir}: several runs in one bag ({", ".join(sorted(several))} on '
                       f'{", ".join(sorted(seen_topics[several[0]]))}); read one namespace')
    rows = {t_ns: {name: stamped[name].get(t_ns) for name in STAMPED} for _, t_ns in poses}
    for name, messages in unstamped.items():
        for t_ns, msg in _align(poses, messages):
            rows[t_ns][name] = msg
    needed = STAMPED + UNSTAMPED + tuple(name for name in OPTIONAL if unstamped[name])
    complete = [(t_ns, row) for t_ns, row in sorted(rows.items())
                if all(row.get(name) is not None for name in needed)]
    if not complete:
        raise BagError(f'{bag_dir}: no complete state (every one of {", ".join(STAMPED)}, '
                       f'{", ".join(needed[len(STAMPED):])}) at any stamp')
    return _columns(complete, tilt)


def _align(poses, messages):
    """
    Yield (pose stamp ns, message) for the messages of one unstamped topic.

    The node publishes every topic once per tick, pose first, and no message is lost on a
    reliable topic, so message j of the topic belongs to pose j + offset, with one offset
    for the topic (its subscription matched at some tick). The offset is the most common
    one between each message and the pose recorded last before it: a message received a tick
    early or late (the recorder takes ready topics in its own order) does not move it. In a
    bag of simulated time every message has its pose's time, so the offset is exact.

    """
    if not poses or not messages:
        return
    pose_times = np.array([t_bag for t_bag, _ in poses])
    times = np.array([t_bag for t_bag, _ in messages])
    before = np.searchsorted(pose_times, times, side='right') - 1
    offsets = before - np.arange(len(times))
    values, counts = np.unique(offsets, return_counts=True)
    offset = int(values[np.argmax(counts)])
    for j, (_, msg) in enumerate(messages):
        if 0 <= j + offset < len(poses):
            yield poses[j + offset][1], msg


def _columns(rows, tilt: float) -> Dict[str, np.ndarray]:
    from helicoid_sim.core.geometry import to_frame_id

    def column(get):
        return np.array([get(row) for _, row in rows], dtype=float)

    out = {'t': np.array([t_ns for t_ns, _ in rows], dtype=float) / 1e9}
    for axis in ('x', 'y', 'z'):
        out[axis] = column(lambda row: getattr(row['pose'].pose.position, axis))
        out['v' + axis] = column(lambda row: getattr(row['velocity'].twist.linear, axis))
    out['u'] = column(lambda row: row['blade_coordinates'].position[0])
    out['alpha'] = column(lambda row: row['blade_coordinates'].position[1])
    out['u_dot'] = column(lambda row: row['blade_coordinates'].velocity[0])
    out['alpha_dot'] = column(lambda row: row['blade_coordinates'].velocity[1])
    # The position in the screw's frame: frame_id's turned back by the tilt (R_y(-tilt)).
    x_screw, y_screw, _ = to_frame_id(-tilt, out['x'], out['y'], out['z'])
    out['rho'] = np.hypot(x_screw, y_screw)
    out['lift_height'] = column(lambda row: row['lift_height'].data)
    if 'axial_advance' in rows[0][1]:
        out['axial_advance'] = column(lambda row: row['axial_advance'].data)
    out['normal_force'] = column(lambda row: row['normal_force'].data)
    out['casing_force'] = column(lambda row: row['casing_force'].data)
    out['phase'] = np.array([row['phase'].data for _, row in rows], dtype=object)
    return out


def run_messages(params, trajectory, frame_id: str = DEFAULTS['frame_id'],
                 namespace: str = '', views=None):
    """
    Yield (topic, t_ns, message) of an offline run as the node publishes them, in order.

    Each output time of ``trajectory`` (a core Trajectory of ``params``, run from t = 0
    without changes) is one tick stamped with its simulated time (ns), built by
    messages.tick_messages as the node's are. ``views`` (a markers.Views) schedules path and
    markers and gives the message classes; by default the node's defaults with rosbags'
    classes (msgtypes.rosbags_types), so no ROS is needed. The blade angle is -omega t.

    """
    from helicoid_sim.ros.markers import Views
    from helicoid_sim.ros.messages import tick_messages
    from helicoid_sim.ros.msgtypes import rosbags_types
    if views is None:
        views = Views(DEFAULTS['blade_turns'], DEFAULTS['path_length'],
                      DEFAULTS['markers_rate_hz'], DEFAULTS['path_rate_hz'],
                      rosbags_types())
    prefix = namespace.rstrip('/') + '/'
    for sample in trajectory.samples:
        t_ns = round(sample.t * 1e9)
        for topic, msg in tick_messages(t_ns, sample, -params.omega * sample.t, params.omega,
                                        views, params, frame_id):
            yield (topic if topic.startswith('/') else prefix + topic), t_ns, msg


def serialized_run_messages(params, trajectory, frame_id: str = DEFAULTS['frame_id'],
                            types=None):
    """
    Yield (topic, t_ns, CDR bytes) of an offline run (see ``run_messages``).

    ``types`` (a msgtypes.MessageTypes) builds and serializes the messages: rosbags' by
    default, which need no ROS and give rclpy's bytes. Bag timestamps are the simulated
    times too, so ``ros2 bag play`` keeps the spacing.

    """
    from helicoid_sim.ros.markers import Views
    from helicoid_sim.ros.msgtypes import rosbags_types
    types = types or rosbags_types()
    views = Views(DEFAULTS['blade_turns'], DEFAULTS['path_length'],
                  DEFAULTS['markers_rate_hz'], DEFAULTS['path_rate_hz'], types)
    for topic, t_ns, msg in run_messages(params, trajectory, frame_id, views=views):
        yield topic, t_ns, types.serialize(msg)
