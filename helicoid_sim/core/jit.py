"""
The compiler's settings, and the core's equations made callable from compiled code.

The engine is numba code. It calls the equations of dynamics.py, casing.py and geometry.py
themselves (registered here as jitable, not copied), on a ``BladeRow``: what those functions
read of a blade (r, p, outer_radius), built from a member's parameter row.

numba's cache (``cache=True``, in __pycache__ next to the modules) is keyed on the file of
each compiled entry point, not on the files it calls: after editing a module below, remove
the ``*.nbi``/``*.nbc`` files (a fresh install has none).

"""

from collections import namedtuple
import os

# OpenMP (numba's threading layer here) spins its idle threads at each loop's end by
# default: on a shared machine they took the cores from the working ones (2 threads were
# twice the CPU time of 1, and slower). Read when the threading layer loads, at the first
# parallel call.
os.environ.setdefault('OMP_WAIT_POLICY', 'PASSIVE')

import numba  # noqa: E402, I100
from numba.extending import register_jitable  # noqa: E402

from . import casing, dynamics, geometry  # noqa: E402

# No checks for division by zero (IEEE results, as numpy gives); no fast-math: the sums keep
# the order of scipy's DOP853, whose step sizes the tests compare to.
OPTIONS = {'error_model': 'numpy'}

_EQUATIONS = (
    (dynamics, ('relative_speed', 'normal_force_per_mass', 'free_acceleration', 'metric_norm',
                'sliding_rhs', 'holding_force_per_mass', 'sticks')),
    (casing, ('edge_terms', 'normal_denominator', 'painleve_margin', '_denominator',
              '_casing_terms', 'contact_forces', 'edge_rhs', 'holding_forces', 'carried',
              'slip_sign', 'wall_rhs', 'entry_alpha_dot', 'entry_energy_lost')),
    (geometry, ('absolute_position', 'absolute_velocity', 'unit_normal',
                'generatrix_direction', 'blade_coordinates', 'blade_rates', 'blade_velocity')),
)
for _module, _names in _EQUATIONS:
    for _name in _names:
        register_jitable(**OPTIONS)(getattr(_module, _name))

BladeRow = namedtuple('BladeRow', 'r p outer_radius')


def jitable(func):
    """Return func compiled into the entry points that call it (and inlined there)."""
    return register_jitable(**OPTIONS)(func)


def entry(func):
    """Return func compiled (and cached) as an entry point called from Python."""
    return numba.njit(cache=True, **OPTIONS)(func)


def parallel_entry(func):
    """Return func compiled (and cached) with its prange loop run on every core."""
    return numba.njit(cache=True, parallel=True, **OPTIONS)(func)
