"""
Helpers for the node tests: the colcon-built package, node processes, and a DDS tester.

The tests run the executable that ``ros2 run helicoid_sim sim_node`` runs
(install/helicoid_sim/lib/helicoid_sim/sim_node, found through AMENT_PREFIX_PATH) as a
separate process on a ROS_DOMAIN_ID of their own, and talk to it over DDS with rclpy.

Every wait has a deadline scaled to the machine: :func:`deadline` multiplies a time that is
ample on an idle machine by :func:`slowdown`, measured once per process (how much of the CPU
a busy loop gets here) or given as ``HELICOID_SIM_TEST_SLOWDOWN``. A node's start-up is waited
for (:meth:`NodeProcess.wait_until_started`), not timed.

Which build: ``HELICOID_SIM_INSTALL`` (the install base, e.g. ``install/``, which ``make test``
builds and sets) when given; otherwise the tests colcon-build the repository into a
temporary directory first.

"""

import functools
import math
import os
import pathlib
import signal
import subprocess
import sys
import tempfile
import time

# Names the node tests take from here.
from helpers import REPO, run_cli, run_cli_process, source_env  # noqa: F401

PACKAGE = 'helicoid_sim'
EXECUTABLE = 'sim_node'


def domain_id(environ=os.environ, pid: int = None) -> int:
    """
    Return the ROS_DOMAIN_ID of this test run: the environment's when set, else 1 + pid % 100.

    One domain per test run, so parallel runs and other ROS users on the machine don't mix;
    two suites run at once are kept apart for sure by giving each its own ROS_DOMAIN_ID.

    """
    given = environ.get('ROS_DOMAIN_ID', '').strip()
    if not given:
        return 1 + (os.getpid() if pid is None else pid) % 100
    if not given.isdigit() or not 0 <= int(given) <= 232:
        raise ValueError(f'ROS_DOMAIN_ID={given!r}: give an integer in [0, 232]')
    return int(given)


# DDS discovery stays on this machine.
DOMAIN_ID = domain_id()
ROS_ENV = {
    'ROS_DOMAIN_ID': str(DOMAIN_ID),
    'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST',
    'RCUTILS_COLORIZED_OUTPUT': '0',
    'PYTHONUNBUFFERED': '1',
}


def build_install_base() -> pathlib.Path:
    """Return the colcon install base holding helicoid_sim: given, or built now in a temp dir."""
    given = os.environ.get('HELICOID_SIM_INSTALL')
    if given:
        base = pathlib.Path(given).resolve()
        if not (base / PACKAGE / 'lib' / PACKAGE / EXECUTABLE).exists():
            raise RuntimeError(f'HELICOID_SIM_INSTALL={given} holds no {PACKAGE} build')
        return base
    work = pathlib.Path(tempfile.mkdtemp(prefix='helicoid_sim_colcon_'))
    colcon = pathlib.Path(sys.executable).with_name('colcon')
    command = [str(colcon) if colcon.exists() else 'colcon', '--log-base', str(work / 'log'),
               'build', '--paths', str(REPO), '--build-base', str(work / 'build'),
               '--install-base', str(work / 'install')]
    # Its install step compiles the engine into the install's cache (setup.py).
    done = subprocess.run(command, cwd=work, capture_output=True, text=True, timeout=900)
    if done.returncode != 0:
        raise RuntimeError(f'colcon build failed:\n{done.stdout}\n{done.stderr}')
    return work / 'install'


@functools.lru_cache(maxsize=None)
def install_base() -> pathlib.Path:
    """Return the install base for this test session (built at most once)."""
    return build_install_base()


def closed_unbounded() -> dict:
    """Return the values of config/closed.yaml with casing false (the START_ARGS of tests)."""
    import yaml
    with open(REPO / 'config' / 'closed.yaml') as f:
        values = yaml.safe_load(f)['helicoid_sim']['ros__parameters']
    values['casing'] = False
    return values


def alias_bomb(levels: int = 9, width: int = 9) -> str:
    """Return a params file whose aliases expand to width ** levels strings (issue 14's)."""
    lines = ['helicoid_sim:', '  ros__parameters:', '    qos_overrides.x: &a0 [lol]']
    for level in range(1, levels):
        items = ', '.join([f'*a{level - 1}'] * width)
        lines.append(f'    qos_overrides.x{level}: &a{level} [{items}]')
    return '\n'.join(lines) + '\n'


SLOWDOWN_ENV = 'HELICOID_SIM_TEST_SLOWDOWN'
MAX_SLOWDOWN = 20.0
START_TIMEOUT = 60.0  # s on an idle machine: a node's start (imports, DDS) takes 1 to 3 s


