"""
The stage-2 phases, at the casing (rho = R): lifting, carried and on_casing.

``Lifting`` and ``Carried`` keep the blade state y = [u, alpha, u', alpha'] with u = u_c and
u' = 0 (one degree of freedom on the blade's outer edge), so that the simulator samples them
as it samples the stage-1 phases. ``OnCasing`` integrates the absolute motion on the wall,
y = [psi, z, psi', z'] (rad, m, rad/s, m/s), and reports the edge point below the particle.
The equations are in casing.py.

"""

import math
from typing import Callable, List, Sequence, Tuple

import numpy as np

from . import casing
from .integrator import Dop853
from .params import Params
from .phases import discharge_events, earliest_root, EdgeEvent, Frame, INTERIOR, Pending, \
    Sliding, Stuck


class Lifting(Sliding):
    """
    On the blade's edge and the casing, sliding on both: eq. (C1) of casing.py, by DOP853.

    ``s1`` (+1 or -1) is the sign of alpha' in this segment: the lift speed p alpha' is
    negative (it slides down the edge) when s1 = -1, which happens below the co-rotation
    band. alpha' reaching 0 ends the segment (``stop``); so do N1 < 0 (``lift_off``, onto
    the wall alone), as a guard N2 < 0 (``leave_casing``; it cannot come first, since
    N2 >= 0 while N1 >= 0), and the denominator of N1 reaching 0 (``painleve``, within
    casing.PAINLEVE_MARGIN: no consistent contact forces; the simulator ends the run with an
    error).

    """

    phase = 'on_edge'

    def __init__(self, params: Params, frame: Frame, t0: float, y0: Sequence[float],
                 t_bound: float, s1: float):
        self.s1 = s1
        super().__init__(params, frame, t0, y0, t_bound)

    def _rhs(self) -> Callable[[float, Sequence[float]], list]:
        blade, part, om, s1 = self.params.blade, self.params.particle, self.frame.omega, self.s1
        f1, f2, g, rhs = part.friction, part.f_casing, part.gravity, casing.edge_rhs
        return lambda t, y: rhs(t, y, blade, om, f1, f2, g, s1)

    def forces(self, y: Sequence[float]) -> Tuple[float, float, float]:
        """Return (alpha'', N1/m, N2/m) in state y (rad/s^2, m/s^2, m/s^2)."""
        part = self.params.particle
        return casing.contact_forces(y[3], self.params.blade, self.frame.omega, part.friction,
                                     part.f_casing, part.gravity, self.s1)

    def _events(self) -> List[EdgeEvent]:
        blade = self.params.blade
        return discharge_events(blade, lambda y: blade.p * y[1]) + [
            EdgeEvent('stop', lambda y: self.s1 * y[3], -1, strict=True),
            EdgeEvent('lift_off', lambda y: self.forces(y)[1], -1),
            EdgeEvent('leave_casing', lambda y: self.forces(y)[2], -1),
            EdgeEvent('painleve', lambda y: casing.painleve_margin(
                y[3], blade, self.frame.omega, self.params.particle.f_casing), -1),
        ]


class Carried(Stuck):
    """At rest on the blade's edge, co-rotating, sliding on the casing only: no lift."""

    phase = 'carried'


