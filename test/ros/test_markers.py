"""The RViz messages of markers.py against RViz's rules, the core's geometry and their schedule."""

import math

from helicoid_sim.core import geometry
from helicoid_sim.core import Params, Simulator
from helicoid_sim.core.results import MOVING_PHASES
from helicoid_sim.ros.markers import BladeMarkers, PathHistory, PHASE_COLORS, Views
from helicoid_sim.ros.messages import state_messages
import node_harness as harness
import numpy as np
import pytest
from visualization_msgs.msg import Marker

CASES = {
    'closed': {},
    'open': {'helicoid_type': 'open', 'start_radius': 0.03},
    'disk': {'helix_angle_deg': 0.0, 'inner_radius': 0.0},
    'unbounded': {'casing': False, 'omega': 20.0},
}


def run(case, t=0.05):
    params = Params.from_flat(CASES[case])
    sim = Simulator(params)
    sample = sim.advance_to(t)
    return params, sim, sample


@pytest.mark.parametrize('case', CASES)
def test_markers_pass_rviz_rules_and_show_what_the_blade_has(case):
    params, sim, sample = run(case)
    array = BladeMarkers(params, 2.0).message(sim.blade_angle, sample, 50_000_000, 'world')
    harness.assert_rviz_accepts(array)
    by_ns = {m.ns: m for m in array.markers}
    assert set(by_ns) == {'blade', 'casing', 'shaft', 'hole', 'particle'}
    blade = params.blade
    added = {ns for ns, m in by_ns.items() if m.action == Marker.ADD}
    expected = {'blade', 'particle'}
    expected |= {'casing'} if blade.casing else set()
    expected |= {'hole'} if blade.helicoid_type == 'open' else set()
    expected |= {'shaft'} if blade.helicoid_type == 'closed' and blade.inner_radius > 0 else set()
    assert added == expected
    assert by_ns['blade'].type == Marker.TRIANGLE_LIST
    assert by_ns['particle'].type == Marker.SPHERE
    p = by_ns['particle'].pose.position
    assert (p.x, p.y, p.z) == (sample.x, sample.y, sample.z)
    if blade.casing:
        casing = by_ns['casing']
        assert casing.type == Marker.CYLINDER and casing.color.a < 0.5  # translucent
        assert casing.scale.x == casing.scale.y == pytest.approx(2 * blade.outer_radius)
    assert all(m.header.stamp.sec == 0 and m.header.stamp.nanosec == 50_000_000
               for m in array.markers)


@pytest.mark.parametrize('case', ['closed', 'open'])
def test_the_mesh_posed_by_the_marker_is_the_turned_blade_under_the_particle(case):
    params, sim, sample = run(case, t=0.13)
    blade_marker = BladeMarkers(params, 2.0).message(sim.blade_angle, sample, 1, 'w').markers[0]
    q = blade_marker.pose.orientation
    angle = 2.0 * math.atan2(q.z, q.w)
    assert q.x == q.y == 0.0
    points = np.array([(v.x, v.y, v.z) for v in blade_marker.points])
    c, s = math.cos(angle), math.sin(angle)
    world = points @ np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]).T
    # The particle is on the blade: the nearest mesh vertex is within a mesh cell of it,
    # and the blade point at the particle's (u, alpha) (eq. 5 at the simulator's angle) too.
    at = np.array(geometry.absolute_position(params.blade, sim.blade_angle, sample.u,
                                             sample.alpha), dtype=float)
    assert np.allclose(at, (sample.x, sample.y, sample.z), atol=1e-9)
    cell = 2 * math.pi * params.blade.outer_radius / 48 + params.blade.outer_radius / 6
    assert np.min(np.linalg.norm(world - at, axis=1)) < cell


def test_each_moving_phase_has_a_colour_of_its_own():
    # A phase without one is drawn in the red of the ended runs.
    assert set(PHASE_COLORS) == set(MOVING_PHASES)
    assert len(set(PHASE_COLORS.values())) == len(PHASE_COLORS)


def test_path_is_bounded_and_keeps_the_newest_poses():
    params = Params.from_flat(CASES['unbounded'])
    sim = Simulator(params)
    history = PathHistory(5)
    stamps = []
    for i in range(12):
        t_ns = i * 10_000_000
        pose = state_messages(sim.advance_to(t_ns / 1e9), t_ns, 'world', params=params)['pose']
        history.add(pose)
        path = history.message()
        stamps.append(t_ns)
        assert len(path.poses) == min(i + 1, 5)
        assert path.header.stamp == pose.header.stamp and path.header.frame_id == 'world'
    assert [p.header.stamp.nanosec for p in path.poses] == stamps[-5:]
    history.resize(3)
    assert history.length == 3
    history.add(pose)
    assert [p.header.stamp.nanosec for p in history.message().poses] == stamps[-2:] + \
        [stamps[-1]]
    history.clear()
    history.add(pose)
    assert len(history.message().poses) == 1


