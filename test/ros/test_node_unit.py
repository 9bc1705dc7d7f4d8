"""
The node's own logic in-process: time keeping, declared parameters, and a failing core.

A stand-in simulator that turns non-finite (or raises) shows that the node never publishes
NaN or Inf, holds the last good state and reports phase ``error`` until a reset.

"""

from dataclasses import replace
import math
import sys

from helicoid_sim.core import PARAMETERS, Params, Sample
from helicoid_sim.core.results import Event
from helicoid_sim.ros.realtime import RealTimeClock, Ticker
import node_harness as harness
import pytest
from rcl_interfaces.msg import ParameterType

# -- RealTimeClock ---------------------------------------------------------------------------


def test_simulated_time_is_steady_time_times_the_factor_without_drift():
    clock = RealTimeClock(steady_ns=5_000, factor=1.0)
    assert [clock.sim_ns(5_000 + k * 10_000_123) for k in range(1000)] == \
        [k * 10_000_123 for k in range(1000)]
    fast = RealTimeClock(steady_ns=0, factor=2.5)
    assert fast.sim_ns(3_600 * 10**9) == 9_000 * 10**9  # an hour: not a nanosecond off


def test_a_late_tick_catches_up_and_time_never_goes_back():
    clock = RealTimeClock(steady_ns=0)
    assert clock.sim_ns(10_000_000) == 10_000_000
    assert clock.sim_ns(61_000_000) == 61_000_000  # 51 ms late: it jumps to where it should be
    assert clock.sim_ns(50_000_000) == 61_000_000  # an older reading does not run it back


def test_a_new_factor_is_anchored_where_time_is():
    clock = RealTimeClock(steady_ns=0, factor=1.0)
    clock.set_factor(0.5, steady_ns=1_000_000_000)
    assert clock.sim_ns(1_000_000_000) == 1_000_000_000
    assert clock.sim_ns(3_000_000_000) == 2_000_000_000
    clock.set_factor(0.0, steady_ns=3_000_000_000)
    assert clock.sim_ns(9_000_000_000) == 2_000_000_000
    with pytest.raises(ValueError, match='real_time_factor must be >= 0'):
        clock.set_factor(-1.0, 0)


def test_pause_stops_time_and_resume_carries_on_from_there():
    clock = RealTimeClock(steady_ns=0)
    assert clock.sim_ns(100) == 100
    clock.pause()
    assert clock.paused and clock.sim_ns(10_000) == 100
    clock.resume(steady_ns=50_000)
    assert not clock.paused and clock.sim_ns(50_007) == 107


def test_the_ticker_keeps_its_rate_against_absolute_deadlines():
    # On a clock of the test's own, calls that take up to 1.2 periods (seeded; 0.85 on
    # average with the loop's cost) must neither drift nor come early: call k is at or after
    # deadline k and never more than max_lag periods behind it (a loop that slept a period
    # after each call would fall 0.85 periods further behind with every call). One call
    # that stalls 20 periods skips the deadlines it missed.
    import random
    import threading
    period = 1_000_000
    clock = {'now': 0}
    rng = random.Random(7)
    times, skipped_before = [], []
    done = threading.Event()

    def read_clock():
        clock['now'] += period // 8  # the loop's own cost, and what lets a wait end
        return clock['now']

    def tick():
        times.append(clock['now'])
        skipped_before.append(ticker.skipped)
        clock['now'] += int(rng.uniform(0.0, 1.2) * period) if len(times) != 100 \
            else 20 * period  # one stall beyond max_lag_periods
        if len(times) == 300:
            done.set()
            return False
        return True

    ticker = Ticker(period, tick, max_lag_periods=10, clock=read_clock)
    ticker.start()
    assert done.wait(30.0)
    ticker.stop()
    assert ticker.skipped > 0 and skipped_before[-1] == ticker.skipped
    # Call k is due at first + (k + deadlines skipped so far) periods: its lateness.
    late = [t - (k + skips) * period for k, (t, skips) in enumerate(zip(times, skipped_before))]
    first = times[0] - period // 8  # the first deadline: the clock read before the first call
    assert min(late) >= first and max(late) < first + 12 * period, (min(late), max(late))


