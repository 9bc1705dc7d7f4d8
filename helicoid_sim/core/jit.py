"""
The compiler's settings, and the core's equations made callable from compiled code.

The engine (numba) calls the functions of dynamics.py, casing.py, geometry.py and ramp.py,
on a ``BladeRow`` (r, p, outer_radius). numba's cache (in __pycache__) is keyed on the file of
each entry point, not of what it calls: after editing the core, remove the ``*.nbi``/``*.nbc``.

"""

from collections import namedtuple
import inspect
import os

# OpenMP (numba's threading layer here) spins its idle threads at each loop's end by
# default: on a shared machine they took the cores from the working ones (2 threads were
# twice the CPU time of 1, and slower). Read when the threading layer loads, at the first
# parallel call.
os.environ.setdefault('OMP_WAIT_POLICY', 'PASSIVE')

import numba  # noqa: E402, I100
from numba.extending import register_jitable  # noqa: E402

from . import casing, dynamics, geometry, ramp  # noqa: E402

# No checks for division by zero (IEEE results, as numpy gives). Of fast-math only 'contract':
# a * b + c in one fused multiply-add (one rounding, not two; 10 % of the engine's time). No
# reordering: the sums keep the order of scipy's DOP853, whose steps the tests compare to.
OPTIONS = {'error_model': 'numpy', 'fastmath': {'contract'}}
# The entry points run without numba's runtime (NRT): it counts references to every array
# passed between the compiled functions, two atomic operations a call that it cannot prove
# redundant, and that took 22 of the 31 ns of a right-hand side in the engine. Without it the
# compiled code allocates nothing: its callers pass its work arrays (engine.work).
# `_nrt` is numba's own flag, not documented API: numba is pinned (requirements.txt), and a
# numba that drops it fails at the first compile (make build), not later.
ENTRY_OPTIONS = {'cache': True, '_nrt': False, **OPTIONS}

# Every function of theirs (compiled when called).
for _module in (casing, dynamics, geometry, ramp):
    for _func in list(vars(_module).values()):
        if inspect.isfunction(_func) and _func.__module__ == _module.__name__:
            register_jitable(**OPTIONS)(_func)

BladeRow = namedtuple('BladeRow', 'r p outer_radius')


def jitable(func):
    """Return func compiled into the entry points that call it (and inlined there)."""
    return register_jitable(**OPTIONS)(func)


@jitable
def copy(dst, src):
    """Copy the 1-d array src into dst (an array assignment would need the runtime, NRT)."""
    for i in range(src.size):
        dst[i] = src[i]


def entry(func):
    """Return func compiled (and cached) as an entry point called from Python."""
    return numba.njit(**ENTRY_OPTIONS)(func)


def parallel_entry(func):
    """Return func compiled (and cached) with its prange loop run on every core."""
    return numba.njit(parallel=True, **ENTRY_OPTIONS)(func)
