"""
The node's ``/diagnostics``: whether the simulation keeps its rate, as ROS monitors read it.

Once a second (steady clock) the node publishes a diagnostic_msgs/DiagnosticArray with one
DiagnosticStatus, named ``<node name>: simulation`` as diagnostic_updater names its tasks,
so that a diagnostic_aggregator analyzer or rqt_robot_monitor groups it by that prefix. Its
level: ERROR after a physics failure (until a reset or a blade change), WARN when the ticks
of the last window did not keep ``rate_hz`` (ticks skipped, or fewer than RATE_TOLERANCE of
the ticks due), OK otherwise. The numbers are over the window since the last report.

"""

from dataclasses import dataclass

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from helicoid_sim.ros.messages import to_stamp
from std_msgs.msg import Header

PERIOD_S = 1.0  # s of steady time between two reports: the 1 Hz of diagnostic_updater
RATE_TOLERANCE = 0.9  # a window with fewer than this share of its ticks due is WARN


@dataclass(frozen=True)
class TickCount:
    """
    The tick loop's counters at one steady-clock reading.

    Attributes: steady_ns (ns), calls and skipped (ticks run and skipped since the start),
    sim_ns (the simulated time of the last tick, ns).

    """

    steady_ns: int
    calls: int
    skipped: int
    sim_ns: int


@dataclass(frozen=True)
class Window:
    """
    What the ticks achieved between two TickCounts.

    Attributes: seconds (steady s), tick_rate_hz (ticks run per second), skipped (ticks
    skipped), real_time_factor (simulated seconds per steady second), ticks_due (what
    rate_hz asked for).

    """

    seconds: float
    tick_rate_hz: float
    skipped: int
    real_time_factor: float
    ticks_due: float

    @classmethod
    def between(cls, before: TickCount, after: TickCount, rate_hz: float) -> 'Window':
        """Return the window from before to after, for a loop asked to run at rate_hz (Hz)."""
        seconds = max(after.steady_ns - before.steady_ns, 1) / 1e9
        calls = after.calls - before.calls
        return cls(seconds=seconds, tick_rate_hz=calls / seconds,
                   skipped=after.skipped - before.skipped,
                   real_time_factor=(after.sim_ns - before.sim_ns) / 1e9 / seconds,
                   ticks_due=rate_hz * seconds)

    def keeps_rate(self) -> bool:
        """
        Tell whether the loop kept its rate: nothing skipped, and the ticks due were run.

        One tick is allowed short: a window cut between two deadlines counts one less.

        """
        return self.skipped == 0 and \
            self.tick_rate_hz * self.seconds >= RATE_TOLERANCE * self.ticks_due - 1.0


def simulation_status(node_name: str, hardware_id: str, window: Window, rate_hz: float,
                      real_time_factor: float, paused: bool, phase: str, total_skipped: int,
                      problem: str = '') -> DiagnosticStatus:
    """
    Return the simulation's DiagnosticStatus over one window.

    ``problem``, when not empty, is the physics failure the node holds its state after: the
    level is ERROR. ``real_time_factor`` is the one asked for (the parameter); the achieved
    one is the window's (0 while paused).

    """
    if problem:
        level, message = DiagnosticStatus.ERROR, f'physics failed: {problem}'
    elif not window.keeps_rate():
        level = DiagnosticStatus.WARN
        message = (f'not keeping rate_hz: {window.tick_rate_hz:.1f} of {rate_hz:g} Hz, '
                   f'{window.skipped} ticks skipped in {window.seconds:.2f} s')
    else:
        level, message = DiagnosticStatus.OK, 'paused' if paused else 'running'
    values = {
        'rate_hz': f'{rate_hz:g}',
        'tick_rate_hz': f'{window.tick_rate_hz:.3f}',
        'skipped_ticks': str(window.skipped),
        'skipped_ticks_total': str(total_skipped),
        'real_time_factor': f'{real_time_factor:g}',
        'real_time_factor_achieved': f'{window.real_time_factor:.4f}',
        'paused': 'true' if paused else 'false',
        'phase': phase,
    }
    return DiagnosticStatus(level=level, name=f'{node_name}: simulation',
                            message=message, hardware_id=hardware_id,
                            values=[KeyValue(key=k, value=v) for k, v in values.items()])


def diagnostic_array(status: DiagnosticStatus, t_ns: int) -> DiagnosticArray:
    """Return the /diagnostics message of one status, stamped t_ns (simulated time, ns)."""
    return DiagnosticArray(header=Header(stamp=to_stamp(t_ns)), status=[status])