def test_the_ticker_skips_deadlines_it_cannot_keep():
    import time
    calls = []

    def slow_tick():
        calls.append(1)
        time.sleep(0.03)  # 30 periods of 1 ms
        return len(calls) < 3

    ticker = Ticker(1_000_000, slow_tick, max_lag_periods=10)
    ticker.start()
    ticker._thread.join(5.0)
    assert len(calls) == 3 and ticker.skipped >= 40
    with pytest.raises(ValueError):
        Ticker(0, slow_tick)


# -- The node in-process, with a stand-in core -----------------------------------------------


class Recorder:
    """Stands in for a publisher with ``subscribers`` subscriptions: keeps what is published."""

    def __init__(self, subscribers: int = 1):
        self.messages = []
        self.subscribers = subscribers

    def publish(self, msg):
        self.messages.append(msg)

    def get_subscription_count(self) -> int:
        return self.subscribers


class FailingSimulator:
    """
    The Simulator API; after ``good_steps`` advances it fails as ``failure`` says.

    ``error``: as the core does, it holds its last good state with phase error, finished,
    and an error event; ``raise``: it raises (which the core should not). ``ends``, per run
    (the first, then every restart), the advances after which the run ends discharged.

    """

    good_steps = 3
    failure = 'error'
    ends = ()

    def __init__(self, params: Params):
        self.params = params
        self.t = 0.0
        self.steps = 0
        self.runs = 0
        self.events = []
        self.finished = False
        self.phase = 'sliding'
        self.blade_angle = 0.0
        self.blade_speed = params.omega

    def sample(self, phase='sliding') -> Sample:
        return Sample(self.t, phase, 0.03 + self.t, 0.0, self.t, 1.0, 0.0, 1.0,
                      0.0, 0.0, 0.0, 0.0, 0.03, self.t, 9.81, 1.0, 0.0, (0.0, 0.0, 0.0, 1.0))

    def advance_to(self, t: float) -> Sample:
        if self.finished:
            self.t = t
            return replace(self.held, t=t)
        self.steps += 1
        if self.steps > self.good_steps and self.failure == 'raise':
            raise RuntimeError('step size underflow')
        self.t = t
        end = self.ends[self.runs] if self.runs < len(self.ends) else None
        if self.steps > self.good_steps or (end is not None and self.steps > end):
            phase = 'discharged' if end is not None and self.steps > end else 'error'
            self.held = replace(self.last, phase=phase)
            self.finished, self.phase = True, phase
            self.events.append(Event(phase, t, self.held, 'step size underflow'
                                     if phase == 'error' else ''))
            return self.held
        self.last = self.sample()
        return self.last

    def set_params(self, params: Params) -> bool:
        restarted = self.params.needs_restart(params)
        self.params = params
        return restarted

    def reset(self) -> None:
        self.steps, self.finished, self.phase = 0, False, 'sliding'
        self.runs += 1
        self.events.append(Event('restart', self.t, self.sample(), 'reset'))
        if self.runs < len(self.ends) and self.ends[self.runs] == 0:  # ends where it starts
            self.held = self.last = self.sample('in_hole')
            self.finished, self.phase = True, 'in_hole'
            self.events.append(Event('in_hole', self.t, self.held, ''))

    def drop_events(self) -> None:
        self.events.clear()


class Discard:
    """Stands in for a publisher with a subscriber: counts what is published, keeps nothing."""

    count = 0

    def publish(self, msg):
        self.count += 1

    def get_subscription_count(self) -> int:
        return 1


class Logger:
    """
    Stands in for the node's logger: keeps (level, message), or only counts the messages.

    As rclpy's does, it refuses a call site (a line of code) that logs at two severities.

    """

    def __init__(self, keep=True):
        self.lines, self.keep, self.count = [], keep, 0
        self.sites = {}

    def __getattr__(self, level):
        def log(message, **kwargs):
            caller = sys._getframe(1)
            site = (caller.f_code.co_filename, caller.f_lineno)
            if self.sites.setdefault(site, level) != level:
                raise ValueError('Logger severity cannot be changed between calls.')
            self.count += 1
            if self.keep:
                self.lines.append((level, message))
        return log


