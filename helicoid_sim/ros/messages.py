"""
The one conversion of a core Sample to the node's messages, shared by every writer.

``tick_messages`` turns one tick (stamp, Sample, blade angle and speed, the views) into the
list of (topic, message) in publish order: the live node publishes it, and
``helicoid-sim simulate --bag`` (bag.run_messages) writes it to a bag: the same messages for
the same state, stamped with the simulated time. Messages are built from a
msgtypes.MessageTypes: rclpy's classes by default (the node), rosbags' for a bag written
without ROS; the fields are mapped here either way.

"""

import struct
from typing import Container, Dict, List, Optional, Tuple

from helicoid_sim.core import Params, Sample
from helicoid_sim.design.power import sample_figures
from helicoid_sim.ros.msgtypes import MessageTypes, rclpy_types
from helicoid_sim.ros.topics import CLOCK
import numpy as np


BLADE_COORDINATES = ('u', 'alpha')
"""The names in ``blade_coordinates``: position u (m), alpha (rad); velocity relative to the
blade, u' (m/s), alpha' (rad/s) (eq. 1; in flight, of the blade point below the particle);
effort 0 (none is computed)."""

BLADE_JOINT = 'blade_joint'
"""The joint name in ``blade_state``: the blade turning about +z (a continuous joint of a URDF
of the screw), position the blade angle phi (rad), velocity dphi/dt (rad/s)."""


def to_stamp(t_ns: int, types: Optional[MessageTypes] = None):
    """Return a builtin_interfaces/Time for a time in integer nanoseconds (types: rclpy's)."""
    sec, nanosec = divmod(int(t_ns), 1_000_000_000)
    return (types or rclpy_types()).Time(sec=sec, nanosec=nanosec)


def stamp_ns(stamp) -> int:
    """Return a builtin_interfaces/Time as integer nanoseconds."""
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def clock_message(t_ns: int, types: Optional[MessageTypes] = None):
    """Return the /clock message of simulated time t_ns (ns) (types: rclpy's)."""
    types = types or rclpy_types()
    return types.Clock(clock=to_stamp(t_ns, types))


def pose_message(sample: Sample, header, types: MessageTypes):
    """Return the particle's pose: position (m) and the blade's surface frame there."""
    pose = types.PoseStamped(header=header)
    position = pose.pose.position
    position.x, position.y, position.z = float(sample.x), float(sample.y), float(sample.z)
    q = pose.pose.orientation
    q.x, q.y, q.z, q.w = (float(c) for c in sample.quaternion)
    return pose


def state_messages(sample: Optional[Sample], t_ns: int, frame_id: str,
                   phase: Optional[str] = None, *, params: Params,
                   types: Optional[MessageTypes] = None,
                   topics: Optional[Container[str]] = None) -> Dict[str, object]:
    """
    Return the state topics' messages of one tick, by relative topic name, in publish order.

    Every message of the tick has the stamp t_ns (simulated time, ns) and ``frame_id``.
    ``phase`` replaces the sample's phase (the node's ``error``); with no sample (the core
    failed before any good state) only ``phase`` is there. ``params``, those in force, give
    ``power`` (W) and ``specific_energy`` (J/(kg m)) (design/power.py). ``types``: the
    message classes (default rclpy's). ``topics``, when given, names the topics wanted, and
    no other is built. ``pose`` and ``phase`` are always there: the path keeps every pose,
    and the phase is latched.

    """
    types = types or rclpy_types()
    wanted = _wanted(topics)
    out = {}
    if sample is not None:
        header = types.Header(stamp=to_stamp(t_ns, types), frame_id=frame_id)
        out['pose'] = pose_message(sample, header, types)
        if wanted('velocity'):
            twist = types.TwistStamped(header=header)
            v = twist.twist.linear
            v.x, v.y, v.z = float(sample.vx), float(sample.vy), float(sample.vz)
            out['velocity'] = twist
        if wanted('blade_coordinates'):
            out['blade_coordinates'] = types.JointState(
                header=header, name=list(BLADE_COORDINATES),
                position=[float(sample.u), float(sample.alpha)],
                velocity=[float(sample.u_dot), float(sample.alpha_dot)],
                # Not a measured effort: zeros rather than an empty sequence, which Fast CDR
                # pads at the end of the message in a way rosbags 0.11 refuses to read.
                effort=[0.0, 0.0])
        for name, value in _scalars(sample, params, wanted):
            out[name] = types.Float64(data=value)
        if wanted('cloud'):
            # The particle alone (particles = 1); the node puts its other grains after it.
            out['cloud'] = types.PoseArray(header=header, poses=[types.Pose(
                position=types.Point(x=float(sample.x), y=float(sample.y), z=float(sample.z)))])
    out['phase'] = types.String(data=phase if phase is not None else sample.phase)
    return out


def _wanted(topics: Optional[Container[str]]):
    """Return the test of a topic name: in ``topics``, or any name when topics is None."""
    return (lambda name: True) if topics is None else topics.__contains__


