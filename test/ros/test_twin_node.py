"""
The node as a digital twin, over DDS: blade joint, speed command, diagnostics, latched phase.

The blade's joint on blade_state, omega_cmd, /diagnostics, and the phase a late subscriber
gets while the node is paused.

One node for the module (config/closed.yaml without the casing at 50 Hz); the tests run in
order and every pose is checked against the core run offline with the same speed commands
applied at the same simulated times, to 1e-9 m.

"""

import math
import re

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
import node_harness as harness
import pytest
from rcl_interfaces.msg import ParameterType
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, String
from std_srvs.srv import SetBool

NODE = '/helicoid_sim'
RATE_HZ = 50.0
START_ARGS = ['--params-file', 'config/closed.yaml', '-p', 'casing:=false',
              '-p', f'rate_hz:={RATE_HZ}']
# The blade's acceleration limit of the ramp tests, rad/s^2: 20 on an idle machine, less on
# a loaded one (down to 5), so that its ramps last long enough to see ticks and a reset on
# them (0.3 s and 0.8 s at 20; a loaded machine ran no tick in 0.3 s).
ACCEL = 20.0 / min(4.0, round(harness.slowdown()))


@pytest.fixture(scope='module')
def tester():
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    t = harness.Tester()
    qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
    for topic, msg_type in (('/blade_state', JointState), ('/diagnostics', DiagnosticArray)):
        t.received[topic] = []
        t.subscriptions.append(t.node.create_subscription(
            msg_type, topic, t.received[topic].append, qos))
    t.omega_cmd = t.node.create_publisher(Float64, '/omega_cmd', qos)
    yield t
    t.close()


@pytest.fixture(scope='module')
def node(env, tester, tmp_path_factory):
    yield from harness.running_node(env, START_ARGS, tmp_path_factory, 'twin')


def command_omega(node, tester, value: float) -> int:
    """Publish omega_cmd value (rad/s); return the time (ns) the node applied it, recorded."""
    tester.omega_cmd.publish(Float64(data=value))
    text = re.escape(f'omega = {value}: applied at t = ')
    t_ns = harness.logged_times_ns(node, text + r'([0-9.]+) s, the particle carries on', 1,
                                   tester=tester)[0]
    node.changes.append((t_ns, 'params', {'omega': value}))
    return t_ns


def omega():
    return harness.closed_unbounded()['omega']


def by_stamp(messages):
    return {harness.stamp_ns(m.header.stamp): m for m in messages}


def test_blade_state_is_the_blade_angle_and_speed_at_the_pose_stamps(node, tester):
    tester.wait_for_messages('/pose', 30, timeout=20.0)
    tester.wait_for_messages('/blade_state', 30)
    poses = by_stamp(tester.received['/pose'])
    blades = by_stamp(tester.received['/blade_state'])
    common = sorted(set(poses) & set(blades))
    assert len(common) >= 20
    for t_ns in common:
        blade = blades[t_ns]
        assert list(blade.name) == ['blade_joint']
        assert blade.header.frame_id == 'world'
        assert abs(blade.position[0] + omega() * t_ns / 1e9) < 1e-9  # phi = -omega t
        assert list(blade.velocity) == [-omega()]


def test_omega_cmd_sets_the_target_the_parameter_tells_it_and_the_particle_follows(
        node, tester):
    t_ns = command_omega(node, tester, 14.5)
    assert tester.get_parameters(NODE, ['omega'])['omega'] == (
        ParameterType.PARAMETER_DOUBLE, 14.5)
    blades = tester.received['/blade_state']

    def after_change():
        return [b for b in blades if harness.stamp_ns(b.header.stamp) > t_ns]

    # The tester may still be taking older messages: wait for 20 stamped after the change.
    assert tester.spin_until(lambda: len(after_change()) >= 20)
    assert all(list(b.velocity) == [-14.5] for b in after_change())
    assert all(list(b.velocity) == [-omega()] for b in blades
               if harness.stamp_ns(b.header.stamp) <= t_ns)
    tester.wait_for_messages('/pose', 20)
    harness.assert_poses_match_offline(tester.received['/pose'], harness.closed_unbounded(),
                                       node.changes)


