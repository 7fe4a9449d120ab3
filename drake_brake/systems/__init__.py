"""LeafSystems: thin wrappers over the braking laws and predictors."""

from drake_brake.systems.braking_controller import BrakingController

__all__ = ["BrakingController"]
