"""CommandPublisher: the guard's torque command to the driver, every period, or nothing."""

from __future__ import annotations

import numpy as np
from drake import lcmt_iiwa_command
from pydrake.lcm import DrakeLcmInterface
from pydrake.systems.framework import LeafSystem

from drake_brake.systems.failsafe import FailureLog


def torque_command(t: float, torque: np.ndarray, position: np.ndarray) -> lcmt_iiwa_command:
    """An lcmt_iiwa_command of torques, its positions the measured ones (drake-iiwa-driver's
    --torque_only reads joint_torque alone and sends the robot its own measured positions; a
    reader that wants positions gets where the arm is), stamped with time t (s), as Drake's
    IiwaCommandSender stamps it."""
    msg = lcmt_iiwa_command()
    msg.utime = int(round(t * 1e6))
    msg.num_joints, msg.joint_position = len(position), [float(x) for x in position]
    msg.num_torques, msg.joint_torque = len(torque), [float(x) for x in torque]
    return msg


class CommandPublisher(LeafSystem):
    """Publishes ``torque`` (and ``position``, the measured one) as an lcmt_iiwa_command on
    ``channel`` every ``period`` while ``publish`` is 1; sends nothing while it is 0, or when a
    torque or a position is not finite.

    .. pydrake_system::

        name: CommandPublisher
        input_ports:
        - torque
        - position
        - publish
        output_ports: []

    Drake's LcmPublisherSystem publishes whatever its input holds at every period; the guard
    needs to fall silent (the driver's command expiry then holds the arm), so this one decides
    per message. ``failures`` counts the periods whose torque was not finite (not sent).
    """

    def __init__(self, *, lcm: DrakeLcmInterface, channel: str, period: float, n: int):
        super().__init__()
        self._lcm, self.channel = lcm, channel
        self.failures = FailureLog()
        self._torque = self.DeclareVectorInputPort("torque", n)
        self._position = self.DeclareVectorInputPort("position", n)
        self._publish = self.DeclareVectorInputPort("publish", 1)
        self.DeclarePeriodicPublishEvent(period, 0.0, self._send)

    def _send(self, context) -> None:
        if not self._publish.Eval(context)[0] > 0.5:  # NaN: silent
            return
        torque, position = self._torque.Eval(context), self._position.Eval(context)
        if not (np.all(np.isfinite(torque)) and np.all(np.isfinite(position))):
            self.failures.record(context.get_time(), f"not finite: τ {torque}, q {position}")
            return
        msg = torque_command(context.get_time(), torque, position)
        self._lcm.Publish(self.channel, msg.encode())
