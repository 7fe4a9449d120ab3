"""MessageMonitor: the guard's reading of the driver's status and the user's command, which
brakes (and latches) on a silence or a message it cannot trust."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from drake import lcmt_iiwa_command, lcmt_iiwa_status
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from drake_brake.errors import DrakeBrakeError
from drake_brake.guard.serializer import Undecodable
from drake_brake.systems.failsafe import SAFETY_ERRORS

# The fault codes of the `fault` output (0: none). The first fault latches; later ones are not
# recorded.
STATUS_TIMEOUT, BAD_STATUS, COMMAND_TIMEOUT, BAD_COMMAND = 1, 2, 3, 4
FAULTS = {
    STATUS_TIMEOUT: "no valid status",
    BAD_STATUS: "bad status",
    COMMAND_TIMEOUT: "no valid command",
    BAD_COMMAND: "bad command",
}
# Indices into the clock group of the discrete state.
T_STATUS, T_COMMAND, FAULT, T_FAULT, SILENT = range(5)


@dataclasses.dataclass(frozen=True)
class Seen:
    """The last messages read (their encodings, to tell a new one from the same one read
    again) and the first fault's text: abstract state of the monitor."""

    status: bytes
    command: bytes
    fault_text: str = ""


def status_problem(msg: lcmt_iiwa_status, n: int) -> str | None:
    """What makes a status unusable (None: nothing): its joint count or a field's size is not
    n, or a position or velocity is not finite, or its bytes did not decode."""
    if isinstance(msg, Undecodable):
        return f"{len(msg.data)} bytes that are not an lcmt_iiwa_status ({msg.error})"
    if msg.num_joints != n:
        return f"num_joints is {msg.num_joints}, expected {n}"
    for field in ("joint_position_measured", "joint_velocity_estimated"):
        values = getattr(msg, field)
        if len(values) != n:
            return f"{field} has {len(values)} entries, expected {n}"
        if not all(math.isfinite(x) for x in values):
            return f"{field} is not finite: {list(values)}"
    return None


def command_problem(msg: lcmt_iiwa_command, n: int) -> str | None:
    """What makes a torque command unusable (None: nothing): num_torques or the size of
    joint_torque is not n, or a torque is not finite, or its bytes did not decode. Positions
    are not read (torque mode)."""
    if isinstance(msg, Undecodable):
        return f"{len(msg.data)} bytes that are not an lcmt_iiwa_command ({msg.error})"
    if msg.num_torques != n or len(msg.joint_torque) != n:
        return f"num_torques is {msg.num_torques} ({len(msg.joint_torque)} entries), expected {n}"
    if not all(math.isfinite(x) for x in msg.joint_torque):
        return f"joint_torque is not finite: {list(msg.joint_torque)}"
    return None


def _encoded(msg) -> bytes | None:
    """The message's bytes; None if it has none (fields of sizes its counts contradict: a
    message built in-process, not one LCM delivered, which is consistent by construction)."""
    try:
        return msg.encode()
    except SAFETY_ERRORS:
        return None


