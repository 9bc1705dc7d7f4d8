"""
Launch sim_node with a params file and, with rviz:=true, RViz with the shipped config.

    ros2 launch helicoid_sim helicoid_sim.launch.py
    ros2 launch helicoid_sim helicoid_sim.launch.py params_file:=/path/open.yaml rviz:=true \
        namespace:=conveyor1

Arguments: ``params_file`` (default: the installed config/closed.yaml), ``rviz`` (true or
false, default false), ``namespace`` (default none). RViz starts only when asked for, and
only if rviz2 is installed: a base install or a robot has none, and a launch that fails on
a missing package after it started the node would leave the node behind. Without rviz2 one
line says so and the node runs alone. The params file is read here and its values handed to
the node, so that its ``helicoid_sim:`` section applies in any namespace (rcl would match it
to /helicoid_sim only); RViz's config names /markers, /path and /pose, which are remapped
into the namespace.

"""

import os

from ament_index_python.packages import (get_package_prefix, get_package_share_directory,
                                         PackageNotFoundError)
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, LogInfo, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

PACKAGE = 'helicoid_sim'
EXECUTABLE = 'sim_node'
DEFAULT_PARAMS = ('config', 'closed.yaml')
RVIZ = 'rviz2'  # the package and its executable
RVIZ_CONFIG = ('rviz', 'helicoid_sim.rviz')
RVIZ_TOPICS = ('markers', 'path', 'pose')  # the topics rviz/helicoid_sim.rviz displays
NO_RVIZ = ('rviz:=true, but rviz2 is not installed (on Jazzy: apt install ros-jazzy-rviz2); '
           'sim_node runs without RViz')


def rviz_installed() -> bool:
    """Tell whether rviz2's executable is installed where launch_ros's Node looks for it."""
    try:
        prefix = get_package_prefix(RVIZ)
    except PackageNotFoundError:
        return False
    return os.access(os.path.join(prefix, 'lib', RVIZ, RVIZ), os.X_OK)


def _rviz(namespace):
    """Return RViz with the shipped config, its topics remapped into namespace."""
    prefix = f'/{namespace}' if namespace else ''
    config = os.path.join(get_package_share_directory(PACKAGE), *RVIZ_CONFIG)
    return Node(package=RVIZ, executable=RVIZ, name=RVIZ, arguments=['-d', config],
                remappings=[(f'/{t}', f'{prefix}/{t}') for t in RVIZ_TOPICS])


def _nodes(context):
    """Return sim_node, its parameters read from the params file, and RViz if asked for."""
    from helicoid_sim.parameters.files import load_params_file, NODE_NAME
    path = LaunchConfiguration('params_file').perform(context)
    namespace = LaunchConfiguration('namespace').perform(context).strip('/')
    # The file is read before any process starts: a bad one fails the launch with no node.
    parameters = [load_params_file(path, NODE_NAME)]
    actions = [Node(package=PACKAGE, executable=EXECUTABLE, name=NODE_NAME,
                    namespace=namespace, parameters=parameters, output='screen')]
    if LaunchConfiguration('rviz').perform(context) == 'true':
        actions.append(_rviz(namespace) if rviz_installed() else LogInfo(msg=NO_RVIZ))
    return actions


def generate_launch_description():
    """Return the launch description: the three arguments, then the nodes."""
    share = get_package_share_directory(PACKAGE)
    return LaunchDescription([
        DeclareLaunchArgument(
            'params_file', default_value=os.path.join(share, *DEFAULT_PARAMS),
            description='params file of sim_node (helicoid_sim: or /**: ros__parameters:)'),
        DeclareLaunchArgument(
            'rviz', default_value='false', choices=['true', 'false'],
            description='also start RViz with the shipped display config, if rviz2 is '
                        'installed'),
        DeclareLaunchArgument(
            'namespace', default_value='',
            description='namespace of the node and its topics, e.g. conveyor1'),
        OpaqueFunction(function=_nodes),
    ])
