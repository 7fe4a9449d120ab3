"""The integrated diagram (thesis fig 5.1), built by one factory from a Scenario: the simulated
arm (truth_world.py), the nominal controller, and the SafetyLayer (layer/) between them.

    plant.state ─> MeasuredState ─┬─> NominalController ─> SafetyLayer.actuation_nominal
                                  └─────────────────────> SafetyLayer.state
    plant.actuation <─ ActuationDelay <─ SafetyLayer.actuation

MeasuredState (scenario.sensing) and ActuationDelay (scenario.actuation) are the world between
the arm and the controllers. The SafetyLayer is built from the safety layer's own model of the
arm and the scene (model.py), not from the simulated plant, and is connected as any user's
diagram would connect it: through its exported ports.
"""

from __future__ import annotations

import dataclasses

from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, SceneGraph
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, VectorLogSink

from drake_brake.clock import Clock, system_clock
from drake_brake.distance import Clearance
from drake_brake.layer import SafetyLayer
from drake_brake.layer.parts import PredictorFactory
from drake_brake.model import SafetyModel, make_model
from drake_brake.robot import Robot
from drake_brake.scenario import Scenario, validate_scenario
from drake_brake.systems import (
    ActuationDelay,
    JointFriction,
    MeasuredState,
    NominalController,
    PredictionVisualizer,
)
from drake_brake.truth_world import add_actuation, add_sensing, add_truth, io_is_perfect
from drake_brake.warnings import announce, at_build


@dataclasses.dataclass
class Handles:
    """The parts of the built diagram a runner or a test needs."""

    plant: MultibodyPlant  # the simulated arm (the truth)
    scene_graph: SceneGraph
    model: SafetyModel
    nominal: NominalController
    layer: SafetyLayer | None  # None when braking is disabled
    loggers: dict[str, VectorLogSink]
    visualizer: MeshcatVisualizer | None
    # The predicted stop drawn in Meshcat (None without Meshcat, braking, or visualization.ghost
    # and .shell).
    prediction_visualizer: PredictionVisualizer | None = None
    # Between the plant and the controllers (None when built with bypass_io).
    measured_state: MeasuredState | None = None
    actuation_delay: ActuationDelay | None = None
    friction: JointFriction | None = None  # the truth's joint friction (None: none)

    @property
    def robot(self) -> Robot:
        return self.model.robot

    @property
    def clearance(self) -> Clearance:
        return self.model.clearance

    def _part(self, name: str):
        return getattr(self.layer, name) if self.layer is not None else None

    law = property(lambda self: self._part("law"))
    braking = property(lambda self: self._part("braking"))
    predictor = property(lambda self: self._part("predictor"))
    trigger = property(lambda self: self._part("trigger"))
    switch = property(lambda self: self._part("switch"))
    estimator = property(lambda self: self._part("estimator"))
    gravity = property(lambda self: self._part("gravity"))

    @property
    def corners(self) -> list[MultibodyPlant]:
        return self.layer.corners if self.layer is not None else []


def add_nominal_controller(
    builder: DiagramBuilder, scenario: Scenario, robot: Robot
) -> NominalController:
    motion = scenario.motion
    nominal = builder.AddSystem(
        NominalController(
            plant=robot.plant,
            initial=motion.initial,
            waypoints=motion.waypoints,
            durations=motion.durations,
            control_period=scenario.control_period,
            frequency=motion.frequency,
            damping_ratio=motion.damping_ratio,
        )
    )
    nominal.set_name("nominal_controller")
    return nominal


