"""Braking-trajectory predictors (thesis ch. 4), built by name with make_predictor."""

from __future__ import annotations

from drake_brake.braking import BrakingLaw
from drake_brake.errors import DrakeBrakeError
from drake_brake.prediction.base import (
    PREDICTOR_CLASSES,
    Prediction,
    Predictor,
    register_predictor,
    supporting,
)
from drake_brake.prediction.constant_inertia import ConstantInertiaPredictor
from drake_brake.prediction.exact import ExactPredictor
from drake_brake.prediction.varying_inertia import VaryingInertiaPredictor, check_step
from drake_brake.robot import Robot

for _cls in (ConstantInertiaPredictor, VaryingInertiaPredictor, ExactPredictor):
    register_predictor(_cls)
PREDICTORS = tuple(PREDICTOR_CLASSES)  # the shipped ones


def make_predictor(
    name: str, *, robot: Robot, law: BrakingLaw, step: float = 0.01, compiled: bool = False
) -> Predictor:
    """The predictor called `name` (one of PREDICTORS) for `law` on `robot`, built once.

    `step` is the varying-inertia update interval Δ, s, > 0 (the others ignore it). A predictor
    that cannot propagate the law (Predictor.supports) raises DrakeBrakeError naming both.
    """
    if name not in PREDICTOR_CLASSES:
        raise DrakeBrakeError(
            f"predictor: unknown '{name}'; allowed: {', '.join(PREDICTOR_CLASSES)}"
        )
    step = check_step(step)
    cls = PREDICTOR_CLASSES[name]
    options = {"step": step} if cls.takes_step else {}
    if cls.compiles:
        options["compiled"] = compiled
    return cls(robot=robot, law=law, **options)


__all__ = [
    "PREDICTORS",
    "PREDICTOR_CLASSES",
    "ConstantInertiaPredictor",
    "ExactPredictor",
    "Prediction",
    "Predictor",
    "VaryingInertiaPredictor",
    "make_predictor",
    "register_predictor",
    "supporting",
]