class MessageMonitor(LeafSystem):
    """Every control period, reads the newest status and command messages and decides whether
    they can be trusted; brakes (latched) when they cannot.

    .. pydrake_system::

        name: MessageMonitor
        input_ports:
        - lcmt_iiwa_status
        - lcmt_iiwa_command
        output_ports:
        - state
        - actuation_nominal
        - brake
        - publish
        - fault

    The inputs are the Python messages of LcmSubscriberSystems (the driver's status, the
    user's command). ``state`` is [q; q̇] of the last valid status (joint_position_measured,
    joint_velocity_estimated; ``initial_state`` until the first), ``actuation_nominal`` the
    joint_torque of the last valid command (zeros until the first). A message is new when its
    bytes differ from the last one read; a status that repeats itself is not news of the arm.

    Faults (``fault``, the first one's code; ``brake`` 1 from then on, never released): a
    malformed status or command (status_problem, command_problem: a wrong size, a NaN, bytes
    that are not a message: the subscribers' TolerantSerializer gives an Undecodable), no
    new valid status for longer than ``status_timeout`` since the last, no new valid command
    for longer than ``command_timeout`` since the last. ``publish`` is 1 once a valid status
    and a valid command have both arrived, and back to 0 for good on a status timeout: a guard
    that cannot see the arm sends nothing, and the driver's own command expiry takes over
    (drake-iiwa-driver holds the arm where it is). Until the first command it is 0 too: the
    driver holds, and a command within its start guard would make it abort.

    Drake's IiwaStatusReceiver and IiwaCommandReceiver are not used: they throw on a message of
    the wrong size (the guard would end without braking) and output zeros before the first.
    """

    def __init__(
        self,
        *,
        n: int,
        period: float,
        status_timeout: float,
        command_timeout: float,
        initial_state: np.ndarray,
    ):
        super().__init__()
        initial_state = np.asarray(initial_state, dtype=float)
        if initial_state.shape != (2 * n,):
            raise DrakeBrakeError(
                f"message monitor: initial_state has shape {initial_state.shape}, expected "
                f"({2 * n},)"
            )
        self.n, self.period = n, period
        self.status_timeout, self.command_timeout = status_timeout, command_timeout
        self._status = self.DeclareAbstractInputPort(
            "lcmt_iiwa_status", AbstractValue.Make(lcmt_iiwa_status())
        )
        self._command = self.DeclareAbstractInputPort(
            "lcmt_iiwa_command", AbstractValue.Make(lcmt_iiwa_command())
        )
        self._measured = self.DeclareDiscreteState(np.concatenate([initial_state, np.zeros(n)]))
        self._clock = self.DeclareDiscreteState(np.array([np.nan, np.nan, 0.0, np.nan, 0.0]))
        self._seen = self.DeclareAbstractState(
            AbstractValue.Make(
                Seen(status=lcmt_iiwa_status().encode(), command=lcmt_iiwa_command().encode())
            )
        )
        state = {self.discrete_state_ticket(self._measured)}
        clock = {self.discrete_state_ticket(self._clock)}
        self.DeclareVectorOutputPort("state", 2 * n, self._calc_state, state)
        self.DeclareVectorOutputPort("actuation_nominal", n, self._calc_nominal, state)
        self.DeclareVectorOutputPort("brake", 1, self._calc_brake, clock)
        self.DeclareVectorOutputPort("publish", 1, self._calc_publish, clock)
        self.DeclareVectorOutputPort("fault", 1, self._calc_fault, clock)
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._update)

    def fault_text(self, context) -> str:
        """The first fault: when and what ('' without one)."""
        return context.get_abstract_state(int(self._seen)).get_value().fault_text

    def _update(self, context, state) -> None:
        t = context.get_time()
        measured = context.get_discrete_state(self._measured).CopyToVector()
        clock = context.get_discrete_state(self._clock).CopyToVector()
        seen = context.get_abstract_state(int(self._seen)).get_value()
        faults = []
        status = self._status.Eval(context)
        status_bytes = _encoded(status)
        if status_bytes is None or status_bytes != seen.status:
            problem = status_problem(status, self.n)
            if problem is None:
                measured[: self.n] = status.joint_position_measured
                measured[self.n : 2 * self.n] = status.joint_velocity_estimated
                clock[T_STATUS] = t
            else:
                faults.append((BAD_STATUS, problem))
        command = self._command.Eval(context)
        command_bytes = _encoded(command)
        if command_bytes is None or command_bytes != seen.command:
            problem = command_problem(command, self.n)
            if problem is None:
                measured[2 * self.n :] = command.joint_torque
                clock[T_COMMAND] = t
            else:
                faults.append((BAD_COMMAND, problem))
        # The silences, measured from the last valid message (none before the first).
        if t - clock[T_STATUS] > self.status_timeout:
            faults.append((STATUS_TIMEOUT, f"none for {t - clock[T_STATUS]:.4f} s"))
        if t - clock[T_COMMAND] > self.command_timeout:
            faults.append((COMMAND_TIMEOUT, f"none for {t - clock[T_COMMAND]:.4f} s"))
        fault_text = seen.fault_text
        if faults and clock[FAULT] == 0:
            code, problem = faults[0]
            clock[FAULT], clock[T_FAULT] = code, t
            fault_text = f"t = {t:.4f} s: {FAULTS[code]}: {problem}"
        if any(code == STATUS_TIMEOUT for code, _ in faults):
            clock[SILENT] = 1.0  # also after another fault came first
        state.get_mutable_discrete_state(self._measured).SetFromVector(measured)
        state.get_mutable_discrete_state(self._clock).SetFromVector(clock)
        state.get_mutable_abstract_state(int(self._seen)).set_value(
            Seen(status=status_bytes or b"", command=command_bytes or b"", fault_text=fault_text)
        )

    def _calc_state(self, context, output) -> None:
        output.SetFromVector(context.get_discrete_state(self._measured).value()[: 2 * self.n])

    def _calc_nominal(self, context, output) -> None:
        output.SetFromVector(context.get_discrete_state(self._measured).value()[2 * self.n :])

    def _calc_brake(self, context, output) -> None:
        output.SetAtIndex(0, float(context.get_discrete_state(self._clock)[FAULT] != 0))

    def _calc_fault(self, context, output) -> None:
        output.SetAtIndex(0, context.get_discrete_state(self._clock)[FAULT])

    def _calc_publish(self, context, output) -> None:
        clock = context.get_discrete_state(self._clock).value()
        seen_both = not (math.isnan(clock[T_STATUS]) or math.isnan(clock[T_COMMAND]))
        output.SetAtIndex(0, float(seen_both and clock[SILENT] == 0))
