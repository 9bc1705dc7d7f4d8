"""
RViz views of the simulation: the ``markers`` MarkerArray and the ``path`` of recent poses.

The geometry comes from the core (core/mesh.py: the blade of eq. 1 in its own frame); this
module only turns it into visualization_msgs and nav_msgs messages. The blade's mesh stays in
the blade's own frame and the marker's pose carries the blade's turn, a rotation by the blade
angle phi about the screw's axis, so the mesh is built once per blade and each message only
moves it. On a tilted screw every part of the screw is turned into frame_id as the core's
positions are (core/geometry.py, docs/model.md section 11): p_world = R_y(gamma) p_screw.
Messages are of a msgtypes.MessageTypes, rclpy's by default (see messages.py).

"""

from collections import deque
from typing import Optional

from helicoid_sim.core import Params, Sample
from helicoid_sim.core.geometry import quaternion_to_frame_id, to_frame_id
from helicoid_sim.core.mesh import (blade_mesh, RADIAL_SEGMENTS, rotation_z_quaternion,
                                    triangle_points)
from helicoid_sim.core.results import (CARRIED, FLIGHT, LIFTING, ON_CASING, SLIDING, STUCK,
                                       STUCK_ON_CASING)
from helicoid_sim.ros.messages import to_stamp
from helicoid_sim.ros.msgtypes import MessageTypes, rclpy_types

NAMESPACES = ('blade', 'casing', 'shaft', 'hole', 'particle')
"""One marker each, id 0: (ns, id) is unique; a part the blade lacks is sent as DELETE."""

BLADE_COLOR = (0.55, 0.6, 0.7, 0.85)
CASING_COLOR = (0.7, 0.8, 0.9, 0.15)  # translucent: the blade is seen through it
SHAFT_COLOR = (0.35, 0.35, 0.4, 1.0)
HOLE_COLOR = (0.9, 0.5, 0.1, 1.0)
PHASE_COLORS = {SLIDING: (0.1, 0.8, 0.2, 1.0), STUCK: (0.2, 0.4, 1.0, 1.0),
                FLIGHT: (1.0, 0.6, 0.0, 1.0), LIFTING: (0.7, 0.2, 0.9, 1.0),
                CARRIED: (0.0, 0.8, 0.8, 1.0), ON_CASING: (1.0, 0.4, 0.7, 1.0),
                STUCK_ON_CASING: (0.55, 0.15, 0.35, 1.0)}
ENDED_COLOR = (0.9, 0.1, 0.1, 1.0)  # any other terminal phase, and error
PARTICLE_DIAMETER = 0.08  # of the outer radius R: visible at any scale of the blade
HOLE_LINE_WIDTH = 0.02  # of R


def _color(types: MessageTypes, rgba):
    return types.ColorRGBA(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3])


class BladeMarkers:
    """
    The MarkerArray of one blade: built once per (blade, start angle, turns), moved per call.

    ``turns`` (of alpha) of the blade are drawn, centred on the start angle, between the inner
    edge and R; the casing and the shaft are cylinders over the same height, along the screw's
    axis. ``types``: the message classes (default rclpy's).

    """

    def __init__(self, params: Params, turns: float, types: Optional[MessageTypes] = None):
        self.types = types = types or rclpy_types()
        blade = params.blade
        self.key = blade_key(params, turns)
        vertices, triangles = blade_mesh(blade, turns, params.start.start_angle)
        self._points = [types.Point(x=x, y=y, z=z) for x, y, z in
                        triangle_points(vertices, triangles).tolist()]
        # The grid's first column (u at the inner edge), in alpha order: the hole's outline.
        self._edge = [types.Point(x=x, y=y, z=z) for x, y, z in
                      vertices[::RADIAL_SEGMENTS + 1].tolist()]
        z = vertices[:, 2]
        self._z_low, self._z_high = float(z.min()), float(z.max())
        self._radius = blade.outer_radius
        self._blade = blade
        self._tilt = blade.tilt  # rad: the screw's frame is frame_id turned by it about y

    def message(self, phi: float, sample: Optional[Sample], t_ns: int, frame_id: str,
                phase: Optional[str] = None):
        """Return the markers with the blade turned to phi (rad) and the particle of sample."""
        types = self.types
        header = types.Header(stamp=to_stamp(t_ns, types), frame_id=frame_id)
        blade, big_r = self._blade, self._radius
        markers = [self._mesh(header, phi)]
        height = max(self._z_high - self._z_low, big_r)
        middle = 0.5 * (self._z_high + self._z_low)
        markers.append(self._cylinder(header, 'casing', big_r, height, middle, CASING_COLOR)
                       if blade.casing else _delete(types, header, 'casing'))
        has_shaft = blade.helicoid_type == 'closed' and blade.inner_radius > 0.0
        markers.append(self._cylinder(header, 'shaft', blade.inner_radius, height, middle,
                                      SHAFT_COLOR)
                       if has_shaft else _delete(types, header, 'shaft'))
        markers.append(self._hole(header, phi) if blade.helicoid_type == 'open'
                       else _delete(types, header, 'hole'))
        markers.append(_particle(types, header, sample, phase, big_r) if sample is not None
                       else _delete(types, header, 'particle'))
        return types.MarkerArray(markers=markers)

    def _mesh(self, header, phi: float):
        marker = _marker(self.types, header, 'blade', self.types.Marker.TRIANGLE_LIST,
                         BLADE_COLOR)
        _turn(marker, phi, self._tilt)
        marker.scale.x = marker.scale.y = marker.scale.z = 1.0  # RViz hides a mesh at 0
        marker.points = self._points
        return marker

    def _hole(self, header, phi: float):
        marker = _marker(self.types, header, 'hole', self.types.Marker.LINE_STRIP, HOLE_COLOR)
        _turn(marker, phi, self._tilt)
        marker.scale.x = HOLE_LINE_WIDTH * self._radius  # a line strip's width, m
        marker.points = self._edge
        return marker

    def _cylinder(self, header, ns: str, radius: float, height: float, z_middle: float, rgba):
        """Return a cylinder about the screw's axis, its middle at z_middle (m) along it."""
        marker = _marker(self.types, header, ns, self.types.Marker.CYLINDER, rgba)
        # A CYLINDER's axis is its own z: the screw's axis once turned by the tilt.
        _turn(marker, 0.0, self._tilt)
        p = marker.pose.position
        p.x, p.y, p.z = (float(c) for c in to_frame_id(self._tilt, 0.0, 0.0, z_middle))
        marker.scale.x = marker.scale.y = 2.0 * radius  # a cylinder's scale is its diameter, m
        marker.scale.z = height
        return marker


