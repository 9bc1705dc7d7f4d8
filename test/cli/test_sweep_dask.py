"""
``helicoid-sim sweep --scheduler``: the same CSV on a Dask cluster, interrupts, lost workers.

The cluster is a ``distributed.LocalCluster`` of two worker processes on 127.0.0.1, started
by the tests; the sweeps run as a user runs them, ``helicoid-sim`` in a process of its own.

"""

import json
import os
import signal
import socket
import subprocess
import sys

from helpers import REPO
import pytest

distributed = pytest.importorskip('distributed')
import dask  # noqa: E402, I100 (there if distributed is)
from test_sweep_cli import rows_written, wait_for  # noqa: E402, I100

ENV = dict(os.environ, PYTHONPATH=os.pathsep.join(
    [str(REPO)] + [p for p in os.environ.get('PYTHONPATH', '').split(os.pathsep) if p]))
# Many short chunks: whenever the sweep runs, each worker has one in hand.
LONG = ['-p', 'casing:=false', '-s', 'start_angle=0:1:1000', '--duration', '20',
        '--chunk-size', '10']


@pytest.fixture(scope='module')
def cluster():
    # The scheduler's transition log (which rerun reads) long enough for every test's sweeps.
    with dask.config.set({'distributed.admin.low-level-log-length': 100_000}):
        with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                      host='127.0.0.1', dashboard_address=None,
                                      env={'PYTHONPATH': ENV['PYTHONPATH']}) as local:
            with distributed.Client(local) as client:
                yield local, client


def sweep(tmp_path, name, argv, **popen):
    """Start ``helicoid-sim sweep ... --output name`` in tmp_path; return the Popen."""
    return subprocess.Popen(
        [sys.executable, '-m', 'helicoid_sim.cli', 'sweep', '--output', name, '-q'] + argv,
        cwd=tmp_path, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        **popen)


def finish(process, timeout=180):
    try:
        out, err = process.communicate(timeout=timeout)
    finally:
        process.kill()
    return process.returncode, out, err


def rerun(scheduler):
    """Return the keys of the tasks that went to a worker more than once."""
    starts = {}
    for key, start, finish, *_ in scheduler.transition_log:
        if finish == 'processing' and start != 'processing':
            starts[key] = starts.get(key, 0) + 1
    return [key for key, count in starts.items() if count > 1]


@pytest.mark.slow
def test_the_csv_on_the_cluster_is_byte_identical_to_the_local_one(tmp_path, cluster):
    grid = ['--params-file', str(REPO / 'config/closed.yaml'), '-s', 'omega=0:30:16', '-s',
            'helix_angle_deg=5:30:8', '--duration', '1', '--chunk-size', '7']
    local = sweep(tmp_path, 'local.csv', grid)
    remote = sweep(tmp_path, 'dask.csv', grid + ['--scheduler', cluster[0].scheduler_address])
    for process in (local, remote):
        code, _, err = finish(process)
        assert code == 0 and err == '', err
    data = (tmp_path / 'dask.csv').read_bytes()
    assert data == (tmp_path / 'local.csv').read_bytes()
    assert data.count(b'\n') == 1 + 128 and b',on_edge,' in data


@pytest.mark.slow
def test_a_worker_killed_mid_sweep_loses_nothing(tmp_path, cluster):
    local, client = cluster
    process = sweep(tmp_path, 'dask.csv', LONG + ['--scheduler', local.scheduler_address])
    busy = {}

    def a_worker_is_busy():
        busy.update({w: keys for w, keys in client.processing().items() if keys})
        return busy

    wait_for(a_worker_is_busy, 120, 'a chunk on a worker')
    address = next(iter(busy))
    before = rerun(local.scheduler)
    os.kill(client.run(os.getpid, workers=[address])[address], signal.SIGKILL)
    code, _, err = finish(process)
    assert code == 0, err
    # The scheduler sent the dead worker's chunks to the other worker, and they ran there.
    assert set(rerun(local.scheduler)) - set(before), 'no chunk went to a worker twice'
    reference = sweep(tmp_path, 'local.csv', LONG)
    assert finish(reference)[0] == 0
    assert (tmp_path / 'dask.csv').read_bytes() == (tmp_path / 'local.csv').read_bytes()
    wait_for(lambda: len(client.nthreads()) == 2, 120, 'the nanny to restart the worker')


