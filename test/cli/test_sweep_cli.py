"""
``helicoid-sim sweep``: the grid, the rows against single runs, bad input, interrupts.

Also the chunks' order (``chunks.in_order``), the size guard and the pool of processes
(``--jobs``: the same bytes, interrupts, a worker killed); a Dask cluster in
test_sweep_dask.py.

"""

import argparse
import contextlib
import csv
import math
import os
from pathlib import Path
import signal
import subprocess
import sys
import threading
import time

from helicoid_sim.cli import main
from helicoid_sim.cli.chunks import ChunkFailed, in_order, Local, Pool
from helicoid_sim.cli.sweep import (_backend, grid, parameter_values, parse_axis,
                                    RESULT_COLUMNS, STEADY_COLUMNS)
from helicoid_sim.core import Params, Simulator
from helicoid_sim.design.power import rad_per_s
from helicoid_sim.design.throughput import figures
from helpers import REPO, run_cli
import numpy as np
import pytest


def read_rows(path):
    with open(path, newline='', encoding='utf-8') as stream:
        return list(csv.DictReader(stream))


def test_axes_are_linspace_or_lists_and_the_grid_is_every_combination():
    assert parse_axis('omega=0:30:61')[1] == np.linspace(0, 30, 61).tolist()
    assert parse_axis('helicoid_type=closed,open') == ('helicoid_type', ['closed', 'open'])
    assert parse_axis('casing=true,false') == ('casing', [True, False])
    values = grid([('omega', [1.0, 2.0]), ('friction', [0.1, 0.2, 0.3])])
    assert values['omega'] == [1.0] * 3 + [2.0] * 3
    assert values['friction'] == [0.1, 0.2, 0.3] * 2


def test_rows_equal_single_simulator_runs(tmp_path, capsys):
    out = tmp_path / 'sweep.csv'
    code = main(['sweep', '-p', 'casing:=true', '-s', 'omega=0:30:4', '-s',
                 'helix_angle_deg=10,25', '--duration', '0.5', '--output', str(out),
                 '--chunk-size', '3'])
    assert code == 0
    rows = read_rows(out)
    assert len(rows) == 8
    assert list(rows[0]) == ['omega', 'helix_angle_deg'] + list(RESULT_COLUMNS)
    for row in rows:
        params = Params.from_flat({'omega': float(row['omega']),
                                   'helix_angle_deg': float(row['helix_angle_deg'])})
        run = Simulator(params).run(0.5, [0.0, 0.5])
        assert row['end_phase'] == run.phase
        assert abs(float(row['lift_height']) - run.column('lift_height')[-1]) < 1e-9
        casing = [e for e in run.events if e.type == 'at_casing']
        if casing:
            assert abs(float(row['casing_time']) - casing[0].t) < 1e-9
            assert abs(float(row['casing_height']) - casing[0].sample.lift_height) < 1e-9
        else:
            assert row['casing_time'] == '' and row['casing_height'] == ''
        end = float(row['end_time'])
        assert abs(float(row['mean_lift_speed']) * end - float(row['lift_height'])) < 1e-12
        expected = figures(params)  # the steady state at the member's parameters
        for name in STEADY_COLUMNS:
            value = expected[name.replace('steady_', '', 1)]
            assert row[name] == ('' if math.isnan(value) else repr(value)), name
    assert {row['end_phase'] for row in rows} >= {'on_edge', 'sliding'}  # stage 2 too
    assert '8 members to' in capsys.readouterr().out


def test_an_rpm_axis_is_typed_in_rpm_and_runs_the_members_in_rad_s():
    assert parse_axis('omega_rpm=100,200') == ('omega_rpm', [100.0, 200.0])
    assert parse_axis('omega_rpm=0:300:4') == ('omega_rpm', [0.0, 100.0, 200.0, 300.0])
    values = grid([('omega_rpm', [100.0, 200.0]), ('friction', [0.1, 0.2])])
    assert parameter_values(values) == {'omega': [rad_per_s(100.0)] * 2 + [rad_per_s(200.0)] * 2,
                                        'friction': [0.1, 0.2] * 2}
    assert rad_per_s(300.0) == pytest.approx(10.0 * math.pi, rel=1e-15)


