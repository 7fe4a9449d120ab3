"""MessageMonitor (guard/message_monitor.py): the guard's reading of the iiwa messages brakes,
and latches, on a silence or a message it cannot trust."""

import math

import numpy as np
import pytest
from drake import lcmt_iiwa_command, lcmt_iiwa_status
from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import Simulator

from drake_brake.errors import DrakeBrakeError
from drake_brake.guard.message_monitor import (
    BAD_COMMAND,
    BAD_STATUS,
    COMMAND_TIMEOUT,
    STATUS_TIMEOUT,
    MessageMonitor,
    command_problem,
    status_problem,
)
from drake_brake.guard.serializer import Undecodable

N = 7
PERIOD = 1e-3
X0 = np.concatenate([np.full(N, 0.1), np.zeros(N)])
Q = np.linspace(-0.3, 0.3, N)
V = np.linspace(0.5, -0.5, N)
TAU = np.arange(1.0, N + 1.0)


def status(utime, q=Q, v=V, num_joints=N):
    msg = lcmt_iiwa_status()
    msg.utime, msg.num_joints = int(utime), num_joints
    msg.joint_position_measured, msg.joint_velocity_estimated = list(q), list(v)
    for field in ("joint_position_commanded", "joint_position_ipo", "joint_torque_measured",
                  "joint_torque_commanded", "joint_torque_external"):  # fmt: skip
        setattr(msg, field, [0.0] * len(q))
    return msg


def command(utime, tau=TAU):
    msg = lcmt_iiwa_command()
    msg.utime, msg.num_joints, msg.joint_position = int(utime), 0, []
    msg.num_torques, msg.joint_torque = len(tau), list(tau)
    return msg


make_status, make_command = status, command


class Run:
    """The monitor in a Simulator, its inputs set between steps as messages would arrive."""

    def __init__(self, status_timeout=0.005, command_timeout=0.02):
        self.dut = MessageMonitor(
            n=N, period=PERIOD, status_timeout=status_timeout,
            command_timeout=command_timeout, initial_state=X0,
        )  # fmt: skip
        self.simulator = Simulator(self.dut)
        self.context = self.simulator.get_mutable_context()
        self.send(lcmt_iiwa_status(), lcmt_iiwa_command())  # what a subscriber holds at first

    def send(self, status_msg=None, command_msg=None):
        for port, msg in (("lcmt_iiwa_status", status_msg), ("lcmt_iiwa_command", command_msg)):
            if msg is not None:
                self.dut.GetInputPort(port).FixValue(self.context, AbstractValue.Make(msg))

    def step(self, seconds=PERIOD):
        self.simulator.AdvanceTo(self.context.get_time() + seconds)
        return self

    def out(self, port):
        value = self.dut.GetOutputPort(port).Eval(self.context)
        return value[0] if port in ("brake", "publish", "fault") else value

    def stream(self, seconds, *, status=True, command=True):
        """Sends a new status and/or command every period for `seconds`."""
        for _ in range(int(round(seconds / PERIOD))):
            us = 1e6 * self.context.get_time()
            self.send(status_msg=make_status(us) if status else None,
                      command_msg=make_command(us) if command else None)  # fmt: skip
            self.step()
        return self


def test_before_any_message_it_sends_nothing_and_holds_the_initial_state():
    run = Run().step(0.05)  # longer than both timeouts: no silence before a first message
    np.testing.assert_allclose(run.out("state"), X0)
    np.testing.assert_allclose(run.out("actuation_nominal"), np.zeros(N))
    assert run.out("publish") == 0.0 and run.out("brake") == 0.0 and run.out("fault") == 0.0


def test_valid_messages_pass_and_publishing_starts_once_both_arrived():
    run = Run().stream(0.003, command=False)
    np.testing.assert_allclose(run.out("state"), np.concatenate([Q, V]))
    assert run.out("publish") == 0.0  # no command yet: the driver holds
    run.stream(0.003)
    np.testing.assert_allclose(run.out("actuation_nominal"), TAU)
    assert run.out("publish") == 1.0 and run.out("brake") == 0.0
    assert run.dut.fault_text(run.context) == ""


