"""The node's live run without ROS (ros/live_run.py): events logged, on_end, a held failure."""

from helicoid_sim.core import Params, Simulator
from helicoid_sim.ros.live_run import LiveRun


class Lines:
    """A logger that keeps (level, text) lines."""

    def __init__(self):
        self.lines = []

    def info(self, text):
        self.lines.append(('info', text))

    def error(self, text):
        self.lines.append(('error', text))


def test_on_end_restart_puts_particle_0_back_and_hold_keeps_the_end():
    params = Params.from_flat({'end_time': 0.05})
    for on_end, restarts in (('restart', True), ('hold', False)):
        log = Lines()
        run = LiveRun(Simulator(params), 3, on_end, lambda: log)
        sample = run.advance_to(0.1)
        assert sample.phase == 'ended' and run.cloud_positions.shape == (3, 3)
        assert run.restart_if_ended(sample, 0.1) is restarts
        assert run.sim.finished is not restarts
        assert ('info', 'end_time at t = 0.050000 s') in log.lines  # the core's event, logged
        assert not run.sim.events  # and forgotten
        assert any('on_end restart' in text for _, text in log.lines) is restarts


def test_a_core_that_raises_is_held_as_a_failure_until_a_reset():
    log = Lines()
    run = LiveRun(Simulator(Params()), 0, 'restart', lambda: log)

    def broken(t):
        raise RuntimeError('boom')
    advance, run.sim.advance_to = run.sim.advance_to, broken
    assert run.advance_to(0.01) is None
    assert 'RuntimeError: boom' in run.problem('error')
    assert [level for level, _ in log.lines] == ['error']
    run.sim.advance_to = advance
    run.reset()
    assert run.failure is None and run.advance_to(0.02).phase == 'sliding'