def test_rpm_axis_rows_equal_the_rad_s_axis_rows(tmp_path):
    # The same members typed in rpm and in rad/s: every result column equal, and the rpm
    # axis is the CSV's one omega_rpm column, as typed.
    speeds = [0.0, 100.0, 200.0, 300.0]
    in_rad_s = ','.join(repr(rad_per_s(speed)) for speed in speeds)
    common = ['-s', 'helix_angle_deg=10,25', '--duration', '0.4', '-q']
    assert main(['sweep', '-s', 'omega_rpm=0:300:4', *common, '--output',
                 str(tmp_path / 'rpm.csv')]) == 0
    assert main(['sweep', '-s', f'omega={in_rad_s}', *common, '--output',
                 str(tmp_path / 'rad.csv')]) == 0
    by_rpm, by_rad = read_rows(tmp_path / 'rpm.csv'), read_rows(tmp_path / 'rad.csv')
    header = (tmp_path / 'rpm.csv').read_text().splitlines()[0].split(',')
    assert header == ['omega_rpm', 'helix_angle_deg'] + [
        name for name in RESULT_COLUMNS if name != 'omega_rpm']
    assert len(by_rpm) == len(by_rad) == 8
    for rpm_row, rad_row, speed in zip(by_rpm, by_rad, np.repeat(speeds, 2).tolist()):
        assert rpm_row['omega_rpm'] == repr(speed)
        assert float(rad_row['omega_rpm']) == pytest.approx(speed, rel=1e-15)
        assert float(rad_row['omega']) == rad_per_s(speed)
        for name in header[1:]:
            if name != 'omega_rpm':
                assert rpm_row[name] == rad_row[name], name
    assert {row['end_phase'] for row in by_rpm} >= {'on_edge', 'sliding'}


def test_the_heatmap_of_an_rpm_axis_is_labelled_in_rpm(tmp_path):
    fig = tmp_path / 'map.svg'
    assert main(['sweep', '-s', 'omega_rpm=0:200:3', '-s', 'friction=0.1,0.3', '--duration',
                 '0.1', '--output', str(tmp_path / 's.csv'), '--heatmap', str(fig),
                 '-q']) == 0
    text = fig.read_text()  # matplotlib writes each text drawn as paths in a comment
    assert '<!-- omega_rpm (rpm) -->' in text and '<!-- friction -->' in text


def test_heatmap_is_written_for_a_two_axis_grid(tmp_path):
    fig = tmp_path / 'map.png'
    assert main(['sweep', '-s', 'omega=0:20:5', '-s', 'helix_angle_deg=5:25:3', '--duration',
                 '0.2', '--output', str(tmp_path / 's.csv'), '--heatmap', str(fig),
                 '-q']) == 0
    assert fig.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'


