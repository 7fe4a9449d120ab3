"""drake_brake: stop a robot arm short of what is in its way, by braking-trajectory prediction.

from drake_brake import SafetyLayer     # the safety layer, a Diagram with ports
"""

from drake_brake.errors import DrakeBrakeError

__all__ = ["DrakeBrakeError", "SafetyLayer"]
__version__ = "0.1.0"


def __getattr__(name: str):
    # Imported on first use: `import drake_brake` (every command's start) stays light.
    if name == "SafetyLayer":
        from drake_brake.layer import SafetyLayer

        return SafetyLayer
    raise AttributeError(f"module 'drake_brake' has no attribute {name!r}")