@pytest.mark.parametrize(
    "bad, code, said",
    [
        (status(5e3, q=[*Q[:-1], math.nan]), BAD_STATUS, "joint_position_measured is not finite"),
        (status(5e3, v=V[:-1]), BAD_STATUS, "joint_velocity_estimated has 6 entries, expected 7"),
        (status(5e3, num_joints=6, q=Q[:6], v=V[:6]), BAD_STATUS, "num_joints is 6, expected 7"),
        (status(5e3, num_joints=6), BAD_STATUS, "num_joints is 6, expected 7"),  # no bytes
        (command(5e3, tau=[*TAU[:-1], math.inf]), BAD_COMMAND, "joint_torque is not finite"),
        (command(5e3, tau=TAU[:5]), BAD_COMMAND, "num_torques is 5 (5 entries), expected 7"),
    ],
)
def test_a_malformed_message_brakes_latched_and_keeps_the_last_valid_one(bad, code, said):
    run = Run().stream(0.004)
    run.send(bad) if isinstance(bad, lcmt_iiwa_status) else run.send(command_msg=bad)
    run.step()
    assert run.out("brake") == 1.0 and run.out("fault") == code
    assert said in run.dut.fault_text(run.context)
    np.testing.assert_allclose(run.out("state"), np.concatenate([Q, V]))  # the last valid
    np.testing.assert_allclose(run.out("actuation_nominal"), TAU)
    run.stream(0.003)  # good messages again: the brake stays, and so does the first fault
    assert run.out("brake") == 1.0 and run.out("fault") == code
    assert run.out("publish") == 1.0  # the driver gets the braking torque, on fresh statuses


def test_a_status_silence_brakes_and_falls_silent_for_good():
    run = Run(status_timeout=0.005).stream(0.004)
    run.stream(0.005, status=False)  # the same status message, not news of the arm
    assert run.out("brake") == 0.0 and run.out("publish") == 1.0  # 5 ms: not longer
    run.stream(0.002, status=False)
    assert run.out("brake") == 1.0 and run.out("fault") == STATUS_TIMEOUT
    assert run.out("publish") == 0.0
    assert "no valid status: none for 0.006" in run.dut.fault_text(run.context)
    run.stream(0.005)  # statuses again: the guard stays silent (restart it)
    assert run.out("publish") == 0.0 and run.out("brake") == 1.0


def test_malformed_statuses_count_as_silence():
    run = Run(status_timeout=0.005).stream(0.004)
    for k in range(8):
        run.send(status(1e3 * k + 1e5, num_joints=3, q=Q[:3], v=V[:3]))
        run.step()
    assert run.out("fault") == BAD_STATUS  # the first fault is kept ...
    assert run.out("publish") == 0.0  # ... and the silence that followed still silences


def test_a_command_silence_brakes_but_keeps_publishing():
    run = Run(command_timeout=0.01).stream(0.004)
    run.stream(0.012, command=False)
    assert run.out("brake") == 1.0 and run.out("fault") == COMMAND_TIMEOUT
    assert run.out("publish") == 1.0  # the layer brakes the arm it still sees
    assert "no valid command" in run.dut.fault_text(run.context)


def test_problems_name_the_field():
    assert status_problem(status(0), N) is None and command_problem(command(0), N) is None
    assert "joint_velocity_estimated" in status_problem(status(0, v=[math.nan] * N), N)


def test_a_wrong_initial_state_is_refused():
    with pytest.raises(DrakeBrakeError, match=r"initial_state has shape \(3,\), expected \(14,\)"):
        MessageMonitor(n=N, period=PERIOD, status_timeout=0.01, command_timeout=0.01,
                       initial_state=np.zeros(3))  # fmt: skip


@pytest.mark.parametrize("port", ["lcmt_iiwa_status", "lcmt_iiwa_command"])
def test_bytes_that_do_not_decode_brake(port):
    run = Run().stream(0.004)
    garbage = Undecodable(data=b"\x00\x01", error="Decode error")
    run.send(**{"status_msg" if port == "lcmt_iiwa_status" else "command_msg": garbage})
    run.step()
    assert run.out("fault") == (BAD_STATUS if port == "lcmt_iiwa_status" else BAD_COMMAND)
    assert "2 bytes that are not an lcmt_iiwa_" in run.dut.fault_text(run.context)