def test_views_schedule_in_simulated_time_and_at_a_restart():
    params = Params.from_flat(CASES['closed'])
    sim = Simulator(params)
    views = Views(1.0, 1000, markers_rate_hz=2.0, path_rate_hz=20.0)
    due = {'markers': [], 'path': []}
    for i in range(101):  # 1 s at 100 Hz
        t_ns = i * 10_000_000
        sample = sim.advance_to(t_ns / 1e9)
        pose = state_messages(sample, t_ns, 'world', params=params)['pose']
        if i == 70:
            views.restart()
        for topic, msg in views.messages(t_ns, params, sim.blade_angle, sample, pose,
                                         'world').items():
            due[topic].append(t_ns // 10_000_000)
            harness.assert_rviz_accepts(msg) if topic == 'markers' else None
    assert due['markers'] == [0, 50, 70]
    assert due['path'] == list(range(0, 70, 5)) + list(range(70, 101, 5))
    # A blade change rebuilds the mesh and makes the markers due at once.
    other = params.with_values(helicoid_type='open')
    out = views.messages(1_010_000_000, other, sim.blade_angle, sample, pose, 'world')
    assert out['markers'].markers[3].action == Marker.ADD  # the hole


def _matrix(q):
    """Return the rotation matrix of a unit quaternion q (qx, qy, qz, qw)."""
    x, y, z, w = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _orientation(marker):
    q = marker.pose.orientation
    return _matrix((q.x, q.y, q.z, q.w))


@pytest.mark.parametrize('gamma', [30.0, 60.0])
@pytest.mark.parametrize('kind', ['closed', 'open'])
def test_a_tilted_screw_is_drawn_along_its_axis_in_frame_id(gamma, kind):
    # Issue 23's convention: the axis is (sin gamma, 0, cos gamma) in frame_id.
    params = Params.from_flat({'casing': False, 'omega': 20.0, 'axis_tilt_deg': gamma,
                               'helicoid_type': kind, 'start_angle': 2.0,
                               'start_radius': 0.06})
    sim = Simulator(params)
    sample = sim.advance_to(0.01)
    assert sample.phase in ('sliding', 'stuck')
    array = BladeMarkers(params, 2.0).message(sim.blade_angle, sample, 1, 'world')
    harness.assert_rviz_accepts(array)
    by_ns = {m.ns: m for m in array.markers}
    g = math.radians(gamma)
    axis = np.array([math.sin(g), 0.0, math.cos(g)])
    turned = _orientation(by_ns['blade'])
    assert np.allclose(turned @ (0.0, 0.0, 1.0), axis, atol=1e-12)
    points = np.array([(v.x, v.y, v.z) for v in by_ns['blade'].points]) @ turned.T
    # Every point of the mesh within R of the axis, and the particle (frame_id) on it.
    along = points @ axis
    radial = np.linalg.norm(points - np.outer(along, axis), axis=1)
    assert radial.max() <= params.blade.outer_radius * (1 + 1e-9)
    assert radial.max() > 0.99 * params.blade.outer_radius
    at = np.array([sample.x, sample.y, sample.z])
    cell = 2 * math.pi * params.blade.outer_radius / 48 + params.blade.outer_radius / 6
    assert np.min(np.linalg.norm(points - at, axis=1)) < cell
    p = by_ns['particle'].pose.position
    assert (p.x, p.y, p.z) == (sample.x, sample.y, sample.z)
    part = 'shaft' if kind == 'closed' else 'hole'
    assert by_ns[part].action == Marker.ADD
    assert np.allclose(_orientation(by_ns[part]) @ (0.0, 0.0, 1.0), axis, atol=1e-12)
    if kind == 'closed':
        # The shaft's middle on the axis, halfway along the mesh (the start angle's height).
        centre = by_ns['shaft'].pose.position
        middle = 0.5 * (along.min() + along.max()) * axis
        assert np.allclose((centre.x, centre.y, centre.z), middle, atol=1e-12)
        assert np.linalg.norm(middle) > 0.01  # the start angle's height, along the axis


def test_at_gamma_0_the_markers_are_those_of_the_vertical_screw():
    params = Params.from_flat({'casing': True})
    sim = Simulator(params)
    sample = sim.advance_to(0.05)
    array = BladeMarkers(params, 2.0).message(sim.blade_angle, sample, 1, 'world')
    by_ns = {m.ns: m for m in array.markers}
    for ns in ('casing', 'shaft'):
        q, p = by_ns[ns].pose.orientation, by_ns[ns].pose.position
        assert (q.x, q.y, q.z, q.w) == (0.0, 0.0, 0.0, 1.0)
        assert (p.x, p.y) == (0.0, 0.0)
    q = by_ns['blade'].pose.orientation
    assert (q.x, q.y, q.z, q.w) == (0.0, 0.0, math.sin(0.5 * sim.blade_angle),
                                    math.cos(0.5 * sim.blade_angle))