@pytest.fixture(scope='module')
def context():
    import rclpy
    ctx = rclpy.context.Context()
    rclpy.init(context=ctx, domain_id=1 + (harness.DOMAIN_ID + 50) % 100)
    yield ctx
    rclpy.try_shutdown(context=ctx)


def make_node(context, monkeypatch, overrides=(), simulator=None):
    from helicoid_sim import core
    from helicoid_sim.ros import sim_node
    if simulator is not None:  # the node imports the core's Simulator as it starts
        monkeypatch.setattr(core, 'Simulator', simulator)
    node = sim_node.SimNode(context=context, parameter_overrides=list(overrides))
    # The ticks are not started (start_ticking): the test calls the tick itself.
    node.recorders = {name: Recorder() for name in node._pubs}
    node._pubs = dict(node.recorders)
    node.recorders['clock'] = node._pub_clock = Recorder()
    return node


def published_numbers(node):
    for msg in node.recorders['pose'].messages:
        p, q = msg.pose.position, msg.pose.orientation
        yield from (p.x, p.y, p.z, q.x, q.y, q.z, q.w)
    for msg in node.recorders['velocity'].messages:
        v = msg.twist.linear
        yield from (v.x, v.y, v.z)
    for name in ('normal_force', 'lift_height'):
        yield from (m.data for m in node.recorders[name].messages)
    for name in ('blade_coordinates', 'path', 'markers'):
        for msg in node.recorders[name].messages:
            yield from harness.message_numbers(msg)


@pytest.mark.parametrize('failure', ['error', 'raise'])
def test_a_failing_core_never_reaches_a_topic(context, monkeypatch, failure):
    from std_srvs.srv import Trigger
    monkeypatch.setattr(FailingSimulator, 'failure', failure)
    node = make_node(context, monkeypatch, simulator=FailingSimulator)
    logger = Logger()
    node.get_logger = lambda: logger
    try:
        for _ in range(8):
            node._on_tick()
        phases = [m.data for m in node.recorders['phase'].messages]
        assert phases == ['sliding'] * 3 + ['error'] * 5
        assert all(math.isfinite(v) for v in published_numbers(node))
        poses = node.recorders['pose'].messages
        if failure == 'error':  # the core holds its last good state: it is published
            held = poses[2].pose.position.x
            assert [p.pose.position.x for p in poses[3:]] == [held] * 5
        else:  # the core raised: no state to publish, only the phase
            assert len(poses) == 3
        stamps = [harness.stamp_ns(p.header.stamp) for p in poses]
        assert stamps == sorted(stamps)  # time goes on while the state is held
        errors = [message for level, message in logger.lines if level == 'error']
        assert len(errors) == 1 and 'step size underflow' in errors[0], logger.lines

        node._on_reset(Trigger.Request(), Trigger.Response())
        node._on_tick()
        assert node.recorders['phase'].messages[-1].data == 'sliding'
    finally:
        node.destroy_node()


def test_one_tick_publishes_every_topic_once_with_one_stamp_and_the_blade(
        context, monkeypatch):
    monkeypatch.setattr(FailingSimulator, 'good_steps', 10**9)
    node = make_node(context, monkeypatch, simulator=FailingSimulator)
    try:
        node._sim.blade_angle = -0.25
        node._on_tick()
        stamps = {name: harness.stamp_ns(rec.messages[0].header.stamp)
                  for name, rec in node.recorders.items()
                  if rec.messages and hasattr(rec.messages[0], 'header')}
        assert set(stamps) >= {'pose', 'velocity', 'blade_coordinates', 'blade_state', 'path'}
        stamps.update((m.ns, harness.stamp_ns(m.header.stamp))
                      for m in node.recorders['markers'].messages[0].markers)
        stamps['clock'] = harness.stamp_ns(node.recorders['clock'].messages[0].clock)
        assert len(set(stamps.values())) == 1, stamps
        published = {name for name, rec in node.recorders.items() if rec.messages}
        assert published == set(node.recorders)  # each topic and /clock, once
        assert all(len(rec.messages) == 1 for rec in node.recorders.values())
        blade = node.recorders['blade_state'].messages[0]
        assert list(blade.name) == ['blade_joint']
        assert list(blade.position) == [-0.25] and list(blade.velocity) == [-10.0]
    finally:
        node.destroy_node()


