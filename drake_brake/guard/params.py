"""What the guard is told besides its scenario: its LCM channels and how long a silence may last."""

from __future__ import annotations

import dataclasses
import math

from drake_brake.errors import DrakeBrakeError

# Drake's iiwa channels: drake-iiwa-driver's and SimIiwaDriver's defaults.
STATUS_CHANNEL = "IIWA_STATUS"
COMMAND_CHANNEL = "IIWA_COMMAND"
NOMINAL_CHANNEL = "IIWA_COMMAND_NOMINAL"
MAX_TIMEOUT = 1.0  # s: a longer silence is no longer a guard's decision to make


@dataclasses.dataclass(frozen=True)
class GuardParams:
    """The guard's LCM wiring and its fail-safe limits (checked by validate_guard_params)."""

    status_channel: str = STATUS_CHANNEL  # the driver's lcmt_iiwa_status
    nominal_channel: str = NOMINAL_CHANNEL  # the user's lcmt_iiwa_command (torques)
    command_channel: str = COMMAND_CHANNEL  # the safe lcmt_iiwa_command, to the driver
    # s: with no valid status for longer the guard brakes and then falls silent (it cannot see
    # the arm; the driver's own command expiry holds it). In [2·control_period, MAX_TIMEOUT].
    status_timeout: float = 0.01
    # s: with no valid command from the user for longer the guard brakes (and holds).
    # In [2·control_period, MAX_TIMEOUT]; drake-iiwa-driver's own --command_expire is 0.05 s.
    command_timeout: float = 0.05
    # true: the driver adds the gravity torque itself (KUKA's torque mode, Drake's
    # SimIiwaDriver in torque_only): the torques on the channels leave g(q) out, and the guard
    # adds it for the layer and takes it off what it sends. false: the torques are whole.
    driver_gravity: bool = True


def validate_guard_params(params: GuardParams, control_period: float) -> GuardParams:
    """Returns params, or raises DrakeBrakeError naming the field and what it may be."""
    for field in ("status_timeout", "command_timeout"):
        value = getattr(params, field)
        low = 2.0 * control_period
        if not (isinstance(value, (int, float)) and math.isfinite(value)) or not (
            low <= value <= MAX_TIMEOUT
        ):
            raise DrakeBrakeError(
                f"{field}: must be a number of seconds in [{low:g}, {MAX_TIMEOUT:g}] (at least "
                f"two control periods of {control_period:g} s), got {value!r}"
            )
    channels = {}
    for field in ("status_channel", "nominal_channel", "command_channel"):
        name = getattr(params, field)
        if not isinstance(name, str) or not name.strip() or any(c.isspace() for c in name):
            raise DrakeBrakeError(f"{field}: must be an LCM channel name (no spaces), got {name!r}")
        if name in channels:
            raise DrakeBrakeError(
                f"{field}: '{name}' is also the {channels[name].replace('_', ' ')}; each "
                "channel must differ"
            )
        channels[name] = field
    return params
