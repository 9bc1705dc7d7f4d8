"""
The one conversion of a core Sample to the node's state messages, shared by every writer.

The live node publishes these, ``record``'s offline twin and ``helicoid-sim simulate --bag``
write them to a bag: the same messages for the same Sample, stamped with the simulated time.

"""

import struct
from typing import Dict, Optional

from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, Pose, PoseArray, PoseStamped, TwistStamped
from helicoid_sim.core import Params, Sample
from helicoid_sim.core.power import sample_figures
import numpy as np
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, Header, String


BLADE_COORDINATES = ('u', 'alpha')
"""The names in ``blade_coordinates``: position u (m), alpha (rad); velocity relative to the
blade, u' (m/s), alpha' (rad/s) (eq. 1; in flight, of the blade point below the particle);
effort 0 (none is computed)."""


def to_stamp(t_ns: int) -> Time:
    """Return a builtin_interfaces/Time for a time in integer nanoseconds."""
    sec, nanosec = divmod(int(t_ns), 1_000_000_000)
    return Time(sec=sec, nanosec=nanosec)


def stamp_ns(stamp: Time) -> int:
    """Return a builtin_interfaces/Time as integer nanoseconds."""
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def clock_message(t_ns: int) -> Clock:
    """Return the /clock message of simulated time t_ns (ns)."""
    return Clock(clock=to_stamp(t_ns))


def pose_message(sample: Sample, header: Header) -> PoseStamped:
    """Return the particle's pose: position (m) and the blade's surface frame there."""
    pose = PoseStamped(header=header)
    position = pose.pose.position
    position.x, position.y, position.z = float(sample.x), float(sample.y), float(sample.z)
    q = pose.pose.orientation
    q.x, q.y, q.z, q.w = (float(c) for c in sample.quaternion)
    return pose


def state_messages(sample: Optional[Sample], t_ns: int, frame_id: str,
                   phase: Optional[str] = None, *, params: Params) -> Dict[str, object]:
    """
    Return the state topics' messages of one tick, by relative topic name, in publish order.

    Every message of the tick has the stamp t_ns (simulated time, ns) and ``frame_id``.
    ``phase`` replaces the sample's phase (the node's ``error``); with no sample (the core
    failed before any good state) only ``phase`` is there. ``params``, those in force, give
    ``power`` (W) and ``specific_energy`` (J/(kg m)) (core/power.py).

    """
    out = {}
    if sample is not None:
        header = Header(stamp=to_stamp(t_ns), frame_id=frame_id)
        out['pose'] = pose_message(sample, header)
        twist = TwistStamped(header=header)
        v = twist.twist.linear
        v.x, v.y, v.z = float(sample.vx), float(sample.vy), float(sample.vz)
        out['velocity'] = twist
        out['blade_coordinates'] = JointState(
            header=header, name=list(BLADE_COORDINATES),
            position=[float(sample.u), float(sample.alpha)],
            velocity=[float(sample.u_dot), float(sample.alpha_dot)],
            # Not a measured effort: zeros rather than an empty sequence, which Fast CDR pads
            # at the end of the message in a way rosbags 0.11 refuses to read.
            effort=[0.0, 0.0])
        out['normal_force'] = Float64(data=float(sample.normal_force))
        out['lift_height'] = Float64(data=float(sample.lift_height))
        out['casing_force'] = Float64(data=float(sample.casing_force))
        figures = sample_figures(sample, params)
        out['power'] = Float64(data=params.particle.mass * figures['blade_power'])
        out['specific_energy'] = Float64(data=figures['specific_energy'])
        # The particle alone (particles = 1); the node puts its other grains after it.
        out['cloud'] = PoseArray(header=header, poses=[Pose(position=Point(
            x=float(sample.x), y=float(sample.y), z=float(sample.z)))])
    out['phase'] = String(data=phase if phase is not None else sample.phase)
    return out


_IDENTITY = (0.0, 0.0, 0.0, 1.0)


def pose_array_cdr(sec: int, nanosec: int, frame_id: str, positions: np.ndarray) -> bytes:
    """
    Return a geometry_msgs/PoseArray serialized as rmw does (CDR, little endian).

    Building 999 Pose objects and converting them costs about 5 ms a tick, this encoding
    0.05 ms: the node's cloud goes out as these bytes.

    positions: (3, n) m; every orientation is the identity. The layout: the encapsulation
    header, std_msgs/Header (stamp int32 sec, uint32 nanosec; frame_id as uint32 length with
    the NUL, bytes, NUL), then uint32 n and n poses of 7 float64 aligned to 8 (the alignment
    counts from after the 4-byte encapsulation header).

    """
    name = frame_id.encode('utf-8') + b'\0'
    body = struct.pack('<iII', sec, nanosec, len(name)) + name
    body += b'\0' * (-len(body) % 4)
    n = positions.shape[1]
    body += struct.pack('<I', n)
    if n:
        body += b'\0' * (-len(body) % 8)
    poses = np.empty((n, 7))
    poses[:, :3] = positions.T
    poses[:, 3:] = _IDENTITY
    return b'\0\1\0\0' + body + poses.astype('<f8').tobytes()
