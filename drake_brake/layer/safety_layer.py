"""SafetyLayer: the safety layer as one Diagram, placed between a controller and a robot.

    state ──────────────> StateEstimator ─┬─> BrakingController ──> TorqueSwitch.braking_actuation
    (measured [q; q̇])      ^ command      └─> BrakingTrajectoryPredictor ─> BrakingTrigger ─> fired
    actuation_nominal ─────┼──────────────────────────────────────────> TorqueSwitch.nominal
                           └──────────────────────────────────────────── TorqueSwitch ─> actuation

The estimator compensates the latency the layer is told of (from the command it sent) and, with
noise declared, filters the measurement; the braking controller and the predictor share one law
and read the estimate; the trigger decides on the prediction of the same tick (docs/concepts.md);
the switch sends the nominal torque until the trigger fires, the braking torque from then on.
It is built from a robot model and a scene (model.SafetyModel) and the safety parameters of a
scenario, not from the simulated plant: the same layer runs in front of a simulated arm or a
real one.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from drake_brake.clock import Clock, system_clock
from drake_brake.layer.estimation import make_state_estimator, state_error
from drake_brake.layer.parts import (
    PredictorFactory,
    braking_law,
    check_declared_weight,
    check_something_to_brake_for,
    make_braking_controller,
    make_momentum_observer,
    make_predictor_for,
    make_trigger,
    payload_range,
)
from drake_brake.model import SafetyModel, make_model, payload_range_plants
from drake_brake.scenario import Scenario, validate_scenario
from drake_brake.systems import BrakeRequest, BrakingTrajectoryPredictor, TorqueSwitch


class SafetyLayer(Diagram):
    """Brakes the arm when its predicted stop would come closer than ε to an obstacle.

    .. pydrake_system::

        name: SafetyLayer
        input_ports:
        - state
        - actuation_nominal
        - brake (with brake_input)
        output_ports:
        - actuation
        - fired
        - holding
        - predicted_distance
        - prediction
        - compute_time
        - estimated_state
        - residual (with detection.enabled)
        - residual_threshold (with detection.enabled)
        - contact (with detection.enabled)
        - braking (with brake_input)

    ``state`` is the arm's measured [q; q̇] (2n), ``actuation_nominal`` the controller's torque
    (n, N·m); ``actuation`` is the torque to send. ``fired`` (1 once the trigger fired: it
    latches), ``holding`` (1 once the braking controller holds the arm at rest; always 0
    without hold.enabled), ``predicted_distance`` (d̂, m; NaN where it cannot be computed),
    ``prediction`` (the BrakingTrajectoryPredictor's PredictionResult, for visualisers),
    ``compute_time`` (the prediction's wall time, s) and ``estimated_state`` (the state the
    layer predicts from) are what it decided on. Every part runs every ``control_period``.

    ``model`` is the layer's robot and scene (model.make_model(scenario) when not given);
    ``predictor_factory(robot, law)`` replaces the scenario's predictor; ``corners`` the arms
    at the corners of the declared ranges if already built; ``clock`` times the ticks (its
    wall time against the deadline); ``end_effector``: whether predictions carry their
    end-effector path (a forward kinematics a row; the Meshcat drawing computes its own).

    ``brake_input``: the layer also has a ``brake`` input (1, or NaN: brake now), for a caller
    that detects a fault of its own (a lost or broken measurement); it brakes as the trigger's
    firing does (the switch, the hold), and ``braking`` is 1 while either asks. The caller
    latches its own request: the layer reads it afresh every tick.
    """

    def __init__(
        self,
        *,
        scenario: Scenario,
        model: SafetyModel | None = None,
        predictor_factory: PredictorFactory | None = None,
        corners: Sequence[MultibodyPlant] | None = None,
        clock: Clock = system_clock,
        end_effector: bool = False,
        brake_input: bool = False,
    ):
        super().__init__()
        validate_scenario(scenario)
        self.scenario = scenario
        self.model = model = model if model is not None else make_model(scenario)
        check_something_to_brake_for(model)
        robot = model.robot
        self.corners = list(
            corners if corners is not None else payload_range_plants(scenario) or []
        )
        self.law = law = braking_law(scenario, robot)
        # The declared world's weight at the motion's poses, checked (and warned) when built.
        self.gravity = check_declared_weight(scenario, robot, law, self.corners)
        builder = DiagramBuilder()
        self.braking = builder.AddNamedSystem(
            "braking_controller", make_braking_controller(scenario, robot, law, self.corners)
        )
        prediction = payload_range(
            scenario, make_predictor_for(scenario, robot, law, predictor_factory), self.corners
        )
        self.predictor = builder.AddNamedSystem(
            "predictor",
            BrakingTrajectoryPredictor(
                predictor=prediction,
                period=scenario.control_period,
                end_effector=end_effector,
                clock=clock,
            ),
        )
        self.switch = builder.AddNamedSystem("torque_switch", TorqueSwitch(n=robot.n))
        self.request = (
            builder.AddNamedSystem("brake_request", BrakeRequest()) if brake_input else None
        )
        self._add_observers(builder, clock)
        self._connect(builder)
        self._export(builder)
        builder.BuildInto(self)
        self.set_name("safety_layer")

    def _add_observers(self, builder: DiagramBuilder, clock: Clock) -> None:
        """The parts that watch the arm: the state estimator, the trigger (on the estimate's
        error) and, with detection.enabled, the collision detector."""
        scenario, model = self.scenario, self.model
        self.estimator = builder.AddNamedSystem(
            "state_estimator", make_state_estimator(scenario, model.robot, self.corners)
        )
        self.trigger = builder.AddNamedSystem(
            "trigger",
            make_trigger(
                scenario, model.clearance, state_error(scenario, self.estimator),
                moving=model.moving, clock=clock,
            ),
        )  # fmt: skip
        self.detector = None
        if scenario.detection.enabled:
            self.detector = builder.AddNamedSystem(
                "momentum_observer", make_momentum_observer(scenario, model.robot, self.corners)
            )

    def _connect(self, builder: DiagramBuilder) -> None:
        braking, predictor, trigger, switch = (
            self.braking,
            self.predictor,
            self.trigger,
            self.switch,
        )
        estimated = self.estimator.GetOutputPort("estimated_state")
        builder.Connect(switch.GetOutputPort("actuation"), self.estimator.GetInputPort("command"))
        builder.Connect(estimated, braking.GetInputPort("state"))
        builder.Connect(estimated, predictor.GetInputPort("state"))
        builder.Connect(predictor.GetOutputPort("prediction"), trigger.GetInputPort("prediction"))
        builder.Connect(
            braking.GetOutputPort("actuation"), switch.GetInputPort("braking_actuation")
        )
        fired = trigger.GetOutputPort("fired")
        if not self.scenario.predictor.after_trigger:
            # The trigger's own latch: on a caller's request the predictor goes on, and
            # `fired` stays the trigger's decision (a first prediction is always made).
            builder.Connect(fired, predictor.GetInputPort("fired"))
        if self.request is not None:  # the trigger's decision or the caller's
            builder.Connect(fired, self.request.GetInputPort("fired"))
            fired = self.request.GetOutputPort("braking")
        builder.Connect(fired, switch.GetInputPort("fired"))
        if self.scenario.hold.enabled:
            builder.Connect(fired, braking.GetInputPort("fired"))

    def _export(self, builder: DiagramBuilder) -> None:
        builder.ExportInput(self.estimator.GetInputPort("measured_state"), "state")
        builder.ExportInput(self.switch.GetInputPort("nominal_actuation"), "actuation_nominal")
        builder.ExportOutput(self.switch.GetOutputPort("actuation"), "actuation")
        builder.ExportOutput(self.trigger.GetOutputPort("fired"), "fired")
        if self.scenario.hold.enabled:
            holding = self.braking.GetOutputPort("holding")
        else:  # no hold: never holding
            holding = builder.AddNamedSystem("no_hold", ConstantVectorSource([0.0]))
            holding = holding.get_output_port()
        builder.ExportOutput(holding, "holding")
        builder.ExportOutput(self.trigger.GetOutputPort("predicted_distance"), "predicted_distance")
        builder.ExportOutput(self.predictor.GetOutputPort("prediction"), "prediction")
        builder.ExportOutput(self.predictor.GetOutputPort("compute_time"), "compute_time")
        builder.ExportOutput(self.estimator.GetOutputPort("estimated_state"), "estimated_state")
        if self.detector is not None:
            builder.ConnectInput("state", self.detector.GetInputPort("state"))
            builder.Connect(
                self.switch.GetOutputPort("actuation"), self.detector.GetInputPort("actuation")
            )
            builder.ExportOutput(self.detector.GetOutputPort("residual"), "residual")
            builder.ExportOutput(self.detector.GetOutputPort("threshold"), "residual_threshold")
            builder.ExportOutput(self.detector.GetOutputPort("contact"), "contact")
        if self.request is not None:
            builder.ExportInput(self.request.GetInputPort("brake"), "brake")
            builder.ExportOutput(self.request.GetOutputPort("braking"), "braking")

    def warm_up(self) -> None:
        """Predicts and bounds once from the arm at rest at motion.initial, outside any Context,
        so that no one-time cost (a first query, a kernel's first call) falls in the first
        tick; on a robot this happens before the arm is enabled."""
        n = self.model.robot.n
        q0 = np.asarray(self.scenario.motion.initial, dtype=float)
        result = self.predictor.predict(np.concatenate([q0, np.zeros(n)]))
        if result.prediction is not None:
            self.trigger.warm_up(result.prediction)
