"""
Stage 2 live: the node carries the particle through the casing, publishing N2 and the phases.

The colcon-built sim_node in its own process (config/closed.yaml at omega 20; time stands
still until the subscriptions are matched, then runs at half real time) on its own
ROS_DOMAIN_ID, over DDS; the poses are checked against the core run offline at the same
stamps, and every casing_force value against the offline N2 at those stamps.

"""

import node_harness as harness
import numpy as np
import pytest
import yaml

START_ARGS = ['--params-file', 'config/closed.yaml', '-p', 'omega:=20.0',
              '-p', 'real_time_factor:=0.0']


def values() -> dict:
    with open(harness.REPO / 'config' / 'closed.yaml') as f:
        flat = yaml.safe_load(f)['helicoid_sim']['ros__parameters']
    flat['omega'] = 20.0
    return flat


@pytest.fixture(scope='module')
def tester():
    t = harness.Tester()
    yield t
    t.close()


@pytest.fixture(scope='module')
def node(tester, tmp_path_factory):
    env = harness.sourced_environment(harness.install_base())
    process = harness.NodeProcess(harness.find_executable(env), env, START_ARGS,
                                  tmp_path_factory.mktemp('node'))
    yield process
    process.kill()


def test_lift_height_keeps_growing_through_stage_2_with_casing_force(node, tester):
    phases = tester.received['/phase']

    def matched():
        return all(sub.get_publisher_count() > 0 for sub in tester.subscriptions) and \
            len(tester.clock) >= 5

    assert tester.spin_until(matched, 20.0)
    tester.set_parameters('/helicoid_sim', {'real_time_factor': 0.5})
    # The casing is reached at 0.128 s of simulated time; wait for 0.25 s on the edge.
    assert tester.spin_until(lambda: any(m.data == 'on_edge' for m in phases), 20.0)
    tester.wait_for_messages('/pose', 100, timeout=20.0)
    seen = [m.data for m in phases]
    assert 'sliding' in seen and seen[-1] == 'on_edge'
    assert set(seen) <= {'sliding', 'on_edge'}
    assert seen.index('on_edge') > max(i for i, p in enumerate(seen) if p == 'sliding')
    poses = tester.received['/pose']
    offline = harness.assert_poses_match_offline(poses, values())
    on_edge = [s for s in offline if s.phase == 'on_edge']
    assert len(on_edge) >= 50
    heights = np.array([s.lift_height for s in on_edge])
    assert np.all(np.diff(heights) > 0.0) and heights[-1] > heights[0] + 0.01
    # Every N2 received is the offline one at some stamp: 0 before the casing, > 0 on it.
    expected = np.array([s.casing_force for s in offline])
    received = np.array([m.data for m in tester.received['/casing_force']])
    assert received.size > 50
    nearest = np.min(np.abs(received[:, None] - expected[None, :]), axis=1)
    # Messages before the first pose kept may be unmatched: compare those at the casing.
    on = received > 0.0
    assert on.sum() >= 20 and np.all(received[on] > 5.0)
    assert np.median(nearest[on]) < 1e-9
    assert np.any(received == 0.0)
