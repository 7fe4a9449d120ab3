"""Braking-trajectory predictors (thesis ch. 4), built by name with make_predictor."""

from __future__ import annotations

from drake_brake.braking import BrakingLaw
from drake_brake.errors import DrakeBrakeError
from drake_brake.prediction.base import Prediction, Predictor
from drake_brake.prediction.constant_inertia import ConstantInertiaPredictor
from drake_brake.prediction.exact import ExactPredictor
from drake_brake.prediction.varying_inertia import VaryingInertiaPredictor, check_step
from drake_brake.robot import Robot

PREDICTORS = ("constant_inertia", "varying_inertia", "exact")


def make_predictor(name: str, *, robot: Robot, law: BrakingLaw, step: float = 0.01) -> Predictor:
    """The predictor called `name` (one of PREDICTORS) for `law` on `robot`, built once.

    `step` is the varying-inertia update interval Δ, s, > 0 (the others ignore it).
    """
    if name not in PREDICTORS:
        raise DrakeBrakeError(f"predictor: unknown '{name}'; allowed: {', '.join(PREDICTORS)}")
    step = check_step(step)
    if name == "constant_inertia":
        return ConstantInertiaPredictor(robot=robot, law=law)
    if name == "varying_inertia":
        return VaryingInertiaPredictor(robot=robot, law=law, step=step)
    return ExactPredictor(robot=robot, law=law)


__all__ = ["PREDICTORS", "ConstantInertiaPredictor", "Prediction", "Predictor", "make_predictor"]
