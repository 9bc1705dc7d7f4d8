"""
Where a sweep's chunks run: in this process, or on a Dask cluster; results back in order.

A back end runs calls ``fn(*args)`` (a chunk each) and gives their results back as they
finish: ``submit(index, fn, args)``, ``next_done() -> (index, result)``, ``slots()`` (how
many chunks it runs at once) and ``close()`` (cancel what is outstanding). ``in_order``
drives one over a sequence of chunks and yields their results in the order of the sequence,
whatever the order they finish in, so the output does not depend on the back end.

``Local`` runs the chunks here, one after the other: the batch engine is vectorized over the
members of a chunk (and, compiled, parallel inside one call), so a process pool gave no more
on this machine (the README has the figures). ``Dask`` sends them to a dask.distributed
scheduler, which is imported only then.

"""

from concurrent.futures import CancelledError
from contextlib import contextmanager
import logging
import uuid

from .common import RunError, Terminated, UsageError


class ChunkFailed(RunError):
    """A chunk the cluster could not run (workers kept dying under it, or it raised)."""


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
    """Run each chunk in this process, when its result is asked for (one slot)."""

    def __init__(self):
        self._queue = []

    def slots(self) -> int:
        """Return 1: one chunk at a time (the engine itself may use every core)."""
        return 1

    def submit(self, index, fn, args):
        """Queue chunk number index: the call ``fn(*args)``."""
        self._queue.append((index, fn, args))

    def next_done(self):
        """Run the oldest queued chunk; return (index, result)."""
        index, fn, args = self._queue.pop(0)
        return index, fn(*args)

    def close(self):
        """Forget the queued chunks."""
        self._queue.clear()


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
        with self._reaching(f'chunk {index}'):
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