def _marker(types: MessageTypes, header, ns: str, kind: int, rgba):
    marker = types.Marker(header=header, ns=ns, id=0, type=kind, action=types.Marker.ADD)
    marker.pose.orientation.w = 1.0
    marker.color = _color(types, rgba)
    return marker


def _turn(marker, phi: float, tilt: float) -> None:
    """
    Orient the marker as the blade at angle phi (rad) on a screw tilted by tilt (rad).

    The blade's turn about the screw's axis (core/mesh.py), then the screw's tilt about y:
    q_y(tilt) q_z(phi), as the core turns the surface frame (docs/model.md section 11).

    """
    q = marker.pose.orientation
    q.x, q.y, q.z, q.w = (float(c) for c in
                          quaternion_to_frame_id(tilt, rotation_z_quaternion(phi)))


def _particle(types: MessageTypes, header, sample: Sample, phase: Optional[str], big_r: float):
    phase = phase if phase is not None else sample.phase
    marker = _marker(types, header, 'particle', types.Marker.SPHERE,
                     PHASE_COLORS.get(phase, ENDED_COLOR))
    p = marker.pose.position
    p.x, p.y, p.z = float(sample.x), float(sample.y), float(sample.z)
    marker.scale.x = marker.scale.y = marker.scale.z = PARTICLE_DIAMETER * big_r
    return marker


def _delete(types: MessageTypes, header, ns: str):
    marker = types.Marker(header=header, ns=ns, id=0, action=types.Marker.DELETE)
    marker.pose.orientation.w = 1.0
    return marker


class PathHistory:
    """The last ``length`` poses of the particle, as a nav_msgs/Path of ``types``."""

    def __init__(self, length: int, types: Optional[MessageTypes] = None):
        self.types = types or rclpy_types()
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

    def add(self, pose) -> None:
        """Add a pose (the oldest one goes when there are length of them)."""
        self._poses.append(pose)

    def message(self):
        """Return the path of the recent poses, stamped and framed as the newest one."""
        return self.types.Path(header=self._poses[-1].header, poses=list(self._poses))


def blade_key(params: Params, turns: float) -> tuple:
    """Return what the markers' mesh depends on: the blade, the start angle, the turns."""
    return (params.blade, params.start.start_angle, turns)


def markers_for(current: Optional[BladeMarkers], params: Params, turns: float,
                types: Optional[MessageTypes] = None) -> BladeMarkers:
    """Return current if it shows params' blade, else new BladeMarkers for it."""
    if current is not None and current.key == blade_key(params, turns):
        return current
    return BladeMarkers(params, turns, types)


class Views:
    """
    Schedule ``markers`` and ``path`` and build their messages: one schedule for every writer.

    Both are timed in simulated time: ``markers`` every 1 / markers_rate_hz s and at once
    after the blade changed (``restart``), ``path`` every 1 / path_rate_hz s; every state
    given to ``messages`` is added to the path, which keeps the last path_length poses.
    ``types``: the message classes of every message of the tick (default rclpy's).

    """

    def __init__(self, turns: float, path_length: int, markers_rate_hz: float,
                 path_rate_hz: float, types: Optional[MessageTypes] = None):
        self.types = types or rclpy_types()
        self.turns = turns
        self.markers_rate_hz, self.path_rate_hz = markers_rate_hz, path_rate_hz
        self.path = PathHistory(path_length, self.types)
        self._blade: Optional[BladeMarkers] = None
        self._next_markers_ns: Optional[int] = None  # None: due at the next state
        self._next_path_ns: Optional[int] = None

    def restart(self) -> None:
        """Start a new path and make markers due at once (a restart, or a new blade)."""
        self.path.clear()
        self._next_markers_ns = self._next_path_ns = None

    def messages(self, t_ns: int, params: Params, phi: float, sample: Optional[Sample],
                 pose, frame_id: str,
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
        blade = markers_for(self._blade, params, self.turns, self.types)
        if blade is not self._blade:
            self._blade, self._next_markers_ns = blade, None
        if self._next_markers_ns is None or t_ns >= self._next_markers_ns:
            out['markers'] = blade.message(phi, sample, t_ns, frame_id, phase)
            self._next_markers_ns = t_ns + round(1e9 / self.markers_rate_hz)
        return out