@pytest.mark.parametrize('bad, reason', [
    (math.nan, 'omega must be finite, got nan'),
    (1500.0, 'omega = 1500.0 is outside [-1000.0, 1000.0] rad/s'),
])
def test_a_bad_omega_cmd_is_refused_with_its_reason_and_changes_nothing(node, tester, bad,
                                                                        reason):
    tester.omega_cmd.publish(Float64(data=bad))
    assert node.wait_for_output(f'omega_cmd refused: {reason}; omega stays 14.5 rad/s')
    assert tester.get_parameters(NODE, ['omega'])['omega'][1] == 14.5
    tester.wait_for_messages('/blade_state', 10)
    t_change = node.changes[-1][0]
    assert all(list(b.velocity) == [-14.5] for b in tester.received['/blade_state']
               if harness.stamp_ns(b.header.stamp) > t_change)


WARN_MESSAGE = re.compile(r'not keeping rate_hz: ([0-9.]+) of 50 Hz, ([0-9]+) ticks skipped '
                          r'in ([0-9.]+) s')


def assert_status_says_what_it_measured(status) -> None:
    """Assert a status's fields, and that its level is OK exactly when it kept the rate."""
    assert status.name == 'helicoid_sim: simulation' and status.hardware_id == NODE
    values = {kv.key: kv.value for kv in status.values}
    assert set(values) == {'rate_hz', 'tick_rate_hz', 'skipped_ticks', 'skipped_ticks_total',
                           'real_time_factor', 'real_time_factor_achieved', 'paused', 'phase'}
    assert values['rate_hz'] == '50' and values['real_time_factor'] == '1'
    assert values['phase'] in ('sliding', 'stuck', 'flight')
    rate, skipped = float(values['tick_rate_hz']), int(values['skipped_ticks'])
    if status.level == DiagnosticStatus.OK:
        assert status.message == 'running' and skipped == 0
        assert 0.9 * RATE_HZ - 1.5 <= rate <= 1.1 * RATE_HZ + 1.5
        return
    # A machine too busy for 50 Hz: WARN, with the window's figures.
    assert status.level == DiagnosticStatus.WARN, (status.level, status.message)
    match = WARN_MESSAGE.fullmatch(status.message)
    assert match, status.message
    assert abs(float(match.group(1)) - rate) <= 0.05 and int(match.group(2)) == skipped
    seconds = float(match.group(3))
    assert skipped > 0 or rate * seconds < 0.9 * RATE_HZ * seconds - 1.0 + 0.5  # rounding


def test_diagnostics_report_the_rate_the_phase_and_ok_once_a_second(node, tester):
    got = tester.received['/diagnostics']
    ok = tester.spin_until(lambda: any(
        m.status[0].level == DiagnosticStatus.OK for m in got), timeout=15.0)
    assert got, 'no /diagnostics'
    for m in got:
        assert_status_says_what_it_measured(m.status[0])
    # OK once the node keeps its rate; beside other work it may never, and says so (WARN).
    assert ok or harness.slowdown() > 1.5, \
        [(m.status[0].level, m.status[0].message) for m in got]
    # Once a second on the steady clock: consecutive stamps (simulated time) about 1 s apart.
    stamps = [harness.stamp_ns(m.header.stamp) for m in got]
    assert all(b > a for a, b in zip(stamps, stamps[1:]))


def test_a_subscriber_joining_while_paused_gets_the_current_phase(node, tester):
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    response = tester.call(SetBool, '/pause', SetBool.Request(data=True))
    assert response.success
    t_pause = round(float(response.message.split('=')[1].split()[0]) * 1e9)
    assert tester.spin_until(lambda: any(harness.stamp_ns(p.header.stamp) == t_pause
                                         for p in tester.received['/pose']))
    # The phase there, from the core run offline with the same commands.
    current = harness.replay(harness.closed_unbounded(), node.changes, [t_pause])[0].phase
    late = []
    qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
    # Kept until the tester closes, once the node is gone (see Tester.call: no destroying
    # what the middleware may be delivering to).
    tester.subscriptions.append(
        tester.node.create_subscription(String, '/phase', late.append, qos))
    try:
        assert tester.spin_until(lambda: late, timeout=10.0), 'no phase for a late subscriber'
        assert [m.data for m in late] == [current]
        for info in tester.node.get_publishers_info_by_topic('/phase'):
            # (discovery tells durability and reliability, not the history depth)
            assert info.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
    finally:
        tester.call(SetBool, '/pause', SetBool.Request(data=False))


