"""The node's command line as rcl reads it, checked before rcl (parameters/node_arguments.py)."""

from helicoid_sim.parameters.files import ParamsFileError
from helicoid_sim.parameters.node_arguments import check_node_arguments, node_fqn
import pytest


def test_the_full_name_follows_the_remaps_for_this_node():
    assert node_fqn('helicoid_sim', []) == '/helicoid_sim'
    assert node_fqn('helicoid_sim', ['__ns:=/a/', 'pose:=p']) == '/a/helicoid_sim'
    assert node_fqn('helicoid_sim', ['helicoid_sim:__node:=b', '__ns:=/c']) == '/c/b'
    assert node_fqn('helicoid_sim', ['other:__ns:=/d']) == '/helicoid_sim'


def test_the_names_given_after_ros_args_are_returned(tmp_path):
    ns_file = tmp_path / 'ns.yaml'
    ns_file.write_text('/a/helicoid_sim:\n  ros__parameters:\n    omega: 2.0\n    omgea: 1\n')
    names = check_node_arguments(
        ['sim_node', '-p', 'omega:=1', '--ros-args', '-r', '__ns:=/a', '--params-file',
         str(ns_file), '-p', 'rate_hz:=50', '--', '-p', 'not_ros:=1'], 'helicoid_sim')
    assert names == ['omega', 'omgea', 'rate_hz']  # only what follows --ros-args
    with pytest.raises(ParamsFileError, match="no section for /helicoid_sim .found '/a/heli"):
        check_node_arguments(['sim_node', '--ros-args', '--params-file', str(ns_file)],
                             'helicoid_sim')


def test_a_bad_qos_override_is_refused_naming_where(tmp_path):
    qos = tmp_path / 'qos.yaml'
    qos.write_text('/**:\n  ros__parameters:\n    qos_overrides:\n      /pose:\n'
                   '        publisher:\n          depth: -1\n')
    with pytest.raises(ParamsFileError, match='qos.yaml: line 6: .*depth must be an integer'):
        check_node_arguments(['sim_node', '--ros-args', '--params-file', str(qos)],
                             'helicoid_sim')
    with pytest.raises(ParamsFileError, match='-p qos_overrides.*reliability must be one of'):
        check_node_arguments(['sim_node', '--ros-args', '-p',
                              'qos_overrides./pose.publisher.reliability:=bogus'],
                             'helicoid_sim')
