"""
RViz views of the simulation: the ``markers`` MarkerArray and the ``path`` of recent poses.

The geometry comes from the core (core/mesh.py: the blade of eq. 1 in its own frame); this
module only turns it into visualization_msgs and nav_msgs messages. The blade's mesh stays in
the blade's own frame and the marker's pose carries the blade's turn, a rotation by the blade
angle phi about z, so the mesh is built once per blade and each message only moves it.

"""

from collections import deque
from typing import Optional

from geometry_msgs.msg import Point, PoseStamped
from helicoid_sim.core import Params, Sample
from helicoid_sim.core.mesh import (blade_mesh, RADIAL_SEGMENTS, rotation_z_quaternion,
                                    triangle_points)
from helicoid_sim.core.results import CARRIED, FLIGHT, LIFTING, ON_CASING, SLIDING, STUCK
from helicoid_sim.ros.messages import to_stamp
from nav_msgs.msg import Path
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

NAMESPACES = ('blade', 'casing', 'shaft', 'hole', 'particle')
"""One marker each, id 0: (ns, id) is unique; a part the blade lacks is sent as DELETE."""

BLADE_COLOR = (0.55, 0.6, 0.7, 0.85)
CASING_COLOR = (0.7, 0.8, 0.9, 0.15)  # translucent: the blade is seen through it
SHAFT_COLOR = (0.35, 0.35, 0.4, 1.0)
HOLE_COLOR = (0.9, 0.5, 0.1, 1.0)
PHASE_COLORS = {SLIDING: (0.1, 0.8, 0.2, 1.0), STUCK: (0.2, 0.4, 1.0, 1.0),
                FLIGHT: (1.0, 0.6, 0.0, 1.0), LIFTING: (0.7, 0.2, 0.9, 1.0),
                CARRIED: (0.0, 0.8, 0.8, 1.0), ON_CASING: (1.0, 0.4, 0.7, 1.0)}
ENDED_COLOR = (0.9, 0.1, 0.1, 1.0)  # any other terminal phase, and error
PARTICLE_DIAMETER = 0.08  # of the outer radius R: visible at any scale of the blade
HOLE_LINE_WIDTH = 0.02  # of R


def _color(rgba) -> ColorRGBA:
    return ColorRGBA(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3])


class BladeMarkers:
    """
    The MarkerArray of one blade: built once per (blade, start angle, turns), moved per call.

    ``turns`` (of alpha) of the blade are drawn, centred on the start angle, between the inner
    edge and R; the casing and the shaft are cylinders over the same height.

    """

    def __init__(self, params: Params, turns: float):
        blade = params.blade
        self.key = blade_key(params, turns)
        vertices, triangles = blade_mesh(blade, turns, params.start.start_angle)
        self._points = [Point(x=x, y=y, z=z) for x, y, z in
                        triangle_points(vertices, triangles).tolist()]
        # The grid's first column (u at the inner edge), in alpha order: the hole's outline.
        self._edge = [Point(x=x, y=y, z=z) for x, y, z in
                      vertices[::RADIAL_SEGMENTS + 1].tolist()]
        z = vertices[:, 2]
        self._z_low, self._z_high = float(z.min()), float(z.max())
        self._radius = blade.outer_radius
        self._blade = blade

    def message(self, phi: float, sample: Optional[Sample], t_ns: int, frame_id: str,
                phase: Optional[str] = None) -> MarkerArray:
        """Return the markers with the blade turned to phi (rad) and the particle of sample."""
        header = Header(stamp=to_stamp(t_ns), frame_id=frame_id)
        blade, big_r = self._blade, self._radius
        markers = [self._mesh(header, phi)]
        height = max(self._z_high - self._z_low, big_r)
        middle = 0.5 * (self._z_high + self._z_low)
        markers.append(_cylinder(header, 'casing', big_r, height, middle, CASING_COLOR)
                       if blade.casing else _delete(header, 'casing'))
        has_shaft = blade.helicoid_type == 'closed' and blade.inner_radius > 0.0
        markers.append(_cylinder(header, 'shaft', blade.inner_radius, height, middle,
                                 SHAFT_COLOR) if has_shaft else _delete(header, 'shaft'))
        markers.append(self._hole(header, phi) if blade.helicoid_type == 'open'
                       else _delete(header, 'hole'))
        markers.append(_particle(header, sample, phase, big_r) if sample is not None
                       else _delete(header, 'particle'))
        return MarkerArray(markers=markers)

    def _mesh(self, header: Header, phi: float) -> Marker:
        marker = _marker(header, 'blade', Marker.TRIANGLE_LIST, BLADE_COLOR)
        _turn(marker, phi)
        marker.scale.x = marker.scale.y = marker.scale.z = 1.0  # RViz hides a mesh at 0
        marker.points = self._points
        return marker

    def _hole(self, header: Header, phi: float) -> Marker:
        marker = _marker(header, 'hole', Marker.LINE_STRIP, HOLE_COLOR)
        _turn(marker, phi)
        marker.scale.x = HOLE_LINE_WIDTH * self._radius  # a line strip's width, m
        marker.points = self._edge
        return marker