@pytest.mark.parametrize('argv, message', [
    (['-s', 'omega=0:30'], 'expected NAME=START:STOP:COUNT'),
    (['-s', 'omegaa=1,2'], "unknown parameter 'omegaa'"),
    (['-s', 'omega=0:3000:3'], '-s omega=0:3000:3: omega = 1500.0 is outside'),
    (['-s', 'omega_rpm=0:20000:3'],
     '-s omega_rpm=0:20000:3: omega_rpm 10000: omega = 1047.19'),
    (['-s', 'omega_rpm=100,nan'], '-s omega_rpm=100,nan: omega_rpm nan: omega must be finite'),
    (['-s', 'omega_rpm=100,fast'], 'omega must be a number'),
    (['-s', 'omega_rpm=1,2', '-s', 'omega=1,2'],
     '-s names the parameter omega twice (omega_rpm, omega)'),
    (['-s', 'inner_radius=0.01,0.5'], 'inner_radius'),
    (['-s', 'omega=1,2', '--heatmap', 'x.png'], '--heatmap needs exactly two'),
    (['-s', 'omega=1:2:0'], 'COUNT must be at least 1'),
    (['-s', 'omega=0:1:2000', '-s', 'friction=0.1:0.5:600'],
     'the grid has 1200000 members (about 168.0 MB of CSV and 960.0 MB of memory), more '
     'than --max-members 1000000; give --max-members 1200000 to run it'),
    (['-s', 'omega=0:1:1000000000'], '-s omega=0:1:1000000000 has 1000000000 members'),
    (['-s', 'omega=1,2,3', '--max-members', '2'], 'give --max-members 3 to run it'),
    (['-s', 'omega=1,2', '--chunk-size', '0'], '--chunk-size must be at least 1'),
    (['-s', 'omega=1,2', '--scheduler', 'tcp://127.0.0.1:1', '--connect-timeout', '0'],
     '--connect-timeout must be a positive number of seconds, got 0.0'),
    (['-s', 'omega=1,2', '--jobs', '0'], '--jobs must be at least 1, got 0'),
    (['-s', 'omega=1,2', '--jobs', '-3'], '--jobs must be at least 1, got -3'),
    (['-s', 'omega=1,2', '--jobs', 'all'], "argument -j/--jobs: invalid int value: 'all'"),
    (['-s', 'omega=1,2', '--jobs', '2', '--scheduler', 'tcp://127.0.0.1:1'],
     '--jobs runs the chunks on this machine, --scheduler on a Dask cluster; give one'),
])
def test_bad_input_is_one_line_exit_2_and_writes_nothing(tmp_path, argv, message):
    result = run_cli('sweep', '--duration', '1', '--output', 'out.csv', *argv, cwd=tmp_path)
    assert result.returncode == 2
    assert len(result.stderr.strip().splitlines()) == 1 and message in result.stderr
    assert os.listdir(tmp_path) == []


# Many short chunks (the Dask tests' grid): whenever the sweep runs, a chunk is in hand.
LONG = ['-p', 'casing:=false', '-s', 'start_angle=0:1:1000', '--duration', '20',
        '--chunk-size', '10']


def start_sweep(tmp_path, argv, name='out.csv'):
    """Start ``helicoid-sim sweep argv --output name`` in tmp_path, its own process group."""
    env = dict(os.environ, PYTHONPATH=str(REPO))
    return subprocess.Popen(
        [sys.executable, '-m', 'helicoid_sim.cli', 'sweep', '--output', name] + argv,
        cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        start_new_session=True)


def wait_for(condition, timeout, what):
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, f'timed out waiting for {what}'
        time.sleep(0.05)


def rows_written(directory):
    """Return whether a sweep's temporary output in directory has a row after its header."""
    temps = [p for p in directory.iterdir() if p.name.endswith('.tmp')]
    return bool(temps) and temps[0].read_text().count('\n') > 1


def children(pid):
    """Return the pids of the child processes of pid (from /proc)."""
    found = []
    for task in Path(f'/proc/{pid}/task').iterdir():
        with contextlib.suppress(OSError):
            found += [int(p) for p in (task / 'children').read_text().split()]
    return found


def ended(pid):
    """Return whether process pid is gone, or has ended and waits for its parent (zombie)."""
    try:
        stat = Path(f'/proc/{pid}/stat').read_text()
    except OSError:
        return True
    return stat.rpartition(')')[2].split()[0] in ('Z', 'X')


def workers(pid):
    """Return the pids of the pool's workers among the children of pid."""
    return [child for child in children(pid)
            if b'multiprocessing.spawn' in _cmdline(child) and b'spawn_main' in _cmdline(child)
            and b'resource_tracker' not in _cmdline(child)]


