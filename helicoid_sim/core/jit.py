"""
The compiler's settings, the core's equations made callable from compiled code, the entries.

The engine (numba) calls the functions of dynamics.py, casing.py, geometry.py and ramp.py,
on a ``BladeRow`` (r, p, outer_radius). An entry point is called from Python with one
signature, compiled on first use (``ready``) or loaded from numba's cache in __pycache__.
That cache is keyed on the sources of the whole core, not only on the entry point's file.

"""

from collections import namedtuple
import contextlib
import hashlib
import inspect
import os
import pathlib
import sys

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
# They release the GIL while they run, so that other Python threads go on beside them. The
# sweep writes the rows of one chunk while the engine runs the next.
ENTRY_OPTIONS = {'cache': True, '_nrt': False, 'nogil': True, **OPTIONS}

# Every function of theirs (compiled when called).
for _module in (casing, dynamics, geometry, ramp):
    for _func in list(vars(_module).values()):
        if inspect.isfunction(_func) and _func.__module__ == _module.__name__:
            register_jitable(**OPTIONS)(_func)

BladeRow = namedtuple('BladeRow', 'r p outer_radius')


def jitable(func):
    """Return func compiled into the entry points that call it (and inlined there)."""
    return register_jitable(**OPTIONS)(func)


def inlined(func):
    """
    Return func compiled into the code of each function that calls it, as numba's IR.

    For a small function under one that dispatches to it: LLVM then sees one body, as if
    it were written there (events.values and each phase's value function).

    """
    return register_jitable(inline='always', **OPTIONS)(func)


@jitable
def copy(dst, src):
    """Copy the 1-d array src into dst (an array assignment would need the runtime, NRT)."""
    for i in range(src.size):
        dst[i] = src[i]


def _core_stamp() -> str:
    """Return a hash of the core's sources (its *.py files), which the engine is built of."""
    digest = hashlib.sha256()
    for path in sorted(pathlib.Path(__file__).parent.glob('*.py')):
        digest.update(path.name.encode() + b'\0' + path.read_bytes())
    return digest.hexdigest()


CORE_STAMP = _core_stamp()


def entry(signature: tuple, label: str, seconds: float, parallel: bool = False):
    """
    Return a decorator: func as an entry point for the argument types signature, compiled lazily.

    ``ready`` compiles it, or loads it from the cache. label (what it runs) and seconds (what
    its compile takes on the 2-core machine, docs/performance.md) are for the line that says
    a compile starts. parallel: its prange loop runs on every core.

    """
    def decorate(func):
        dispatcher = numba.njit(parallel=parallel, **ENTRY_OPTIONS)(func)
        # numba keys the cache on the entry point's file alone, so an edit of phases.py would
        # load a stale engine. Its key is the file's content in numba 0.68 but its mtime and
        # size in 0.58 (Ubuntu 24.04's), and an install's copy of the file keeps only whole
        # seconds of the mtime. The stamp that the cache's index holds and is checked
        # against is made of contents alone: the entry point's file and the whole core.
        # `_cache_file._source_stamp` is numba's own, not documented API (numba is pinned).
        index = dispatcher._cache._cache_file
        source = pathlib.Path(inspect.getsourcefile(func)).read_bytes()
        index._source_stamp = (hashlib.sha256(source).hexdigest(), CORE_STAMP)
        dispatcher.entry_signature = tuple(signature)
        dispatcher.compile_line = (f'compiling the physics engine (numba, {label}) for this '
                                   f'install: about {seconds:.0f} s, once')
        return dispatcher
    return decorate


def _to_stderr(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


_report = [_to_stderr]


def report_compiles_to(report) -> None:
    """Send the line that says a compile starts to report(line) (default: stderr)."""
    _report[0] = report


def will_compile(dispatcher) -> bool:
    """
    Tell whether ``ready(dispatcher)`` compiles: not loaded yet, and not in numba's cache.

    Asks the cache's index, as numba's Dispatcher.compile does before loading: an entry for
    the signature and this machine's CPU, stamped with the current sources, its data file
    present. (`_cache`, `_index_key`, `_load_index`, `_data_path`: numba's own API.)

    """
    signature = dispatcher.entry_signature
    if signature in dispatcher.overloads:
        return False
    cache = dispatcher._cache
    index = getattr(cache, '_cache_file', None)
    if index is None:  # caching disabled (NUMBA_DISABLE_CACHE?)
        return True
    name = index._load_index().get(cache._index_key(signature, dispatcher.targetctx.codegen()))
    return name is None or not os.path.exists(index._data_path(name))


def ready(dispatcher) -> None:
    """
    Compile an entry point (or load it from the cache); a compile says so first, in one line.

    Then it compiles nothing more: a call with other argument types is converted to its
    signature, or refused (as numba's njit given a signature does).

    """
    if dispatcher.entry_signature in dispatcher.overloads:
        return
    if will_compile(dispatcher):
        _report[0](dispatcher.compile_line)
        dispatcher.compile(dispatcher.entry_signature)
    else:
        with _unrefreshed_load(dispatcher._cache):
            dispatcher.compile(dispatcher.entry_signature)
    dispatcher.disable_compile()


@contextlib.contextmanager
def _unrefreshed_load(cache):
    """
    Within it, the cache loads an entry point without numba's registries of implementations.

    numba's FunctionCache.load_overload refreshes the target context first: it imports and
    installs every implementation numba has, numpy's, the typed containers' and the rest.
    Only a compile uses them, and numba's compiler refreshes the context itself, so a load
    that falls through to a compile still has them. The refresh was 0.6 s of CPU of each
    start of the CLI or the node, two thirds of the load (docs/performance.md).
    `_guard_against_spurious_io_errors` and `_load_overload` are numba's own, not documented
    API: the two steps of load_overload after the refresh, the same in 0.58 and 0.68.

    """
    def load_overload(signature, target_context):
        with cache._guard_against_spurious_io_errors():
            return cache._load_overload(signature, target_context)

    cache.load_overload = load_overload  # shadows the method on this instance
    try:
        yield
    finally:
        del cache.load_overload
