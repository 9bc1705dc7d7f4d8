"""
The ROS 2 layer: the node, its topics and QoS, messages, markers, bags and the recorder.

Built on helicoid_sim.core and helicoid_sim.parameters (the parameter table, params files).
Importing this package loads nothing of rclpy: the modules that need it (sim_node,
rclpy_parameters, record, spinning) import it themselves, and messages and markers build
rclpy's messages only when given no other classes (msgtypes.py), so the ROS-free ones
(topics, realtime, live_run, and bag writing and reading with rosbags) serve the CLI without ROS.

"""
