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

START_ARGS = ['--params-file', 'config/closed.yaml', '-p', 'omega:=20.0',
              '-p', 'real_time_factor:=0.0']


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
    # Every N2 is the offline one at its pose's stamp. casing_force is a Float64 (no stamp);
    # the node publishes one of each topic per tick, and with time standing still until all
    # subscriptions matched every subscriber saw the same ticks: so the k-th casing_force
    # belongs to the k-th pose. Pause, let both streams finish the last tick, and pair them.
    assert tester.call(SetBool, '/pause', SetBool.Request(data=True)).success
    forces = tester.received['/casing_force']
    assert tester.spin_until(lambda: len(forces) == len(poses) and len(poses) > 0, 10.0), \
        f'{len(forces)} casing forces for {len(poses)} poses'
    offline = harness.assert_poses_match_offline(poses, values())
    expected = np.array([s.casing_force for s in offline])
    received = np.array([m.data for m in forces])
    assert np.all(np.abs(received - expected) <= 1e-9 * np.maximum(1.0, np.abs(expected)))
    on = expected > 0.0
    assert on.sum() >= 50 and np.all(received[on] > 5.0) and np.any(received == 0.0)


@pytest.mark.slow
def test_power_and_specific_energy_are_the_core_figures_of_the_ticks(node, tester):
    # After the test above (paused): sliding up to the casing, then on its edge. As for
    # casing_force, the k-th message of each Float64 topic belongs to the k-th pose.
    poses = tester.received['/pose']
    power, energy = tester.received['/power'], tester.received['/specific_energy']
    assert tester.spin_until(lambda: len(power) == len(energy) == len(poses), 10.0), \
        f'{len(power)} power and {len(energy)} specific energy for {len(poses)} poses'
    offline = harness.assert_poses_match_offline(poses, values())
    params = Params.from_flat(values())
    figures = [sample_figures(s, params) for s in offline]
    expected = np.array([params.particle.mass * f['blade_power'] for f in figures])
    received = np.array([m.data for m in power])
    assert received.size > 50
    assert np.all(np.abs(received - expected) <= 1e-9 * np.max(np.abs(expected)))
    assert np.max(expected) > 1.0          # the blade drives it: W for 1 kg
    want = np.array([f['specific_energy'] for f in figures])
    got = np.array([m.data for m in energy])
    finite = np.isfinite(want)
    assert finite.sum() > 20 and np.array_equal(np.isfinite(got), finite)
    assert np.all(np.abs(got[finite] - want[finite]) <= 1e-9 * np.max(np.abs(want[finite])))
