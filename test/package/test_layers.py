"""
The package's layers, read from its sources: which module imports which.

parameters (the one parameter table and the params-file reader; PyYAML) <- core (physics,
numpy/scipy/numba) <- design (the designer's answers: steady state, power,
work, design speeds, fit; numpy/scipy) <- ros (the node, bags, the recorder) and viz
(figures, the report) <- cli (on top). A module may import its own layer and those below,
never one above or beside it; no chain of imports comes back to where it started. parameters
imports nothing but the standard library and PyYAML; core and design nothing but the standard
library, numpy, scipy and (core only) numba. No module takes a private name of another, and
no two module names differ by a letter or two.

"""

import ast
import os
import pathlib
import sys

import pytest

PACKAGE = pathlib.Path(__file__).resolve().parents[2] / 'helicoid_sim'
BELOW_ROS = {'parameters', 'core', 'design'}
ALLOWED = {'parameters': {'parameters'}, 'core': {'parameters', 'core'},
           'design': {'parameters', 'core', 'design'}, 'ros': BELOW_ROS | {'ros'},
           'viz': BELOW_ROS | {'viz'}, 'cli': BELOW_ROS | {'ros', 'viz', 'cli'}}
# The packages outside the standard library each ROS-free layer may import.
THIRD_PARTY = {'parameters': {'yaml'}, 'core': {'numpy', 'scipy', 'numba'},
               'design': {'numpy', 'scipy'}}


