"""The node's power and specific_energy messages: the core's steady figures, in W and J/(kg m)."""

from helicoid_sim.core import Params, Simulator
from helicoid_sim.core.results import LIFTING
from helicoid_sim.design import throughput
from helicoid_sim.ros.messages import state_messages
import helpers
from helpers import MASS
import pytest

PAPER = dict(helpers.PAPER, casing_friction=0.3, mass=MASS)


def test_the_node_messages_carry_the_power_in_watts_and_the_specific_energy():
    params = Params.from_flat(dict(PAPER, omega=20.0))        # mass 2 kg
    sample = Simulator(params).advance_to(2.0)
    assert sample.phase == LIFTING
    messages = state_messages(sample, 2_000_000_000, 'world', params=params)
    expected = throughput.figures(params)
    assert messages['power'].data == pytest.approx(2.0 * expected['blade_power'], rel=1e-6)
    assert messages['specific_energy'].data == pytest.approx(expected['specific_energy'],
                                                             rel=1e-6)
