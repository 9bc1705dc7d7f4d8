"""
The message classes that the node's messages are built from: rclpy's, or rosbags' without ROS.

messages.py and markers.py map the model's state to message fields once, through a
``MessageTypes`` (``types.PoseStamped(header=...)``, ``types.serialize(msg)``). The live node
builds rclpy's messages with ``rclpy_types``. ``helicoid-sim simulate --bag`` builds rosbags'
Jazzy messages with ``rosbags_types``, which needs no ROS. rosbags' CDR serializer gives the
same bytes as rclpy's for every topic type the node publishes (test/ros/test_bag.py).

"""

from functools import lru_cache
from typing import Callable, Dict

import numpy as np

USED = ('builtin_interfaces/msg/Time', 'geometry_msgs/msg/Point', 'geometry_msgs/msg/Pose',
        'geometry_msgs/msg/PoseArray', 'geometry_msgs/msg/PoseStamped',
        'geometry_msgs/msg/TwistStamped', 'nav_msgs/msg/Path', 'rosgraph_msgs/msg/Clock',
        'sensor_msgs/msg/JointState', 'std_msgs/msg/ColorRGBA', 'std_msgs/msg/Float64',
        'std_msgs/msg/Header', 'std_msgs/msg/String', 'visualization_msgs/msg/Marker',
        'visualization_msgs/msg/MarkerArray')
"""The ROS types that messages.py and markers.py build, by full name."""


class MessageTypes:
    """
    The classes of USED by short name (``types.Header``), and the CDR serializer for them.

    ``serialize(msg)`` returns a message's CDR bytes (little endian, as rmw writes them).

    """

    def __init__(self, classes: Dict[str, Callable], serialize: Callable[[object], bytes]):
        self.__dict__.update(classes)  # plain attributes: as fast as a module's names
        self.serialize = serialize


def _short(type_name: str) -> str:
    return type_name.rsplit('/', 1)[-1]


@lru_cache(maxsize=None)
def rclpy_types() -> MessageTypes:
    """Return rclpy's message classes and serializer (needs a sourced ROS 2)."""
    from helicoid_sim.ros.topics import message_class
    from rclpy.serialization import serialize_message
    return MessageTypes({_short(name): message_class(name) for name in USED},
                        serialize_message)


@lru_cache(maxsize=None)
def rosbags_types() -> MessageTypes:
    """Return rosbags' Jazzy message classes and CDR serializer (needs only rosbags)."""
    from rosbags.typesys import get_typestore, Stores
    store = get_typestore(Stores.ROS2_JAZZY)

    def serialize(msg) -> bytes:
        return bytes(store.serialize_cdr(msg, msg.__msgtype__))

    return MessageTypes({_short(name): _defaulted(store, name) for name in USED}, serialize)


class _Defaulted:
    """
    A rosbags message class called as rclpy's: fields not given take ROS defaults.

    rosbags' classes are dataclasses that want every field, with numpy arrays for sequences
    of numbers. Called with some fields, this fills the others as rclpy does (0, '', an
    empty sequence, a default nested message, or the .msg file's default in MSG_DEFAULTS)
    and turns lists of numbers into arrays. Its other attributes are the class's, so the
    constants (``Marker.ADD``) are there.

    """

    def __init__(self, store, type_name: str):
        self._store, self._class = store, store.types[type_name]
        self._fields = store.fielddefs[type_name][1]
        self._given = MSG_DEFAULTS.get(type_name, {})

    def __getattr__(self, name: str):
        return getattr(self.__dict__['_class'], name)

    def __call__(self, **values):
        """Return a message with these field values and the defaults for the rest."""
        for name, desc in self._fields:
            if name not in values:
                values[name] = self._given.get(name, _default(self._store, desc))
            elif _number_dtype(desc) is not None:
                values[name] = np.asarray(values[name], dtype=_number_dtype(desc))
        return self._class(**values)


MSG_DEFAULTS = {'geometry_msgs/msg/Quaternion': {'w': 1.0}}
"""The defaults that the .msg files of USED (and the types in them) give, which rosbags' type
store does not hold: Quaternion.msg has ``float64 w 1``, the identity."""


@lru_cache(maxsize=None)
def _defaulted(store, type_name: str) -> _Defaulted:
    return _Defaulted(store, type_name)


_BASE, _NAME, _ARRAY, _SEQUENCE = 1, 2, 3, 4  # rosbags.interfaces.Nodetype
_DTYPES = {'bool': np.bool_, 'byte': np.uint8, 'char': np.uint8, 'float32': np.float32,
           'float64': np.float64, 'int8': np.int8, 'int16': np.int16, 'int32': np.int32,
           'int64': np.int64, 'uint8': np.uint8, 'uint16': np.uint16, 'uint32': np.uint32,
           'uint64': np.uint64}


def _number_dtype(desc):
    """Return the dtype of an array or sequence of numbers (desc: a rosbags field), or None."""
    if desc[0] in (_ARRAY, _SEQUENCE) and desc[1][0][0] == _BASE:
        return _DTYPES.get(desc[1][0][1][0])
    return None


def _default(store, desc):
    """Return ROS's default value of a field described as rosbags does (Nodetype, details)."""
    kind, detail = desc
    if kind == _BASE:
        name = detail[0]
        return '' if 'string' in name else _DTYPES[name](0).item()
    if kind == _NAME:
        return _defaulted(store, detail)()
    dtype = _number_dtype(desc)
    length = detail[1] if kind == _ARRAY else 0
    if dtype is not None:
        return np.zeros(length, dtype=dtype)
    return [_default(store, detail[0]) for _ in range(length)]
