"""
Starting the node the ways users do: params files, ``-p`` overrides, remapping, namespaces.

Several nodes run at once, all but one in a namespace of its own, none publishing /clock;
that shows that every name is relative. Each is stopped with SIGINT or SIGTERM and must exit 0.

"""

import math
import signal
import subprocess

import node_harness as harness
import pytest
from rcl_interfaces.msg import ParameterType
import yaml


def config(name: str) -> dict:
    with open(harness.REPO / 'config' / name) as f:
        return yaml.safe_load(f)['helicoid_sim']['ros__parameters']


INT_PARAMS = """\
# Integers where doubles are expected: the node must start with them. ('/**' matches the
# node in any namespace; the 'helicoid_sim' key of config/*.yaml only the un-namespaced one.)
/**:
  ros__parameters:
    omega: 20
    helix_angle_deg: 20
"""


@pytest.fixture(scope='module')
def nodes(env, tmp_path_factory):
    """Start every node of this module at once; kill what is left at the end."""
    tmp = tmp_path_factory.mktemp('startup')
    int_file = tmp / 'ints.yaml'
    int_file.write_text(INT_PARAMS)

    def for_any_namespace(name):  # config/NAME with /** for its helicoid_sim key
        path = tmp / name
        path.write_text(yaml.safe_dump({'/**': {'ros__parameters': config(name)}}))
        return str(path)
    exe = harness.find_executable(env)
    common = ['-p', 'publish_clock:=false']
    specs = {
        # A params file, then a second one with integers for doubles (later files win).
        # No namespace: the 'helicoid_sim:' key of config/open.yaml names the node /helicoid_sim.
        'open_file': ['--params-file', 'config/open.yaml', '--params-file', str(int_file)],
        # -p with an integer for a double; a remapped topic; a misspelt parameter name; a
        # QoS override for one topic.
        'int_arg': ['-p', 'omega:=20', '-p', 'omgea:=3.0', '-r', 'pose:=particle_pose',
                    '-p', 'qos_overrides./int_arg/lift_height.publisher.reliability:=best_effort',
                    '-r', '__ns:=/int_arg'],
        # -p with a double; on_end restart on the paper's closed blade, on the edge at the casing
        # to a discharge at 0.05 m.
        'restart': ['--params-file', for_any_namespace('closed.yaml'), '-p', 'omega:=20.0',
                    '-p', 'conveyor_height:=0.05', '-p', 'on_end:=restart',
                    '-r', '__ns:=/restart'],
        # end_time with on_end restart: a run of 0.2 s, again and again.
        'loop': ['--params-file', for_any_namespace('unbounded.yaml'), '-p', 'end_time:=0.2',
                 '-p', 'on_end:=restart', '-r', '__ns:=/loop'],
        # A value the model cannot use: the node must not start.
        'bad': ['-p', 'inner_radius:=0.2', '-r', '__ns:=/bad'],
    }
    started = {name: harness.NodeProcess(exe, env, args + common, tmp)
               for name, args in specs.items()}
    for name, process in started.items():
        if name != 'bad':
            process.wait_until_started()
    yield started
    for process in started.values():
        process.kill()


