"""The safety layer as a component: SafetyLayer, a Diagram with exported ports (safety_layer.py),
built from a robot model and a scene and a scenario's safety parameters (parts.py,
estimation.py)."""

from drake_brake.layer.safety_layer import SafetyLayer

__all__ = ["SafetyLayer"]