def add_to_builder(
    builder: DiagramBuilder,
    scenario: Scenario,
    *,
    meshcat: Meshcat | None = None,
    predictor_factory: PredictorFactory | None = None,
    bypass_io: bool | None = None,
    clock: Clock = system_clock,
) -> Handles:
    """Adds the whole closed loop for `scenario` to `builder` (Meshcat only when given one), for
    a caller who adds systems of their own before building. `predictor_factory(robot, law)`
    replaces the scenario's predictor with one of the caller's. `bypass_io`: True leaves out
    MeasuredState and ActuationDelay (perfect sensing and actuation only); None (default)
    leaves them out where they do nothing (the same run to the digit, without their Python
    calls at every integrator stage); False keeps them (the reference). `clock` times the
    safety layer's ticks."""
    validate_scenario(scenario)
    if bypass_io is None:
        bypass_io = io_is_perfect(scenario)
    period, model = scenario.control_period, make_model(scenario)
    world, friction = add_truth(builder, scenario, model)
    plant = world.plant
    nominal = add_nominal_controller(builder, scenario, model.robot)
    state = plant.get_state_output_port()
    loggers = {"state": LogVectorOutput(state, builder, publish_period=period)}  # the truth
    measured_state, state = add_sensing(builder, scenario, model.robot, state, bypass=bypass_io)
    builder.Connect(state, nominal.GetInputPort("state"))
    actuation, layer = nominal.GetOutputPort("actuation"), None
    if scenario.braking_enabled:
        layer = builder.AddSystem(
            SafetyLayer(
                scenario=scenario, model=model, predictor_factory=predictor_factory, clock=clock
            )
        )
        builder.Connect(state, layer.GetInputPort("state"))
        builder.Connect(actuation, layer.GetInputPort("actuation_nominal"))
        actuation = layer.GetOutputPort("actuation")
        loggers.update(_safety_loggers(builder, scenario, layer))
    actuation_delay, actuation = add_actuation(builder, scenario, model.robot, actuation, bypass_io)
    builder.Connect(actuation, plant.get_actuation_input_port())
    # The torque at the motors (with an actuation delay, the command of L ticks before).
    loggers["actuation"] = LogVectorOutput(actuation, builder, publish_period=period)
    visualizer, prediction_visualizer = _add_meshcat(
        builder, scenario, world.scene_graph, model, meshcat, layer
    )
    return Handles(
        plant=plant,
        scene_graph=world.scene_graph,
        model=model,
        nominal=nominal,
        layer=layer,
        loggers=loggers,
        visualizer=visualizer,
        measured_state=measured_state,
        actuation_delay=actuation_delay,
        friction=friction,
        prediction_visualizer=prediction_visualizer,
    )


def _safety_loggers(builder, scenario, layer: SafetyLayer) -> dict[str, VectorLogSink]:
    period = scenario.control_period
    names = ["predicted_distance", "fired", "compute_time"]
    if scenario.hold.enabled:
        names.append("holding")
    if layer.detector is not None:
        names += ["residual", "residual_threshold"]
    return {name: LogVectorOutput(layer.GetOutputPort(name), builder, period) for name in names}


def _add_meshcat(builder, scenario, scene_graph, model, meshcat, layer):
    """(the arm's MeshcatVisualizer, the PredictionVisualizer) when given a Meshcat; each None
    when not drawn (the prediction only with braking)."""
    if meshcat is None:
        return None, None
    params = MeshcatVisualizerParams(publish_period=scenario.visualization.publish_period)
    visualizer = MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, params)
    if layer is None:
        return visualizer, None
    return visualizer, add_prediction_visualizer(builder, scenario, model, meshcat, layer)


def add_prediction_visualizer(
    builder: DiagramBuilder,
    scenario: Scenario,
    model: SafetyModel,
    meshcat: Meshcat,
    layer: SafetyLayer,
) -> PredictionVisualizer | None:
    """The drawing of the safety layer's prediction and decision (scenario.visualization.ghost,
    .shell), or None when neither is asked for."""
    view = scenario.visualization
    if not (view.ghost or view.shell):
        return None
    system = builder.AddNamedSystem(
        "prediction_visualizer",
        PredictionVisualizer(
            meshcat=meshcat,
            robot=model.robot,
            clearance=model.clearance,
            threshold=scenario.threshold,
            period=view.ghost_period,
            ghost=view.ghost,
            shell=view.shell,
        ),
    )
    builder.Connect(layer.GetOutputPort("prediction"), system.GetInputPort("prediction"))
    builder.Connect(layer.GetOutputPort("fired"), system.GetInputPort("fired"))
    return system


def make_diagram(
    scenario: Scenario,
    *,
    meshcat: Meshcat | None = None,
    predictor_factory: PredictorFactory | None = None,
    bypass_io: bool | None = None,
    clock: Clock = system_clock,
) -> tuple[Diagram, Handles]:
    """Builds the whole closed loop for `scenario`; Meshcat only when given one (`bypass_io`,
    `clock`: see add_to_builder). Logs what the scenario alone shows it does not vouch for (a
    baseline pairing, an experimental hold: warnings.at_build)."""
    announce(at_build(scenario))
    builder = DiagramBuilder()
    handles = add_to_builder(
        builder,
        scenario,
        meshcat=meshcat,
        predictor_factory=predictor_factory,
        bypass_io=bypass_io,
        clock=clock,
    )
    diagram = builder.Build()
    diagram.set_name(f"drake_brake_{scenario.name}")
    return diagram, handles
