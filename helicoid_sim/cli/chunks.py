"""
Where a sweep's chunks run: here, in a pool of processes, on Dask; results back in order.

A back end runs calls ``fn(*args)`` (a chunk each) and gives their results back as they
finish: ``submit(index, fn, args)``, ``next_done() -> (index, result)``, ``slots()`` (how
many chunks it runs at once) and ``close()`` (cancel what is outstanding). ``in_order``
drives one over a sequence of chunks and yields their results in the order of the sequence,
whatever the order they finish in, so the output does not depend on the back end.

``Local`` runs the chunks here, one after the other, in a thread beside the one that writes
the rows. The engine is parallel over the members of a chunk, on every core, and the design
figures each chunk computes after it are numpy over its members (design/batch.py). ``Pool``
runs them in spawned processes of this machine, one per core, the engine on one thread in
each. It costs its start (about 1 s) and shares the same work, so on 2 cores it ran slower
than ``Local`` (docs/performance.md has the figures). ``Dask`` sends them to a
dask.distributed scheduler, imported only then.

"""

from concurrent.futures import CancelledError
from contextlib import contextmanager
import logging
import os
import queue
import signal
import threading
import uuid

from .common import RunError, Terminated, UsageError


PR_SET_PDEATHSIG = 1  # prctl(2): the signal a process gets when its parent ends (Linux)
# s: the longest a wait for a chunk lasts before SIGINT and SIGTERM are let through. The wait
# holds them: KeyboardInterrupt raised inside a threading.Condition's wait can leave its lock
# released, and the wait's exit then raised "RuntimeError: release unlocked lock" in place of
# the interrupt (seen with --jobs 2, make test-noble).
WAIT = 0.1


@contextmanager
def signals_held():
    """
    Hold SIGINT and SIGTERM back until the block is done; they take effect just after it.

    Their handlers raise where the program is: between writing a chunk's rows and counting
    them, the message would say fewer members were kept than the file holds; inside a Dask
    Future's construction, the half-made Future fails in its __del__. (Masking them would not
    do: another thread, Dask's or numba's, would take them.) Call it in the main thread.

    """
    caught = []
    held = (signal.SIGINT, signal.SIGTERM)
    previous = [signal.signal(number, lambda n, _: caught.append(n)) for number in held]
    try:
        yield
    finally:
        for number, handler in zip(held, previous):
            signal.signal(number, handler)
        if caught:
            signal.raise_signal(caught[0])


class ChunkFailed(RunError):
    """A chunk that could not be run (its workers kept dying, the cluster went, it raised)."""


def in_order(backend, chunks, window=None):
    """
    Yield ``fn(*args)`` for each ``(fn, args)`` of chunks, in order, as they finish.

    At most ``window`` chunks (default two per slot of the back end, read anew as workers
    come and go) are submitted and not yet yielded: that bounds the results held back
    behind a slow chunk, and the chunk data sent ahead of the workers.

    """
    chunks = iter(chunks)
    ready, submitted, done = {}, 0, 0
    exhausted = False
    while True:
        while not exhausted and submitted - done < (window or 2 * backend.slots()):
            chunk = next(chunks, None)
            if chunk is None:
                exhausted = True
                break
            backend.submit(submitted, *chunk)
            submitted += 1
        if done == submitted:
            return
        while done not in ready:
            index, result = backend.next_done()
            ready[index] = result
        while done in ready:
            yield ready.pop(done)
            done += 1


