"""
The ROS 2 node ``helicoid_sim``: the live simulation on topics, switched through parameters.

Run it with ``ros2 run helicoid_sim sim_node --ros-args --params-file config/closed.yaml``.
Every tick advances the run (ros/live_run.py: the physics core's particle 0 and the cloud)
to the simulated time ``t = t0 + (steady - steady0) * real_time_factor`` (ros/realtime.py),
converts the state there to messages (ros/messages.py) and publishes them, all with that
stamp and ``frame_id``. The topics, their types, QoS and meanings are the table in
ros/topics.py: ``TOPICS`` once per tick, ``CLOCK`` with ``publish_clock``, ``DIAGNOSTICS``
once a second (ros/diagnostics.py), and ``OMEGA_CMD``, the one it subscribes to. A volatile
topic of ``TOPICS`` goes out only while it has a subscriber, a latched one always. The
parameters are the table in helicoid_sim/parameters/table.py. Services: ``reset``
(std_srvs/Trigger) and ``pause`` (std_srvs/SetBool). The node computes no physics itself.

"""

import sys
import threading
import time
from typing import Dict, List, Optional, Sequence

from diagnostic_msgs.msg import DiagnosticArray
from helicoid_sim.core import ParameterError, Params, Sample
from helicoid_sim.core.results import ERROR
from helicoid_sim.parameters.files import ParamsFileError
from helicoid_sim.parameters.node_arguments import check_node_arguments
from helicoid_sim.parameters.table import checked, NODE_NAME, SPECS
from helicoid_sim.ros.diagnostics import (diagnostic_array, PERIOD_S as DIAGNOSTICS_PERIOD_S,
                                          simulation_status, TickCount, Window)
from helicoid_sim.ros.markers import Views
from helicoid_sim.ros.messages import clock_message, PoseArrayEncoder, tick_messages
from helicoid_sim.ros.rclpy_parameters import (as_doubles, declare_parameters,
                                               parameter_changes, StartupError, validation,
                                               warn_unknown)
from helicoid_sim.ros.realtime import RealTimeClock, Ticker
from helicoid_sim.ros.spinning import spin_until_shutdown
from helicoid_sim.ros.startup_signals import disarm
from helicoid_sim.ros.topics import (CLOCK, DIAGNOSTICS, message_class, OMEGA_CMD, qos_profile,
                                     TOPICS)
import numpy as np
import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile
from rclpy.qos_overriding_options import QoSOverridingOptions
from rosgraph_msgs.msg import Clock as ClockMsg
from std_msgs.msg import Float64
from std_srvs.srv import SetBool, Trigger


