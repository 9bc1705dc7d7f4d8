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
  as it is then: particle 0's, at its actual angle and speed (the node passes them);
- every grain rides that one blade: fed (first, again, or refed after its run ends) on its
  actual angle and speed, its speed ramping to the same target at the same limit
  (omega_accel_limit) as particle 0's. The ramp's profile is deterministic (ramp.profile):
  the same start speed, target, limit and start time give the same blade motion.

Grains fed together differ only in their start angle, and the model is screw-symmetric:
nothing in it depends on alpha or z (gravity is along the axis, the blade, its edges and
the casing are the same after a turn delta with a rise p delta; the Euler terms of a
ramping blade, ramp.py, take neither alpha nor z: docs/model.md §10) but the discharge at
``conveyor_height``. So the grains fed together (a cohort) move as one, each its start
angle's screw image of the others (geometry.screw): the Batch runs one member for them and
the grains are placed from it. The member starts as the cohort's lowest grain (z0 = p
alpha0 least). With a top, grain g reaches it when the member reaches conveyor_height -
(z0_g - z0_member): the member has a chain of tops (layout.TOP), one per grain, highest z0
first; at each but the last the engine marks that grain discharged (the first crossing,
by its event finder) and goes on to the next top within the same step (engine._look), and
the grain is fed again at the next tick, in the cohort of that tick; the last one, and any
other terminal event, ends the member's run and its grains are fed again. A grain that
starts at or above its top is a member of its own (its first crossing needs a fall first).

The node encodes the positions on the wire with ros.messages.PoseArrayEncoder.

"""

import math

import numpy as np

from . import engine
from .batch import Batch, members_from_values
from .geometry import screw, screw_motion
from .layout import TOP
from .params import ParameterError, Params

SEED = 20260


class Cloud:
    """The grains 1 .. count of the node's stream, advanced in simulated time (s)."""

    def __init__(self, params: Params, count: int, t: float = 0.0, phi: float = 0.0,
                 omega: float = None):
        self.count = count
        self.rng = np.random.default_rng(SEED)
        self.refed = 0  # grains fed again after their run ended
        self.restart(params, t, phi, params.omega if omega is None else omega)
        if count > 1:
            # Load the compiled engine now, not at the first tick (it would stall the ticks).
            # One grain is one member (Batch runs it with engine.one, as the Simulator).
            engine.ready(engine.many)

    def restart(self, params: Params, t: float, phi: float, omega: float) -> None:
        """
        Feed every grain again at time t (s), the blade then at phi (rad), omega (rad/s).

        The blade goes on from there toward params.omega at params.omega_accel_limit, as
        particle 0's does (phases.begin): the grains see its motion.

        """
        if self.count > 0 and params.blade.axis_tilt_deg > 0.0:
            # Gravity's part across a tilted axis turns with the blade (docs/model.md §11):
            # the grains fed together are no screw images of one another there.
            raise ParameterError(
                f'particles above 1 need axis_tilt_deg 0 (got {params.blade.axis_tilt_deg} '
                "deg): the stream of grains rests on the vertical screw's symmetry")
        self.params, self.t0 = params, t
        self.batch = None
        if self.count > 0:
            self._start_angle = self._angles(self.count)  # rad, per grain
            self._member = np.zeros(self.count, dtype=np.int64)  # the member that moves it
            self._screw = screw_motion(params.blade, np.zeros(self.count))  # from it to it
            top = params.blade.conveyor_height > 0.0
            members = members_from_values(params, {'start_angle': [0.0]})
            self.batch = Batch(members, phi0=phi, omega0=omega, keep_events=False,
                               tops=self.count if top else 0)
            self._feed(np.arange(self.count), spare=[0])  # member 0 is the Batch's first

    @property
    def members(self) -> int:
        """Return how many Batch members move the grains now (cohorts, and grains alone)."""
        return 0 if self.batch is None else np.unique(self._member).size

    def advance_to(self, t: float) -> np.ndarray:
        """Advance every grain to t (s); feed the finished ones again; return (3, count) m."""
        if self.batch is None:
            return np.zeros((3, 0))
        self.batch.advance_to(t - self.t0)
        done = self.batch.finished[self._member]  # the grains whose run ended
        if self.batch.tops.size:
            # Discharged from a chain by now (a step that the engine looked at may end after t:
            # a crossing in it is marked already, and counts at the tick after it).
            done |= self.batch.tops[:, TOP.T] <= self.batch.t
        grains = np.flatnonzero(done)
        if grains.size:
            self._start_angle[grains] = self._angles(grains.size)
            self._feed(grains)
            self.refed += grains.size
        x, y, z = self.batch.positions()[:, self._member]
        return np.array(screw(self._screw, x, y, z))

    def _feed(self, grains: np.ndarray, spare=()) -> None:
        """Start grains (at their start angles) now: their cohort, those above the top."""
        blade = self.params.blade
        top, angle = blade.conveyor_height, self._start_angle
        z0 = blade.p * angle[grains]  # m
        below = z0 < top if top > 0.0 else np.ones(grains.size, dtype=bool)
        cohort, alone = grains[below], grains[~below]
        leads, chain = alone, np.full(alone.size, -1)
        turn = np.zeros(grains.size)  # rad, from each grain's member to it
        if self.batch.tops.size:
            self.batch.tops[grains] = (top, -1, np.nan)  # none crossed; unlinked
        if cohort.size:
            order = cohort[np.argsort(-z0[below], kind='stable')]  # the first to discharge first
            lead = order[-1]  # the lowest: the others are its screw images, raised
            first = self._link(order, lead) if top > 0.0 else -1
            leads, chain = np.concatenate([[lead], alone]), np.concatenate([[first], chain])
            turn[below] = angle[cohort] - angle[lead]
        slots = self._slots(leads.size, spare)
        self.batch.refeed(slots, angle[leads], chain)
        self._member[cohort] = slots[0]
        self._member[alone] = slots[leads.size - alone.size:]
        for part, value in zip(self._screw, screw_motion(blade, turn)):
            part[grains] = value

    def _slots(self, count: int, spare) -> np.ndarray:
        """Return count members to feed: ended ones (all their grains are fed now), spare."""
        free = np.union1d(np.flatnonzero(self.batch.finished), spare).astype(np.int64)
        if free.size < count:
            more = max(count - free.size, self.batch.n)  # room for as many again
            free = np.concatenate([free, self.batch.n + np.arange(more)])
            self.batch.add(more)
        return free[:count]

    def _link(self, order: np.ndarray, lead: int) -> int:
        """Chain the tops of the grains order (highest z0 first) for the member of lead."""
        tops, p = self.batch.tops, self.params.blade.p
        rise = p * (self._start_angle[order] - self._start_angle[lead])  # m above the member
        tops[order, TOP.Z] = self.params.blade.conveyor_height - rise
        tops[order[:-1], TOP.NEXT] = order[1:]
        return int(order[0])

    def _angles(self, n: int) -> np.ndarray:
        return self.rng.uniform(0.0, 2.0 * math.pi, n)
