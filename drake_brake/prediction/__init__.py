"""Braking-trajectory predictors (thesis ch. 4), built by name with make_predictor."""

from __future__ import annotations

from drake_brake.braking import BrakingLaw, Propagation
from drake_brake.errors import DrakeBrakeError
from drake_brake.prediction.base import Prediction, Predictor
from drake_brake.prediction.constant_inertia import ConstantInertiaPredictor
from drake_brake.prediction.exact import ExactPredictor
from drake_brake.prediction.varying_inertia import VaryingInertiaPredictor, check_step
from drake_brake.robot import Robot

# name -> class; every class takes (robot=, law=), and those with takes_step also `step`.
PREDICTOR_CLASSES: dict[str, type[Predictor]] = {
    cls.name: cls for cls in (ConstantInertiaPredictor, VaryingInertiaPredictor, ExactPredictor)
}
PREDICTORS = tuple(PREDICTOR_CLASSES)


def supporting(propagation: Propagation) -> tuple[str, ...]:
    """The names of the predictors that can propagate laws of this kind."""
    return tuple(name for name, cls in PREDICTOR_CLASSES.items() if propagation in cls.supports)


def make_predictor(name: str, *, robot: Robot, law: BrakingLaw, step: float = 0.01) -> Predictor:
    """The predictor called `name` (one of PREDICTORS) for `law` on `robot`, built once.

    `step` is the varying-inertia update interval Δ, s, > 0 (the others ignore it). A predictor
    that cannot propagate the law (Predictor.supports) raises DrakeBrakeError naming both.
    """
    if name not in PREDICTOR_CLASSES:
        raise DrakeBrakeError(f"predictor: unknown '{name}'; allowed: {', '.join(PREDICTORS)}")
    step = check_step(step)
    cls = PREDICTOR_CLASSES[name]
    if cls.takes_step:
        return cls(robot=robot, law=law, step=step)
    return cls(robot=robot, law=law)


__all__ = [
    "PREDICTORS",
    "PREDICTOR_CLASSES",
    "ConstantInertiaPredictor",
    "ExactPredictor",
    "Prediction",
    "Predictor",
    "VaryingInertiaPredictor",
    "make_predictor",
    "supporting",
]