@functools.lru_cache(maxsize=None)
def slowdown() -> float:
    """
    Return how much slower than an idle machine this one runs now: 1 or more.

    ``HELICOID_SIM_TEST_SLOWDOWN`` when set; otherwise the wall time over the CPU time of a
    busy loop of 0.2 s, which is the share of a core this process gets (beside two processes
    that keep both cores of a 2-core machine busy, about 2). Measured once per process, at
    the first wait; at most MAX_SLOWDOWN.

    """
    given = os.environ.get(SLOWDOWN_ENV, '').strip()
    if given:
        try:
            factor = float(given)
        except ValueError:
            raise ValueError(f'{SLOWDOWN_ENV}={given!r}: give a number, 1 or more') from None
        if not factor >= 1.0:
            raise ValueError(f'{SLOWDOWN_ENV}={given!r}: give a number, 1 or more')
        return min(factor, MAX_SLOWDOWN)
    wall0, cpu0 = time.perf_counter(), time.thread_time()
    while time.perf_counter() - wall0 < 0.2:
        sum(range(1000))
    wall, cpu = time.perf_counter() - wall0, time.thread_time() - cpu0
    return min(max(1.0, wall / max(cpu, 1e-3)), MAX_SLOWDOWN)


def deadline(seconds: float) -> float:
    """Return ``seconds``, ample on an idle machine, scaled to this one (:func:`slowdown`)."""
    return seconds * slowdown()


def waited(timeout: float) -> str:
    """Return how long a wait of ``timeout`` (idle-machine seconds) lasted, for a message."""
    return f'{deadline(timeout):.1f} s ({timeout:g} s x {slowdown():.2f}, the slowdown)'


def wait_until(condition, timeout: float = 10.0, poll: float = 0.02) -> bool:
    """
    Poll ``condition()`` until it is true; tell whether it became true within the deadline.

    ``timeout`` is in seconds on an idle machine; the wait lasts :func:`deadline` of it.

    """
    end = time.monotonic() + deadline(timeout)
    while True:
        if condition():
            return True
        if time.monotonic() >= end:
            return False
        time.sleep(poll)  # for conditions with no event to wait on (a log file, a process)


def sourced_environment(install_base: pathlib.Path) -> dict:
    """Return the environment after ``source install/setup.bash``, as a user's shell has it."""
    env = {k: v for k, v in os.environ.items()
           if k not in ('AMENT_PREFIX_PATH', 'COLCON_PREFIX_PATH')}
    script = f'source {install_base / "setup.bash"} && env -0'
    out = subprocess.run(['bash', '-c', script], env=env, capture_output=True, check=True,
                         timeout=60).stdout
    sourced = dict(item.split('=', 1) for item in out.decode().split('\0') if '=' in item)
    sourced.update(ROS_ENV)
    return sourced


def find_executable(env: dict, package: str = PACKAGE, executable: str = EXECUTABLE) -> str:
    """
    Find an executable the way ``ros2 run`` does, or raise LookupError.

    The package's prefix is the first entry of AMENT_PREFIX_PATH that holds the ament index
    marker share/ament_index/resource_index/packages/<package>; the executable is the file
    <prefix>/lib/<package>/<executable>, which must have its executable bit set.

    """
    for prefix in env.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        if not prefix:
            continue
        marker = pathlib.Path(prefix, 'share', 'ament_index', 'resource_index', 'packages',
                              package)
        if marker.is_file():
            path = pathlib.Path(prefix, 'lib', package, executable)
            if path.is_file() and os.access(path, os.X_OK):
                return str(path)
            raise LookupError(f'no executable {executable} in {path.parent}')
    raise LookupError(f'package {package} not found in AMENT_PREFIX_PATH')


def running_node(env: dict, args, tmp_path_factory, name: str = 'node'):
    """
    Yield the colcon-built sim_node started with args, for a module fixture; kill it after.

    The process's ``changes`` list is for the test's record of what the node applied, as
    (t_ns, what, values), to replay offline.

    """
    process = NodeProcess(find_executable(env), env, args, tmp_path_factory.mktemp(name))
    process.changes = []
    process.wait_until_started()
    yield process
    process.kill()


STARTED = 'stamps = simulated time'  # in the line sim_node logs when it is up (sim_node.py)