def test_a_volatile_topic_goes_out_only_while_subscribed_and_a_latched_one_always(
        context, monkeypatch):
    import helicoid_sim.ros.messages as messages
    figures, sample_figures = [], messages.sample_figures
    monkeypatch.setattr(messages, 'sample_figures',
                        lambda *a: figures.append(1) or sample_figures(*a))
    node = make_node(context, monkeypatch)
    try:
        assert node._latched == {'phase', 'markers'}
        for recorder in node._pubs.values():
            recorder.subscribers = 0
        node._on_tick()
        published = {name for name, rec in node.recorders.items() if rec.messages}
        assert published == {'phase', 'markers', 'clock'}
        assert figures == []  # the power figures, the costliest, not even computed
        node._pubs['power'].subscribers = node._pubs['pose'].subscribers = 1
        node._on_tick()
        published = {name for name, rec in node.recorders.items() if rec.messages}
        assert published == {'phase', 'markers', 'clock', 'power', 'pose'}
        assert len(figures) == 1
        # The path kept both poses, the one published and the one not: a late subscriber
        # gets the whole path.
        assert len(node._views.path.message().poses) == 2
    finally:
        node.destroy_node()


def diagnostics_of(node):
    """Publish the node's diagnostics once; return the status it published."""
    node._pub_diagnostics = recorder = Recorder()
    node._on_diagnostics()
    (status,) = recorder.messages[-1].status
    return status


def test_diagnostics_go_to_error_after_a_physics_failure_until_a_reset(context, monkeypatch):
    from diagnostic_msgs.msg import DiagnosticStatus
    from std_srvs.srv import Trigger
    monkeypatch.setattr(FailingSimulator, 'failure', 'raise')
    node = make_node(context, monkeypatch, simulator=FailingSimulator)
    try:
        for _ in range(5):
            node._on_tick()
        status = diagnostics_of(node)
        assert status.level == DiagnosticStatus.ERROR
        assert status.message.startswith('physics failed: the simulator failed at t = ')
        assert status.message.endswith('RuntimeError: step size underflow')
        assert {kv.key: kv.value for kv in status.values}['phase'] == 'error'
        node._on_reset(Trigger.Request(), Trigger.Response())
        node._on_tick()
        status = diagnostics_of(node)
        assert status.level != DiagnosticStatus.ERROR
        assert {kv.key: kv.value for kv in status.values}['phase'] == 'sliding'
    finally:
        node.destroy_node()


class SlowSimulator(FailingSimulator):
    """A core whose every advance takes 30 ms: 3 periods of a 100 Hz node."""

    good_steps = 10**9

    def advance_to(self, t: float) -> Sample:
        import time
        time.sleep(0.03)
        return super().advance_to(t)


def test_diagnostics_warn_when_a_held_up_tick_loses_the_rate(context, monkeypatch):
    from diagnostic_msgs.msg import DiagnosticStatus
    node = make_node(context, monkeypatch, simulator=SlowSimulator)
    try:
        node.start_ticking()
        assert harness.wait_until(lambda: node._ticker.calls >= 10, timeout=10.0)
        status = diagnostics_of(node)
    finally:
        node.stop_ticking()
        node.destroy_node()
    values = {kv.key: kv.value for kv in status.values}
    assert status.level == DiagnosticStatus.WARN, status.message
    assert status.message.startswith('not keeping rate_hz: ')
    assert float(values['tick_rate_hz']) < 40.0 and values['rate_hz'] == '100'