def _scalars(sample: Sample, params: Params, wanted):
    """
    Yield (topic, value) of the Float64 topics wanted, in publish order.

    The values are N, m, m, N, then W and J/(kg m). The power figures are computed only
    when one of them is wanted: they are the costliest part of a tick's messages.

    """
    for name in ('normal_force', 'lift_height', 'axial_advance', 'casing_force'):
        if wanted(name):
            yield name, float(getattr(sample, name))
    if wanted('power') or wanted('specific_energy'):
        figures = sample_figures(sample, params)
        if wanted('power'):
            yield 'power', float(params.particle.mass * figures['blade_power'])
        if wanted('specific_energy'):
            yield 'specific_energy', float(figures['specific_energy'])


def blade_state_message(header, phi: float, omega: float, types: MessageTypes):
    """
    Return the blade's joint state: angle phi (rad) and its rate dphi/dt = -omega (rad/s).

    The blade turns clockwise seen from above (phi = -omega t for a constant omega), so a
    positive omega is a negative joint velocity about +z: position and velocity are the
    joint's own, as robot_state_publisher integrates nothing and a URDF turns by position.

    """
    # effort: zeros rather than an empty sequence (see state_messages' blade_coordinates).
    return types.JointState(header=header, name=[BLADE_JOINT], position=[float(phi)],
                            velocity=[-float(omega)], effort=[0.0])


def tick_messages(t_ns: int, sample: Optional[Sample], phi: float, omega: float, views,
                  params, frame_id: str, phase: Optional[str] = None, clock: bool = True,
                  cloud: Optional[bytes] = None,
                  topics: Optional[Container[str]] = None) -> List[Tuple[str, object]]:
    """
    Return the (topic, message) pairs of one tick, in publish order, every one stamped t_ns.

    ``/clock`` first (when ``clock``), then the state topics (``state_messages``), the blade
    (angle phi, rad, and speed omega, rad/s, at t_ns), then ``path`` and ``markers`` when
    ``views`` (a markers.Views of ``params``) says they are due. ``cloud``, when given, is the
    cloud already serialized (the node's many grains), sent in place of the one-pose message.
    ``topics``, when given, names the relative topics wanted; the others are left out, and
    ``views`` still keeps its path and schedule. Topic names are relative, except /clock.
    The messages are of ``views.types``.

    """
    types = views.types
    wanted = _wanted(topics)
    out = [(CLOCK.name, clock_message(t_ns, types))] if clock else []
    messages = state_messages(sample, t_ns, frame_id, phase, params=params, types=types,
                              topics=topics)
    if cloud is not None and 'cloud' in messages:
        messages['cloud'] = cloud
    if wanted('blade_state'):
        messages['blade_state'] = blade_state_message(
            types.Header(stamp=to_stamp(t_ns, types), frame_id=frame_id), phi, omega, types)
    messages.update(views.messages(t_ns, params, phi, sample, messages.get('pose'),
                                   frame_id, phase))
    out.extend((name, msg) for name, msg in messages.items() if wanted(name))
    return out


def pose_array_cdr(sec: int, nanosec: int, frame_id: str, positions: np.ndarray) -> bytes:
    """
    Return a geometry_msgs/PoseArray serialized as rmw does (CDR, little endian).

    positions: (3, n) m; every orientation is the identity (see PoseArrayEncoder).

    """
    return PoseArrayEncoder(frame_id, positions.shape[1]).encode(sec, nanosec, positions)


class PoseArrayEncoder:
    """
    A geometry_msgs/PoseArray of n poses serialized as rmw does (CDR, little endian).

    Building 999 Pose objects and converting them costs about 5 ms a tick: the node's cloud
    goes out as these bytes. The layout: the encapsulation header, std_msgs/Header (stamp
    int32 sec, uint32 nanosec; frame_id as uint32 length with the NUL, bytes, NUL), then
    uint32 n and n poses of 7 float64 aligned to 8 (the alignment counts from after the
    4-byte encapsulation header). Everything but the stamp and the positions is written
    once, in a buffer kept from call to call.

    """

    def __init__(self, frame_id: str, n: int):
        name = frame_id.encode('utf-8') + b'\0'
        head = struct.pack('<iII', 0, 0, len(name)) + name
        head += b'\0' * (-len(head) % 4) + struct.pack('<I', n)
        if n:
            head += b'\0' * (-len(head) % 8)
        # Message byte k is _raw[4 + k]: the poses (at 4 + 8 j) are aligned float64s.
        self._raw = np.zeros(8 + len(head) + 56 * n, dtype=np.uint8)
        self._raw[4:8] = (0, 1, 0, 0)
        self._raw[8:8 + len(head)] = np.frombuffer(head, dtype=np.uint8)
        self._poses = self._raw[8 + len(head):].view('<f8').reshape(n, 7)
        self._poses[:, 6] = 1.0  # the identity quaternion (0, 0, 0, 1)

    def encode(self, sec: int, nanosec: int, positions: np.ndarray) -> bytes:
        """Return the message with this stamp (s, ns) and positions ((3, n) m) as bytes."""
        struct.pack_into('<iI', self._raw, 8, sec, nanosec)
        self._poses[:, :3] = positions.T
        return self._raw[4:].tobytes()
