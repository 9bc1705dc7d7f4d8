"""Unit tests of helicoid_sim.parameters.files: params files and -p overrides, read as rcl does."""

import math
from pathlib import Path

from helicoid_sim.core import ParameterError, PARAMETERS, Params
from helicoid_sim.parameters.files import (check_name, is_node_only, load_params_file,
                                           NODE_NAME, NODE_ONLY_PARAMETERS, ParamsFileError,
                                           parse_override, parse_value, split_node_only)
import node_harness as harness
import pytest

CONFIG = Path(__file__).resolve().parents[2] / 'config'


def write(tmp_path, text, name='params.yaml'):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def assert_one_line_error(excinfo, *words):
    message = str(excinfo.value)
    assert '\n' not in message
    for word in words:
        assert word in message, message


# --- Scalars are typed as rcl_yaml_param_parser types them -------------------------------

@pytest.mark.parametrize('text, value', [
    ('10', 10), ('-3', -3), ('+3', 3), ('0x10', 16), ('010', 8), ('0', 0),
    ('10.0', 10.0), ('1e-10', 1e-10), ('1E3', 1000.0), ('-2.5e3', -2500.0), ('.5', 0.5),
    ('5.', 5.0), ('08', 8.0), ('.inf', math.inf), ('-.Inf', -math.inf), ('+.INF', math.inf),
    ('true', True), ('True', True), ('yes', True), ('on', True), ('y', True),
    ('false', False), ('FALSE', False), ('no', False), ('off', False), ('N', False),
    ('open', 'open'), ('closed', 'closed'), ('null', 'null'), ('1_000', '1_000'),
])
def test_plain_scalars_typed_like_rcl(text, value):
    parsed = parse_value(text)
    assert parsed == value and type(parsed) is type(value)


def test_nan_is_a_double():
    assert math.isnan(parse_value('.nan')) and math.isnan(parse_value('nan'))


@pytest.mark.parametrize('text', ['10', 'true', '1e-3'])
def test_quoted_scalars_are_strings(text):
    assert parse_value(text, quoted=True) == text


def test_int64_overflow_becomes_a_double():
    assert parse_value('9223372036854775808') == 9223372036854775808.0
    assert isinstance(parse_value('9223372036854775808'), float)
    assert parse_value('9223372036854775807') == 2 ** 63 - 1


# --- -p name:=value ------------------------------------------------------------------------

@pytest.mark.parametrize('text, name, value', [
    ('omega:=20', 'omega', 20.0),          # an int for a float: converted, as the node does
    ('omega:=-2.5', 'omega', -2.5),
    ('rtol:=1e-9', 'rtol', 1e-9),          # PyYAML alone would give the string '1e-9'
    ('casing:=false', 'casing', False),
    ('casing:=off', 'casing', False),
    ('helicoid_type:=open', 'helicoid_type', 'open'),
    ("helicoid_type:='open'", 'helicoid_type', 'open'),
    ('rate_hz:=50', 'rate_hz', 50.0),       # node only: typed by the table, then ignored
    ('frame_id:=world', 'frame_id', 'world'),
    ('qos_overrides./pose.publisher.depth:=5', 'qos_overrides./pose.publisher.depth', 5),
])
def test_override(text, name, value):
    parsed = parse_override(text)
    assert parsed == (name, value) and type(parsed[1]) is type(value)


@pytest.mark.parametrize('text, words', [
    ('omega', ['-p omega', 'name:=value']),
    (':=3', ['name:=value']),
    ('omga:=3', ["unknown parameter 'omga'", 'did you mean omega', 'known: helicoid_type',
                 'node only: rate_hz']),
    ('omega:=fast', ['omega must be a number', "'fast'"]),
    ("omega:='10'", ['omega must be a number']),   # quoted: a string, as in ROS
    ('casing:=1', ['casing must be a bool']),
    ('helicoid_type:=3', ['helicoid_type must be a str']),
    ('omega:=', ['no value for omega']),
    ('omega:=[1', ['malformed YAML']),
])
def test_bad_override(text, words):
    with pytest.raises(ParamsFileError) as excinfo:
        parse_override(text)
    assert_one_line_error(excinfo, *words)


def test_params_file_error_is_a_parameter_error():
    assert issubclass(ParamsFileError, ParameterError)
    assert issubclass(ParamsFileError, ValueError)


# --- Names ----------------------------------------------------------------------------------

def test_every_core_name_is_known_and_not_node_only():
    for spec in PARAMETERS:
        check_name(spec.name)
        assert not is_node_only(spec.name)