def test_omega_cmd_sets_the_omega_parameter_and_refuses_nan_or_out_of_range(
        context, monkeypatch):
    from std_msgs.msg import Float64
    monkeypatch.setattr(FailingSimulator, 'good_steps', 10**9)
    node = make_node(context, monkeypatch, simulator=FailingSimulator)
    try:
        node._on_omega_cmd(Float64(data=15.5))
        assert node.get_parameter('omega').value == 15.5 and node._params.omega == 15.5
        assert node._sim.params.omega == 15.5
        for bad in (math.nan, math.inf, 1000.5, -2000.0):
            node._on_omega_cmd(Float64(data=bad))
            assert node.get_parameter('omega').value == 15.5 and node._sim.params.omega == 15.5
    finally:
        node.destroy_node()


def test_omega_cmd_with_a_limit_sets_the_target_and_the_blade_ramps_to_it(context, monkeypatch):
    from rclpy.parameter import Parameter
    from std_msgs.msg import Float64
    node = make_node(context, monkeypatch)
    try:
        assert node.set_parameters([Parameter('omega_accel_limit', value=20.0)])[0].successful
        start = node._sim.blade_speed
        node._on_omega_cmd(Float64(data=start + 10.0))
        # The parameter is the target; the blade is where the ramp has got to.
        assert node.get_parameter('omega').value == start + 10.0
        assert node._sim.blade_speed == start
        node._sim.advance_to(node._sim.t + 0.25)
        assert node._sim.blade_speed == pytest.approx(start + 5.0, abs=1e-12)
        node._sim.advance_to(node._sim.t + 0.5)
        assert node._sim.blade_speed == start + 10.0
    finally:
        node.destroy_node()


@pytest.mark.parametrize('ends', [(2,), (2, 0)])
def test_a_failed_restart_ends_the_run_once_in_error(context, monkeypatch, ends):
    # on_end restart: the first run ends (discharged) after 2 advances; the restarted one
    # fails (phase error, the core's integration) after 3, or ends at once where it starts.
    # Either would fail again on every tick: the run ends once, logged at ERROR, no loop.
    from rclpy.parameter import Parameter
    monkeypatch.setattr(FailingSimulator, 'ends', ends)
    node = make_node(context, monkeypatch, [Parameter('on_end', value='restart')],
                     simulator=FailingSimulator)
    logger = Logger()
    node.get_logger = lambda: logger
    try:
        for _ in range(100):
            node._on_tick()
        assert node._sim.runs == 1  # one restart, never another
        phases = [m.data for m in node.recorders['phase'].messages]
        assert phases[:3] == ['sliding', 'sliding', 'discharged']
        assert phases[-1] == ('error' if ends == (2,) else 'in_hole')
        assert len(set(phases[-90:])) == 1
        errors = [message for level, message in logger.lines if level == 'error']
        assert 1 <= len(errors) <= 2 and len(logger.lines) <= 6, logger.lines
        assert 'call reset' in errors[-1]
    finally:
        node.destroy_node()


@pytest.mark.slow
def test_memory_stays_flat_over_1000_restarts(context, monkeypatch):
    # The real core, ending every 10 us (end_time) and restarted (on_end restart) at every
    # tick, on a clock of the test's own: what 1,000 more restarts leave allocated (the
    # event list kept across restarts grew by about 4 KB a restart).
    import gc
    import tracemalloc
    from rclpy.parameter import Parameter
    from helicoid_sim.ros import sim_node

    class Clock:
        now = 0

        @classmethod
        def monotonic_ns(cls):
            cls.now += 20_000  # 20 us of simulated time a tick: a run and a restart
            return cls.now

    monkeypatch.setattr(sim_node, 'time', Clock)
    node = make_node(context, monkeypatch, [Parameter('on_end', value='restart'),
                                            Parameter('end_time', value=1e-5),
                                            Parameter('casing', value=False)])
    logger = Logger(keep=False)
    node.get_logger = lambda: logger
    for name in node._pubs:  # publish to nothing: the test's recorders would keep it all
        node._pubs[name] = node._pub_clock = Discard()
    resets = []
    reset = node._sim.reset
    monkeypatch.setattr(node._sim, 'reset', lambda: resets.append(1) or reset())
    try:
        for _ in range(200):  # warm up: caches, the path filling to path_length
            node._on_tick()
        tracemalloc.start()
        gc.collect()
        before = tracemalloc.take_snapshot()
        for _ in range(1000):
            node._on_tick()
        gc.collect()
        after = tracemalloc.take_snapshot()
        tracemalloc.stop()
        assert len(resets) >= 1199  # a restart at every tick but the first
        grown = sum(stat.size_diff for stat in after.compare_to(before, 'filename'))
        assert grown < 20_000, [str(s) for s in after.compare_to(before, 'lineno')[:5]]
    finally:
        node.destroy_node()


