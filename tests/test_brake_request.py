"""BrakeRequest (systems/brake_request.py): the trigger's decision or the caller's."""

import math

import pytest

from drake_brake.systems import BrakeRequest


@pytest.fixture(scope="module")
def dut():
    return BrakeRequest()


@pytest.mark.parametrize(
    "fired, brake, braking",
    [(0, 0, 0), (1, 0, 1), (0, 1, 1), (1, 1, 1), (math.nan, 0, 1), (0, math.nan, 1), (0.5, 0, 0)],
)
def test_either_request_brakes_and_nan_reads_as_one(dut, fired, brake, braking):
    context = dut.CreateDefaultContext()
    dut.GetInputPort("fired").FixValue(context, [fired])
    dut.GetInputPort("brake").FixValue(context, [brake])
    assert dut.GetOutputPort("braking").Eval(context)[0] == braking
