"""The one parameter table (parameters/table.py): well formed, and the only source of values."""

import ast
import pathlib

from helicoid_sim.core import Params
from helicoid_sim.parameters.table import (ALL_SPECS, checked, LIVE, MODEL, NODE, READ_ONLY,
                                           RESTART, ROS, TABLE)
import pytest

CORE_PARAMS = pathlib.Path(__file__).resolve().parents[2] / 'helicoid_sim' / 'core' / 'params.py'


def test_names_are_unique_and_each_row_is_well_formed():
    assert len(ALL_SPECS) == len(TABLE)
    for spec in TABLE:
        assert spec.applies in (MODEL, NODE, ROS), spec.name
        assert spec.change in (LIVE, RESTART, READ_ONLY), spec.name
        assert (spec.low is None) == (spec.high is None), spec.name
        assert checked(spec, spec.default) == spec.default, spec.name  # the default is valid
        if spec.change == RESTART:
            assert spec.applies == MODEL, spec.name  # only the model has a particle to restart


def test_the_core_takes_every_model_row_and_only_those():
    model = {spec.name: spec.default for spec in TABLE if spec.applies == MODEL}
    assert Params().flat() == model


@pytest.mark.parametrize('name, value, message', [
    ('particles', 0, r'particles = 0 is outside \[1, 100000\]'),
    ('frame_id', '/world', 'frame_id must be a frame name'),
    ('on_end', 'again', 'on_end must be one of hold, restart'),
    ('rate_hz', float('nan'), 'rate_hz must be finite'),
])
def test_a_node_row_checks_its_range_choices_and_rule(name, value, message):
    with pytest.raises(ValueError, match=message):
        checked(ALL_SPECS[name], value)


def test_the_core_dataclasses_spell_no_default_of_their_own():
    # Each field of a flat parameter takes DEFAULTS[name]: the value is written once, in TABLE.
    tree = ast.parse(CORE_PARAMS.read_text(encoding='utf-8'))
    literal = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ClassDef):
            for item in node.body:
                if isinstance(item, ast.AnnAssign) and item.target.id in ALL_SPECS:
                    value = item.value
                    if not (isinstance(value, ast.Subscript) and
                            getattr(value.value, 'id', '') == 'DEFAULTS' and
                            getattr(value.slice, 'value', None) == item.target.id):
                        literal.append(f'{node.name}.{item.target.id}')
    assert literal == []
    assert 'DEFAULTS[' in CORE_PARAMS.read_text(encoding='utf-8')