def test_every_core_parameter_is_declared_from_the_table(context, monkeypatch):
    node = make_node(context, monkeypatch)
    try:
        for spec in PARAMETERS:
            d = node.describe_parameter(spec.name)
            expected = {float: ParameterType.PARAMETER_DOUBLE, bool: ParameterType.PARAMETER_BOOL,
                        str: ParameterType.PARAMETER_STRING}[spec.type]
            assert d.type == expected, spec.name
            assert node.get_parameter(spec.name).value == spec.default
            assert d.description.startswith(spec.description)
            assert not d.read_only
            if spec.unit:
                assert f'[{spec.unit}]' in d.description
            if spec.type is float:
                r = d.floating_point_range[0]
                assert (r.from_value, r.to_value) == (spec.low, spec.high), spec.name
            restart = 'restarts the particle' in d.description
            assert restart == (not spec.live), spec.name
        for name, read_only in (('rate_hz', True), ('frame_id', True), ('publish_clock', True),
                                ('real_time_factor', False), ('on_end', False)):
            assert node.describe_parameter(name).read_only == read_only
        assert node.describe_parameter('on_end').additional_constraints == \
            'one of: hold, restart'
    finally:
        node.destroy_node()


def test_integer_overrides_for_doubles_become_doubles(context, monkeypatch):
    from rclpy.parameter import Parameter
    node = make_node(context, monkeypatch,
                     [Parameter('omega', value=20), Parameter('rate_hz', value=250)])
    try:
        assert node.get_parameter('omega').type_ == Parameter.Type.DOUBLE
        assert node.get_parameter('omega').value == 20.0
        assert node.get_parameter('rate_hz').value == 250.0
        assert node.describe_parameter('omega').floating_point_range[0].to_value == 1000.0
        result = node.set_parameters([Parameter('friction', value=1)])[0]
        assert result.successful and node.get_parameter('friction').value == 1.0
    finally:
        node.destroy_node()


def test_standing_time_repeats_only_the_clock_until_something_changes(context, monkeypatch):
    from rclpy.parameter import Parameter
    from std_srvs.srv import SetBool, Trigger
    monkeypatch.setattr(FailingSimulator, 'good_steps', 10**9)
    node = make_node(context, monkeypatch, [Parameter('real_time_factor', value=0.0)],
                     simulator=FailingSimulator)
    try:
        for _ in range(5):
            node._on_tick()
        assert len(node.recorders['pose'].messages) == 1  # t stands at 0: one state
        assert len(node.recorders['clock'].messages) == 5
        node._on_reset(Trigger.Request(), Trigger.Response())
        node._on_tick()
        node._on_tick()
        assert len(node.recorders['pose'].messages) == 2  # the reset's new state, once,
        stamps = [harness.stamp_ns(m.header.stamp) for m in node.recorders['pose'].messages]
        assert stamps == [0, 1]  # 1 ns on: no stamp carries two states
        clock = [harness.stamp_ns(m.clock) for m in node.recorders['clock'].messages]
        assert clock[-1] == 1 and clock == sorted(clock)

        node.set_parameters([Parameter('real_time_factor', value=1.0)])
        node._on_tick()
        paused = node._on_pause(SetBool.Request(data=True), SetBool.Response())
        t_pause = harness.stamp_ns(node.recorders['pose'].messages[-1].header.stamp)
        assert t_pause > 0 and paused.message == f'paused at t = {t_pause / 1e9:.9f} s'
        n = len(node.recorders['pose'].messages)
        for _ in range(3):
            node._on_tick()
        assert len(node.recorders['pose'].messages) == n
        assert harness.stamp_ns(node.recorders['clock'].messages[-1].clock) == t_pause
    finally:
        node.destroy_node()
