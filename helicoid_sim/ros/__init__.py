"""
The ROS 2 layer: the node, its topics and QoS, messages, markers, bags and the recorder.

Built on helicoid_sim.core only. Importing this package loads nothing of rclpy: the modules
that need it (sim_node, record, markers, messages, spinning) import it themselves, so the
ROS-free ones (params_file, node_params, topics, realtime, and bag reading) serve the CLI
without ROS.

"""
