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

The node encodes the positions on the wire with ros.messages.pose_array_cdr.

"""

import math

import numpy as np

from .batch import Batch, members_from_values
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
            angles = self._angles(self.count)
            members = members_from_values(params, {'start_angle': angles})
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
        done = np.flatnonzero(self.batch.finished)
        if done.size:
            self.batch.refeed(done, self._angles(done.size))
            self.refed += done.size
        return self.batch.positions()

    def _angles(self, n: int) -> np.ndarray:
        return self.rng.uniform(0.0, 2.0 * math.pi, n)
