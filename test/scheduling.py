"""
The order of the suite under pytest-xdist (``make test``): units of tests, the longest first.

A unit runs on one worker, in order. The tests under ros/ are one unit, so that one node test
runs at a time, as alone, on the one ROS_DOMAIN_ID of the run. So is package/: few tests,
but long ones (the pip install, the linters). Any other module is a unit of its own, so that
its module fixtures (the Dask cluster, say) are set up once.

The ros unit starts first on one worker and package/ on the other; the other units follow,
the longest first by the time their tests took in the last run (pytest's cache), so that
the workers end together. Without a record a unit counts one second per test.

UnitScheduling implements xdist's scheduler protocol (xdist.scheduler.protocol.Scheduling)
through the public hook ``pytest_xdist_make_scheduler``. A worker that crashes reports the
test it was running as the crashed one, and that test is not run again; the rest of its
units go back to the queue, whole.

"""

import collections

DURATIONS_KEY = 'helicoid_sim/durations'
UNRECORDED = 1.0  # s: a test without a recorded time
# A worker gets its next unit when this many of its tests or fewer are left to run.
LOW_WATER = 2


def recorded_durations(config) -> dict:
    """Return {nodeid: seconds} from pytest's cache ({} without the cacheprovider)."""
    cache = getattr(config, 'cache', None)
    return dict(cache.get(DURATIONS_KEY, {})) if cache is not None else {}


def record_durations(config, durations: dict) -> None:
    """Merge {nodeid: seconds} into the record in pytest's cache, if there is one."""
    cache = getattr(config, 'cache', None)
    if cache is not None and durations:
        cache.set(DURATIONS_KEY, {**recorded_durations(config), **durations})


class UnitScheduling:
    """An xdist scheduler: whole units, the first ones named, then the longest first."""

    def __init__(self, config, folders, numnodes: int):
        self.config = config
        self.folders = folders  # the folders that are units, in the order they start
        self.numnodes = numnodes
        self.collections = {}  # node -> its list of nodeids
        self.pending = {}  # node -> {nodeid: index in its collection} not yet reported
        self.order = {}  # node -> its assigned nodeids in order of assignment
        self.queue = None  # the units not yet assigned: lists of nodeids, the next first
        self.collection = None

    @property
    def nodes(self):
        """Return the workers."""
        return list(self.pending)

    @property
    def collection_is_completed(self) -> bool:
        """Tell whether every first worker has sent its collection."""
        return len(self.collections) >= self.numnodes

    @property
    def tests_finished(self) -> bool:
        """Tell whether no test is left, but the last one or two running."""
        return (self.collection_is_completed and not self.queue
                and all(len(p) < LOW_WATER for p in self.pending.values()))

    @property
    def has_pending(self) -> bool:
        """Tell whether a test is left to run or to report."""
        return bool(self.queue) or any(self.pending.values())

    def add_node(self, node) -> None:
        """Take a new worker."""
        self.pending[node] = {}
        self.order[node] = []

    def add_node_collection(self, node, collection) -> None:
        """Take a worker's collection; a worker started later must collect the same."""
        if self.collection is not None and list(collection) != self.collection:
            raise RuntimeError(f'worker {node.gateway.id} collected other tests than the first')
        self.collections[node] = list(collection)

    def unit_of(self, nodeid: str) -> str:
        """Return the unit of a test: its folder if that is a unit, else its module."""
        module = nodeid.split('::', 1)[0]
        return next((folder for folder in self.folders if module.startswith(folder)), module)

    def units(self, collection) -> list:
        """Return the collection cut into units, in the order they are to start."""
        units = collections.defaultdict(list)
        for nodeid in collection:
            units[self.unit_of(nodeid)].append(nodeid)
        seconds = recorded_durations(self.config)

        def rank(item):
            name, nodeids = item
            first = self.folders.index(name) if name in self.folders else len(self.folders)
            return first, -sum(seconds.get(nodeid, UNRECORDED) for nodeid in nodeids)
        return [nodeids for _, nodeids in sorted(units.items(), key=rank)]

    def schedule(self) -> None:
        """Cut the collection into units at the first call; give each worker work."""
        if self.collection is None:
            first = next(iter(self.collections.values()))
            differing = [n.gateway.id for n, c in self.collections.items() if c != first]
            if differing:
                raise RuntimeError(f'workers {differing} collected other tests than the first')
            self.collection = first
            self.queue = collections.deque(self.units(first))
        for node in self.nodes:
            self.reschedule(node)

    def reschedule(self, node) -> None:
        """Give the worker its next unit when it is nearly through; stop it when none is left."""
        if node.shutting_down:
            return
        if not self.queue:
            node.shutdown()
            return
        if len(self.pending[node]) > LOW_WATER:
            return
        unit = self.queue.popleft()
        indices = {nodeid: self.collections[node].index(nodeid) for nodeid in unit}
        self.pending[node].update(indices)
        self.order[node].extend(unit)
        node.send_runtest_some(list(indices.values()))

    def mark_test_complete(self, node, item_index: int, duration: float = 0) -> None:
        """Take the report of a test; give the worker more work if it is nearly through."""
        self.pending[node].pop(self.collections[node][item_index], None)
        self.reschedule(node)

    def mark_test_pending(self, item: str) -> None:
        """Not supported: a unit is never split."""
        raise NotImplementedError

    def remove_pending_tests_from_node(self, node, indices) -> None:
        """Not supported: a unit is never split (work stealing)."""
        raise NotImplementedError

    def remove_node(self, node):
        """
        Drop a worker; return the test it was running if it crashed, else None.

        That test is reported as crashed and not run again: run after the crash it would lack
        the module state its earlier tests made. The worker's other tests go back to the
        queue, each unit whole and first.

        """
        pending = self.pending.pop(node)
        order = self.order.pop(node)
        if not pending:
            return None
        left = [nodeid for nodeid in order if nodeid in pending]
        crashed, rest = left[0], left[1:]
        returned = collections.defaultdict(list)
        for nodeid in rest:
            returned[self.unit_of(nodeid)].append(nodeid)
        self.queue.extendleft(reversed(list(returned.values())))
        for other in self.nodes:
            self.reschedule(other)
        return crashed
