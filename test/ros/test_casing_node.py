"""
Stage 2 live: the node carries the particle through the casing, publishing N2 and the phases.

The colcon-built sim_node in its own process (config/closed.yaml at omega 20; time stands
still until the subscriptions are matched, then runs at half real time) on its own
ROS_DOMAIN_ID, over DDS; the poses are checked against the core run offline at the same
stamps, and every casing_force value against the offline N2 at its pose's stamp.

"""

from helicoid_sim.core import Params
from helicoid_sim.design.power import sample_figures
import node_harness as harness
import numpy as np
import pytest
from std_srvs.srv import SetBool
import yaml

# The tests pair the k-th message of each topic with the k-th pose, so none may be lost. A
# reliable writer keeps its last 10 messages by default, and drops the oldest unacknowledged
# one when a loaded tester falls behind: here each keeps 1000.
PAIRED = ('pose', 'phase', 'casing_force', 'power', 'specific_energy')
START_ARGS = ['--params-file', 'config/closed.yaml', '-p', 'omega:=20.0',
              '-p', 'real_time_factor:=0.0'] + [
    arg for topic in PAIRED for arg in ('-p', f'qos_overrides./{topic}.publisher.depth:=1000')]


def matched_in_order(tester, topic, poses, expected_at):
    """
    Return (received, expected): topic's Float64 values and the offline ones they match.

    The values received after a pause, each with the offline value at the stamp of the pose
    it belongs to.

    These topics carry no stamp, and the streams need not pair one to one: under load, before
    every subscription matched or at the pause, one topic's reader may get a tick that
    another's does not. So each message is matched to the first offline value after the
    last one matched that equals it to 1e-9: the received values must be a subsequence of
    the offline ones, in order. expected_at(samples) gives the offline values at the stamps.

    """
    received = tester.received[topic]
    # Most of the messages in first; some may never come.
    tester.spin_until(lambda: len(received) >= len(poses), 5.0)
    offline = harness.assert_poses_match_offline(poses, values())
    # The tick at t = 0 too: a reader may have it while /pose's has not.
    candidates = expected_at(harness.replay(values(), (), [0])) + expected_at(offline)
    got, want, j = [m.data for m in received], [], 0
    for value in got:
        while j < len(candidates) and not _same(value, candidates[j]):
            j += 1
        assert j < len(candidates), (f'{topic}: {value} is none of the offline values after '
                                     f'the {len(want)} matched ({len(got)} messages)')
        want.append(candidates[j])
        j += 1
    assert len(got) >= 0.9 * len(poses), f'{len(got)} {topic} messages for {len(poses)} poses'
    return np.array(got), np.array(want)


def _same(a: float, b: float) -> bool:
    return abs(a - b) <= 1e-9 * max(1.0, abs(b)) or (np.isnan(a) and np.isnan(b))


def values() -> dict:
    with open(harness.REPO / 'config' / 'closed.yaml') as f:
        flat = yaml.safe_load(f)['helicoid_sim']['ros__parameters']
    flat['omega'] = 20.0
    return flat


@pytest.fixture(scope='module')
def node(env, tester, tmp_path_factory):
    yield from harness.running_node(env, START_ARGS, tmp_path_factory)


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
    # Every N2 is the offline one at its pose's stamp. Pause, and match the two streams.
    assert tester.call(SetBool, '/pause', SetBool.Request(data=True)).success
    received, expected = matched_in_order(
        tester, '/casing_force', poses, lambda samples: [s.casing_force for s in samples])
    assert np.all(np.abs(received - expected) <= 1e-9 * np.maximum(1.0, np.abs(expected)))
    on = expected > 0.0
    assert on.sum() >= 50 and np.all(received[on] > 5.0) and np.any(received == 0.0)


@pytest.mark.slow
def test_power_and_specific_energy_are_the_core_figures_of_the_ticks(node, tester):
    # After the test above (paused): sliding up to the casing, then on its edge. As for
    # casing_force, each Float64 topic is matched to the offline values at the poses.
    poses = tester.received['/pose']
    params = Params.from_flat(values())

    def figure(name, scale=1.0):
        return lambda samples: [scale * sample_figures(s, params)[name] for s in samples]

    received, expected = matched_in_order(
        tester, '/power', poses, figure('blade_power', params.particle.mass))
    assert received.size > 50
    assert np.all(np.abs(received - expected) <= 1e-9 * np.max(np.abs(expected)))
    assert np.max(expected) > 1.0          # the blade drives it: W for 1 kg
    got, want = matched_in_order(tester, '/specific_energy', poses, figure('specific_energy'))
    finite = np.isfinite(want)
    assert finite.sum() > 20 and np.array_equal(np.isfinite(got), finite)
    assert np.all(np.abs(got[finite] - want[finite]) <= 1e-9 * np.max(np.abs(want[finite])))