def _cmdline(pid):
    try:
        return Path(f'/proc/{pid}/cmdline').read_bytes()
    except OSError:
        return b''


@pytest.mark.slow
@pytest.mark.parametrize('jobs', ['1', '2'])
@pytest.mark.parametrize('sig, code, last', [(signal.SIGINT, 130, 'interrupted'),
                                             (signal.SIGTERM, 143, 'terminated')])
def test_an_interrupt_keeps_the_finished_chunks_in_a_complete_file(tmp_path, sig, code, last,
                                                                   jobs):
    process = start_sweep(tmp_path, ['-p', 'casing:=false', '-s', 'start_angle=0:1:100000',
                                     '--duration', '20', '--chunk-size', '50', '--jobs', jobs])
    try:
        wait_for(lambda: rows_written(tmp_path), 120, 'a finished chunk')
        started = children(process.pid)  # the pool's workers and resource tracker
        assert len(workers(process.pid)) == (0 if jobs == '1' else 2)
        # To the whole group, as a Ctrl-C on the terminal: the workers ignore it (one dying
        # of it would print its traceback, and its chunks would run again).
        os.killpg(process.pid, sig)
        _, stderr = process.communicate(timeout=120)
    finally:
        process.kill()
    assert process.returncode == code, stderr
    assert sorted(os.listdir(tmp_path)) == ['out.csv']
    rows = read_rows(tmp_path / 'out.csv')
    assert stderr == (f'helicoid-sim: kept {len(rows)} finished members of 100000 in out.csv\n'
                      f'helicoid-sim: {last}\n')
    assert 0 < len(rows) < 100000 and len(rows) % 50 == 0
    assert all(row['end_phase'] == 'sliding' and row['mean_lift_speed'] for row in rows)
    # No worker is left behind (the zombie of the resource tracker, orphaned when the sweep
    # ended, is the init process's to reap).
    wait_for(lambda: all(ended(pid) for pid in started), 30, 'the workers to end')


@pytest.mark.slow
def test_the_workers_ignore_sigint_and_sigterm_of_their_own(tmp_path):
    process = start_sweep(tmp_path, LONG + ['--jobs', '2'])
    try:
        wait_for(lambda: rows_written(tmp_path), 120, 'a finished chunk')
        first = workers(process.pid)
        for pid in first:
            os.kill(pid, signal.SIGINT)
            os.kill(pid, signal.SIGTERM)
        seen = set()

        def finished():
            seen.update(workers(process.pid))
            return process.poll() is not None

        wait_for(finished, 120, 'the sweep to finish')
        _, stderr = process.communicate(timeout=60)
    finally:
        process.kill()
    assert process.returncode == 0 and stderr == '', stderr
    assert seen <= set(first), 'a fresh pool: a worker died of the signal'
    assert len(read_rows(tmp_path / 'out.csv')) == 1000


@pytest.mark.slow
def test_a_worker_killed_mid_sweep_loses_nothing(tmp_path):
    process = start_sweep(tmp_path, LONG + ['--jobs', '2'], 'pool.csv')
    try:
        wait_for(lambda: rows_written(tmp_path), 120, 'a finished chunk')
        first = workers(process.pid)
        assert len(first) == 2
        os.kill(first[0], signal.SIGKILL)
        # The chunks it had outstanding run again in a fresh pool.
        wait_for(lambda: set(workers(process.pid)) - set(first) or process.poll() is not None,
                 60, 'a fresh pool')
        assert set(workers(process.pid)) - set(first), 'no fresh pool'
        _, stderr = process.communicate(timeout=180)
    finally:
        process.kill()
    assert process.returncode == 0 and stderr == '', stderr
    reference = run_cli('sweep', *LONG, '--jobs', '1', '--output', 'here.csv', cwd=tmp_path)
    assert reference.stderr == '' and reference.returncode == 0
    assert (tmp_path / 'pool.csv').read_bytes() == (tmp_path / 'here.csv').read_bytes()