class Local:
    """
    Run the chunks in this process, one at a time, in a thread of their own (one slot).

    The engine releases the GIL (core/jit.py), so the next chunk runs while the caller writes
    the rows of the last one. The thread is a daemon: an interrupted sweep ends without
    waiting for the chunk it was running. An exception a chunk raises is raised again by
    ``next_done``.

    """

    def __init__(self):
        self._todo = queue.SimpleQueue()  # (index, fn, args), then None to end
        self._done = queue.SimpleQueue()  # (index, result, exception)
        self._thread = None

    def slots(self) -> int:
        """Return 1: one chunk at a time (the engine itself may use every core)."""
        return 1

    def submit(self, index, fn, args):
        """Queue chunk number index: the call ``fn(*args)``."""
        if self._thread is None:
            self._thread = threading.Thread(target=_run_queued, args=(self._todo, self._done),
                                            name='sweep chunks', daemon=True)
            self._thread.start()
        self._todo.put((index, fn, args))

    def next_done(self):
        """Return (index, result) of the oldest chunk queued, when it is done."""
        while True:
            try:
                with signals_held():  # see WAIT
                    index, result, error = self._done.get(timeout=WAIT)
                break
            except queue.Empty:
                continue
        if error is not None:
            raise error
        return index, result

    def close(self):
        """Forget the queued chunks; the thread ends after the one it runs, if any."""
        while not self._todo.empty():
            self._todo.get_nowait()
        self._todo.put(None)
        self._todo, self._done, self._thread = queue.SimpleQueue(), queue.SimpleQueue(), None


def _run_queued(todo, done):
    """Run the calls queued in todo until None; put (index, result, exception) in done."""
    for index, fn, args in iter(todo.get, None):
        try:
            done.put((index, fn(*args), None))
        except Exception as error:  # raised again in the caller's thread by next_done
            done.put((index, None, error))


class Pool:
    """
    Run the chunks in a pool of ``workers`` spawned processes on this machine (a slot each).

    Each worker runs the engine on one thread (``NUMBA_NUM_THREADS=1`` in its environment
    from its start, before numba is imported), so that the workers use one core each, and
    ignores SIGINT and SIGTERM: the sweep's process handles them, closing the pool. The
    chunks outstanding when a worker dies (killed, out of memory: BrokenProcessPool) run
    again in a fresh pool; a chunk outstanding in two broken pools raises ChunkFailed.

    """

    def __init__(self, workers: int):
        self._workers = workers
        self._outstanding = {}  # future: (index, fn, args)
        self._lost = set()  # the chunks outstanding in a pool that broke
        self._executor, self._started = _start_pool(workers)

    def slots(self) -> int:
        """Return the number of worker processes."""
        return self._workers

    def submit(self, index, fn, args):
        """Send chunk number index, the call ``fn(*args)``, to the pool."""
        from concurrent.futures.process import BrokenProcessPool
        try:
            future = self._executor.submit(fn, *args)
        except BrokenProcessPool:  # a worker died since the last result
            self._restart()
            future = self._executor.submit(fn, *args)
        self._outstanding[future] = (index, fn, args)

    def next_done(self):
        """Wait for any chunk to finish; return (index, result)."""
        from concurrent.futures import FIRST_COMPLETED, wait
        from concurrent.futures.process import BrokenProcessPool
        while True:
            with signals_held():  # see WAIT
                done, _ = wait(self._outstanding, timeout=WAIT, return_when=FIRST_COMPLETED)
            if not done:
                continue
            future = min(done, key=lambda f: self._outstanding[f][0])
            if not isinstance(future.exception(), BrokenProcessPool):
                return self._outstanding.pop(future)[0], future.result()
            self._restart()

    def _restart(self):
        """Run the chunks the broken pool had not finished again, in a fresh pool."""
        from concurrent.futures.process import BrokenProcessPool
        _stop(self._executor, kill=True)  # then every chunk it had not finished is marked
        lost = [future for future in self._outstanding
                if isinstance(future.exception(), BrokenProcessPool)]
        # In order of index (unique: the chunks' data is never compared).
        calls = sorted(self._outstanding.pop(future) for future in lost)
        twice = [index for index, _, _ in calls if index in self._lost]
        if twice:
            raise ChunkFailed(f'the process pool lost chunk {twice[0]} twice: a worker '
                              'process died while it was outstanding (killed, or out of '
                              'memory?)')
        self._lost.update(index for index, _, _ in calls)
        self._executor, self._started = _start_pool(self._workers)
        for index, fn, args in calls:
            self.submit(index, fn, args)

    def close(self):
        """Cancel the chunks not finished yet and stop the workers."""
        running = [future for future in self._outstanding if not future.cancel()]
        _stop(self._executor, kill=any(not future.done() for future in running + self._started))
        self._outstanding.clear()


