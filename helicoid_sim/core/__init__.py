"""
The ROS-free physics core of helicoid_sim: a particle on a rotating vertical helicoid.

Imports numpy, scipy and numba (never rclpy or matplotlib). One compiled engine
(engine.py; a member's rows in layout.py) has two front ends: the Simulator (one particle)
and batch.Batch (many; not imported here). An install step (``colcon build``, ``make
build``) compiles the engine into numba's cache next to the modules; a first use without
that cache compiles it, and says so first in one line (jit.ready).

"""

from importlib import import_module

from .params import (Blade, Bulk, ParameterError, PARAMETERS, ParameterSpec, Params, Particle,
                     Start)
from .results import (CSV_COLUMNS, Event, EVENT_TYPES, MOVING_PHASES, Sample,
                      TERMINAL_PHASES, Trajectory)

__all__ = [
    'Blade', 'Bulk', 'CSV_COLUMNS', 'Event', 'EVENT_TYPES', 'MOVING_PHASES', 'PARAMETERS',
    'ParameterError', 'ParameterSpec', 'Params', 'Particle', 'Sample', 'Simulator', 'Start',
    'TERMINAL_PHASES', 'Trajectory', 'casing',
]

# What needs the engine (numba and scipy.integrate: 0.5 s to import, measured 2026-12-15)
# is imported on first use (PEP 562), so that a command refusing its input, or anything
# needing only the parameters, starts without them: name -> (module, attribute or None).
_ON_FIRST_USE = {'Simulator': ('one_particle', 'Simulator'), 'casing': ('casing', None)}


def __getattr__(name):
    """
    Return Simulator or casing, importing its module on first use.

    Raises AttributeError for any other name, as a module does.

    """
    if name not in _ON_FIRST_USE:
        raise AttributeError(f'module {__name__!r} has no attribute {name!r}')
    module, attribute = _ON_FIRST_USE[name]
    value = import_module(f'.{module}', __name__)
    return value if attribute is None else getattr(value, attribute)