@pytest.mark.slow
def test_a_chunk_lost_with_two_pools_is_one_line_exit_1_and_the_rows_are_kept(tmp_path):
    process = start_sweep(tmp_path, LONG + ['--jobs', '2'])
    started, killed = set(), set()

    def killed_until_the_end():
        # Every worker of every pool killed as soon as it is seen, so some chunk is lost twice
        # whichever chunks the fresh pools had time to finish.
        started.update(children(process.pid))
        for pid in set(workers(process.pid)) - killed:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
            killed.add(pid)
        return process.poll() is not None

    try:
        wait_for(lambda: rows_written(tmp_path), 120, 'a finished chunk')
        wait_for(killed_until_the_end, 120, 'the sweep to end')
        _, stderr = process.communicate(timeout=120)
    finally:
        process.kill()
    assert process.returncode == 1, stderr
    rows = (tmp_path / 'out.csv').read_text().splitlines()[1:]
    kept, error = stderr.splitlines()
    assert kept == f'helicoid-sim: kept {len(rows)} finished members of 1000 in out.csv'
    assert error.startswith('helicoid-sim: error: the process pool lost chunk ')
    assert 0 < len(rows) < 1000 and len(rows) % 10 == 0
    assert sorted(os.listdir(tmp_path)) == ['out.csv']
    wait_for(lambda: all(ended(pid) for pid in started), 30, 'the workers to end')


def test_a_chunk_that_ends_its_worker_runs_once_more_in_a_fresh_pool_then_fails():
    backend = Pool(2)
    try:
        backend.submit(0, math.sqrt, (4.0,))
        assert backend.next_done() == (0, 2.0)
        backend.submit(1, os._exit, (3,))
        wait_for(lambda: all(f.done() for f in backend._outstanding), 60, 'a broken pool')
        backend.submit(2, math.sqrt, (9.0,))  # to the broken pool: to a fresh one, after 1
        done = []
        with pytest.raises(ChunkFailed, match='^the process pool lost chunk 1 twice: '):
            while True:
                done.append(backend.next_done())
        assert done in ([], [(2, 3.0)])
    finally:
        backend.close()


@pytest.mark.slow
def test_the_pool_s_rows_are_byte_identical_to_this_process_s(tmp_path):
    # Through both stages, with the steady-state columns, in chunks of 7 finishing in
    # whatever order the two workers finish them; and the heat map, and Parquet if pyarrow.
    grid = ['--params-file', str(REPO / 'config/closed.yaml'), '-s', 'omega=0:30:16', '-s',
            'helix_angle_deg=5:30:8', '--duration', '1', '--chunk-size', '7', '-q']
    outputs = {}
    for jobs in ('1', '2'):
        names = {'csv': tmp_path / f'{jobs}.csv', 'png': tmp_path / f'{jobs}.png'}
        argv = ['sweep', *grid, '--jobs', jobs, '--output', str(names['csv']), '--heatmap',
                str(names['png'])]
        if _has_pyarrow():
            names['parquet'] = tmp_path / f'{jobs}.parquet'
            argv += ['--parquet', str(names['parquet'])]
        assert main(argv) == 0
        outputs[jobs] = {kind: path.read_bytes() for kind, path in names.items()}
    assert outputs['2'] == outputs['1']
    data = outputs['1']['csv']
    assert data.count(b'\n') == 1 + 128 and b',on_edge,' in data and b',carried,' in data
    header = data.split(b'\n')[0].decode().split(',')
    assert header[-len(STEADY_COLUMNS):] == list(STEADY_COLUMNS)


def _has_pyarrow():
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        return False
    return True


