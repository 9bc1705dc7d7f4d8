"""
launch/helicoid_sim.launch.py as installed, run against stand-ins for launch and launch_ros.

launch is not installable here (no wheel), so the test checks what can be checked without
it: the installed file compiles, imports nothing else, declares its three arguments, and the
package, executable, params file and RViz config it hands to its nodes exist in the install.
The stand-ins record what the file builds; ``perform`` reads the given launch arguments.
ament_index_python is the real one, on an AMENT_PREFIX_PATH of the test's making: the
install, and for RViz a prefix that has rviz2 or lacks it.

"""

import ast
import importlib.util
import os
import sys
import types

from helicoid_sim.parameters.files import load_params_file
import node_harness as harness
import pytest

LAUNCH = 'helicoid_sim.launch.py'


class Recorded:
    """A stand-in for a launch class: keeps its arguments."""

    def __init__(self, *args, **kwargs):
        self.args, self.kwargs = args, kwargs


class LaunchConfiguration(Recorded):
    """Stands in for launch.substitutions.LaunchConfiguration: performs from a dict."""

    def perform(self, context):
        return context[self.args[0]]


class LogInfo(Recorded):
    """Stands in for launch.actions.LogInfo."""


def stand_ins():
    modules = {
        'launch': {'LaunchDescription': Recorded},
        'launch.actions': {'DeclareLaunchArgument': Recorded, 'LogInfo': LogInfo,
                           'OpaqueFunction': Recorded},
        'launch.substitutions': {'LaunchConfiguration': LaunchConfiguration},
        'launch_ros': {},
        'launch_ros.actions': {'Node': Recorded},
    }
    return {name: types.SimpleNamespace(**attrs) for name, attrs in modules.items()}


@pytest.fixture
def installed(monkeypatch):
    base = harness.install_base() / harness.PACKAGE
    monkeypatch.setenv('AMENT_PREFIX_PATH', str(base))
    return base, base / 'share' / harness.PACKAGE


def add_prefix(monkeypatch, prefix, package, executable=None):
    """Put prefix first on AMENT_PREFIX_PATH with package in its index (and its executable)."""
    index = prefix / 'share' / 'ament_index' / 'resource_index' / 'packages'
    index.mkdir(parents=True)
    (index / package).touch()
    if executable is not None:
        path = prefix / 'lib' / package / executable
        path.parent.mkdir(parents=True)
        path.write_text('#!/bin/sh\n')
        path.chmod(0o755)
    monkeypatch.setenv('AMENT_PREFIX_PATH', f'{prefix}:{os.environ["AMENT_PREFIX_PATH"]}')


@pytest.fixture
def launch_file(installed, monkeypatch):
    _, share = installed
    for name, module in stand_ins().items():
        monkeypatch.setitem(sys.modules, name, module)
    spec = importlib.util.spec_from_file_location('helicoid_sim_launch', share / 'launch' / LAUNCH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_installed_launch_file_is_the_source_and_imports_only_launch_packages(installed):
    _, share = installed
    path = share / 'launch' / LAUNCH
    assert path.read_text() == (harness.REPO / 'launch' / LAUNCH).read_text()
    tree = ast.parse(path.read_text())
    compile(tree, str(path), 'exec')
    imported = {alias.name.split('.')[0] for node in ast.walk(tree)
                if isinstance(node, ast.Import) for alias in node.names}
    imported |= {node.module.split('.')[0] for node in ast.walk(tree)
                 if isinstance(node, ast.ImportFrom)}
    assert imported == {'os', 'ament_index_python', 'launch', 'launch_ros', 'helicoid_sim'}


def test_it_declares_params_file_rviz_and_namespace_with_defaults_that_exist(
        launch_file, installed):
    _, share = installed
    description = launch_file.generate_launch_description()
    entities = description.args[0]
    arguments = {e.args[0]: e.kwargs for e in entities if 'default_value' in e.kwargs}
    assert set(arguments) == {'params_file', 'rviz', 'namespace'}
    assert arguments['params_file']['default_value'] == str(share / 'config' / 'closed.yaml')
    assert os.path.isfile(arguments['params_file']['default_value'])
    assert arguments['rviz']['choices'] == ['true', 'false']
    assert arguments['rviz']['default_value'] == 'false'  # a base install has no rviz2
    assert arguments['namespace']['default_value'] == ''
    assert all(kwargs['description'] for kwargs in arguments.values())


def nodes(launch_file, **arguments):
    description = launch_file.generate_launch_description()
    (opaque,) = [e for e in description.args[0] if 'function' in e.kwargs]
    return opaque.kwargs['function'](arguments)


def test_the_nodes_are_the_installed_executables_with_the_params_and_the_rviz_config(
        launch_file, installed, monkeypatch, tmp_path):
    base, share = installed
    add_prefix(monkeypatch, tmp_path / 'rviz', 'rviz2', 'rviz2')
    params = str(harness.REPO / 'config' / 'open.yaml')
    sim, rviz = (n.kwargs for n in nodes(launch_file, params_file=params, rviz='true',
                                         namespace='/conveyor1'))
    assert (sim['package'], sim['name'], sim['namespace']) == (
        harness.PACKAGE, 'helicoid_sim', 'conveyor1')
    executable = base / 'lib' / sim['package'] / sim['executable']
    assert os.access(executable, os.X_OK), executable
    assert sim['parameters'] == [load_params_file(params)]
    assert sim['parameters'][0]['helicoid_type'] == 'open'
    assert rviz['package'] == 'rviz2' and rviz['arguments'][0] == '-d'
    assert os.path.isfile(rviz['arguments'][1])
    assert rviz['arguments'][1] == str(share / 'rviz' / 'helicoid_sim.rviz')
    shown = {line.split('Value:')[1].strip() for line in
             open(rviz['arguments'][1]).read().splitlines() if 'Value: /' in line}
    assert dict(rviz['remappings']) == {t: '/conveyor1' + t for t in shown}

    (alone,) = nodes(launch_file, params_file=params, rviz='false', namespace='')
    assert alone.kwargs['namespace'] == '' and alone.kwargs['executable'] == 'sim_node'


def test_rviz_true_without_rviz2_installed_starts_the_node_alone_and_says_so(
        launch_file, monkeypatch, tmp_path):
    params = str(harness.REPO / 'config' / 'closed.yaml')
    # Not in the index; then in the index but without its executable (a broken install).
    for case in ('absent', 'no_executable'):
        if case == 'no_executable':
            add_prefix(monkeypatch, tmp_path / case, 'rviz2')
        sim, said = nodes(launch_file, params_file=params, rviz='true', namespace='')
        assert sim.kwargs['executable'] == 'sim_node', case
        assert isinstance(said, LogInfo), case
        assert 'rviz2 is not installed' in said.kwargs['msg'], case
        assert '\n' not in said.kwargs['msg']
