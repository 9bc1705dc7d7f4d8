"""
The ROS-free physics core of helicoid_sim: a particle on a rotating vertical helicoid.

Imports numpy and scipy only (never rclpy or matplotlib). The batch engine (batch.py, not
imported here) loads its compiled kernel (_kernel.py, numba) on first use.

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