def test_the_pool_s_workers_run_the_engine_on_one_thread_and_ignore_signals():
    import numba
    threads = os.environ.get('NUMBA_NUM_THREADS')

    def backend_of(jobs):
        return _backend(argparse.Namespace(scheduler=None, jobs=jobs, quiet=True))

    cores = len(os.sched_getaffinity(0))
    backend = backend_of(cores)
    try:
        assert isinstance(backend, Pool if cores > 1 else Local)
        if cores == 1:
            return
        assert backend.slots() == cores
        calls = [(numba.get_num_threads, ()), (signal.getsignal, (signal.SIGINT,)),
                 (signal.getsignal, (signal.SIGTERM,)), (os.getenv, ('NUMBA_NUM_THREADS',))]
        assert list(in_order(backend, calls)) == [1, signal.SIG_IGN, signal.SIG_IGN, '1']
    finally:
        backend.close()
    assert os.environ.get('NUMBA_NUM_THREADS') == threads  # this process's own, as it was
    assert isinstance(backend_of(None), Local)  # the default: here, the engine on every core
    assert isinstance(backend_of(1), Local)


def test_more_jobs_than_cores_are_capped_at_the_cores_with_a_line(tmp_path, monkeypatch,
                                                                  capsys):
    from helicoid_sim.cli import chunks
    started = []

    class Recorded(Local):  # a pool that starts no process: its size is what is tested
        def __init__(self, workers):
            super().__init__()
            started.append(workers)

    monkeypatch.setattr(chunks, 'Pool', Recorded)
    cores = len(os.sched_getaffinity(0))
    out = tmp_path / 'out.csv'
    code = main(['sweep', '-s', 'omega=1:5:5', '--duration', '0.01', '--jobs', '1000',
                 '--output', str(out)])
    assert code == 0
    assert started == ([cores] if cores > 1 else [])
    err = capsys.readouterr().err
    assert err == (f'helicoid-sim: --jobs 1000 capped at {cores}: one process per core this '
                   'process may run on\n')
    assert len(read_rows(out)) == 5
    code = main(['sweep', '-s', 'omega=1:5:5', '--duration', '0.01', '--jobs', '1000', '-q',
                 '--output', str(out)])
    assert code == 0 and capsys.readouterr().err == ''


@pytest.mark.slow
def test_progress_bar_on_a_terminal_only(tmp_path):
    import pty
    env = dict(os.environ, PYTHONPATH=str(REPO))
    argv = [sys.executable, '-m', 'helicoid_sim.cli', 'sweep', '-p', 'casing:=false', '-s',
            'omega=5:20:400', '--duration', '0.05', '--chunk-size', '100', '--output', 'out.csv']
    leader, follower = pty.openpty()
    try:
        code = subprocess.run(argv, cwd=tmp_path, env=env, stderr=follower,
                              stdout=subprocess.DEVNULL, timeout=120).returncode
        os.close(follower)
        shown = b''
        while True:
            try:
                chunk = os.read(leader, 65536)
            except OSError:
                break
            if not chunk:
                break
            shown += chunk
    finally:
        os.close(leader)
    assert code == 0
    assert b'] 400/400 members' in shown and b'\r[' in shown
    piped = run_cli(*argv[3:], cwd=tmp_path)  # stderr no terminal: no bar
    assert piped.returncode == 0 and piped.stderr == ''


def test_parquet_is_written_with_pyarrow_and_refused_without(tmp_path, capsys):
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        assert main(['sweep', '-s', 'omega=1,2', '--duration', '0.1', '--output',
                     str(tmp_path / 'a.csv'), '--parquet', str(tmp_path / 'a.parquet')]) == 2
        assert 'needs pyarrow' in capsys.readouterr().err
        assert os.listdir(tmp_path) == []
    else:
        assert main(['sweep', '-s', 'omega=1,2', '--duration', '0.1', '--output',
                     str(tmp_path / 'a.csv'), '--parquet', str(tmp_path / 'a.parquet')]) == 0
        import pyarrow.parquet as pq
        assert pq.read_table(tmp_path / 'a.parquet').num_rows == 2