class NodeProcess:
    """A sim_node process with its output in a file; stop it with a signal."""

    def __init__(self, executable: str, env: dict, ros_args=(), log_dir=None):
        self.args = [executable, '--ros-args', *ros_args]
        log_dir = pathlib.Path(log_dir or tempfile.mkdtemp(prefix='helicoid_sim_node_'))
        self.log_path = log_dir / f'sim_node_{time.monotonic_ns()}.log'
        self._log = open(self.log_path, 'w')
        self.process = subprocess.Popen(self.args, env=env, cwd=REPO, stdout=self._log,
                                        stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)

    def output(self) -> str:
        """Return everything the process printed so far."""
        if not self._log.closed:
            self._log.flush()
        return self.log_path.read_text()

    def wait_for_output(self, text: str, timeout: float = 10.0) -> bool:
        """Wait until the process printed ``text``; tell whether it did."""
        wait_until(lambda: text in self.output() or self.process.poll() is not None, timeout)
        return text in self.output()

    def wait_until_started(self, timeout: float = START_TIMEOUT) -> None:
        """
        Wait until the node logged its start line (its first tick follows), or raise.

        A start is waited for, not timed: on a loaded machine its imports alone may take
        tens of seconds, and every later wait of a test counts from here.

        """
        if not self.wait_for_output(STARTED, timeout):
            raise RuntimeError(f'{self.args} did not start in {waited(timeout)}:\n'
                               f'{self.output()}')

    def stop(self, sig=signal.SIGINT, timeout: float = 2.0):
        """
        Send ``sig``; return (exit code, seconds taken), or (None, seconds waited) if it hangs.

        The wait lasts :func:`deadline` of ``timeout`` (idle-machine seconds).

        """
        if self.process.poll() is not None:
            return self.process.returncode, 0.0
        start = time.monotonic()
        self.process.send_signal(sig)
        try:
            code = self.process.wait(timeout=deadline(timeout))
        except subprocess.TimeoutExpired:
            return None, time.monotonic() - start
        return code, time.monotonic() - start

    def assert_stops(self, sig=signal.SIGINT, within: float = 2.0) -> float:
        """
        Assert that ``sig`` ends the node with exit 0 and no traceback; return the seconds.

        The promise is ``within`` seconds on an idle machine; a loaded one gets
        :func:`deadline` of it (a stop needs CPU time: rclpy's and DDS's teardown).

        """
        assert self.process.poll() is None, self.output()
        code, seconds = self.stop(sig, within)
        assert code == 0, f'exit {code} after {seconds:.2f} s, limit {waited(within)}:\n' \
            f'{self.output()}'
        assert 'Traceback' not in self.output()
        return seconds

    def kill(self):
        """
        End the process for good (teardown): SIGINT first, SIGKILL if it is still there.

        A node stopped by SIGINT tells the other participants that it leaves (they drop it
        within 0.2 s here); a killed one stays in their discovery until its lease runs out,
        20 s later, and its removal then lands in whatever they do: this suite's process
        crashed in rclpy's destroy_node at such a moment.

        """
        if self.stop(signal.SIGINT, timeout=5.0)[0] is None:
            self.process.kill()
            self.process.wait(timeout=10)
        self._log.close()


def message_numbers(msg):
    """Yield every float of a ROS message, recursively (sequences and nested messages)."""
    if isinstance(msg, float):
        yield msg
    elif isinstance(msg, (list, tuple)) or type(msg).__name__ == 'array':
        for item in msg:
            yield from message_numbers(item)
    elif hasattr(msg, 'get_fields_and_field_types'):
        for name in msg.get_fields_and_field_types():
            yield from message_numbers(getattr(msg, name))


def assert_rviz_accepts(array, frame_id='world'):
    """Assert the rules RViz applies to a MarkerArray (rviz_default_plugins' marker display)."""
    from visualization_msgs.msg import Marker
    keys = [(m.ns, m.id) for m in array.markers]
    assert len(set(keys)) == len(keys), f'duplicate (ns, id): {keys}'
    for marker in array.markers:
        assert marker.header.frame_id == frame_id
        values = list(message_numbers(marker))
        assert values and all(math.isfinite(v) for v in values), marker.ns
        if marker.action == Marker.DELETE:
            continue
        assert marker.action == Marker.ADD
        q = marker.pose.orientation
        assert math.isclose(q.x ** 2 + q.y ** 2 + q.z ** 2 + q.w ** 2, 1.0, abs_tol=1e-12)
        assert marker.color.a > 0.0, marker.ns
        if marker.type == Marker.TRIANGLE_LIST:
            assert len(marker.points) > 0 and len(marker.points) % 3 == 0
            assert (marker.scale.x, marker.scale.y, marker.scale.z) == (1.0, 1.0, 1.0)
        elif marker.type == Marker.LINE_STRIP:
            assert len(marker.points) >= 2 and marker.scale.x > 0.0
        else:
            assert min(marker.scale.x, marker.scale.y, marker.scale.z) > 0.0, marker.ns