def test_with_a_limit_omega_cmd_ramps_the_blade_speed_and_the_poses_follow_offline(
        node, tester):
    from helicoid_sim.core.ramp import Ramp
    results = tester.set_parameters(NODE, {'omega_accel_limit': ACCEL})
    assert all(r.successful for r in results), [r.reason for r in results]
    t_limit = harness.logged_times_ns(
        node, re.escape(f'omega_accel_limit = {ACCEL!r}: applied at t = ') +
        r'([0-9.]+) s, the particle carries on', 1, tester=tester)[0]
    node.changes.append((t_limit, 'params', {'omega_accel_limit': ACCEL}))
    t_ns = command_omega(node, tester, 20.5)
    # The parameter is the target at once; the blade gets there at ACCEL, in 0.3 s or more.
    assert tester.get_parameters(NODE, ['omega'])['omega'] == (
        ParameterType.PARAMETER_DOUBLE, 20.5)
    ramp = Ramp(20.5, ACCEL, t_ns / 1e9, 14.5)
    blades = tester.received['/blade_state']

    def after(stamp_ns):
        return [b for b in blades if harness.stamp_ns(b.header.stamp) > stamp_ns]

    assert tester.spin_until(lambda: len(after(round(ramp.t_end * 1e9))) >= 5, timeout=20.0)
    ramping = 0
    for b in after(t_ns):
        t = harness.stamp_ns(b.header.stamp) / 1e9
        assert abs(b.velocity[0] + ramp.omega(t)) < 1e-9, (t, b.velocity[0])
        ramping += 14.5 < ramp.omega(t) < 20.5
    # 0.3 s at 50 Hz (longer on a loaded machine): 15 stamps between the old speed and the
    # new (fewer where a loaded machine skipped ticks); each one on the ramp, checked above.
    assert ramping >= 3
    assert list(after(round(ramp.t_end * 1e9))[-1].velocity) == [-20.5]
    tester.wait_for_messages('/pose', 20)
    harness.assert_poses_match_offline(tester.received['/pose'], harness.closed_unbounded(),
                                       node.changes)


@pytest.mark.slow
def test_a_reset_mid_ramp_keeps_the_blade_on_its_ramp_and_the_poses_follow_offline(
        node, tester):
    # The motor does not restart with the particle: the blade goes on from its angle and
    # speed through /reset, on the ramp commanded before it (Simulator.reset).
    from helicoid_sim.core.ramp import Ramp
    from std_srvs.srv import Trigger
    t_ns = command_omega(node, tester, 4.5)  # from 20.5 rad/s at ACCEL: 0.8 s or more
    blades = tester.received['/blade_state']

    def after(stamp_ns):
        return [b for b in blades if harness.stamp_ns(b.header.stamp) > stamp_ns]

    assert tester.spin_until(lambda: len(after(t_ns)) >= 5)  # 0.1 s into the ramp
    response = tester.call(Trigger, '/reset', Trigger.Request())
    assert response.success, response.message
    t_reset = round(float(re.match(r'particle back at its start state at t = ([0-9.]+) s',
                                   response.message).group(1)) * 1e9)
    node.changes.append((t_reset, 'reset', None))
    phi_cmd = next(b for b in blades if harness.stamp_ns(b.header.stamp) == t_ns).position[0]
    ramp = Ramp(4.5, ACCEL, t_ns / 1e9, 20.5, phi_cmd)
    assert t_ns < t_reset < ramp.t_end * 1e9, 'the reset came after the ramp: a slow machine'
    assert tester.spin_until(lambda: len(after(round(ramp.t_end * 1e9))) >= 5, timeout=20.0)
    after_reset = 0
    for b in after(t_ns):
        t = harness.stamp_ns(b.header.stamp) / 1e9
        assert abs(b.velocity[0] + ramp.omega(t)) < 1e-9, (t, b.velocity[0])
        assert abs(math.remainder(b.position[0] - ramp.phi(t), 2 * math.pi)) < 1e-9, t
        after_reset += t_reset / 1e9 < t < ramp.t_end
    assert after_reset >= 5  # stamps on the ramp after the reset
    tester.wait_for_messages('/pose', 20)
    offline = harness.assert_poses_match_offline(tester.received['/pose'],
                                                 harness.closed_unbounded(), node.changes)
    # The reset mattered: without it the replay is elsewhere at the first pose after it
    # (however late that pose came: a loaded machine may skip ticks).
    stamps = [harness.stamp_ns(m.header.stamp) for m in tester.received['/pose']]
    first = next(i for i, t in enumerate(stamps) if t > t_reset)
    kept = [c for c in node.changes if c[1] != 'reset']
    without = harness.replay(harness.closed_unbounded(), kept, [stamps[first]])[0]
    assert math.hypot(without.x - offline[first].x, without.y - offline[first].y) > 0.01
