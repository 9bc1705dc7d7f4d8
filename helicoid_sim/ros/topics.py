"""
The node's topics in one table: name, message type, QoS kind and meaning.

The node creates its publishers from it, and whatever records or replays the node's output
(a recorder, an offline bag writer, the README) reads the same table. Names are relative, as
in turtlesim, so a namespace or a remapping moves them all. No rclpy here; message classes
are imported on demand by ``message_class``.

QoS kinds: ``state``, a stream of states: reliable, keep last 10, volatile; ``latched``,
what a late subscriber needs once (the markers): reliable, keep last 1, transient local.

"""

from dataclasses import dataclass
from importlib import import_module

STATE = 'state'
LATCHED = 'latched'
QOS_KINDS = (STATE, LATCHED)


@dataclass(frozen=True)
class Topic:
    """One published topic: relative name, ROS type name (pkg/msg/Type), QoS kind, meaning."""

    name: str
    type: str  # noqa: A003 (the ROS message type, as rosbag2 writes it)
    qos: str
    description: str


TOPICS = (
    Topic('pose', 'geometry_msgs/msg/PoseStamped', STATE,
          'position (m) and the blade surface frame at the particle (x along the '
          'generatrix, z along the normal)'),
    Topic('velocity', 'geometry_msgs/msg/TwistStamped', STATE,
          'absolute velocity, m/s (linear only)'),
    Topic('normal_force', 'std_msgs/msg/Float64', STATE,
          'normal reaction N of the blade, N (0 in flight)'),
    Topic('lift_height', 'std_msgs/msg/Float64', STATE,
          'z - z0 from the start point, m'),
    Topic('phase', 'std_msgs/msg/String', STATE,
          'the phase: a contact phase while moving, or the terminal phase that ended the run'),
    Topic('casing_force', 'std_msgs/msg/Float64', STATE,
          'normal reaction N2 of the casing, N, radially inward (0 off the casing)'),
    Topic('power', 'std_msgs/msg/Float64', STATE,
          'power the blade gives the particle, W: its contact force dotted with the blade '
          "point's velocity (core/power.py; 0 off the blade)"),
    Topic('specific_energy', 'std_msgs/msg/Float64', STATE,
          "the blade's power per unit mass and lift speed, J/(kg m); NaN while the particle "
          'does not rise'),
    Topic('blade_coordinates', 'sensor_msgs/msg/JointState', STATE,
          'the blade coordinates of eq. (1): position u (m), alpha (rad); velocity du/dt, '
          'dalpha/dt relative to the blade (m/s, rad/s); effort 0'),
    Topic('path', 'nav_msgs/msg/Path', STATE,
          'the last path_length poses, every 1 / path_rate_hz simulated seconds'),
    Topic('markers', 'visualization_msgs/msg/MarkerArray', LATCHED,
          'RViz: the blade mesh turned to its angle, the casing, the shaft or hole, the '
          'particle; every 1 / markers_rate_hz simulated seconds and when the blade changes'),
    Topic('cloud', 'geometry_msgs/msg/PoseArray', STATE,
          'positions (m) of all `particles` grains, particle 0 first (orientation identity)'),
)

BY_NAME = {topic.name: topic for topic in TOPICS}

CLOCK = Topic('/clock', 'rosgraph_msgs/msg/Clock', STATE,
              'the simulated time of each tick, published first (when publish_clock)')
"""The node's one absolute topic, which it publishes only with publish_clock."""


def message_class(type_name: str):
    """Return the message class of a ROS type name such as 'std_msgs/msg/Float64'."""
    package, kind, name = type_name.split('/')
    return getattr(import_module(f'{package}.{kind}'), name)