def test_node_only_names():
    for name in ('rate_hz', 'real_time_factor', 'frame_id', 'on_end', 'publish_clock',
                 'use_sim_time'):
        assert name in NODE_ONLY_PARAMETERS
        assert is_node_only(name)
        check_name(name)
    assert not set(NODE_ONLY_PARAMETERS) & {spec.name for spec in PARAMETERS}


def test_split_node_only():
    core, node = split_node_only({'omega': 1.0, 'rate_hz': 50, 'use_sim_time': False})
    assert core == {'omega': 1.0}
    assert node == {'rate_hz': 50, 'use_sim_time': False}


# --- Params files ---------------------------------------------------------------------------

@pytest.mark.parametrize('name', ['closed', 'open', 'disk', 'unbounded'])
def test_config_files_load_and_validate(name):
    values = load_params_file(str(CONFIG / f'{name}.yaml'))
    assert set(values) <= {spec.name for spec in PARAMETERS}
    Params.from_flat(values)


def test_config_files_are_the_papers_cases():
    closed = Params.from_flat(load_params_file(str(CONFIG / 'closed.yaml')))
    opened = Params.from_flat(load_params_file(str(CONFIG / 'open.yaml')))
    disk = Params.from_flat(load_params_file(str(CONFIG / 'disk.yaml')))
    unbounded = Params.from_flat(load_params_file(str(CONFIG / 'unbounded.yaml')))
    for params in (closed, opened, unbounded):
        blade = params.blade
        assert (blade.inner_radius, blade.outer_radius, blade.helix_angle_deg) == \
            (0.03, 0.1, 15.0)
        assert params.particle.friction == 0.3
        assert params.start.start_radius == 0.03
    assert closed.blade.helicoid_type == 'closed' and closed.omega == 10.0
    assert closed.blade.casing
    assert opened.blade.helicoid_type == 'open' and opened.omega == 10.0
    assert opened.blade.u_of_rho(opened.start.start_radius) == 0.0  # u0 = 0, the hole's edge
    assert disk.blade.helix_angle_deg == 0.0 and disk.blade.inner_radius == 0.0
    assert disk.blade.helicoid_type == 'closed'
    assert unbounded.omega == 20.0 and unbounded.end_time == 1.0
    assert not unbounded.blade.casing and unbounded.blade.helicoid_type == 'closed'


@pytest.mark.parametrize('section', ['helicoid_sim', '/helicoid_sim', '/**', '/**/helicoid_sim'])
def test_section_names(tmp_path, section):
    path = write(tmp_path, f'{section}:\n  ros__parameters:\n    omega: 2\n')
    assert load_params_file(path) == {'omega': 2.0}


def test_node_section_wins_over_wildcard_in_any_order(tmp_path):
    text = ('helicoid_sim:\n  ros__parameters:\n    omega: 3.0\n'
            '/**:\n  ros__parameters:\n    omega: 1.0\n    friction: 0.1\n')
    assert load_params_file(write(tmp_path, text)) == {'omega': 3.0, 'friction': 0.1}


def test_other_nodes_sections_are_skipped(tmp_path):
    text = ('other_node:\n  ros__parameters:\n    whatever: 1\n'
            'helicoid_sim:\n  ros__parameters:\n    omega: 3.0\n')
    assert load_params_file(write(tmp_path, text)) == {'omega': 3.0}


def test_node_name_argument(tmp_path):
    text = 'conveyor:\n  ros__parameters:\n    omega: 3.0\n'
    assert load_params_file(write(tmp_path, text), node_name='conveyor') == {'omega': 3.0}
    assert NODE_NAME == 'helicoid_sim'


def test_values_are_converted_and_typed_like_ros(tmp_path):
    text = ('helicoid_sim:\n  ros__parameters:\n'
            '    omega: 20\n    rtol: 1e-9\n    casing: false\n    helicoid_type: open\n'
            '    rate_hz: 50\n    frame_id: world\n    use_sim_time: false\n'
            '    qos_overrides:\n      /pose:\n        publisher:\n          depth: 5\n')
    values = load_params_file(write(tmp_path, text))
    assert values == {'omega': 20.0, 'rtol': 1e-9, 'casing': False, 'helicoid_type': 'open',
                      'rate_hz': 50.0, 'frame_id': 'world', 'use_sim_time': False,
                      'qos_overrides./pose.publisher.depth': 5}
    assert isinstance(values['omega'], float) and isinstance(values['rate_hz'], float)


def test_empty_ros_parameters_is_no_parameters(tmp_path):
    assert load_params_file(write(tmp_path, 'helicoid_sim:\n  ros__parameters:\n')) == {}