@pytest.mark.slow
@pytest.mark.parametrize('sig, code, last', [(signal.SIGINT, 130, 'interrupted'),
                                             (signal.SIGTERM, 143, 'terminated')])
def test_an_interrupt_keeps_the_finished_chunks_and_cancels_the_rest(tmp_path, cluster, sig,
                                                                     code, last):
    local, client = cluster
    process = sweep(tmp_path, 'out.csv', LONG + ['--scheduler', local.scheduler_address])
    wait_for(lambda: rows_written(tmp_path), 120, 'a finished chunk')
    process.send_signal(sig)
    returncode, _, err = finish(process)
    assert returncode == code, err
    rows = (tmp_path / 'out.csv').read_text().splitlines()[1:]
    assert err == (f'helicoid-sim: kept {len(rows)} finished members of 1000 in out.csv\n'
                   f'helicoid-sim: {last}\n')
    assert 0 < len(rows) < 1000 and len(rows) % 10 == 0
    assert sorted(os.listdir(tmp_path)) == ['out.csv']
    # Nothing of the sweep is left on the cluster.
    wait_for(lambda: not local.scheduler.tasks, 60, 'the cancelled chunks to go')


@pytest.mark.slow
def test_an_unreachable_scheduler_or_no_dask_is_one_line_and_writes_nothing(tmp_path):
    with socket.socket() as probe:  # a port nothing listens on
        probe.bind(('127.0.0.1', 0))
        port = probe.getsockname()[1]
    argv = ['-s', 'omega=1,2', '--duration', '0.1']
    process = sweep(tmp_path, 'out.csv', argv + ['--scheduler', f'tcp://127.0.0.1:{port}',
                                                 '--connect-timeout', '1'])
    code, _, err = finish(process)
    assert code == 2 and len(err.strip().splitlines()) == 1, err
    assert f'--scheduler tcp://127.0.0.1:{port}: cannot connect within 1 s' in err
    # Without dask.distributed importable: refused before anything runs.
    hide = ('import sys; sys.modules["distributed"] = None; '
            'from helicoid_sim.cli import main; sys.exit(main(sys.argv[1:]))')
    result = subprocess.run(
        [sys.executable, '-c', hide, 'sweep', '--output', 'out.csv', '--scheduler',
         f'tcp://127.0.0.1:{port}'] + argv, cwd=tmp_path, env=ENV, capture_output=True,
        text=True, timeout=120)
    assert result.returncode == 2
    assert result.stderr == ('helicoid-sim: error: --scheduler needs dask.distributed '
                             '(pip install "dask[distributed]")\n')
    assert os.listdir(tmp_path) == []


@pytest.mark.slow
@pytest.mark.parametrize('address, why', [
    ('notaurl', "missing port number in address 'notaurl'"),
    ('tcp://127.0.0.1', "missing port number in address '127.0.0.1'"),
    ('tcp://:8786', 'no host'),
    ('tcp://127.0.0.1:99999', 'port 99999 is not 1 to 65535'),
    ('http://127.0.0.1:8786', "unknown address scheme 'http'")])
def test_a_malformed_scheduler_address_is_refused_before_any_connection(tmp_path, monkeypatch,
                                                                        address, why):
    from helicoid_sim.cli.chunks import Dask
    from helicoid_sim.cli.common import UsageError

    def connect(*args, **kwargs):
        raise AssertionError('a connection was tried')

    monkeypatch.setattr(distributed, 'Client', connect)
    monkeypatch.setattr(distributed, 'rpc', connect)
    with pytest.raises(UsageError) as refused:
        Dask(address, 30.0)
    assert str(refused.value).startswith(f'--scheduler {address}: not a scheduler address '
                                         '(tcp://HOST:PORT): ')
    assert why in str(refused.value)
    # As a command: that one line, exit 2, nothing written (no half-made client's noise).
    code, _, err = finish(sweep(tmp_path, 'out.csv', ['-s', 'omega=1,2', '--duration', '0.1',
                                                      '--scheduler', address,
                                                      '--connect-timeout', '1']), timeout=120)
    assert code == 2 and err == f'helicoid-sim: error: {refused.value}\n', err
    assert os.listdir(tmp_path) == []


