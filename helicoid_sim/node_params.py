"""
The parameters of the ROS node itself, beside the core's PARAMETERS: one table, no rclpy.

sim_node declares them; the offline CLI accepts and ignores them, so that one params file
configures both.

"""

from .core.params import ParameterSpec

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
)
"""The parameters of the node itself."""

READ_ONLY = frozenset(('rate_hz', 'frame_id', 'publish_clock', 'particles'))
"""Node parameters fixed at start-up (``--ros-args -p`` or a params file)."""

STANDARD_ROS_PARAMETERS = {
    'use_sim_time': 'standard ROS parameter: take time from /clock',
    'start_type_description_service': 'standard ROS parameter of every Jazzy node',
}
"""Parameters every rclpy node has, which a params file may set."""
