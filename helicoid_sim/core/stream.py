"""
The node's stream of grains: non-interacting particles fed at the inner edge (no rclpy).

Particle 0 is the node's single Simulator; the grains 1 .. particles - 1 run in one Batch
(core/batch.py). The feed rule:

- every grain starts like particle 0 (start_radius, start_u_dot, start_alpha_dot: by default
  at rest at the inner edge, rho = 0.03 m) but at a start angle drawn uniformly from
  [0, 2 pi) rad by a generator seeded with ``SEED``, so runs repeat;
- a grain whose run ends (hole, shaft, under_blade, discharge, end_time, error) is fed
  again at the inner edge at the next tick, at a new random angle; at the casing the grains
  lift, are carried or go along the wall, as particle 0 does;
- a parameter change, or a reset, feeds every grain again at the current time, on the blade
  as it has turned by then.

Grains fed together differ only in their start angle, and the model is screw-symmetric:
nothing in it depends on alpha or z (gravity is along the axis, the blade, its edges and
the casing are the same after a turn delta with a rise p delta) but the discharge at
``conveyor_height``. So without a top the grains fed together move as one, each its
start angle's screw image of the others (geometry.screw): the Batch runs one member for
them (a cohort) and the grains are placed from it. With a top every grain is a cohort of
its own (the top ends their runs at different times).

The node encodes the positions on the wire with ros.messages.PoseArrayEncoder.

"""

import math

import numpy as np

from .batch import Batch, members_from_values
from .geometry import screw, screw_motion
from .params import Params

SEED = 20260


class Cloud:
    """The grains 1 .. count of the node's stream, advanced in simulated time (s)."""

    def __init__(self, params: Params, count: int, t: float = 0.0, phi: float = 0.0):
        self.count = count
        self.rng = np.random.default_rng(SEED)
        self.refed = 0  # grains fed again after their run ended
        self.restart(params, t, phi)
        if count > 0:
            # Load the compiled engine now, not at the first tick (it would stall the ticks).
            Batch(members_from_values(params, {'start_angle': [0.0]})).run(1e-3)

    def restart(self, params: Params, t: float, phi: float) -> None:
        """Feed every grain again at time t (s), the blade then at angle phi (rad)."""
        self.params, self.t0 = params, t
        self.batch = None
        if self.count > 0:
            self._cohort = cohorts(params, self.count)
            self._leader = np.unique(self._cohort, return_index=True)[1]  # its first grain
            self._start_angle = self._angles(self.count)  # rad, per grain
            self._screw = self._motions()
            members = members_from_values(
                params, {'start_angle': self._start_angle[self._leader]})
            self.batch = Batch(members, phi0=phi, keep_events=False)

    def phi(self, t: float) -> float:
        """Return the blade angle (rad) at time t (s), continuous across restarts."""
        if self.batch is None:
            return 0.0
        return self.batch.phi0 - self.params.omega * (t - self.t0)

    def advance_to(self, t: float) -> np.ndarray:
        """Advance every grain to t (s); feed the finished ones again; return (3, count) m."""
        if self.batch is None:
            return np.zeros((3, 0))
        self.batch.advance_to(t - self.t0)
        done = np.flatnonzero(self.batch.finished)  # the cohorts whose run ended
        if done.size:
            grains = np.flatnonzero(np.isin(self._cohort, done))
            self._start_angle[grains] = self._angles(grains.size)
            self._screw = self._motions()
            self.batch.refeed(done, self._start_angle[self._leader[done]])
            self.refed += grains.size
        x, y, z = self.batch.positions()[:, self._cohort]
        return np.array(screw(self._screw, x, y, z))

    def _motions(self) -> tuple:
        """Return the screw motions from each grain's cohort to it (geometry.screw_motion)."""
        turn = self._start_angle - self._start_angle[self._leader[self._cohort]]  # rad
        return screw_motion(self.params.blade, turn)

    def _angles(self, n: int) -> np.ndarray:
        return self.rng.uniform(0.0, 2.0 * math.pi, n)


def cohorts(params: Params, count: int) -> np.ndarray:
    """
    Return, per grain, the Batch member that moves it (see the module's docstring).

    One member for all without a top (the model is screw-symmetric), one each with one.

    """
    if params.blade.conveyor_height > 0.0:
        return np.arange(count)
    return np.zeros(count, dtype=np.int64)
