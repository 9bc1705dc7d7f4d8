"""Parameter dataclasses: defaults, conversion and one clear message per bad value."""

import dataclasses
import math

from helicoid_sim.core import Blade, ParameterError, PARAMETERS, Params
import pytest


def test_defaults_are_the_papers_closed_compartment():
    p = Params()
    assert p.flat() == {spec.name: spec.default for spec in PARAMETERS}
    assert p.blade.r == 0.0 and p.blade.p == pytest.approx(0.1 * math.tan(math.radians(15)))


def test_switching_type_keeps_the_compartment():
    closed = Params.from_flat({'helicoid_type': 'closed'})
    opened = closed.with_values(helicoid_type='open')
    assert closed.blade.u_min == 0.03 and opened.blade.r == 0.03 and opened.blade.u_min == 0.0
    assert opened.blade.u_max == pytest.approx(math.sqrt(0.1 ** 2 - 0.03 ** 2))
    assert closed.needs_restart(opened) and not closed.needs_restart(
        closed.with_values(omega=20))


def test_integers_are_accepted_for_doubles_and_frozen():
    p = Params.from_flat({'omega': 20, 'inner_radius': 0})
    assert type(p.omega) is float and type(p.blade.inner_radius) is float
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.omega = 1.0


@pytest.mark.parametrize('values, words', [
    ({'inner_radius': 0.1}, 'inner_radius (0.1 m) must be less than outer_radius'),
    ({'inner_radius': -0.01}, 'inner_radius = -0.01 is outside'),
    ({'helix_angle_deg': 90.0}, 'helix_angle_deg = 90.0 is outside'),
    ({'friction': -0.1}, 'friction = -0.1 is outside'),
    ({'mass': 0.0}, 'mass = 0.0 is outside'),
    ({'omega': math.nan}, 'omega must be finite'),
    ({'gravity': math.inf}, 'gravity must be finite'),
    ({'helicoid_type': 'conical'}, 'helicoid_type must be one of closed, open'),
    ({'helicoid_type': 1}, 'helicoid_type must be a str'),
    ({'omega': 'fast'}, 'omega must be a number'),
    ({'casing': 1.0}, 'casing must be a bool'),
    ({'omega': True}, 'omega must be a number'),
    ({'start_radius': 0.2}, 'start_radius (0.2 m) must be on the blade'),
    ({'start_radius': 0.01}, 'start_radius (0.01 m) must be on the blade'),
    ({'static_friction': 0.1}, 'static_friction (0.1) must not be below friction'),
    ({'helicoid_type': 'open', 'helix_angle_deg': 0.0}, 'an open blade needs helix_angle_deg'),
    ({'inner_radius': 0.0, 'start_radius': 0.0}, 'on a closed blade without a shaft'),
    ({'spin': 1.0}, "unknown parameter 'spin'"),
])
def test_bad_values_get_one_line_naming_the_problem(values, words):
    with pytest.raises(ParameterError) as error:
        Params.from_flat(values)
    message = str(error.value)
    assert words in message and '\n' not in message


def test_no_casing_lets_the_start_lie_beyond_r():
    p = Params.from_flat({'casing': False, 'start_radius': 0.5})
    assert p.blade.u_max == math.inf


def test_an_unchecked_start_is_kept_as_given_through_changes():
    p = Params.from_flat({'inner_radius': 0.05}, check_start=False)
    assert p.start.start_radius == 0.03 and not p.check_start
    q = p.with_values(omega=20.0)
    assert q.omega == 20.0 and not q.check_start
    with pytest.raises(ParameterError, match='outer_radius'):
        p.with_values(outer_radius=0.04)  # the blade itself is checked all the same
    with pytest.raises(ParameterError, match='start_radius'):
        Params.from_flat({'inner_radius': 0.05})


def test_dataclasses_validate_on_their_own():
    with pytest.raises(ParameterError, match='outer_radius'):
        Blade(outer_radius=0.01)
