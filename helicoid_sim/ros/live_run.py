"""
The node's live run: particle 0 and the cloud, advanced together, and what ends a run.

No rclpy here. The node's tick asks ``LiveRun.advance_to`` for the state at the simulated
time and publishes it; its services and parameter callbacks call ``reset`` and
``set_params``. This class keeps what the node decides about a run on top of the core: the
core's events logged and forgotten, a failure held until a reset, and ``on_end restart``.

"""

from typing import Optional

from helicoid_sim.core import ParameterError, Params, Sample
from helicoid_sim.core.results import ERROR
from helicoid_sim.core.stream import Cloud


class LiveRun:
    """
    Particle 0 (a core Simulator) and the other grains of the cloud, on one blade.

    Parameters
    ----------
    sim
        The Simulator of particle 0, the one of the single-particle topics.
    grains
        The number of other grains, fed at the inner edge (core/stream.py).
    on_end
        ``hold`` or ``restart``: what a terminal event does to particle 0's run.
    logger
        A function that returns the logger of the run's events and decisions (one with
        ``info`` and ``error`` methods): the node's, looked up at each line.

    """

    def __init__(self, sim, grains: int, on_end: str, logger):
        check_grains(sim.params, grains)
        self.sim = sim
        self.cloud = Cloud(sim.params, grains)
        self.cloud_positions = None  # the grains' positions (3, grains), m, at the last time
        self.on_end = on_end
        self._logger = logger
        # Why the run stopped for good until a reset: the core raised, or a restart failed.
        self.failure: Optional[str] = None
        self.last_event = None  # the last event logged (the one that ended a run)

    def advance_to(self, t: float) -> Optional[Sample]:
        """
        Advance every grain to t (s); return particle 0's state, or None after a failure.

        The core holds its last good state itself (phase error) when its integration fails
        or its state stops being finite; should it raise instead, the run ends here, and only
        the phase (error) is published until a reset.

        """
        sample = self._advance(t)
        self.cloud_positions = self.cloud.advance_to(t)
        return sample

    def restart_if_ended(self, sample: Sample, t: float) -> bool:
        """
        Start particle 0 again after a terminal event (on_end restart), unless that fails.

        Return whether it was put back at its start. A run that failed (phase error: the
        core's integration or its state broke down) is not restarted; nor, once, a restart
        whose new run ends where it starts: either would fail again on every tick. The run
        then stays ended, logged once at ERROR.

        """
        if not self.sim.finished or self.failure is not None or self.on_end != 'restart':
            return False
        ended = self.last_event
        when = f' at t = {ended.t:.6f} s' if ended is not None else ''
        if sample.phase == ERROR:
            reason = ended.detail if ended is not None and ended.detail else 'the run failed'
            self._fail(f'run ended in {ERROR}{when} ({reason}); on_end restart is not '
                       'tried after a failure')
            return False
        self.sim.reset()
        self.sim.drop_events()  # the restart is logged here
        if self.sim.finished:
            self._fail(f'on_end restart failed: the new run ended at its start '
                       f'({self.sim.phase}); not restarting again')
        else:
            self._logger().info(
                f'run ended ({sample.phase}{when}); on_end restart: the particle restarts '
                f'from its start at t = {t:.9f} s')
        return True

    def reset(self) -> None:
        """Put particle 0 back at its start and feed every grain again, at the current time."""
        self.sim.reset()
        self.restart_cloud()
        self._clear_failure()

    def check(self, params: Params) -> None:
        """Raise ParameterError, naming the problem, when the run cannot take params."""
        check_grains(params, self.cloud.count)

    def set_params(self, params: Params) -> bool:
        """Apply new parameters to every grain; return whether particle 0 restarted."""
        restarted = self.sim.set_params(params)
        self.restart_cloud()
        if restarted:
            self._clear_failure()
        return restarted

    def restart_cloud(self) -> None:
        """Feed every grain of the cloud again now, with the parameters in force."""
        # On particle 0's blade as it turns now: one blade, one motor (a ramp goes on).
        self.cloud.restart(self.sim.params, self.sim.t, self.sim.blade_angle,
                           self.sim.blade_speed)

    def problem(self, phase: str) -> str:
        """Return what failed while the run is held in phase error ('' otherwise)."""
        if self.failure is not None:
            return self.failure
        if phase == ERROR:
            event = self.last_event
            return event.detail if event is not None and event.detail else 'the run failed'
        return ''

    def _advance(self, t: float) -> Optional[Sample]:
        if self.failure is not None:  # a held end (the core's), or nothing if it raised
            return self.sim.advance_to(t) if self.sim.finished else None
        try:
            sample = self.sim.advance_to(t)
        except Exception as err:  # noqa: B902 -- the core failed: report it, keep the node up
            self._fail(f'the simulator failed at t = {t:.6f} s: {type(err).__name__}: {err}')
            return None
        self._log_events()
        return sample

    def _fail(self, reason: str) -> None:
        """End the run for good until a reset or a parameter change: logged once, at ERROR."""
        self.failure = reason
        self._logger().error(f'{reason}; call reset or change a parameter to restart')

    def _log_events(self) -> None:
        """Log the core's new events (a failure at ERROR) and let the core forget them."""
        for event in self.sim.events:
            detail = f': {event.detail}' if event.detail else ''
            text = f'{event.type} at t = {event.t:.6f} s{detail}'
            # One severity per call site: rclpy refuses a second one from the same line.
            if event.type == ERROR:
                self._logger().error(text)
            else:
                self._logger().info(text)
            self.last_event = event
        # Nothing grows with restarts: the events, once logged, are not kept.
        self.sim.drop_events()

    def _clear_failure(self) -> None:
        """Forget a failure and the events of a restart (a reset or a new start logs itself)."""
        self.failure = None
        self.sim.drop_events()


def check_grains(params: Params, grains: int) -> None:
    """
    Raise ParameterError when a cloud of ``grains`` more grains cannot run on params.

    The stream of grains rests on the vertical screw's symmetry (core/stream.py): gravity's
    part across a tilted axis turns with the blade, so the cloud refuses axis_tilt_deg above
    0. Checked here, before a change is accepted, and not where the cloud restarts, after it.

    """
    tilt = params.blade.axis_tilt_deg
    if grains > 0 and tilt > 0.0:
        raise ParameterError(
            f'axis_tilt_deg ({tilt} deg) above 0 needs particles 1 (the node runs '
            f'{grains + 1}): the cloud of grains is for a vertical screw only')
