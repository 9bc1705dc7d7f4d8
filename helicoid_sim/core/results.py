"""
What a simulation reports: samples of the state, events, and whole trajectories.

All quantities SI: s, m, rad, m/s, rad/s, N.

"""

from dataclasses import dataclass, fields
from functools import cached_property
import math
from typing import Mapping, Sequence, Tuple

import numpy as np

# Contact phases, while the particle moves.
SLIDING = 'sliding'
STUCK = 'stuck'
FLIGHT = 'flight'
# Stage 2, at the casing (rho = R): on the blade's outer edge and on the casing, sliding on
# both (on_edge: the lift speed is negative when it slides down the edge, below the
# co-rotation band; the steady regimes, design/steady.py, tell lifting from descending);
# at rest on the blade, co-rotating and sliding on the casing only, no lift; off the blade, on
# the casing wall alone until it lands on the blade's edge again; at rest on the wall alone,
# held by its friction on a tilted screw, until the blade's edge comes round to it.
LIFTING = 'on_edge'  # where it is, not which way: the lift speed has either sign
CARRIED = 'carried'
ON_CASING = 'on_casing'
STUCK_ON_CASING = 'stuck_on_casing'
# The event of reaching the casing (no longer a phase: stage 2 follows).
AT_CASING = 'at_casing'
# Terminal phases: the run is over; the position and forces at the event are held, with the
# particle standing still (zero velocities) from then on.
DISCHARGED = 'discharged'
IN_HOLE = 'in_hole'
AT_SHAFT = 'at_shaft'
UNDER_BLADE = 'under_blade'
ENDED = 'ended'
ERROR = 'error'
MOVING_PHASES = (SLIDING, STUCK, FLIGHT, LIFTING, CARRIED, ON_CASING, STUCK_ON_CASING)
TERMINAL_PHASES = (DISCHARGED, IN_HOLE, AT_SHAFT, UNDER_BLADE, ENDED, ERROR)


@dataclass(frozen=True)
class Sample:
    """
    The particle's state at one time.

    Attributes
    ----------
    t : simulated time, s.
    phase : one of MOVING_PHASES or TERMINAL_PHASES.
    x, y, z : absolute position in frame_id, m (eq. 5; z up; the screw's axis is the z axis,
        or leans from it by axis_tilt_deg in the x-z plane, docs/model.md §11).
    vx, vy, vz : absolute velocity in frame_id, m/s.
    u, alpha : blade coordinates of eq. (1), m and rad. In flight and on the casing wall
        alone: those of the point of the blade sheet directly below the particle.
    u_dot, alpha_dot : their rates, relative to the blade, m/s and rad/s. At the casing
        u = sqrt(R^2 - r^2) and u_dot = 0; on the wall alone alpha_dot is the part of the
        relative velocity along the blade's edge (what a landing keeps).
    rho : distance from the axis, m.
    lift_height : z - z0, m, the vertical rise from the start point (frame_id's z).
    normal_force : normal reaction N (N1) of the blade, N (0 in flight and on the wall alone).
    friction_force : magnitude of the friction force, N (at most f N).
    relative_speed : speed V relative to the blade, m/s.
    quaternion : (qx, qy, qz, qw), unit quaternion of the blade's surface frame at the
        particle in the absolute frame: x along the generatrix (increasing u), z along the
        blade's upward unit normal, y = z cross x.
    casing_force : normal reaction N2 of the casing, N, radially inward (0 off the casing).
    axial_advance : the advance along the screw's axis from the start point, m (equal to
        lift_height on a vertical screw).

    """

    t: float
    phase: str
    x: float
    y: float
    z: float
    vx: float
    vy: float
    vz: float
    u: float
    alpha: float
    u_dot: float
    alpha_dot: float
    rho: float
    lift_height: float
    normal_force: float
    friction_force: float
    relative_speed: float
    quaternion: Tuple[float, float, float, float]
    casing_force: float = 0.0
    axial_advance: float = 0.0

    def is_finite(self) -> bool:
        """Tell whether every number of the sample is finite."""
        values = [getattr(self, f.name) for f in fields(self) if f.name not in _NOT_NUMBERS]
        return all(math.isfinite(v) for v in values + list(self.quaternion))


_NOT_NUMBERS = ('phase', 'quaternion')