class Scrambled:
    """A back end that finishes its submitted chunks in a seeded random order."""

    def __init__(self, seed):
        self.random = np.random.default_rng(seed)
        self.pending, self.submitted, self.most_ahead, self.yielded = [], 0, 0, 0

    def slots(self):
        return 3

    def submit(self, index, fn, args):
        assert index == self.submitted
        self.submitted += 1
        self.most_ahead = max(self.most_ahead, self.submitted - self.yielded)
        self.pending.append((index, fn, args))

    def next_done(self):
        index, fn, args = self.pending.pop(self.random.integers(len(self.pending)))
        return index, fn(*args)


@pytest.mark.parametrize('seed', range(5))
def test_chunks_finishing_in_any_order_are_given_back_in_order_as_soon_as_they_can(seed):
    backend = Scrambled(seed)
    chunks = [(lambda i: i * i, (i,)) for i in range(40)]
    results = []
    for result in in_order(backend, chunks):
        results.append(result)
        backend.yielded += 1
        # Streamed: given back while chunks are still to be sent, never more than the
        # window (two per slot) sent ahead of what was given back.
        assert backend.submitted <= len(results) + 6
    assert results == [i * i for i in range(40)]
    assert backend.most_ahead == 6
    assert list(in_order(Local(), chunks)) == results
    assert list(in_order(backend, [])) == []


def test_here_the_next_chunk_runs_while_the_last_one_s_rows_are_written():
    backend = Local()
    second = threading.Event()
    try:
        backend.submit(0, threading.get_ident, ())
        backend.submit(1, second.set, ())
        index, ident = backend.next_done()
        # Chunk 1 runs before its result is asked for, in a thread of its own.
        assert index == 0 and ident != threading.get_ident()
        assert second.wait(60)
        assert backend.next_done() == (1, None)
    finally:
        backend.close()


def test_a_chunk_that_raises_here_raises_in_the_caller_and_close_drops_the_queue():
    backend = Local()
    started, release = threading.Event(), threading.Event()
    ran = []

    def blocked():
        started.set()
        release.wait(60)

    backend.submit(0, math.sqrt, (-1.0,))
    with pytest.raises(ValueError, match='math domain error'):
        backend.next_done()
    backend.submit(1, blocked, ())
    backend.submit(2, ran.append, (2,))
    assert started.wait(60)
    backend.close()
    release.set()
    backend.submit(3, math.sqrt, (4.0,))  # a fresh thread and queue after close
    assert backend.next_done() == (3, 2.0)
    backend.close()
    assert ran == []


def test_a_grid_within_max_members_runs(tmp_path):
    out = tmp_path / 'a.csv'
    assert main(['sweep', '-s', 'omega=1,2,3', '--duration', '0.05', '--output', str(out),
                 '--max-members', '3', '-q']) == 0
    assert len(read_rows(out)) == 3


def test_a_signal_while_a_chunk_is_written_takes_effect_after_it():
    # Between writing a chunk's rows and counting them, an interrupt would make the message
    # say fewer members were kept than the file holds (seen on the Dask path): it waits.
    from helicoid_sim.cli.common import signals_held
    done = []
    with pytest.raises(KeyboardInterrupt):
        with signals_held():
            signal.raise_signal(signal.SIGINT)
            done.append('written and counted')
    assert done == ['written and counted']
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


@pytest.mark.parametrize('duration', ['1e300', '5e-324'])
def test_a_duration_no_run_could_end_or_begin_is_refused(tmp_path, capsys, duration):
    # 1e300 s ran for ever (found by the fuzz harness); simulate has the same bounds.
    out = tmp_path / 'sweep.csv'
    assert main(['sweep', '-s', 'omega=1,2', '--duration', duration, '--output', str(out),
                 '-q']) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and '--duration must be a number of seconds from' in err, err
    assert not out.exists()