def _start_pool(workers: int):
    """
    Return a ProcessPoolExecutor of workers spawned processes, and the futures of their start.

    Spawned, not forked: a fork of a process whose engine has run OpenMP threads is unsafe
    (GNU OpenMP ends the child). The workers inherit this process's environment and signal
    mask when they start: both are set for them meanwhile. SIGINT and SIGTERM blocked from
    their first instruction, then ignored (_worker_start), leave no moment at which a
    Ctrl-C on the terminal (sent to every process of the group) would end one.

    """
    from concurrent.futures import ProcessPoolExecutor
    import multiprocessing
    executor = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context('spawn'),
                                   initializer=_worker_start, initargs=(os.getpid(),))
    try:
        with _worker_settings():
            # Python 3.11's executor starts a spawned process at each submit while none is
            # idle: these calls start them all, now, with the settings above.
            started = [executor.submit(os.getpid) for _ in range(workers)]
    except BaseException:  # an interrupt: the sweep has no pool to close yet
        _stop(executor, kill=True)
        raise
    return executor, started


@contextmanager
def _worker_settings():
    """Within the block, NUMBA_NUM_THREADS is 1 and this thread blocks SIGINT and SIGTERM."""
    held = {signal.SIGINT, signal.SIGTERM}
    threads = os.environ.get('NUMBA_NUM_THREADS')
    os.environ['NUMBA_NUM_THREADS'] = '1'
    signal.pthread_sigmask(signal.SIG_BLOCK, held)
    try:
        yield
    finally:
        if threads is None:
            del os.environ['NUMBA_NUM_THREADS']
        else:
            os.environ['NUMBA_NUM_THREADS'] = threads
        signal.pthread_sigmask(signal.SIG_UNBLOCK, held)  # a signal held back acts here


def _worker_start(parent: int):
    """
    Set up a pool's worker: SIGINT and SIGTERM ignored, killed if parent (a pid) ends.

    The executor's workers would otherwise outlive a sweep killed with SIGKILL: each holds
    both ends of the pipe it reads its chunks from, so it never sees the end of it.

    """
    import ctypes
    held = {signal.SIGINT, signal.SIGTERM}
    for number in held:
        signal.signal(number, signal.SIG_IGN)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, held)
    ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
    if os.getppid() != parent:  # it ended before prctl
        os._exit(1)


def _stop(executor, kill: bool):
    """
    Stop the executor's workers (kill: at once, with SIGKILL) and wait until they end.

    SIGKILL, since the workers ignore SIGTERM: the executor, when one of them dies, sends it
    to the others and waits for them to end, which a worker busy with a chunk, or blocked
    sending its result to a pool that no longer reads, would not do. Python 3.11's executor
    has no public call for it (3.14 adds ``kill_workers``): its ``_processes``.

    """
    if kill:  # (None once shut down)
        for process in list((executor._processes or {}).values()):
            process.kill()
    executor.shutdown(wait=True, cancel_futures=True)


