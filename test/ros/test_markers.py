"""The RViz messages of markers.py against RViz's rules, the core's geometry and their schedule."""

import math

from helicoid_sim.core import geometry
from helicoid_sim.core import Params, Simulator
from helicoid_sim.ros.markers import BladeMarkers, PathHistory, Views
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
