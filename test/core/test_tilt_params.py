"""
The axis_tilt_deg parameter: its range, what it needs for now, and the outputs it turns.

Positions, velocities and the orientation are published in frame_id, turned by R_y(gamma)
from the screw's frame; lift_height is the rise of frame_id's z, axial_advance the advance
along the axis, both from the start point.

"""

import math

from helicoid_sim.core import ParameterError, Params, Simulator
from helicoid_sim.core.batch import Batch, members_from_values
from helicoid_sim.core.stream import Cloud
import numpy as np
import pytest

TILTED = {'axis_tilt_deg': 30.0, 'casing': False, 'helicoid_type': 'open', 'omega': 20.0,
          'start_angle': 0.7}


@pytest.mark.parametrize('value', [-1.0, 90.5])
def test_tilt_outside_0_to_90_degrees_is_refused(value):
    with pytest.raises(ParameterError, match=r'axis_tilt_deg = .* is outside \[0.0, 90.0\] deg'):
        Params.from_flat({'axis_tilt_deg': value, 'casing': False})


def test_the_steady_state_refuses_a_tilted_screw():
    from helicoid_sim.design import steady
    params = Params.from_flat({'axis_tilt_deg': 10.0})          # the casing: stage 2
    with pytest.raises(ParameterError, match='steady state needs axis_tilt_deg 0'):
        steady.steady_state(params)
    with pytest.raises(ParameterError, match='critical speed needs axis_tilt_deg 0'):
        steady.critical_speed(params)


def test_the_stream_of_grains_refuses_a_tilted_screw():
    with pytest.raises(ParameterError, match='particles above 1 need axis_tilt_deg 0'):
        Cloud(Params.from_flat(TILTED), 3)


def test_outputs_are_in_frame_id_with_lift_and_axial_advance():
    params = Params.from_flat(TILTED)
    run = Simulator(params).run(0.2, t_eval=np.linspace(0.0, 0.2, 21))
    gamma = math.radians(30.0)
    axis = np.array([math.sin(gamma), 0.0, math.cos(gamma)])
    pos = np.column_stack([run.column(n) for n in ('x', 'y', 'z')])
    # Along the axis from the start: the advance; the vertical rise: frame_id's z.
    np.testing.assert_allclose((pos - pos[0]) @ axis, run.column('axial_advance'),
                               rtol=0.0, atol=1e-15)
    np.testing.assert_allclose(pos[:, 2] - pos[0, 2], run.column('lift_height'), rtol=0.0,
                               atol=1e-15)
    # The blade's unit normal (the surface frame's z) turned into frame_id: n . axis is
    # u / sqrt(p^2 + u^2), as in the screw's frame.
    q = run.column('quaternion')
    x, y, z, w = q.T
    normal = np.column_stack([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)])
    u, p = run.column('u'), params.blade.p
    on_blade = run.column('phase') == 'sliding'
    assert on_blade.any()
    np.testing.assert_allclose((normal @ axis)[on_blade], (u / np.hypot(p, u))[on_blade],
                               rtol=0.0, atol=1e-12)


def test_batch_positions_are_the_simulators_in_frame_id():
    params = Params.from_flat(TILTED)
    run = Simulator(params).run(0.2, t_eval=[0.1, 0.2])
    result = Batch(members_from_values(params, {'omega': [20.0, 20.0]})).run(0.2, [0.1, 0.2])
    for name in ('x', 'y', 'z', 'lift_height', 'axial_advance'):
        np.testing.assert_allclose(getattr(result, name)[:, 0], run.column(name), rtol=0.0,
                                   atol=1e-9)
