"""drake_brake: stop a robot arm short of what is in its way, by braking-trajectory prediction."""

from drake_brake.errors import DrakeBrakeError

__all__ = ["DrakeBrakeError"]
__version__ = "0.1.0"