def _module_name(path: pathlib.Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix('').parts
    return '.'.join(parts[:-1] if parts[-1] == '__init__' else parts)


def _imports(path: pathlib.Path, modules):
    """Yield every helicoid_sim module that path imports, at any depth of its code."""
    name = _module_name(path)
    package = name if path.name == '__init__.py' else name.rsplit('.', 1)[0]
    for node in ast.walk(ast.parse(path.read_text(encoding='utf-8'))):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ''
            if node.level:
                parent = package.split('.')[:len(package.split('.')) - node.level + 1]
                base = '.'.join(parent + ([base] if base else []))
            # from package import module: that module; from module import name: the module.
            targets = [f'{base}.{alias.name}' if f'{base}.{alias.name}' in modules else base
                       for alias in node.names]
        else:
            continue
        yield from (t for t in targets if t.startswith('helicoid_sim'))


def _graph():
    modules = {_module_name(p): p for p in PACKAGE.rglob('*.py')}
    return {name: {t for t in _imports(path, modules) if t in modules and t != name}
            for name, path in modules.items()}


def _layer(module: str) -> str:
    parts = module.split('.')
    return parts[1] if len(parts) > 2 or (len(parts) == 2 and parts[1] in ALLOWED) else ''


def test_every_module_belongs_to_a_layer_folder():
    loose = [m for m in _graph() if m != 'helicoid_sim' and not _layer(m)]
    assert loose == []
    assert {p.name for p in PACKAGE.iterdir() if p.is_dir() and p.name != '__pycache__'} == \
        set(ALLOWED)


def test_no_module_imports_a_layer_above_or_beside_its_own():
    wrong = [(m, t) for m, targets in _graph().items() for t in targets
             if _layer(m) and _layer(t) and _layer(t) not in ALLOWED[_layer(m)]]
    assert wrong == []


def external_imports(path: pathlib.Path):
    """Yield the top-level name of every absolute import in path that is not helicoid_sim."""
    for node in ast.walk(ast.parse(path.read_text(encoding='utf-8'))):
        if isinstance(node, ast.Import):
            yield from (alias.name.split('.')[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and not node.level:
            yield node.module.split('.')[0]


def test_the_ros_free_layers_import_only_what_they_may():
    wrong = [(str(path.relative_to(PACKAGE)), name)
             for layer, allowed in THIRD_PARTY.items()
             for path in sorted((PACKAGE / layer).glob('*.py'))
             for name in external_imports(path)
             if name != 'helicoid_sim' and name not in allowed
             and name not in sys.stdlib_module_names]
    assert wrong == []


def test_the_layer_reader_sees_the_design_layer():
    # The design layer is read as one (or the test above it would pass empty).
    graph = _graph()
    assert 'helicoid_sim.core.casing' in graph['helicoid_sim.design.steady']
    assert 'helicoid_sim.design.power' in graph['helicoid_sim.ros.messages']
    assert 'numba' in set(external_imports(PACKAGE / 'core' / 'engine.py'))


def test_the_import_graph_has_no_cycle():
    graph = _graph()
    state = {}

    def visit(module, chain):
        state[module] = 'open'
        for target in sorted(graph[module]):
            if state.get(target) == 'open':
                raise AssertionError('import cycle: ' + ' -> '.join(chain + [module, target]))
            if target not in state:
                visit(target, chain + [module])
        state[module] = 'done'

    for module in sorted(graph):
        if module not in state:
            visit(module, [])


def test_the_graph_is_read_from_the_sources():
    # The reader must see the imports it is meant to judge, or the tests above pass empty.
    graph = _graph()
    assert 'helicoid_sim.parameters.table' in graph['helicoid_sim.core.params']
    assert 'helicoid_sim.parameters.files' in graph['helicoid_sim.ros.rclpy_parameters']
    assert 'helicoid_sim.ros.bag' in graph['helicoid_sim.cli.simulate']
    assert 'helicoid_sim.viz.plotting' in graph['helicoid_sim.viz.report']


@pytest.mark.slow
def test_the_ros_free_suite_imports_no_ros_package():
    # pytest -m "not ros" collects every test module outside test/ros (importing the core,
    # the CLI and the figures) and none under it: rclpy and the message packages stay out.
    import subprocess
    probe = ('import sys, pytest\n'
             'code = pytest.main(["-m", "not ros", "--collect-only", "-q", "-p",'
             ' "no:cacheprovider", sys.argv[1]])\n'
             'ros = sorted(m for m in sys.modules if m.split(".")[0] in ("rclpy",'
             ' "geometry_msgs", "std_msgs", "sensor_msgs", "rosbags"))\n'
             'print("RESULT", code, ros)\n')
    test_dir = PACKAGE.parent / 'test'
    done = subprocess.run([sys.executable, '-c', probe, str(test_dir)], capture_output=True,
                          text=True, timeout=300, cwd=PACKAGE.parent)
    result = [line for line in done.stdout.splitlines() if line.startswith('RESULT')]
    assert result == ['RESULT 0 []'], done.stdout[-2000:] + done.stderr[-2000:]
    collected = [line for line in done.stdout.splitlines() if '::' in line]
    assert len(collected) > 300 and not any(line.startswith('test/ros/') for line in collected)


def _private_imports(path: pathlib.Path, modules):
    """Yield 'module.name' for each private name path takes from another of our modules."""
    name = _module_name(path)
    bound = {}  # local name -> one of our modules, as an import binds it
    tree = ast.parse(path.read_text(encoding='utf-8'))
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            base = next(iter(_imports_of(node, path, modules)), None)
            for alias in node.names:
                target = f'{base}.{alias.name}' if base else ''
                if target in modules:
                    bound[alias.asname or alias.name] = target
                elif base and base != name and _private(alias.name):
                    yield f'{base}.{alias.name}'
        elif isinstance(node, ast.Import):
            bound.update({a.asname: a.name for a in node.names if a.asname and a.name in modules})
    for node in ast.walk(tree):
        if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                and bound.get(node.value.id, name) != name and _private(node.attr)):
            yield f'{bound[node.value.id]}.{node.attr}'


def _imports_of(node: ast.ImportFrom, path: pathlib.Path, modules):
    """Yield the module an ImportFrom node of path names, resolved as _imports resolves it."""
    name = _module_name(path)
    package = name if path.name == '__init__.py' else name.rsplit('.', 1)[0]
    base = node.module or ''
    if node.level:
        parent = package.split('.')[:len(package.split('.')) - node.level + 1]
        base = '.'.join(parent + ([base] if base else []))
    yield base


def _private(name: str) -> bool:
    return name.startswith('_') and not name.startswith('__')


def test_no_module_takes_a_private_name_of_another():
    modules = {_module_name(p): p for p in PACKAGE.rglob('*.py')}
    found = sorted(f'{_module_name(p)}: {hit}' for p in modules.values()
                   for hit in _private_imports(p, modules))
    assert not found, found


def _distance(a: str, b: str) -> int:
    """Return the edit distance of a and b (Levenshtein)."""
    row = list(range(len(b) + 1))
    for i, x in enumerate(a, 1):
        last, row[0] = row[:], i
        for j, y in enumerate(b, 1):
            row[j] = min(last[j] + 1, row[j - 1] + 1, last[j - 1] + (x != y))
    return row[-1]


def _alike(a: str, b: str) -> bool:
    """Tell whether two module names differ by a letter or two, or one abbreviates the other."""
    if a == b:  # cli/steady.py is the steady subcommand of design/steady.py: a convention
        return False
    if min(len(a), len(b)) >= 7 and _distance(a, b) <= 2:  # simulate, simulator
        return True
    stem = len(os.path.commonprefix([a, b]))
    short, long = sorted((a[stem:], b[stem:]), key=len)
    return stem >= 5 and long.endswith(short)  # node_params, node_parameters


def test_no_two_module_names_differ_by_a_letter_or_two():
    stems = sorted({p.stem for p in PACKAGE.rglob('*.py')} - {'__init__', '__main__'})
    alike = [(a, b) for i, a in enumerate(stems) for b in stems[i + 1:] if _alike(a, b)]
    assert not alike, alike


def test_the_name_rules_catch_what_they_are_for():
    assert _alike('node_params', 'node_parameters') and _alike('simulate', 'simulator')
    assert not _alike('fit', 'jit') and not _alike('bag_reader', 'bag_repair')
    assert not _alike('record', 'report')
