"""
The ROS-free physics core of helicoid_sim: a particle on a rotating vertical helicoid.

Imports numpy, scipy and numba (never rclpy or matplotlib). One compiled engine
(engine.py; a member's rows in layout.py) has two front ends: the Simulator (one particle)
and batch.Batch (many; not imported here). The first run after an install compiles the
engine and caches it next to the modules; later starts load the cache.

"""

from . import casing, steady
from .params import (Blade, Bulk, ParameterError, PARAMETERS, ParameterSpec, Params, Particle,
                     Start)
from .results import (CSV_COLUMNS, Event, EVENT_TYPES, MOVING_PHASES, Sample,
                      TERMINAL_PHASES, Trajectory)
from .simulator import Simulator

__all__ = [
    'Blade', 'Bulk', 'CSV_COLUMNS', 'Event', 'EVENT_TYPES', 'MOVING_PHASES', 'PARAMETERS',
    'ParameterError', 'ParameterSpec', 'Params', 'Particle', 'Sample', 'Simulator', 'Start',
    'TERMINAL_PHASES', 'Trajectory', 'casing', 'steady',
]
