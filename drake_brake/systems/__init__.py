"""LeafSystems: thin wrappers over the braking laws and predictors."""

from drake_brake.systems.actuation_delay import ActuationDelay
from drake_brake.systems.brake_request import BrakeRequest
from drake_brake.systems.braking_controller import BrakingController
from drake_brake.systems.joint_friction import JointFriction
from drake_brake.systems.measured_state import MeasuredState
from drake_brake.systems.nominal_controller import NominalController
from drake_brake.systems.prediction_visualizer import PredictionVisualizer
from drake_brake.systems.predictor import BrakingTrajectoryPredictor, PredictionResult
from drake_brake.systems.state_estimator import StateEstimator
from drake_brake.systems.torque_switch import TorqueSwitch

__all__ = [
    "ActuationDelay",
    "BrakeRequest",
    "MeasuredState",
    "StateEstimator",
    "BrakingController",
    "JointFriction",
    "NominalController",
    "BrakingTrajectoryPredictor",
    "PredictionResult",
    "PredictionVisualizer",
    "TorqueSwitch",
]
