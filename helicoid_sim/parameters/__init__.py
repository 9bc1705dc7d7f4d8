"""
The parameters of helicoid_sim: one table, and the readers of params files and overrides.

table.py holds every parameter the core, the node and the CLI know. files.py reads params
files and ``name:=value`` overrides as rcl types them, checked against the table. This layer
sits below the core: it imports the standard library and PyYAML, nothing of helicoid_sim's
other layers and never rclpy.

"""