class SimNode(Node):
    """
    The live helicoid simulation: a fixed-rate tick advances the core and publishes.

    Parameters are declared from the parameter table, and changes checked as a whole, by
    ros/rclpy_parameters.py; a refused change names the reason (a ``ParameterError``).
    ``names`` are the parameter names the command line gave (check_node_arguments), to warn
    about those the node does not have.

    """

    def __init__(self, names: Sequence[str] = (), **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        self._params, values = declare_parameters(self)
        warn_unknown(self, names)

        self._frame_id = values['frame_id']
        self._rate_hz = values['rate_hz']
        # The engine (numba) is imported only now, so that bad start-up input is refused
        # without it: 0.4 s of CPU sooner (as core/__init__.py's first use).
        from helicoid_sim.core import jit, Simulator
        from helicoid_sim.ros.live_run import LiveRun
        # A start that must compile the engine (no cache for this install) says so first.
        jit.report_compiles_to(self.get_logger().info)
        # Particle 0 and grains 1 .. particles - 1 of the cloud (live_run.py, stream.py).
        try:
            self._run = LiveRun(Simulator(self._params), values['particles'] - 1,
                                values['on_end'], lambda: self.get_logger())
        except ParameterError as err:  # a combination the cloud cannot run
            raise StartupError(str(err)) from None
        self._cloud_encoder = PoseArrayEncoder(self._frame_id, values['particles'])
        self._phase = ''  # the phase published last (diagnostics)
        self._last_ns = 0
        self._published = False  # whether a state went out at _last_ns
        self._changed = False  # whether a change made a new state since

        # QoS by the topic's kind (topics.QOS): late subscribers (RViz, a monitor joining a
        # paused node) get the last markers and phase at once.
        self._pubs = {topic.name: self._publisher(
            message_class(topic.type), topic.name, qos_profile(topic.qos)) for topic in TOPICS}
        # A volatile topic is built and sent only while something subscribes to it. A
        # transient local one always is, so that a subscriber joining later gets the last.
        self._latched = frozenset(
            name for name, pub in self._pubs.items()
            if pub.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL)
        self._views = Views(values['blade_turns'], values['path_length'],
                            values['markers_rate_hz'], values['path_rate_hz'])
        self._pub_clock = (self.create_publisher(ClockMsg, CLOCK.name, qos_profile(CLOCK.qos))
                           if values['publish_clock'] else None)

        self.create_service(Trigger, 'reset', self._on_reset)
        self.create_service(SetBool, 'pause', self._on_pause)
        self.create_subscription(Float64, OMEGA_CMD.name, self._on_omega_cmd,
                                 qos_profile(OMEGA_CMD.qos))
        self._pub_diagnostics = self.create_publisher(
            DiagnosticArray, DIAGNOSTICS.name, qos_profile(DIAGNOSTICS.qos))
        self._diagnostics_from: Optional[TickCount] = None  # the window's start
        # On the steady clock, as the ticks: with use_sim_time a ROS timer would wait on /clock.
        self.create_timer(DIAGNOSTICS_PERIOD_S, self._on_diagnostics,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))

        self.add_pre_set_parameters_callback(as_doubles)
        self.add_on_set_parameters_callback(self._validate)
        self.add_post_set_parameters_callback(self._apply)

        self._rt_clock = RealTimeClock(time.monotonic_ns(), values['real_time_factor'])
        # The tick runs on a thread of its own (Ticker says why); the lock keeps it apart
        # from the service and parameter callbacks, which the executor runs.
        self._lock = threading.Lock()
        period_ns = round(1e9 / self._rate_hz)
        # Catch up after a stall of up to 0.1 s (or 10 ticks); skip what is older than that.
        self._ticker = Ticker(period_ns, self._tick, max(10, round(0.1 * self._rate_hz)),
                              name='helicoid_sim_tick')
        tilt = self._params.blade.axis_tilt_deg
        self.get_logger().info(
            f'{self._params.blade.helicoid_type} helicoid'
            + (f' on an axis tilted {tilt:g} deg' if tilt > 0.0 else '')
            + f', omega {self._params.omega} rad/s, '
            f'{self._rate_hz:g} Hz, real_time_factor {self._rt_clock.factor:g}, frame '
            f'{self._frame_id!r}, stamps = simulated time'
            + (' (also on /clock)' if self._pub_clock else ''))

    @property
    def _sim(self):
        """Return particle 0's Simulator."""
        return self._run.sim

    def start_ticking(self) -> None:
        """Start the simulation: simulated time 0 is now; a tick every 1 / rate_hz s."""
        with self._lock:
            self._rt_clock = RealTimeClock(time.monotonic_ns(), self._rt_clock.factor)
            self._diagnostics_from = self._tick_count()
        self._ticker.start()

    def stop_ticking(self) -> str:
        """Stop the ticks (before destroy_node); return a summary line to log."""
        self._ticker.stop()
        calls, skipped = self._ticker.calls, self._ticker.skipped
        summary = f'stopped after {calls} ticks'
        if skipped:
            summary += (f'; {skipped} of {calls + skipped} ticks skipped: the machine could not '
                        'keep up with rate_hz')
        return summary

    # Parameters ----------------------------------------------------------------------------

    def _validate(self, parameters: List[Parameter]):
        """Accept or refuse a set of changes, without side effects (on-set callback)."""
        result = validation(self._params, parameters, self._run.check)
        if not result.successful:
            self.get_logger().warning(f'refused: {result.reason}')
        return result

    def _apply(self, parameters: List[Parameter]) -> None:
        """Apply accepted changes to the clock and the simulator (post-set callback)."""
        with self._lock:
            self._apply_changes(*parameter_changes(self._params, parameters))

    def _apply_changes(self, new_params: Optional[Params], node: Dict) -> None:
        """Apply checked changes: the node's own values, then the core's (under the lock)."""
        if 'real_time_factor' in node:
            now = time.monotonic_ns()
            self._rt_clock.set_factor(node['real_time_factor'], now)
            # The log line's wall time and t, read together: a subscriber's arrival times
            # are no measure of the pace on a busy machine, these two are.
            self.get_logger().info(f'real_time_factor = {self._rt_clock.factor:g} from t = '
                                   f'{self._rt_clock.sim_ns(now) / 1e9:.9f} s')
        if 'on_end' in node:
            self._run.on_end = node['on_end']
        self._apply_views(node)
        if new_params is None or new_params == self._params:
            return
        old = self._params.flat()
        changed = ', '.join(f'{n} = {v!r}' for n, v in new_params.flat().items()
                            if old[n] != v)
        restarted = self._run.set_params(new_params)
        self._params = new_params
        self._changed = True
        if restarted:
            self._views.restart()
            self.get_logger().info(
                f'{changed}: the blade or the start changed, the particle restarts from its '
                f'start at t = {self._sim.t:.9f} s')
        elif self._sim.finished:
            self.get_logger().info(
                f'{changed}: applied at t = {self._sim.t:.9f} s; the run has ended '
                f'({self._sim.phase}): call reset to start again')
        else:
            self.get_logger().info(
                f'{changed}: applied at t = {self._sim.t:.9f} s, the particle carries on')

    def _apply_views(self, node: Dict) -> None:
        """Apply changes of the path's and the markers' node parameters."""
        views = self._views
        if 'path_length' in node:
            views.path.resize(node['path_length'])
        if 'path_rate_hz' in node:
            views.path_rate_hz = node['path_rate_hz']
        if 'markers_rate_hz' in node:
            views.markers_rate_hz = node['markers_rate_hz']
        if 'blade_turns' in node:
            views.turns = node['blade_turns']

    # Services ------------------------------------------------------------------------------

    def _on_reset(self, request: Trigger.Request, response: Trigger.Response):
        """Put the particle back at its start state, at the current simulated time."""
        with self._lock:
            self._run.reset()
            self._views.restart()
            self._changed = True
        response.success = True
        response.message = f'particle back at its start state at t = {self._sim.t:.9f} s'
        self.get_logger().info(response.message)
        return response

    def _on_pause(self, request: SetBool.Request, response: SetBool.Response):
        """Pause (data true) or resume (data false) simulated time."""
        with self._lock:
            if request.data == self._rt_clock.paused:
                response.message = 'already ' + ('paused' if request.data else 'running')
            elif request.data:
                self._rt_clock.pause(self._last_ns)
                response.message = f'paused at t = {self._rt_clock.sim_ns(0) / 1e9:.9f} s'
            else:
                self._rt_clock.resume(time.monotonic_ns())
                response.message = f'resumed at t = {self._rt_clock.sim_ns(0) / 1e9:.9f} s'
        response.success = True
        self.get_logger().info(response.message)
        return response

    # The speed command and the diagnostics -------------------------------------------------

    def _on_omega_cmd(self, msg: Float64) -> None:
        """
        Set the target blade speed omega (rad/s) from omega_cmd, as ``param set omega`` does.

        The command goes through the node's parameter callbacks, so the ``omega`` parameter
        is the target and ``ros2 param get omega`` tells it; NaN, Inf or a value out of the
        parameter's range is refused with a logged reason and changes nothing.

        """
        try:
            value = checked(SPECS['omega'], msg.data)
        except ParameterError as err:
            self.get_logger().warning(f'omega_cmd refused: {err}; omega stays '
                                      f'{self._params.omega} rad/s')
            return
        result = self.set_parameters([Parameter('omega', Parameter.Type.DOUBLE, value)])[0]
        if not result.successful:
            self.get_logger().warning(f'omega_cmd {value} refused: {result.reason}')

    def _tick_count(self) -> TickCount:
        return TickCount(time.monotonic_ns(), self._ticker.calls, self._ticker.skipped,
                         self._last_ns)

    def _on_diagnostics(self) -> None:
        """Publish /diagnostics: the window since the last report (see ros/diagnostics.py)."""
        now = self._tick_count()
        before, self._diagnostics_from = self._diagnostics_from or now, now
        status = simulation_status(
            self.get_name(), self.get_fully_qualified_name(),
            Window.between(before, now, self._rate_hz), self._rate_hz, self._rt_clock.factor,
            self._rt_clock.paused, self._phase, now.skipped, self._run.problem(self._phase))
        self._pub_diagnostics.publish(diagnostic_array(status, now.sim_ns))

    # The timer -----------------------------------------------------------------------------

    def _tick(self) -> bool:
        """Run one tick under the lock; return False once ROS is shut down (ends the loop)."""
        try:
            with self._lock:
                self._on_tick()
        except Exception as err:  # noqa: B902 -- keep ticking; report what went wrong
            if not self.context.ok():
                return False
            self.get_logger().error(f'tick failed: {type(err).__name__}: {err}',
                                    throttle_duration_sec=5.0)
        return True

    def _on_tick(self) -> None:
        """
        Advance the core to the clock's simulated time and publish the state there.

        When simulated time has not moved since the last tick (paused, or a real-time factor
        of 0) only /clock is published again; a change (reset, a parameter) made meanwhile is
        shown 1 ns later, so that no topic ever repeats a stamp.

        """
        now = time.monotonic_ns()
        t_ns = self._rt_clock.sim_ns(now)
        if t_ns == self._last_ns and self._published:
            if not self._changed:
                if self._pub_clock is not None:
                    self._pub_clock.publish(clock_message(t_ns))
                return
            self._rt_clock.step_forward(1, now)
            t_ns = self._rt_clock.sim_ns(now)
        sample = self._run.advance_to(t_ns / 1e9)
        self._last_ns = t_ns
        self._publish(t_ns, sample)
        self._published, self._changed = True, False
        self._phase = ERROR if sample is None else sample.phase
        if self._run.restart_if_ended(sample, t_ns / 1e9):
            self._views.restart()
            self._changed = True

    def _publish(self, t_ns: int, sample: Optional[Sample]) -> None:
        """Publish one tick's messages (messages.tick_messages), every one stamped t_ns."""
        topics = self._latched.union(
            name for name, pub in self._pubs.items() if pub.get_subscription_count())
        cloud = (self._cloud_bytes(t_ns, sample)
                 if sample is not None and self._run.cloud.count and 'cloud' in topics
                 else None)
        for topic, msg in tick_messages(
                t_ns, sample, self._sim.blade_angle, self._sim.blade_speed, self._views,
                self._params, self._frame_id, ERROR if sample is None else None,
                clock=self._pub_clock is not None, cloud=cloud, topics=topics):
            (self._pub_clock if topic == CLOCK.name else self._pubs[topic]).publish(msg)

    def _cloud_bytes(self, t_ns: int, sample: Sample) -> bytes:
        """Return the cloud, particle 0 (the single Simulator's) first, serialized."""
        grains = self._run.cloud_positions
        positions = np.empty((3, 1 + grains.shape[1]))
        positions[:, 0] = (sample.x, sample.y, sample.z)
        positions[:, 1:] = grains
        # Serialized here (as rmw would): converting 1000 Pose objects costs ~5 ms a tick.
        sec, nanosec = divmod(int(t_ns), 1_000_000_000)
        return self._cloud_encoder.encode(sec, nanosec, positions)

    def _publisher(self, msg_type, topic: str, qos: QoSProfile):
        return self.create_publisher(
            msg_type, topic, qos,
            qos_overriding_options=QoSOverridingOptions.with_default_policies())