def stamp_ns(stamp) -> int:
    """Return a builtin_interfaces/Time as integer nanoseconds."""
    return stamp.sec * 1_000_000_000 + stamp.nanosec


class Tester:
    """
    The test side over DDS: an rclpy node of its own context, recording what it receives.

    Everything waits on conditions with timeouts, spinning the executor meanwhile.

    """

    TOPICS = ('pose', 'velocity', 'normal_force', 'lift_height', 'axial_advance', 'phase',
              'casing_force', 'power', 'specific_energy')
    """The state topics watched, of the node's table (ros/topics.py), which gives their types."""

    def __init__(self, namespace: str = '', watch: bool = True):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        os.environ.update(ROS_ENV)
        self.rclpy = rclpy
        self.context = rclpy.context.Context()
        rclpy.init(context=self.context, domain_id=DOMAIN_ID)
        self.node = rclpy.create_node('helicoid_sim_tester', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.received = {}
        self.arrivals = {}  # topic: time.monotonic_ns() at each message's callback
        self.clock = []
        self.subscriptions = []
        self._clients = {}
        self._clock_sub = None
        if watch:
            self.watch(namespace)

    def watch(self, namespace: str = '') -> None:
        """Subscribe to every state topic of a node in ``namespace`` and to /clock."""
        from helicoid_sim.ros.topics import BY_NAME, message_class
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from rosgraph_msgs.msg import Clock
        # Deep enough for a loaded tester: a reliable reader keeps only its last depth.
        qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        for topic in self.TOPICS:
            msg_type = message_class(BY_NAME[topic].type)
            full = f'{namespace}/{topic}'
            self.received[full], self.arrivals[full] = [], []
            self.subscriptions.append(self.node.create_subscription(
                msg_type, full, self._keeper(full), qos))
        if self._clock_sub is None:
            self._clock_sub = self.node.create_subscription(
                Clock, '/clock', self.clock.append, qos)

    def _keeper(self, topic: str):
        """Return a callback keeping each message of topic and when it arrived."""
        received, arrivals = self.received[topic], self.arrivals[topic]

        def keep(msg):
            received.append(msg)
            arrivals.append(time.monotonic_ns())
        return keep

    def spin_until(self, condition, timeout: float = 10.0) -> bool:
        """
        Spin until ``condition()`` is true; tell whether it became true in time.

        ``timeout`` is in seconds on an idle machine; the wait lasts :func:`deadline` of it.

        """
        end = time.monotonic() + deadline(timeout)
        while not condition():
            left = end - time.monotonic()
            if left <= 0:
                return False
            # One slice always: the executor keeps its wait (and its timeout timer) between
            # calls with the same arguments, and makes new ones for new arguments.
            self.executor.spin_once(timeout_sec=0.05)
        return True

    def wait_for_messages(self, topic: str, count: int, timeout: float = 10.0) -> list:
        """Wait until ``count`` more messages arrived on ``topic``; return the new ones."""
        got = self.received[topic]
        start = len(got)
        ok = self.spin_until(lambda: len(got) >= start + count, timeout)
        assert ok, f'{len(got) - start} of {count} messages on {topic} in {waited(timeout)}'
        return got[start:]

    def wait_for_stamp_after(self, topic: str, t_ns: int, timeout: float = 10.0):
        """
        Wait for a message on ``topic`` stamped after ``t_ns``; return the first such one.

        Counting messages is not enough after a change: a busy tester may still be reading
        what the node published before it.

        """
        got = self.received[topic]

        def after():
            return next((m for m in reversed(got) if stamp_ns(m.header.stamp) > t_ns), None)

        assert self.spin_until(lambda: after() is not None, timeout), \
            f'no message on {topic} stamped after {t_ns} ns in {waited(timeout)}'
        return next(m for m in got if stamp_ns(m.header.stamp) > t_ns)

    def call(self, srv_type, name: str, request, timeout: float = 10.0):
        """
        Call a service, waiting for it to appear; return the response.

        A service's client is made at its first call and kept until :meth:`close`: a client
        destroyed while the middleware's threads may still deliver to it is the kind of race
        that crashes a process (ros2/rclpy#1508), and a test process calls dozens of times.

        """
        client = self._clients.get((srv_type, name))
        if client is None:
            client = self._clients[srv_type, name] = self.node.create_client(srv_type, name)
        assert self.spin_until(client.service_is_ready, timeout), f'no service {name}'
        future = client.call_async(request)
        assert self.spin_until(future.done, timeout), f'no answer from {name}'
        return future.result()

    def set_parameters(self, node: str, values: dict, timeout: float = 10.0):
        """Set parameters through the standard ``<node>/set_parameters`` service."""
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter
        request = SetParameters.Request(
            parameters=[Parameter(k, value=v).to_parameter_msg() for k, v in values.items()])
        return self.call(SetParameters, f'{node}/set_parameters', request, timeout).results

    def get_parameters(self, node: str, names, timeout: float = 10.0) -> dict:
        """Get parameter values through the standard ``<node>/get_parameters`` service."""
        from rcl_interfaces.srv import GetParameters
        from rclpy.parameter import parameter_value_to_python
        response = self.call(GetParameters, f'{node}/get_parameters',
                             GetParameters.Request(names=list(names)), timeout)
        return {n: (v.type, parameter_value_to_python(v))
                for n, v in zip(names, response.values)}

    def close(self) -> None:
        """Destroy the node and shut the context down, once discovery has gone quiet."""
        # Not while discovery reports peers gone (see NodeProcess.kill): two looks at the
        # graph a spin apart agree first (at most 2 s).
        last = [None]

        def settled():
            now = sorted(self.node.get_node_names_and_namespaces())
            same, last[0] = now == last[0], now
            return same
        self.spin_until(settled, timeout=2.0 / slowdown())
        self.executor.remove_node(self.node)
        self.node.destroy_node()
        self.executor.shutdown()
        self.rclpy.try_shutdown(context=self.context)


TOL = 1e-9
"""Agreement of published poses with the offline core: m, and for quaternion components."""


def replay(values: dict, changes, stamps_ns):
    """
    Run the core offline from flat ``values``: advance to each stamp, applying the changes.

    ``changes`` holds (t_ns, kind, value): kind 'params' (a flat dict for with_values) or
    'reset'. A change at t applies after the tick at t, as in the node: the message stamped
    t shows the state before it. Return the samples at ``stamps_ns``.

    """
    from helicoid_sim.core import Params, Simulator
    sim = Simulator(Params.from_flat(values))
    pending = sorted(changes, key=lambda c: c[0])
    out = []
    for t_ns in stamps_ns:
        while pending and pending[0][0] < t_ns:
            at, kind, value = pending.pop(0)
            sim.advance_to(at / 1e9)
            if kind == 'reset':
                sim.reset()
            else:
                sim.set_params(sim.params.with_values(**value))
        out.append(sim.advance_to(t_ns / 1e9))
    return out


def assert_poses_match_offline(poses, values: dict, changes=()):
    """Assert that PoseStamped messages match the offline core to TOL; return its samples."""
    stamps = [stamp_ns(m.header.stamp) for m in poses]
    offline = replay(values, changes, stamps)
    worst, where = 0.0, None
    for msg, sample, t_ns in zip(poses, offline, stamps):
        p, q = msg.pose.position, msg.pose.orientation
        error = max(abs(p.x - sample.x), abs(p.y - sample.y), abs(p.z - sample.z),
                    *(abs(a - b) for a, b in zip((q.x, q.y, q.z, q.w), sample.quaternion)))
        if error > worst:
            worst, where = error, (t_ns, sample.phase)
    assert worst < TOL, (f'poses differ from the offline run by {worst} at {where} (t ns, '
                         f'phase), of {len(stamps)} from {stamps[0]}; changes {list(changes)}')
    return offline


def logged_lines(node: NodeProcess, pattern: str, count: int, timeout: float = 10.0,
                 tester: Tester = None) -> list:
    """
    Wait for ``count`` log lines matching ``pattern``; return the groups of every match.

    With a ``tester``, spin it meanwhile, so that it keeps receiving.

    """
    import re
    regex = re.compile(pattern)

    def logged():
        return len(regex.findall(node.output())) >= count

    ok = tester.spin_until(logged, timeout) if tester else wait_until(logged, timeout)
    assert ok, f'no {count} lines matching {pattern!r} in {waited(timeout)}:\n{node.output()}'
    return regex.findall(node.output())


def logged_times_ns(node: NodeProcess, pattern: str, count: int, timeout: float = 10.0,
                    tester: Tester = None):
    """Wait for ``count`` log lines matching ``pattern`` (group 1: t in s); return t in ns."""
    return [round(float(t) * 1e9) for t in logged_lines(node, pattern, count, timeout, tester)]