class Dask:
    """
    Run the chunks on the dask.distributed scheduler at address (``tcp://HOST:8786``).

    Each chunk's data travels in its task, held by the scheduler until the chunk is done:
    when a worker dies, the scheduler runs its chunks again elsewhere (up to its
    ``distributed.scheduler.allowed-failures``, 3 by default, then ChunkFailed). Data
    scattered to a worker instead would die with it.

    """

    def __init__(self, address: str, timeout: float):
        distributed = _import_distributed()
        # What goes wrong is said in one line (ChunkFailed, UsageError); dask's own log of
        # it (a lost scheduler; an interrupt within one of its calls, through tornado) is a
        # traceback on stderr. The loggers distributed.config gives a level of their own:
        for name in ('distributed', 'distributed.client', 'tornado', 'tornado.application'):
            logging.getLogger(name).setLevel(logging.CRITICAL)
        self._timeout = timeout
        _check_address(distributed, address)
        _reach(distributed, address, timeout)
        try:
            self._client = distributed.Client(address, timeout=timeout,
                                              set_as_default=False)
        except (OSError, TimeoutError, ValueError) as error:
            raise UsageError(f'--scheduler {address}: cannot connect within {timeout:g} s: '
                             f'{_one_line(error)}') from None
        # The workers died under it, or the connection to the scheduler went (OSError).
        self._lost = (distributed.KilledWorker, CancelledError, OSError)
        self._completed = distributed.as_completed(loop=self._client.loop)
        self._futures = {}
        self._prefix = f'helicoid-sweep-{uuid.uuid4().hex}'

    def slots(self) -> int:
        """Return the threads of the cluster's workers now (at least 1: workers may join)."""
        with self._reaching('the connection to its scheduler'):
            return max(1, sum(self._client.nthreads().values()))

    def submit(self, index, fn, args):
        """Send chunk number index, the call ``fn(*args)``, to the cluster."""
        with self._reaching(f'chunk {index}'), signals_held():  # no half-made Future
            future = self._client.submit(fn, *args, key=f'{self._prefix}-{index}')
        self._futures[future.key] = index
        self._completed.add(future)

    @contextmanager
    def _reaching(self, what):
        """Within the block, a lost cluster raises ChunkFailed (not an output's OSError)."""
        try:
            yield
        except self._lost as error:
            raise ChunkFailed(f'the Dask cluster lost {what}: {_one_line(error)}') from None

    def next_done(self):
        """Wait for any chunk to finish; return (index, result)."""
        future = next(self._completed)
        index = self._futures.pop(future.key)
        try:
            with self._reaching(f'chunk {index}'):
                return index, future.result()
        except (ChunkFailed, Terminated):  # SIGTERM may come while the result is fetched
            raise
        except Exception as error:
            # Most often a scheduler or worker without helicoid_sim, which unpickles the
            # task: dask's RuntimeError then has the ModuleNotFoundError as its cause.
            cause = error.__cause__ or error
            raise ChunkFailed(f'chunk {index} failed on the Dask cluster: '
                              f'{type(cause).__name__}: {_one_line(cause)}') from None

    def close(self):
        """Cancel the chunks not finished yet and disconnect."""
        futures = list(self._completed.futures)
        if futures:
            self._client.cancel(futures)
        self._client.close(timeout=self._timeout)


def _check_address(distributed, address: str):
    """Refuse (UsageError) an address that names no host and port, before any connection."""
    try:
        host, port = distributed.comm.get_address_host_port(address)
    except (ValueError, TypeError) as error:
        raise UsageError(f'--scheduler {address}: not a scheduler address '
                         f'(tcp://HOST:PORT): {_one_line(error)}') from None
    if not host or not 0 < port < 65536:
        raise UsageError(f'--scheduler {address}: not a scheduler address (tcp://HOST:PORT): '
                         f'{"no host" if not host else f"port {port} is not 1 to 65535"}')


def _reach(distributed, address: str, timeout: float):
    """
    Raise UsageError unless a Dask scheduler at address answers within timeout (s).

    Asked before a Client is made: a Client's own connection waits for ever on a server that
    accepts and does not answer, and one that fails half-made writes its errors on stderr
    when it is collected. Anything that answers otherwise than a scheduler is refused too.

    """
    import asyncio

    async def identity():
        remote = distributed.rpc(address, timeout=timeout)
        try:
            return await remote.identity()
        finally:
            await remote.close_rpc()

    try:
        reply = asyncio.run(asyncio.wait_for(identity(), timeout))
    except (asyncio.TimeoutError, TimeoutError):
        raise UsageError(f'--scheduler {address}: cannot connect within {timeout:g} s: no '
                         'answer (--connect-timeout)') from None
    except OSError as error:  # refused, unreachable (distributed's own timeout too)
        raise UsageError(f'--scheduler {address}: cannot connect within {timeout:g} s: '
                         f'{_one_line(error)}') from None
    except Exception as error:  # an answer in another protocol
        raise UsageError(f'--scheduler {address}: what answers there is not a Dask '
                         f'scheduler ({type(error).__name__}: {_one_line(error)})') from None
    if not (isinstance(reply, dict) and reply.get('type') == 'Scheduler'):
        raise UsageError(f'--scheduler {address}: what answers there is not a Dask scheduler')


def _import_distributed():
    try:
        import distributed
    except ImportError:
        raise UsageError('--scheduler needs dask.distributed (pip install '
                         '"dask[distributed]")') from None
    return distributed


def _one_line(error) -> str:
    text = str(error).strip().splitlines()
    return text[0] if text else type(error).__name__
