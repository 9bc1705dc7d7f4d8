"""
The engine's entry points: compiled once for their signature, and a compile says so first.

A small entry point in a module of its own stands for the engine's (whose compile takes half a
minute); the engine's own are asked only whether they would compile, which compiles nothing.

"""

import os
import shutil
import subprocess
import sys

import node_harness as harness
import pytest

TINY = """\
from numba import types

from helicoid_sim.core.jit import entry


@entry((types.float64,), 'a test', 1)
def twice(x):
    return 2.0 * x
"""
LINE = 'compiling the physics engine (numba, a test) for this install: about 1 s, once\n'


def python(code: str, cwd, **env) -> subprocess.CompletedProcess:
    """Run code in a new Python with the source tree first on sys.path, in cwd."""
    done = subprocess.run([sys.executable, '-c', code], cwd=cwd,
                          env={**harness.source_env(), **env}, capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr
    return done


def use_tiny(tmp_path, before: str = '') -> subprocess.CompletedProcess:
    # Written once: numba's cache is stamped with the file's mtime, and numba 0.58 (Ubuntu
    # 24.04's) takes a file written again, even the same text, for a changed one.
    if not (tmp_path / 'tiny.py').exists():
        (tmp_path / 'tiny.py').write_text(TINY)
    return python(f'{before}import tiny; from helicoid_sim.core.jit import ready; '
                  'ready(tiny.twice); print(tiny.twice(1.5), tiny.twice(2))', tmp_path)


@pytest.mark.slow
def test_a_compile_says_so_first_and_a_cached_entry_does_not(tmp_path):
    first = use_tiny(tmp_path)
    assert (first.stderr, first.stdout) == (LINE, '3.0 4.0\n')  # an int is converted
    again = use_tiny(tmp_path)
    assert (again.stderr, again.stdout) == ('', '3.0 4.0\n')
    for path in (tmp_path / '__pycache__').glob('tiny.*.nb[ic]'):
        path.unlink()
    assert use_tiny(tmp_path).stderr == LINE


@pytest.mark.slow
def test_the_cache_is_keyed_on_the_whole_core_not_only_the_entry_points_file(tmp_path):
    use_tiny(tmp_path)
    assert use_tiny(tmp_path).stderr == ''
    other = use_tiny(tmp_path, "import helicoid_sim.core.jit as jit; jit.CORE_STAMP = 'x'; ")
    assert other.stderr == LINE


def test_a_copy_with_another_mtime_loads_the_cache(tmp_path):
    # The Makefile copies the install's cache beside the sources; the install's copy of a
    # file keeps whole seconds of its mtime, which numba 0.58 keyed the cache on.
    (tmp_path / 'a').mkdir()
    use_tiny(tmp_path / 'a')
    shutil.copytree(tmp_path / 'a', tmp_path / 'b')
    os.utime(tmp_path / 'b' / 'tiny.py', (1e9, 1e9))
    assert use_tiny(tmp_path / 'b').stderr == ''


def test_an_entry_point_ready_compiles_no_other_signature(tmp_path):
    (tmp_path / 'tiny.py').write_text(TINY)
    done = subprocess.run(
        [sys.executable, '-c', 'import numpy, tiny; from helicoid_sim.core.jit import ready; '
         'ready(tiny.twice); tiny.twice(numpy.zeros(2))'], cwd=tmp_path,
        env=harness.source_env(), capture_output=True, text=True, timeout=300)
    assert done.returncode != 0 and 'TypeError' in done.stderr


def test_the_engines_entry_points_would_compile_with_an_empty_cache(tmp_path):
    code = ('from helicoid_sim.core import engine, jit; '
            'print(jit.will_compile(engine.one), jit.will_compile(engine.many))')
    done = python(code, tmp_path, NUMBA_CACHE_DIR=str(tmp_path / 'cache'))
    assert done.stdout == 'True True\n'


# numba's implementations (of numpy and the rest), which only a compile uses; the BLAS check
# of numba.np.arraymath imports scipy.linalg.
IMPLEMENTATIONS = "('numba.np.npyimpl', 'numba.np.arraymath', 'scipy.linalg')"
IMPORTED = f'import sys; print([m for m in {IMPLEMENTATIONS} if m in sys.modules])'


def test_a_cached_entry_point_loads_without_numbas_implementations(tmp_path):
    # Importing them was 0.6 s of CPU of each start of the CLI or the node (jit.py).
    compiled = use_tiny(tmp_path, before='import sys; ')
    assert compiled.stderr == LINE
    loaded = python(f'import tiny; from helicoid_sim.core.jit import ready; ready(tiny.twice); '
                    f'print(tiny.twice(2)); {IMPORTED}', tmp_path)
    assert loaded.stdout == '4.0\n[]\n'


def test_the_engine_loads_without_numbas_implementations(tmp_path):
    # Nothing of the compiled engine refers to numba.np.arraymath (np.rint, not np.round).
    code = ('from helicoid_sim.core import engine, jit, Params, Simulator; '
            'cold = jit.will_compile(engine.one); Simulator(Params()).run(0.1); '
            f'print(cold); {IMPORTED}')
    assert python(code, tmp_path).stdout == 'False\n[]\n', 'make build fills the cache first'
