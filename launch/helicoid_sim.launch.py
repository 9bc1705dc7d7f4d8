"""
Launch sim_node with a params file and, unless rviz:=false, RViz with the shipped config.

    ros2 launch helicoid_sim helicoid_sim.launch.py
    ros2 launch helicoid_sim helicoid_sim.launch.py params_file:=/path/open.yaml rviz:=false \
        namespace:=conveyor1

Arguments: ``params_file`` (default: the installed config/closed.yaml), ``rviz`` (true or
false), ``namespace`` (default none). The params file is read here and its values handed to
the node, so that its ``helicoid_sim:`` section applies in any namespace (rcl would match it
to /helicoid_sim only); RViz's config names /markers, /path and /pose, which are remapped
into the namespace.

"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

PACKAGE = 'helicoid_sim'
EXECUTABLE = 'sim_node'
NODE_NAME = 'helicoid_sim'
DEFAULT_PARAMS = ('config', 'closed.yaml')
RVIZ_CONFIG = ('rviz', 'helicoid_sim.rviz')
RVIZ_TOPICS = ('markers', 'path', 'pose')  # the topics rviz/helicoid_sim.rviz displays


def _nodes(context):
    """Return sim_node, its parameters read from the params file, and RViz if rviz."""
    from helicoid_sim.ros.params_file import load_params_file
    share = get_package_share_directory(PACKAGE)
    path = LaunchConfiguration('params_file').perform(context)
    namespace = LaunchConfiguration('namespace').perform(context).strip('/')
    nodes = [Node(package=PACKAGE, executable=EXECUTABLE, name=NODE_NAME, namespace=namespace,
                  parameters=[load_params_file(path, NODE_NAME)], output='screen')]
    if LaunchConfiguration('rviz').perform(context) == 'true':
        prefix = f'/{namespace}' if namespace else ''
        nodes.append(Node(package='rviz2', executable='rviz2', name='rviz2',
                          arguments=['-d', os.path.join(share, *RVIZ_CONFIG)],
                          remappings=[(f'/{t}', f'{prefix}/{t}') for t in RVIZ_TOPICS]))
    return nodes


def generate_launch_description():
    """Return the launch description: the three arguments, then the nodes."""
    share = get_package_share_directory(PACKAGE)
    return LaunchDescription([
        DeclareLaunchArgument(
            'params_file', default_value=os.path.join(share, *DEFAULT_PARAMS),
            description='params file of sim_node (helicoid_sim: or /**: ros__parameters:)'),
        DeclareLaunchArgument(
            'rviz', default_value='true', choices=['true', 'false'],
            description='start RViz with the shipped display config'),
        DeclareLaunchArgument(
            'namespace', default_value='',
            description='namespace of the node and its topics, e.g. conveyor1'),
        OpaqueFunction(function=_nodes),
    ])