def _marker(header: Header, ns: str, kind: int, rgba) -> Marker:
    marker = Marker(header=header, ns=ns, id=0, type=kind, action=Marker.ADD)
    marker.pose.orientation.w = 1.0
    marker.color = _color(rgba)
    return marker


def _turn(marker: Marker, phi: float) -> None:
    """Give the marker the blade's turn: rotation by phi (rad) about z (core/mesh.py)."""
    q = marker.pose.orientation
    q.x, q.y, q.z, q.w = rotation_z_quaternion(phi)


def _cylinder(header: Header, ns: str, radius: float, height: float, z_middle: float,
              rgba) -> Marker:
    marker = _marker(header, ns, Marker.CYLINDER, rgba)
    marker.pose.position.z = z_middle
    marker.scale.x = marker.scale.y = 2.0 * radius  # a cylinder's scale is its diameter, m
    marker.scale.z = height
    return marker


def _particle(header: Header, sample: Sample, phase: Optional[str], big_r: float) -> Marker:
    phase = phase if phase is not None else sample.phase
    marker = _marker(header, 'particle', Marker.SPHERE, PHASE_COLORS.get(phase, ENDED_COLOR))
    p = marker.pose.position
    p.x, p.y, p.z = float(sample.x), float(sample.y), float(sample.z)
    marker.scale.x = marker.scale.y = marker.scale.z = PARTICLE_DIAMETER * big_r
    return marker


def _delete(header: Header, ns: str) -> Marker:
    marker = Marker(header=header, ns=ns, id=0, action=Marker.DELETE)
    marker.pose.orientation.w = 1.0
    return marker


class PathHistory:
    """The last ``length`` poses of the particle, as a nav_msgs/Path."""

    def __init__(self, length: int):
        self._poses = deque(maxlen=length)

    @property
    def length(self) -> int:
        """Return the most poses the path holds."""
        return self._poses.maxlen

    def resize(self, length: int) -> None:
        """Keep at most length poses from now on (the newest ones)."""
        self._poses = deque(self._poses, maxlen=length)

    def clear(self) -> None:
        """Forget the poses (a restart: the particle is somewhere else)."""
        self._poses.clear()

    def add(self, pose: PoseStamped) -> None:
        """Add a pose (the oldest one goes when there are length of them)."""
        self._poses.append(pose)

    def message(self) -> Path:
        """Return the path of the recent poses, stamped and framed as the newest one."""
        return Path(header=self._poses[-1].header, poses=list(self._poses))


def blade_key(params: Params, turns: float) -> tuple:
    """Return what the markers' mesh depends on: the blade, the start angle, the turns."""
    return (params.blade, params.start.start_angle, turns)


def markers_for(current: Optional[BladeMarkers], params: Params,
                turns: float) -> BladeMarkers:
    """Return current if it shows params' blade, else new BladeMarkers for it."""
    if current is not None and current.key == blade_key(params, turns):
        return current
    return BladeMarkers(params, turns)


class Views:
    """
    Schedule ``markers`` and ``path`` and build their messages: one schedule for every writer.

    Both are timed in simulated time: ``markers`` every 1 / markers_rate_hz s and at once
    after the blade changed (``restart``), ``path`` every 1 / path_rate_hz s; every state
    given to ``messages`` is added to the path, which keeps the last path_length poses.

    """

    def __init__(self, turns: float, path_length: int, markers_rate_hz: float,
                 path_rate_hz: float):
        self.turns = turns
        self.markers_rate_hz, self.path_rate_hz = markers_rate_hz, path_rate_hz
        self.path = PathHistory(path_length)
        self._blade: Optional[BladeMarkers] = None
        self._next_markers_ns: Optional[int] = None  # None: due at the next state
        self._next_path_ns: Optional[int] = None

    def restart(self) -> None:
        """Start a new path and make markers due at once (a restart, or a new blade)."""
        self.path.clear()
        self._next_markers_ns = self._next_path_ns = None

    def messages(self, t_ns: int, params: Params, phi: float, sample: Optional[Sample],
                 pose: Optional[PoseStamped], frame_id: str,
                 phase: Optional[str] = None) -> dict:
        """
        Return {'markers': MarkerArray, 'path': Path}, or the part due, at t_ns (ns).

        phi is the blade angle (rad) at t_ns; pose, the tick's pose message (None: no state).

        """
        out = {}
        if pose is not None:
            self.path.add(pose)
            if self._next_path_ns is None or t_ns >= self._next_path_ns:
                out['path'] = self.path.message()
                self._next_path_ns = t_ns + round(1e9 / self.path_rate_hz)
        blade = markers_for(self._blade, params, self.turns)
        if blade is not self._blade:
            self._blade, self._next_markers_ns = blade, None
        if self._next_markers_ns is None or t_ns >= self._next_markers_ns:
            out['markers'] = blade.message(phi, sample, t_ns, frame_id, phase)
            self._next_markers_ns = t_ns + round(1e9 / self.markers_rate_hz)
        return out
