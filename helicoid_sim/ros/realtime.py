"""
Simulated time that follows a steady clock times a real-time factor, and a fixed-rate loop.

This module is plain Python (no rclpy): the node's Ticker calls its tick at a fixed rate;
the tick reads the steady clock, asks RealTimeClock for the simulated time there, and
advances the physics core to it.

"""

import time


class RealTimeClock:
    """
    Map steady-clock time to simulated time: ``sim = sim0 + (steady - steady0) * factor``.

    The anchor (``steady0``, ``sim0``) is moved whenever the factor changes and on pause
    and resume, so simulated time is continuous and never goes backwards. Everything is in
    integer nanoseconds, so a simulated time is exactly representable in a
    builtin_interfaces/Time stamp and a subscriber can recompute it from the stamp.

    Parameters
    ----------
    steady_ns
        Steady-clock reading at which simulated time is ``sim_ns``, ns.
    factor
        Real-time factor: simulated seconds per steady-clock second (>= 0).
    sim_ns
        Simulated time at ``steady_ns``, ns.

    """

    def __init__(self, steady_ns: int, factor: float = 1.0, sim_ns: int = 0):
        if not factor >= 0.0:
            raise ValueError(f'real_time_factor must be >= 0, got {factor}')
        self._steady0 = int(steady_ns)
        self._sim0 = int(sim_ns)
        self._factor = float(factor)
        self._paused = False
        self._last = int(sim_ns)

    @property
    def factor(self) -> float:
        """Return the real-time factor: simulated seconds per steady-clock second."""
        return self._factor

    @property
    def paused(self) -> bool:
        """Tell whether simulated time stands still."""
        return self._paused

    def sim_ns(self, steady_ns: int) -> int:
        """
        Return the simulated time (ns) at steady-clock time ``steady_ns`` (ns).

        The result never decreases from one call to the next, even for a steady reading
        older than the anchor.

        """
        if not self._paused:
            elapsed = int(steady_ns) - self._steady0
            t = self._sim0 + int(round(elapsed * self._factor))
            self._last = max(self._last, t)
        return self._last

    def set_factor(self, factor: float, steady_ns: int) -> None:
        """Change the real-time factor from steady-clock time ``steady_ns`` (ns) on."""
        if not factor >= 0.0:
            raise ValueError(f'real_time_factor must be >= 0, got {factor}')
        self._reanchor(steady_ns)
        self._factor = float(factor)

    def pause(self, sim_ns: int = None) -> None:
        """
        Stop simulated time, at ``sim_ns`` (ns) if given, else where it last was.

        ``sim_ns`` must not be older than the last time returned, so time never runs back.

        """
        if sim_ns is not None:
            self._last = max(self._last, int(sim_ns))
        self._paused = True

    def resume(self, steady_ns: int) -> None:
        """Let simulated time run again from where it stopped, at steady time ``steady_ns``."""
        if self._paused:
            self._paused = False
            self._steady0 = int(steady_ns)
            self._sim0 = self._last

    def step_forward(self, ns: int, steady_ns: int) -> None:
        """
        Move simulated time on by ``ns`` (ns) at once, at steady time ``steady_ns`` (ns).

        For a state made while time stands still (paused, or a factor of 0): it then gets a
        stamp of its own, so no topic carries two states with one stamp.

        """
        self._reanchor(steady_ns)
        self._sim0 += int(ns)
        self._last = max(self._last, self._sim0)

    def _reanchor(self, steady_ns: int) -> None:
        self._sim0 = self.sim_ns(steady_ns)
        self._steady0 = int(steady_ns)


class Ticker:
    """
    Call ``tick()`` every ``period_ns`` on a thread of its own, against absolute deadlines.

    Deadlines are ``start + k * period`` on the steady clock, so a late call does not delay
    the ones after it and the average rate is exact (as the update loop of ros2_control's
    controller manager does with sleep_until). When the loop falls more than
    ``max_lag_periods`` behind (an overloaded machine), it skips the missed deadlines and
    counts them in ``skipped`` rather than calling ``tick`` in a burst. ``tick`` returns False
    to end the loop.

    Why the node ticks on this thread and not on an rclpy timer: an rclpy timer lost rate at
    1 kHz, as measured in docs/performance.md ("The node in real time"). rcl skips a timer's
    late periods, and each call costs an executor round. The executor's thread stays free
    for the parameter and service callbacks, which the node keeps apart from a tick by one
    lock.

    """

    def __init__(self, period_ns: int, tick, max_lag_periods: int = 10, name: str = 'ticker',
                 clock=time.monotonic_ns):
        import threading
        if period_ns <= 0:
            raise ValueError(f'period must be positive, got {period_ns} ns')
        self._period = int(period_ns)
        self._tick = tick
        self._clock = clock  # the steady clock, ns (a test may give another)
        self._max_lag = int(max_lag_periods)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self.skipped = 0
        self.calls = 0

    def start(self) -> None:
        """Start calling; the first call is at once."""
        self._thread.start()

    def stop(self, timeout: float = 2.0) -> None:
        """Stop calling and wait (at most ``timeout`` s) for a call in progress to end."""
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout)

    def _run(self) -> None:
        next_ns = self._clock()
        while not self._stop.is_set():
            now = self._clock()
            if now < next_ns:
                self._stop.wait((next_ns - now) / 1e9)
                continue
            self.calls += 1
            if self._tick() is False:
                return
            next_ns += self._period
            behind = self._clock() - next_ns
            if behind > self._max_lag * self._period:
                missed = behind // self._period + 1
                self.skipped += missed
                next_ns += missed * self._period