class OnCasing:
    """
    On the casing wall alone, off the blade: casing.wall_rhs in (psi, z), by DOP853.

    It lasts until the blade's edge, turning below the particle, meets it (``landing``), or
    the particle meets the underside of the next turn (``under_blade``) or the top. The edge
    below is at alpha_e(t) = eps - phi(t) - psi + 2 pi k (psi = theta + eps of eq. 5, r =
    R sin eps), followed continuously from the sheet below at the start.

    """

    phase = 'on_casing'

    def __init__(self, params: Params, frame: Frame, t0: float, y0: Sequence[float],
                 a_near: float, t_bound: float):
        self.params, self.frame, self.t_bound = params, frame, t_bound
        blade, part = params.blade, params.particle
        self.u_c, _, self.length, _ = casing.edge_terms(blade)
        self.eps = math.atan2(blade.r, self.u_c)
        raw = self._edge_angle(t0, y0[0], 0)
        self.turns = round((a_near - raw) / (2.0 * math.pi))
        radius, f2, g = blade.outer_radius, part.f_casing, part.gravity
        self.solver = Dop853(lambda t, y: casing.wall_rhs(t, y, radius, f2, g), t0, y0,
                             t_bound, params.rtol, params.atol)
        self.events = self._events()
        self.g = [e.func((t0, *y0)) for e in self.events]
        # Leaving the blade with zero gap, opening: as for a flight, just positive.
        self.g[0] = max(self.g[0], math.ulp(0.0))
        self.last, self.steps = None, 0
        # Every step is kept: the simulator samples a segment's output times after it has
        # stepped on, and the wall state, unlike a blade state, is not in those samples.
        # A segment is short (the particle falls onto the turning edge), so is the list.
        self.history, self.ends = [], []
        self.t_start = self.t_end = t0
        self.y0 = tuple(y0)
        self.pending = None

    def _edge_angle(self, t, psi, turns):
        """Return alpha (rad) of the edge point at polar angle psi (rad) at time t (s)."""
        return self.eps - self.frame.phi(t) - psi + 2.0 * math.pi * turns

    def _gap(self, ty: Sequence[float]) -> float:
        """Return the height (m) above the edge below, for ty = (t, psi, z, psi', z')."""
        return ty[2] - self.params.blade.p * self._edge_angle(ty[0], ty[1], self.turns)

    def _events(self) -> List[EdgeEvent]:
        blade = self.params.blade
        events = [EdgeEvent('landing', self._gap, -1, strict=True)]
        events += discharge_events(blade, lambda ty: ty[2])
        if blade.p > 0.0:
            step = 2.0 * math.pi * blade.p
            events.append(EdgeEvent('under_blade', lambda ty: self._gap(ty) - step, +1))
        return events

    def _at(self, t: float) -> Tuple[float, ...]:
        return (t, *(self.y0 if self.last is None else self.last(t)))

    def step(self) -> None:
        """Take one natural step; set ``pending`` if an event or t_bound ends the segment."""
        step = self.solver.step()
        self.last = step
        self.history.append(step)
        self.ends.append(step.t_new)
        self.steps += 1
        h = step.t_new - step.t_old
        times = [step.t_old + f * h for f in INTERIOR] + [step.t_new]
        values = [(t, *y) for t, y in zip(times[1:], step.many(times[1:]).tolist())]
        hit, self.g = earliest_root(self.events, self._at, times, self.g, values)
        if hit is not None:
            t, event = hit
            self.t_end = t
            self.pending = Pending(event.type, t, self.state_at(t))
        else:
            self.t_end = step.t_new
            if step.t_new >= self.t_bound:
                self.pending = Pending('end_time', step.t_new, self.state_at(step.t_new))

    def wall_states(self, ts) -> np.ndarray:
        """Return [psi, z, psi', z'] at the times ts (s) in the segment, shape (n, 4)."""
        ts = np.atleast_1d(np.asarray(ts, dtype=float))
        if not self.history:
            return np.tile(self.y0, (len(ts), 1))
        # The step that holds each time (its end included), on that step's interpolant.
        which = np.minimum(np.searchsorted(self.ends, ts), len(self.ends) - 1)
        out = np.empty((len(ts), 4))
        for i in np.unique(which):
            mask = which == i
            out[mask] = self.history[i].many(ts[mask])
        return out

    def position(self, t):
        """Return the absolute x, y, z (m) at time(s) t (s) in the segment."""
        psi, z, _, _ = self.wall_states(np.atleast_1d(t)).T
        radius = self.params.blade.outer_radius
        return radius * np.sin(psi), radius * np.cos(psi), z

    def velocity(self, t):
        """Return the absolute vx, vy, vz (m/s) at time(s) t (s) in the segment."""
        psi, _, psi_d, z_d = self.wall_states(np.atleast_1d(t)).T
        radius = self.params.blade.outer_radius
        return radius * psi_d * np.cos(psi), -radius * psi_d * np.sin(psi), z_d

    def casing_force_per_mass(self, ts) -> np.ndarray:
        """Return N2/m = R psi'^2 (m/s^2) at the times ts (s)."""
        psi_d = self.wall_states(ts)[:, 2]
        return self.params.blade.outer_radius * psi_d * psi_d

    def states_at(self, ts) -> np.ndarray:
        """
        Return the edge states below the particle at the times ts (s), shape (n, 4).

        (u_c, alpha_e, 0, (w . P_a) / L^2): the rate is that of the relative velocity's part
        along the edge, which a landing keeps.

        """
        ts = np.asarray(ts, dtype=float)
        psi, z, psi_d, z_d = self.wall_states(ts).T
        blade = self.params.blade
        a_e = self._edge_angle(ts, psi, self.turns)
        # w = R (psi' - omega) e_psi + z' e_z, P_a = -R e_psi + p e_z.
        along = -blade.outer_radius ** 2 * (psi_d - self.frame.omega) + blade.p * z_d
        return np.column_stack([np.full(len(ts), self.u_c), a_e, np.zeros(len(ts)),
                                along / self.length ** 2])

    def state_at(self, t: float) -> Tuple[float, ...]:
        """Return the edge state below the particle at time t (s)."""
        return tuple(float(v) for v in self.states_at([t])[0])

    def energy_lost_at_landing(self, t: float) -> float:
        """Return the kinetic energy per mass (J/kg) a landing at t (s) takes: |w|^2 - w_a^2."""
        psi, _, psi_d, z_d = self.wall_states([t])[0]
        w_psi = self.params.blade.outer_radius * (psi_d - self.frame.omega)
        along = self.state_at(t)[3] * self.length
        return 0.5 * (w_psi * w_psi + z_d * z_d - along * along)