@pytest.mark.parametrize('text, words', [
    ('', ['empty', 'helicoid_sim: ros__parameters']),
    ('# only a comment\n', ['empty']),
    ('helicoid_sim: [1, 2\n', ['malformed YAML', 'line 2']),
    ('helicoid_sim:\n  ros__parameters:\n    omega: 1\n   friction: 2\n', ['malformed YAML']),
    ('a: 1\n---\nb: 2\n', ['malformed YAML']),
    ('- 1\n- 2\n', ['top level must be a mapping']),
    ('omega: 10\n', ["'omega' is not a node section"]),
    ('other:\n  ros__parameters:\n    omega: 1\n', ['no section for /helicoid_sim', "'other'"]),
    ('helicoid-sim:\n  ros__parameters:\n    omega: 1\n',
     ['no section for /helicoid_sim', "found 'helicoid-sim'"]),
    ('helicoid_sim:\n  omega: 10\n', ["'omega' under 'helicoid_sim'", 'only ros__parameters']),
    ('helicoid_sim: 3\n', ["'helicoid_sim' is not a node section"]),
    ('helicoid_sim:\n  ros__parameters: 3\n', ['must be a mapping of parameter names']),
    ('helicoid_sim:\n  ros__parameters:\n    omga: 1\n',
     ["unknown parameter 'omga'", 'line 3', 'known: helicoid_type']),
    ('helicoid_sim:\n  ros__parameters:\n    omega: fast\n',
     ['line 3', 'omega must be a number']),
    ('helicoid_sim:\n  ros__parameters:\n    omega:\n', ['line 3', 'no value for omega']),
    ('helicoid_sim:\n  ros__parameters:\n    omega: 1\n    omega: 2\n', ['duplicate key']),
    ('helicoid_sim:\n  ros__parameters:\n    casing: "true"\n', ['casing must be a bool']),
    ('helicoid_sim:\n  ros__parameters:\n    omega: [1, 2]\n', ['omega must be a number']),
])
def test_bad_files(tmp_path, text, words):
    path = write(tmp_path, text)
    with pytest.raises(ParamsFileError) as excinfo:
        load_params_file(path)
    assert_one_line_error(excinfo, path, *words)


def test_missing_file(tmp_path):
    path = str(tmp_path / 'missing.yaml')
    with pytest.raises(ParamsFileError) as excinfo:
        load_params_file(path)
    assert_one_line_error(excinfo, path, 'no such params file')


def test_directory_instead_of_file(tmp_path):
    with pytest.raises(ParamsFileError) as excinfo:
        load_params_file(str(tmp_path))
    assert_one_line_error(excinfo, 'directory')


def test_not_utf8(tmp_path):
    path = tmp_path / 'binary.yaml'
    path.write_bytes(b'helicoid_sim:\n  ros__parameters:\n    frame_id: \xff\xfe\n')
    with pytest.raises(ParamsFileError) as excinfo:
        load_params_file(str(path))
    assert_one_line_error(excinfo, 'cannot read')


def test_range_and_consistency_are_left_to_the_core(tmp_path):
    text = 'helicoid_sim:\n  ros__parameters:\n    inner_radius: 0.2\n    friction: 0.1\n'
    values = load_params_file(write(tmp_path, text))
    with pytest.raises(ParameterError, match='inner_radius'):
        Params.from_flat(values)


def test_a_node_parameter_of_the_wrong_type_is_refused(tmp_path):
    text = 'helicoid_sim:\n  ros__parameters:\n    particles: 2.5\n'
    with pytest.raises(ParamsFileError, match='line 3: particles must be an integer, got 2.5'):
        load_params_file(write(tmp_path, text))


def test_node_only_names_are_the_nodes_table_and_the_standard_ones():
    from helicoid_sim.parameters.table import NODE_PARAMETERS, ROS_PARAMETERS
    declared = {spec.name for spec in NODE_PARAMETERS + ROS_PARAMETERS}
    assert declared == set(NODE_ONLY_PARAMETERS)


# --- Bounded reading: anchors, aliases, size; sections by the node's full name; QoS ---------

def test_an_alias_bomb_is_refused_at_once_in_little_memory(tmp_path):
    import time
    import tracemalloc
    path = write(tmp_path, harness.alias_bomb())
    assert len(harness.alias_bomb()) < 700
    tracemalloc.start()
    start = time.perf_counter()
    try:
        with pytest.raises(ParamsFileError) as excinfo:
            load_params_file(path)
        elapsed = time.perf_counter() - start
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert_one_line_error(excinfo, path, 'line 3', 'anchor', 'may not use anchors or aliases')
    assert elapsed < 1.0 and peak < 100e6, (elapsed, peak)


