"""TorqueSwitch: nominal torque until fired, braking torque once fired (NaN counts as fired)."""

import math

import numpy as np
import pytest

from drake_brake.errors import DrakeBrakeError
from drake_brake.systems.torque_switch import TorqueSwitch

NOMINAL = np.arange(1.0, 8.0)
BRAKING = -10.0 * np.arange(1.0, 8.0)


@pytest.fixture
def dut():
    return TorqueSwitch(n=7)


def actuation(dut, fired):
    context = dut.CreateDefaultContext()
    dut.GetInputPort("nominal_actuation").FixValue(context, NOMINAL)
    dut.GetInputPort("braking_actuation").FixValue(context, BRAKING)
    dut.GetInputPort("fired").FixValue(context, [fired])
    return dut.GetOutputPort("actuation").Eval(context)


def test_ports(dut):
    names = [dut.get_input_port(i).get_name() for i in range(dut.num_input_ports())]
    assert names == ["nominal_actuation", "braking_actuation", "fired"]
    assert [dut.get_input_port(i).size() for i in range(3)] == [7, 7, 1]
    assert dut.num_output_ports() == 1
    assert dut.get_output_port(0).get_name() == "actuation"
    assert dut.get_output_port(0).size() == 7
    assert dut.num_discrete_state_groups() == 0 and dut.num_abstract_states() == 0


@pytest.mark.parametrize("fired", [0.0, 0.5])
def test_nominal_until_fired(dut, fired):
    np.testing.assert_allclose(actuation(dut, fired), NOMINAL)


@pytest.mark.parametrize("fired", [1.0, 0.51, math.nan])
def test_braking_once_fired(dut, fired):
    np.testing.assert_allclose(actuation(dut, fired), BRAKING)


def test_follows_its_input_both_ways(dut):
    """Stateless: the latch is the trigger's, so 'fired' going back to 0 gives nominal again."""
    context = dut.CreateDefaultContext()
    dut.GetInputPort("nominal_actuation").FixValue(context, NOMINAL)
    dut.GetInputPort("braking_actuation").FixValue(context, BRAKING)
    for fired, expected in [(0.0, NOMINAL), (1.0, BRAKING), (0.0, NOMINAL)]:
        dut.GetInputPort("fired").FixValue(context, [fired])
        np.testing.assert_allclose(dut.GetOutputPort("actuation").Eval(context), expected)


@pytest.mark.parametrize("n", [0, -1, 2.0])
def test_bad_size(n):
    with pytest.raises(DrakeBrakeError, match="n must be an integer >= 1"):
        TorqueSwitch(n=n)