@dataclass(frozen=True)
class Event:
    """
    Something that happened: ``type`` (see EVENT_TYPES), its time ``t`` (s) and the state.

    For a change of phase the sample is the state just after it (for a landing: with the
    normal part of the relative velocity already removed); ``detail`` says more in words;
    ``energy_lost`` (J) is the kinetic energy of the normal relative velocity lost at a
    landing, 0 for other events.

    """

    type: str  # noqa: A003 (the event type)
    t: float
    sample: Sample
    detail: str = ''
    energy_lost: float = 0.0


EVENT_TYPES = {
    'lift_off': 'N would turn negative: the particle leaves the blade (at the casing: for the '
                'casing wall alone)',
    'landing': 'the particle meets the blade again; the normal part of its relative velocity '
               'is lost (energy_lost, J); at the casing, all but its part along the edge (also '
               'where the edge comes round to a particle at rest on the wall)',
    'stick': 'the particle comes to rest on the blade and co-rotates (at the casing: carried; '
             'on the casing wall alone: at rest there, stuck_on_casing)',
    'slip': 'the holding force exceeds the static friction: sliding starts',
    'at_casing': 'the particle reaches the casing at R and stays on it (stage 2); the normal '
                 'part of its velocity is lost (energy_lost, J)',
    'discharge': 'the particle reaches conveyor_height: the run ends (phase discharged)',
    'in_hole': 'the particle falls through the hole of an open helicoid',
    'at_shaft': 'the particle meets the shaft of a closed helicoid',
    'under_blade': 'in flight the particle meets the underside of the next turn',
    'end_time': 'the optional end time is reached',
    'leave_casing': 'N2 would turn negative: the particle leaves the casing for the blade, '
                    'or from the wall alone for a flight (on a vertical screw a guard: N2 >= 0 '
                    'while N1 >= 0, so lift_off comes first)',
    'error': 'the state stopped being finite',
    'restart': 'the particle restarts from its start state',
}


SAMPLE_FIELDS = tuple(f.name for f in fields(Sample))


@dataclass(frozen=True)
class Trajectory:
    """
    Samples at the requested output times, the events met, and how the run ended.

    ``columns`` maps each Sample field name to an array over the output times
    (``quaternion``: shape (n, 4); ``phase``: strings). ``phase`` is the phase at the end;
    ``status`` is 0 when the run reached its end time with the particle still moving, 1
    when a terminal event ended it first (as in scipy's solve_ivp); ``message`` says which.

    """

    columns: Mapping[str, np.ndarray]
    events: Tuple[Event, ...]
    phase: str
    status: int
    message: str

    def __len__(self) -> int:
        return len(self.columns['t'])

    def column(self, name: str) -> np.ndarray:
        """Return one field over the output times (see Sample for names and units)."""
        if name not in self.columns:
            raise KeyError(f'no column {name!r}; columns: {", ".join(self.columns)}')
        return self.columns[name]

    @cached_property
    def samples(self) -> Tuple[Sample, ...]:
        """Return the output as Sample objects, one per output time."""
        return tuple(self.sample(i) for i in range(len(self)))

    def sample(self, i: int) -> Sample:
        """Return the i-th output time as a Sample."""
        values = {name: float(self.columns[name][i]) for name in SAMPLE_FIELDS
                  if name not in _NOT_NUMBERS}
        values['quaternion'] = tuple(float(q) for q in self.columns['quaternion'][i])
        values['phase'] = str(self.columns['phase'][i])
        return Sample(**values)


def stack_columns(parts: Sequence[Mapping[str, np.ndarray]]) -> dict:
    """Join column dicts end to end (an empty list gives empty columns)."""
    if not parts:
        empty = {name: np.zeros(0) for name in SAMPLE_FIELDS}
        empty['quaternion'] = np.zeros((0, 4))
        empty['phase'] = np.zeros(0, dtype=object)
        return empty
    return {name: np.concatenate([p[name] for p in parts]) for name in SAMPLE_FIELDS}


def sample_columns(sample: Sample) -> dict:
    """Return one sample as columns of length 1."""
    out = {name: np.array([getattr(sample, name)]) for name in SAMPLE_FIELDS}
    out['quaternion'] = np.array([sample.quaternion])
    out['phase'] = np.array([sample.phase], dtype=object)
    return out


CSV_COLUMNS = ('t', 'x', 'y', 'z', 'u', 'alpha', 'u_dot', 'alpha_dot', 'rho', 'lift_height',
               'axial_advance', 'normal_force', 'phase', 'casing_force')
