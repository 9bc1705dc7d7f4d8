"""Build the ament_python package helicoid_sim (run by ``colcon build``)."""

from glob import glob

from setuptools import setup

package_name = 'helicoid_sim'

setup(
    name=package_name,
    version='0.1.0',
    # The layers: core (physics, no ROS), ros (the node), viz (figures), cli (on top).
    packages=[package_name] + [f'{package_name}.{layer}'
                               for layer in ('core', 'ros', 'viz', 'cli')],
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', sorted(glob('config/*.yaml'))),
        ('share/' + package_name + '/rviz', sorted(glob('rviz/*.rviz'))),
    ],
    # sim_node and record: scripts that set their signal handlers first (startup_signals.py).
    scripts=['scripts/sim_node', 'scripts/record'],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='helicoid_sim maintainers',
    maintainer_email='helicoid-sim@example.org',
    description='A particle on a rotating vertical helicoid: physics core, CLI and ROS 2 node.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'helicoid-sim = helicoid_sim.cli:main',
        ],
    },
)