@pytest.fixture
def listener():
    """
    Yield start(reply): a server on 127.0.0.1 that accepts and answers reply (None: never).

    start returns the server's address.

    """
    import threading
    servers, held = [], []

    def start(reply):
        server = socket.create_server(('127.0.0.1', 0))
        servers.append(server)

        def serve():
            while True:
                try:
                    conn, _ = server.accept()
                except OSError:  # closed
                    return
                held.append(conn)
                if reply is not None:
                    conn.sendall(reply)

        threading.Thread(target=serve, daemon=True).start()
        return f'tcp://127.0.0.1:{server.getsockname()[1]}'

    yield start
    for sock in servers + held:
        sock.close()


@pytest.mark.slow
@pytest.mark.parametrize('reply, message', [
    (None, 'cannot connect within 1 s: no answer (--connect-timeout)'),
    (b'HTTP/1.1 400 Bad Request\r\n\r\n' * 20, 'what answers there is not a Dask scheduler')])
def test_a_server_that_is_no_scheduler_is_given_up_within_the_connect_timeout(
        tmp_path, listener, reply, message):
    address = listener(reply)
    # On main before this, the silent server kept the sweep waiting for ever (the Client's
    # handshake has no deadline) and the other gave a traceback, exit 1.
    code, _, err = finish(sweep(tmp_path, 'out.csv', ['-s', 'omega=1,2', '--duration', '0.1',
                                                      '--scheduler', address,
                                                      '--connect-timeout', '1']), timeout=60)
    assert code == 2 and len(err.splitlines()) == 1, err
    assert err.startswith(f'helicoid-sim: error: --scheduler {address}: {message}'), err
    assert os.listdir(tmp_path) == []


@pytest.mark.slow
def test_a_cluster_of_dask_scheduler_and_dask_worker_and_its_scheduler_lost(tmp_path):
    """The cluster of docs/cli.md; its scheduler killed mid-sweep is one line, rows kept."""
    file = str(tmp_path / 'scheduler.json')
    dask = [sys.executable, '-m']
    quiet = {'env': ENV, 'stdout': subprocess.DEVNULL, 'stderr': subprocess.DEVNULL}
    scheduler = subprocess.Popen(dask + ['distributed.cli.dask_scheduler', '--host',
                                         '127.0.0.1', '--port', '0', '--no-dashboard',
                                         '--scheduler-file', file], **quiet)
    worker = subprocess.Popen(dask + ['distributed.cli.dask_worker', '--scheduler-file', file,
                                      '--nthreads', '1', '--no-dashboard'], **quiet)
    try:
        wait_for(lambda: os.path.exists(file) and os.path.getsize(file), 60, 'the scheduler')
        with open(file, encoding='utf-8') as stream:
            address = json.load(stream)['address']
        process = sweep(tmp_path, 'out.csv', LONG + ['--scheduler', address])
        wait_for(lambda: rows_written(tmp_path), 120, 'a finished chunk')
        scheduler.kill()
        code, _, err = finish(process)
    finally:
        for daemon in (worker, scheduler):
            daemon.kill()
            daemon.wait(timeout=60)
    rows = (tmp_path / 'out.csv').read_text().splitlines()[1:]
    assert code == 1, err
    kept, error = err.splitlines()
    assert kept == f'helicoid-sim: kept {len(rows)} finished members of 1000 in out.csv'
    assert error.startswith('helicoid-sim: error: the Dask cluster lost ')  # a chunk or all
    assert 0 < len(rows) < 1000 and len(rows) % 10 == 0
    assert sorted(os.listdir(tmp_path)) == ['out.csv', 'scheduler.json']