@pytest.fixture(scope='module')
def tester(nodes):
    t = harness.Tester()
    t.watch('/restart')
    t.watch('/int_arg')
    t.watch('/loop')
    from geometry_msgs.msg import PoseStamped
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    t.received['/int_arg/particle_pose'] = []
    t.node.create_subscription(PoseStamped, '/int_arg/particle_pose',
                               t.received['/int_arg/particle_pose'].append,
                               QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
    yield t
    for process in nodes.values():  # first: no publisher left while the tester's readers go
        process.kill()
    t.close()


@pytest.mark.slow
def test_a_bad_start_value_exits_2_naming_the_problem(nodes):
    bad = nodes['bad']
    assert bad.process.wait(timeout=harness.deadline(harness.START_TIMEOUT)) == 2
    out = bad.output()
    assert 'cannot start: inner_radius (0.2 m) must be less than outer_radius (0.1 m)' in out
    assert 'Traceback' not in out


def test_the_node_checks_its_input_before_it_imports_the_engine(env):
    # sim_node imports numba as it builds its Simulator, once its arguments and parameters
    # are checked: a refusal costs no numba (0.4 s of CPU).
    import sys
    probe = 'import sys; from helicoid_sim.ros import sim_node; print("numba" in sys.modules)'
    done = subprocess.run([sys.executable, '-c', probe], env=env, capture_output=True,
                          text=True, timeout=harness.deadline(120))
    assert done.stdout == 'False\n', done.stderr


def test_params_files_with_integers_for_doubles_take_effect(nodes, tester):
    got = tester.get_parameters('/helicoid_sim',
                                ['helicoid_type', 'omega', 'helix_angle_deg', 'rate_hz'])
    assert got == {'helicoid_type': (ParameterType.PARAMETER_STRING, 'open'),
                   'omega': (ParameterType.PARAMETER_DOUBLE, 20.0),
                   'helix_angle_deg': (ParameterType.PARAMETER_DOUBLE, 20.0),
                   'rate_hz': (ParameterType.PARAMETER_DOUBLE, 100.0)}
    poses = tester.wait_for_messages('/pose', 30, timeout=20.0)
    values = dict(config('open.yaml'), omega=20.0, helix_angle_deg=20.0)
    harness.assert_poses_match_offline(tester.received['/pose'], values)
    first = poses[0].pose.position
    assert math.hypot(first.x, first.y) >= 0.03 - 1e-12  # on the open blade, outside the hole
    assert all(m.header.frame_id == 'world' for m in poses)


@pytest.mark.slow
def test_sigterm_ends_it_with_exit_0_within_2_s(nodes, tester):
    nodes['open_file'].assert_stops(signal.SIGTERM, within=2.0)


@pytest.mark.slow
def test_an_integer_on_the_command_line_and_remapping(nodes, tester):
    got = tester.get_parameters('/int_arg/helicoid_sim', ['omega', 'helicoid_type'])
    assert got == {'omega': (ParameterType.PARAMETER_DOUBLE, 20.0),
                   'helicoid_type': (ParameterType.PARAMETER_STRING, 'closed')}
    tester.wait_for_messages('/int_arg/particle_pose', 20, timeout=20.0)
    tester.wait_for_messages('/int_arg/phase', 5)
    assert tester.node.get_publishers_info_by_topic('/int_arg/particle_pose')
    assert not tester.node.get_publishers_info_by_topic('/int_arg/pose')
    qos = {topic: [i.qos_profile.reliability.name for i in
                   tester.node.get_publishers_info_by_topic('/int_arg/' + topic)]
           for topic in ('lift_height', 'phase', 'particle_pose')}
    assert qos == {'lift_height': ['BEST_EFFORT'], 'phase': ['RELIABLE'],
                   'particle_pose': ['RELIABLE']}
    harness.assert_poses_match_offline(tester.received['/int_arg/particle_pose'],
                                       {'omega': 20.0})
    node = nodes['int_arg']
    assert "ignoring unknown parameter 'omgea' (did you mean omega?)" in node.output()
    node.assert_stops(signal.SIGINT, within=2.0)
    # The last line too is logged under the node's name in its namespace.
    assert '[int_arg.helicoid_sim]: stopped after ' in node.output().splitlines()[-1]


@pytest.mark.slow
def test_on_end_restart_starts_the_particle_again(nodes, tester):
    node = nodes['restart']
    got = tester.get_parameters('/restart/helicoid_sim', ['omega', 'on_end'])
    assert got['omega'] == (ParameterType.PARAMETER_DOUBLE, 20.0)
    assert got['on_end'] == (ParameterType.PARAMETER_STRING, 'restart')
    pattern = (r'run ended \(discharged at t = [0-9.]+ s\); on_end restart: the particle '
               r'restarts from its start at t = ([0-9.]+) s')
    received = tester.received['/restart/phase']

    def restarted():  # the end, then the particle moving again
        phases = [m.data for m in received]
        return 'discharged' in phases and 'sliding' in phases[phases.index('discharged'):]

    assert tester.spin_until(restarted, 20.0), [m.data for m in received]
    harness.logged_times_ns(node, pattern, 2, timeout=20.0, tester=tester)
    poses = tester.received['/restart/pose']
    assert tester.spin_until(lambda: len(poses) >= 30, 20.0)
    node.assert_stops(signal.SIGINT, within=2.0)
    restarts = harness.logged_times_ns(node, pattern, 2)
    harness.assert_poses_match_offline(poses, dict(config('closed.yaml'), omega=20.0,
                                                   conveyor_height=0.05),
                                       [(t, 'reset', None) for t in restarts])


def test_end_time_with_on_end_restart_repeats_the_run(nodes, tester):
    received = tester.received['/loop/phase']

    def ended_twice():  # each run ends end_time after its own start, then starts again
        phases = [m.data for m in received]
        return sum(1 for a, b in zip(phases, phases[1:]) if a == 'ended' and b == 'sliding') >= 2

    assert tester.spin_until(ended_twice, 20.0), [m.data for m in received][-20:]
    assert 'error' not in {m.data for m in received}
    assert 'integration failed' not in nodes['loop'].output()


@pytest.mark.slow
def test_an_unreadable_params_file_exits_2_in_one_line(env, tmp_path):
    result = subprocess.run(
        [harness.find_executable(env), '--ros-args', '--params-file', str(tmp_path / 'no.yaml')],
        env=env, capture_output=True, text=True, timeout=harness.deadline(30.0))
    assert result.returncode == 2
    assert 'Traceback' not in result.stderr
    assert 'sim_node: cannot start: ' in result.stderr and 'no.yaml' in result.stderr


@pytest.mark.slow
def test_start_up_input_the_cli_refuses_is_refused_by_the_node_in_one_line(env, tmp_path):
    # Each exits 2 with one line naming the problem, before any topic: a file with no
    # section for the node (a typo), the alias bomb, a bad QoS override, an empty frame.
    typo = tmp_path / 'typo.yaml'
    typo.write_text('helicoid_simm:\n  ros__parameters:\n    omega: 2.0\n')
    bomb = tmp_path / 'bomb.yaml'
    bomb.write_text(harness.alias_bomb())
    qos = tmp_path / 'qos.yaml'
    qos.write_text('/**:\n  ros__parameters:\n    qos_overrides:\n      /pose:\n'
                   '        publisher:\n          depth: -1\n')
    cases = {
        'typo': (['--params-file', str(typo)],
                 ["no section for /helicoid_sim (found 'helicoid_simm')"]),
        'namespaced': (['--params-file', 'config/closed.yaml', '-r', '__ns:=/a'],
                       ["no section for /a/helicoid_sim (found 'helicoid_sim')"]),
        'bomb': (['--params-file', str(bomb)], ['may not use anchors or aliases']),
        'qos_file': (['--params-file', str(qos)],
                     ['qos.yaml: line 6', 'depth must be an integer from 0']),
        'qos_arg': (['-p', 'qos_overrides./pose.publisher.reliability:=bogus'],
                    ['reliability must be one of']),
        'frame': (['-p', 'frame_id:=""'], ['frame_id must be a frame name']),
        'frame_slash': (['-p', 'frame_id:=/world'], ['frame_id must be a frame name']),
    }
    exe = harness.find_executable(env)
    started = {name: subprocess.Popen([exe, '--ros-args', *args], env=env, text=True,
                                      stdout=subprocess.PIPE, stderr=subprocess.PIPE)
               for name, (args, _) in cases.items()}
    for name, process in started.items():
        out, err = process.communicate(timeout=harness.deadline(60.0))
        assert process.returncode == 2, (name, err)
        lines = [line for line in err.splitlines() if line.strip()]
        assert len(lines) == 1 and 'cannot start' in lines[0], (name, err)
        for words in cases[name][1]:
            assert words in lines[0], (name, lines[0])
