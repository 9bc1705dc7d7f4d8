"""
What a conveyor designer asks of the physics core: numpy and scipy over helicoid_sim.core.

steady (the closed-form steady state at the casing and the critical speeds), power (power
per unit mass along a trajectory), work (the work of a run and its energy balance), design
(the design figures and the blade speed that meets a target), fit (friction fitted to
measurements) and batch (the steady state and design figures of many members at once).
This layer imports the core, never the reverse, and no ROS.

"""
