"""The node's cloud: ``particles`` grains on ``cloud``; particle 0 is the single Simulator's."""

import math

from geometry_msgs.msg import PoseArray
from helicoid_sim.core import Params
from helicoid_sim.core.stream import Cloud
from helicoid_sim.ros.messages import pose_array_cdr, PoseArrayEncoder
import node_harness as harness
import numpy as np
import pytest
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message
import yaml

PARTICLES = 40


def closed_values() -> dict:
    with open(harness.REPO / 'config' / 'closed.yaml') as f:
        return yaml.safe_load(f)['helicoid_sim']['ros__parameters']


@pytest.mark.parametrize('frame, n', [('world', 0), ('ab', 1), ('map_frame_x', 3)])
def test_pose_array_encoding_is_what_rclpy_serializes(frame, n):
    positions = np.random.default_rng(n).normal(size=(3, n))
    ours = pose_array_cdr(12, 345, frame, positions)
    msg = deserialize_message(ours, PoseArray)
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec, msg.header.frame_id) == \
        (12, 345, frame)
    got = np.array([[p.position.x, p.position.y, p.position.z] for p in msg.poses]).T
    assert got.reshape(3, n).tolist() == positions.tolist()
    assert all((p.orientation.x, p.orientation.w) == (0.0, 1.0) for p in msg.poses)
    assert len(serialize_message(msg)) == len(ours)


def test_an_encoder_used_again_writes_each_stamp_and_positions_anew():
    encoder = PoseArrayEncoder('map', 4)
    rng = np.random.default_rng(5)
    for sec, nanosec in ((3, 999_999_999), (-2, 0), (40, 17)):
        positions = rng.normal(size=(3, 4))
        ours = encoder.encode(sec, nanosec, positions)
        msg = deserialize_message(ours, PoseArray)
        assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (sec, nanosec)
        got = np.array([[p.position.x, p.position.y, p.position.z] for p in msg.poses]).T
        assert got.tolist() == positions.tolist()
        assert len(ours) == len(serialize_message(msg))  # its padding is not zeroed


def test_cloud_refeeds_finished_grains_at_the_inner_edge():
    params = Params.from_flat(dict(closed_values(), end_time=0.1))
    cloud = Cloud(params, 30)
    first = cloud.advance_to(0.0)
    angles = np.arctan2(first[1], first[0])
    assert np.ptp(angles) > 3.0  # random start angles all round
    assert np.allclose(np.hypot(first[0], first[1]), params.start.start_radius)
    for t in np.arange(0.01, 0.105, 0.01):
        before = cloud.advance_to(t)
    assert cloud.refed == 0 and np.all(np.hypot(before[0], before[1]) > 0.031)
    # Every grain's run ends at end_time (0.1 s): at the next tick all are fed again, at
    # the inner edge and at new angles.
    again = cloud.advance_to(0.11)
    assert cloud.refed == 30
    assert np.allclose(np.hypot(again[0], again[1]), params.start.start_radius, atol=1e-3)
    assert not np.allclose(np.arctan2(again[1], again[0]), angles, atol=0.1)


@pytest.fixture(scope='module')
def run(tmp_path_factory):
    env = harness.sourced_environment(harness.install_base())
    node = harness.NodeProcess(harness.find_executable(env), env,
                               ['--params-file', 'config/closed.yaml', '-p',
                                f'particles:={PARTICLES}'], tmp_path_factory.mktemp('node'))
    tester = harness.Tester()
    clouds = []
    tester.node.create_subscription(PoseArray, 'cloud', clouds.append,
                                    QoSProfile(depth=100,
                                               reliability=ReliabilityPolicy.RELIABLE))
    try:
        node.wait_until_started()
        assert tester.spin_until(lambda: len(clouds) >= 40 and len(tester.received['/pose'])
                                 >= 40, 30.0), node.output()
        yield tester, clouds
    finally:
        node.kill()  # first: no publisher left while the tester's readers are destroyed
        tester.close()


def test_cloud_has_every_particle_and_particle_0_is_the_pose(run):
    tester, clouds = run
    poses = {harness.stamp_ns(m.header.stamp): m.pose.position for m in tester.received['/pose']}
    matched = 0
    for cloud in clouds:
        assert len(cloud.poses) == PARTICLES and cloud.header.frame_id == 'world'
        pose = poses.get(harness.stamp_ns(cloud.header.stamp))
        if pose is not None:
            first = cloud.poses[0].position
            assert (first.x, first.y, first.z) == (pose.x, pose.y, pose.z)
            matched += 1
    assert matched >= 20


def test_particle_0_is_exactly_the_single_simulator(run):
    tester, _ = run
    harness.assert_poses_match_offline(tester.received['/pose'], closed_values())


@pytest.mark.slow
def test_grains_lie_on_the_blade_between_shaft_and_casing(run):
    _, clouds = run
    values = Params.from_flat(closed_values())
    for cloud in clouds:
        for pose in cloud.poses[1:]:
            rho = math.hypot(pose.position.x, pose.position.y)
            assert values.blade.inner_radius - 1e-9 <= rho <= values.blade.outer_radius + 1e-9
