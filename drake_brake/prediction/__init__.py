"""Braking-trajectory predictors (thesis ch. 4)."""

from drake_brake.prediction.base import Prediction, Predictor

__all__ = ["Prediction", "Predictor"]
