"""What every braking-trajectory predictor returns, and the interface they share."""

from __future__ import annotations

import abc
import dataclasses

import numpy as np

from drake_brake.braking import BrakingLaw
from drake_brake.errors import DrakeBrakeError
from drake_brake.robot import Robot


@dataclasses.dataclass(frozen=True)
class Prediction:
    """A predicted braking trajectory from the current state, braking starting now.

    Row 0 is the current state; the last row is the predicted rest state.
    """

    t: np.ndarray  # (N,) s since braking starts, t[0] = 0
    q: np.ndarray  # (N, n) rad
    v: np.ndarray  # (N, n) rad/s
    stop_time: float  # s, predicted time to rest
    ee: np.ndarray  # (N, 3) m, p_WE: end-effector path in world

    @property
    def final_ee(self) -> np.ndarray:
        return self.ee[-1]


class Predictor(abc.ABC):
    """Predicts where the arm goes if it brakes now with `law`. Built once, called every tick:
    implementations keep their plant contexts and buffers, and parse nothing in `predict`."""

    name: str = ""

    def __init__(self, *, robot: Robot, law: BrakingLaw):
        if law is not None and law.n != robot.n:
            raise DrakeBrakeError(f"prediction: law has {law.n} joints, robot {robot.n}")
        self.robot = robot
        self.law = law

    @abc.abstractmethod
    def predict(self, q: np.ndarray, v: np.ndarray) -> Prediction:
        """The braking trajectory from (q, v); raises DrakeBrakeError on a bad state."""