def main(args=None) -> int:
    """
    Run the node until Ctrl-C or SIGTERM; exit 0 then, 2 for bad start-up parameters.

    A signal at any moment of start-up is a stop too (see startup_signals.py): before
    rclpy.init it ends the process (exit 0), after it shuts the context down, and whatever
    rclpy raises on the shut-down context while the node is being built is that stop.

    """
    try:
        names = check_node_arguments(sys.argv if args is None else args, NODE_NAME)
        rclpy.init(args=args)
        disarm()
    except (ParamsFileError, RuntimeError) as err:  # RuntimeError: rclpy's RCLError
        print(f'sim_node: cannot start: {str(err).splitlines()[0]}', file=sys.stderr)
        return 2
    node = None
    try:
        node = SimNode(names)
        node.start_ticking()
        spin_until_shutdown(node)
    except StartupError as err:
        rclpy.logging.get_logger(NODE_NAME).fatal(f'cannot start: {err}')
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):  # during construction
        pass
    except Exception:  # noqa: B902 -- rclpy on a context shut down by a signal: a stop
        if rclpy.ok():
            raise
    finally:
        _shut_down(node)
    return 0


def _shut_down(node: Optional[SimNode]) -> None:
    """Stop the ticks, destroy the node, log the summary and shut rclpy down."""
    if node is not None:
        summary = node.stop_ticking()
        logger = node.get_logger().name  # conveyor1.helicoid_sim in a namespace
        node.destroy_node()  # then log without /rosout, whose context may be gone
        rclpy.logging.get_logger(logger).info(summary)
    rclpy.try_shutdown()


if __name__ == '__main__':
    sys.exit(main())
