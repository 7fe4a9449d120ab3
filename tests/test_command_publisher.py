"""CommandPublisher (guard/command_publisher.py): the torque command every period, or nothing."""

import math

import numpy as np
from drake import lcmt_iiwa_command
from pydrake.lcm import DrakeLcm
from pydrake.systems.analysis import Simulator

from drake_brake.guard.command_publisher import CommandPublisher

TAU = np.arange(7.0)
Q = np.linspace(-1.0, 1.0, 7)


def _sent(publish, torque=TAU, seconds=0.0045, position=Q):
    """The commands the publisher sent on memq:// in `seconds` with its inputs fixed."""
    lcm = DrakeLcm("memq://")
    got = []
    lcm.Subscribe("CMD", lambda data: got.append(lcmt_iiwa_command.decode(data)))
    dut = CommandPublisher(lcm=lcm, channel="CMD", period=1e-3, n=7)
    simulator = Simulator(dut)
    context = simulator.get_mutable_context()
    dut.GetInputPort("torque").FixValue(context, torque)
    dut.GetInputPort("position").FixValue(context, position)
    dut.GetInputPort("publish").FixValue(context, [publish])
    simulator.AdvanceTo(seconds)
    lcm.HandleSubscriptions(0)
    return got, dut


def test_publishes_the_torques_and_the_measured_positions_every_period():
    got, _ = _sent(1.0)
    assert [m.utime for m in got] == [0, 1000, 2000, 3000, 4000]
    for msg in got:
        assert msg.num_joints == 7 and msg.num_torques == 7
        np.testing.assert_allclose(msg.joint_torque, TAU)
        np.testing.assert_allclose(msg.joint_position, Q)


def test_silent_when_told_or_when_nan():
    assert _sent(0.0)[0] == [] and _sent(math.nan)[0] == []


def test_a_torque_or_position_that_is_not_finite_is_not_sent_and_is_logged():
    got, dut = _sent(1.0, torque=[*TAU[:-1], math.nan])
    assert got == [] and dut.failures.count == 5
    assert "not finite: τ" in dut.failures.first
    assert _sent(1.0, position=[math.inf, *Q[1:]])[0] == []
