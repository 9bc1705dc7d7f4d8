<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>helicoid_sim</name>
  <version>0.2.0</version>
  <description>
    A particle sliding on the blade of a rotating vertical straight helicoid (a screw conveyor):
    a hybrid physics core (sliding, stuck, flight), an offline CLI, and a ROS 2 node that
    publishes the live simulation and is switched through parameters.
  </description>
  <maintainer email="helicoid-sim@example.org">helicoid_sim maintainers</maintainer>
  <license>Apache-2.0</license>

  <!-- The keys of ros/rosdistro (a ROS package's key is its name; python3-* and the *-pip
       keys are in rosdep/python.yaml). test/package/test_package.py checks that every
       import of the package, its launch file, its scripts and its tests has its key here. -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <!-- launch/helicoid_sim.launch.py. No rviz2: the launch starts RViz only with rviz:=true,
       and then only if rviz2 is installed (a desktop install has it, a base install not). -->
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <!-- rosbags (record, simulate - -bag) is not packaged by Ubuntu: this key pip-installs it. -->
  <exec_depend>python3-rosbags-pip</exec_depend>
  <!-- Optional, with no rosdep key: dask and distributed (sweep - -scheduler, and
       test/cli/test_sweep_dask.py), pyarrow (sweep - -parquet). pip-install them to use them;
       the tests that need them skip without them. -->

  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-catkin-pkg</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-pytest-timeout</test_depend>
  <test_depend>python3-pytest-xdist</test_depend>
  <test_depend>python3-sympy</test_depend>
  <!-- mcap and mcap_ros2 (the bags read independently of rosbags): this key pip-installs
       mcap-ros2-support, which brings mcap. -->
  <test_depend>mcap-ros2-support</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