def test_an_alias_alone_is_refused_naming_its_line(tmp_path):
    text = 'base: &b\n  ros__parameters:\n    omega: 1.0\nhelicoid_sim: *b\n'
    with pytest.raises(ParamsFileError) as excinfo:
        load_params_file(write(tmp_path, text))
    assert_one_line_error(excinfo, 'line 1', 'anchor')
    text = 'helicoid_sim:\n  ros__parameters:\n    omega: *b\n'
    with pytest.raises(ParamsFileError) as excinfo:
        load_params_file(write(tmp_path, text))
    assert_one_line_error(excinfo, 'line 3', 'alias')


def test_a_file_over_the_size_limit_is_refused_unparsed(tmp_path):
    import time
    from helicoid_sim.parameters.files import MAX_FILE_BYTES
    path = tmp_path / 'big.yaml'
    line = '    qos_overrides./p.publisher.depth: 5\n'
    path.write_text('helicoid_sim:\n  ros__parameters:\n' + line * (MAX_FILE_BYTES // len(line)))
    start = time.perf_counter()
    with pytest.raises(ParamsFileError) as excinfo:
        load_params_file(str(path))
    assert time.perf_counter() - start < 1.0
    assert_one_line_error(excinfo, str(path), f'larger than {MAX_FILE_BYTES} bytes')


@pytest.mark.parametrize('key, fqn, applies', [
    ('helicoid_sim', '/helicoid_sim', True), ('/helicoid_sim', '/helicoid_sim', True),
    ('/**', '/a/b/helicoid_sim', True), ('/**/helicoid_sim', '/a/helicoid_sim', True),
    ('/*/helicoid_sim', '/a/helicoid_sim', True), ('/*/helicoid_sim', '/helicoid_sim', False),
    ('helicoid_sim', '/a/helicoid_sim', False), ('/a/helicoid_sim', '/a/helicoid_sim', True),
    ('helicoid-sim', '/helicoid_sim', False), ('/a/*', '/a/helicoid_sim', True),
])
def test_sections_match_the_full_node_name_as_in_rclcpp(key, fqn, applies):
    from helicoid_sim.parameters.files import section_matches
    assert section_matches(key, fqn) is applies


def test_a_namespace_section_holds_its_nodes_sections(tmp_path):
    from helicoid_sim.parameters.files import node_section_values
    text = ('conveyor1:\n  helicoid_sim:\n    ros__parameters:\n      omega: 3.0\n'
            '/**:\n  ros__parameters:\n    omega: 1.0\n    friction: 0.1\n')
    path = write(tmp_path, text)
    assert node_section_values(path, '/conveyor1/helicoid_sim') == {
        'omega': (3.0, 4), 'friction': (0.1, 8)}
    with pytest.raises(ParamsFileError) as excinfo:
        node_section_values(write(tmp_path, text.split('/**')[0]), '/helicoid_sim')
    assert_one_line_error(excinfo, "found 'conveyor1/helicoid_sim'")


@pytest.mark.parametrize('name, value', [
    ('qos_overrides./pose.publisher.reliability', 'best_effort'),
    ('qos_overrides./pose.publisher.reliability', 'RELIABLE'),
    ('qos_overrides./pose.publisher.history', 'keep_all'),
    ('qos_overrides./pose.publisher.depth', 0),
    ('qos_overrides./a/markers.publisher.durability', 'transient_local'),
    ('qos_overrides./pose.subscription_7.deadline', 1000),
])
def test_good_qos_overrides(name, value):
    assert parse_override(f'{name}:={value}') == (name, value)


@pytest.mark.parametrize('text, words', [
    ('qos_overrides./pose.publisher.reliability:=bogus', ['must be one of', 'best_effort']),
    ('qos_overrides./pose.publisher.depth:=-1', ['depth must be an integer from 0']),
    ('qos_overrides./pose.publisher.depth:=2.5', ['depth must be an integer']),
    ('qos_overrides./pose.publisher.depth:=9999999999', ['depth must be an integer']),
    ('qos_overrides./pose.publisher.speed:=1', ["unknown QoS policy 'speed'"]),
    ('qos_overrides.x:=1', ['not a QoS override']),
    ("frame_id:=''", ['frame_id must be a frame name']),
    ('frame_id:=a//b', ['frame_id must be a frame name']),
])
def test_bad_qos_overrides_are_refused_where_read(text, words):
    with pytest.raises(ParamsFileError) as excinfo:
        parse_override(text)
    assert_one_line_error(excinfo, *words)
