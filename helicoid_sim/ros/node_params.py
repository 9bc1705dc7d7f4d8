"""
The parameters of the ROS node itself, beside the core's PARAMETERS: one table, no rclpy.

sim_node declares them; the offline CLI accepts and ignores them, so that one params file
configures both.

"""

import re

from ..core.params import ParameterError, ParameterSpec

NODE_NAME = 'helicoid_sim'
"""The node's name: its parameter services and its params-file section."""

ON_END_CHOICES = ('hold', 'restart')

NODE_PARAMETERS = (
    ParameterSpec('rate_hz', float, 100.0,
                  'rate of the simulation timer; every topic is published once per tick',
                  'Hz', 1.0, 10000.0),
    ParameterSpec('real_time_factor', float, 1.0,
                  'simulated seconds per wall-clock second; 0 stands time still',
                  '', 0.0, 100.0, live=True),
    ParameterSpec('frame_id', str, 'world',
                  "frame_id of every published message (set RViz's Fixed Frame to it)"),
    ParameterSpec('on_end', str, 'hold',
                  'when a terminal event ends the run: hold keeps publishing the final '
                  'state; restart starts the particle again from its start',
                  live=True, choices=ON_END_CHOICES),
    ParameterSpec('particles', int, 1,
                  'number of grains: particle 0 is the one of the single-particle topics, '
                  'all of them are on cloud; the others are fed at the inner edge at random '
                  'start angles and fed again when their run ends', '', 1, 100000),
    ParameterSpec('publish_clock', bool, True,
                  'publish the simulated time on /clock (rosgraph_msgs/Clock), as simulators '
                  'do; give other nodes use_sim_time:=true to follow it'),
    ParameterSpec('path_length', int, 500,
                  'most poses in the path topic (nav_msgs/Path): the recent trajectory',
                  'poses', 1, 100000, live=True),
    ParameterSpec('path_rate_hz', float, 10.0,
                  'how often path is published, per simulated second (every state joins it)',
                  'Hz', 0.1, 1000.0, live=True),
    ParameterSpec('markers_rate_hz', float, 1.0,
                  'how often markers (RViz: blade mesh, casing, shaft or hole, particle) is '
                  'published, per simulated second; also at once when the blade changes',
                  'Hz', 0.1, 100.0, live=True),
    ParameterSpec('blade_turns', float, 2.0,
                  'turns of the blade drawn in markers, centred on the start angle',
                  'turns', 0.25, 10.0, live=True),
)
"""The parameters of the node itself."""

READ_ONLY = frozenset(('rate_hz', 'frame_id', 'publish_clock', 'particles'))
"""Node parameters fixed at start-up (``--ros-args -p`` or a params file)."""

STANDARD_ROS_PARAMETERS = {
    'use_sim_time': 'standard ROS parameter: take time from /clock',
    'start_type_description_service': 'standard ROS parameter of every Jazzy node',
}
"""Parameters every rclpy node has, which a params file may set."""

NODE_DEFAULTS = {spec.name: spec.default for spec in NODE_PARAMETERS}
"""The node parameters' defaults, by name."""

_FRAME_ID = re.compile(r'[A-Za-z0-9_]+(/[A-Za-z0-9_]+)*')


def check_frame_id(frame_id: str) -> None:
    """
    Raise ParameterError unless frame_id is a frame name tf2 and RViz take.

    Name tokens of letters, digits and ``_`` joined by single ``/``, without the leading
    ``/`` that tf2 strips (and warns about): an empty frame_id would send every message with
    no frame, which RViz drops.

    """
    if not isinstance(frame_id, str) or _FRAME_ID.fullmatch(frame_id) is None:
        raise ParameterError(f'frame_id must be a frame name (letters, digits and _, joined by '
                             f"single '/', no leading '/'), got {frame_id!r}")
