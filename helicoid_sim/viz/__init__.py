"""
Pictures and the paper report: matplotlib (headless Agg) over helicoid_sim.core.

plotting is the only module of the package that imports matplotlib.

"""
