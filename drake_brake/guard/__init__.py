"""The guard: the SafetyLayer as a process between a controller and an iiwa driver on LCM
(guard.py), its reading of the messages (message_monitor.py), its command (command_publisher.py),
its parameters (params.py) and the replay of a recorded log through it (replay.py)."""

from drake_brake.guard.guard import Guard
from drake_brake.guard.params import GuardParams, validate_guard_params

__all__ = ["Guard", "GuardParams", "validate_guard_params"]
