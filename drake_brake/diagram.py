"""The integrated diagram (thesis fig 5.1), built by one factory from a Scenario.

    plant.state ─┬─> NominalController ───────────> TorqueSwitch.nominal_actuation ─┐
                 ├─> BrakingController ───────────> TorqueSwitch.braking_actuation  │
                 └─> BrakingTrajectoryPredictor ──> BrakingTrigger.prediction       │
                                    BrakingTrigger.fired ─> TorqueSwitch.fired      │
    plant.actuation <───────────────────────────────────────── TorqueSwitch.actuation┘

Two worlds come from one builder (scene/world.py). The simulated one is what the arm moves in:
a continuous plant (the runner integrates it with error control), robot–obstacle contact
filtered so that an unguarded run shows how deep the arm would go. The other is the safety
layer's own model of the arm and the scene (`SafetyModel`): its robot is the one the controllers,
the braking law and the predictor compute with, and its SceneGraph is where the trigger's
Clearance measures signed distances. The robot model, the law and the predictor are built once
here and handed to the systems.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, SceneGraph
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import Diagram, DiagramBuilder, OutputPort
from pydrake.systems.primitives import LogVectorOutput, VectorLogSink

from drake_brake.braking import BrakingLaw, make_law
from drake_brake.errors import DrakeBrakeError
from drake_brake.prediction import Predictor, make_predictor
from drake_brake.robot import Robot, load_defaults
from drake_brake.scenario import Scenario
from drake_brake.scene import Clearance, add_world
from drake_brake.systems import (
    BrakingController,
    BrakingTrajectoryPredictor,
    BrakingTrigger,
    JointFriction,
    NominalController,
    TorqueSwitch,
)
from drake_brake.truth import model_hook, truth_hook

PredictorFactory = Callable[[Robot, BrakingLaw], Predictor]


@dataclasses.dataclass
class SafetyModel:
    """What the safety layer knows: the robot model and the scene, in a diagram of its own."""

    robot: Robot  # on the model's plant (its own FK context)
    clearance: Clearance  # signed distances robot–obstacles, on the model's SceneGraph
    diagram: Diagram  # owns the model's plant and SceneGraph


@dataclasses.dataclass
class Handles:
    """The parts of the built diagram a runner or a test needs."""

    plant: MultibodyPlant  # the simulated arm (the truth)
    scene_graph: SceneGraph
    model: SafetyModel
    nominal: NominalController
    law: BrakingLaw | None  # None (and the next four) when braking is disabled
    braking: BrakingController | None
    predictor: BrakingTrajectoryPredictor | None
    trigger: BrakingTrigger | None
    switch: TorqueSwitch | None
    loggers: dict[str, VectorLogSink]
    visualizer: MeshcatVisualizer | None
    friction: JointFriction | None = None  # the truth's joint friction (None: none)

    @property
    def robot(self) -> Robot:
        return self.model.robot

    @property
    def clearance(self) -> Clearance:
        return self.model.clearance


def _add_world(builder: DiagramBuilder, scenario: Scenario, *, robot_pushed: bool):
    """The simulated world (robot_pushed=False) is the truth: scenario.truth's payload and mass
    scale; the safety model (True) carries the payload it is told of (truth.py)."""
    return add_world(
        builder,
        model=scenario.robot.model,
        base_frame=scenario.robot.base_frame,
        obstacles=scenario.scene.obstacles,
        directives=scenario.scene.directives,
        robot_pushed=robot_pushed,
        before_finalize=model_hook(scenario) if robot_pushed else truth_hook(scenario),
    )


def add_joint_friction(
    builder: DiagramBuilder, scenario: Scenario, plant: MultibodyPlant
) -> JointFriction | None:
    """The truth's joint friction on the simulated plant (None when truth.friction gives none)."""
    friction = scenario.truth.friction
    if not (friction.coulomb or friction.viscous):
        return None
    system = builder.AddNamedSystem(
        "joint_friction",
        JointFriction(
            n=plant.num_velocities(),
            coulomb=friction.coulomb,
            viscous=friction.viscous,
            smoothing=friction.smoothing,
        ),
    )
    builder.Connect(plant.get_state_output_port(), system.GetInputPort("state"))
    builder.Connect(
        system.GetOutputPort("generalized_force"), plant.get_applied_generalized_force_input_port()
    )
    return system


def make_model(scenario: Scenario) -> SafetyModel:
    """The safety layer's model of the scenario's robot and obstacles (parsed once), with the
    payload it is told of: the midpoint of known.payload_mass (truth.known_payload)."""
    builder = DiagramBuilder()
    world = _add_world(builder, scenario, robot_pushed=True)
    diagram = builder.Build()
    robot = Robot(
        world.plant,
        world.robot_instance,
        ee_frame=scenario.robot.ee_frame,
        defaults=load_defaults(scenario.robot.model),
    )
    clearance = Clearance(
        diagram=diagram,
        plant=world.plant,
        scene_graph=world.scene_graph,
        robot_instance=world.robot_instance,
        bodies=scenario.robot.monitored_bodies or None,
    )
    return SafetyModel(robot=robot, clearance=clearance, diagram=diagram)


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


def add_safety_layer(
    builder: DiagramBuilder,
    scenario: Scenario,
    model: SafetyModel,
    state: OutputPort,
    nominal_actuation: OutputPort,
    *,
    predictor_factory: PredictorFactory | None = None,
) -> tuple[BrakingLaw, BrakingController, BrakingTrajectoryPredictor, BrakingTrigger, TorqueSwitch]:
    """The braking controller, predictor, trigger and switch, wired between `state` and the
    switch's `actuation` output (connect that to the plant). The law is built once and shared by
    the controller and the predictor."""
    robot, period = model.robot, scenario.control_period
    if not model.clearance.pairs:
        raise DrakeBrakeError(
            "scene: nothing to brake for: no obstacle geometry (scene.obstacles and "
            "scene.directives are empty), or robot.monitored_bodies have no collision geometry; "
            "set braking_enabled: false to run the motion alone"
        )
    law = make_law(
        scenario.braking,
        effort_limit=robot.limits.effort,
        control_period=period,
        default_damping=robot.defaults.damping or None,
    )
    hold = scenario.hold
    braking = builder.AddNamedSystem(
        "braking_controller",
        BrakingController(
            plant=robot.plant,
            law=law,
            rest_velocity=scenario.rest_velocity if hold.enabled else None,
            hold_frequency=hold.frequency,
            hold_damping_ratio=hold.damping_ratio,
        ),
    )
    if predictor_factory is not None:
        prediction = predictor_factory(robot, law)
    else:
        prediction = make_predictor(
            scenario.predictor.name, robot=robot, law=law, step=scenario.predictor.step
        )
    predictor = builder.AddNamedSystem(
        "predictor", BrakingTrajectoryPredictor(predictor=prediction, period=period)
    )
    trigger = builder.AddNamedSystem(
        "trigger",
        BrakingTrigger(clearance=model.clearance, threshold=scenario.threshold, period=period),
    )
    switch = builder.AddNamedSystem("torque_switch", TorqueSwitch(n=robot.n))
    builder.Connect(state, braking.GetInputPort("state"))
    builder.Connect(state, predictor.GetInputPort("state"))
    builder.Connect(predictor.GetOutputPort("prediction"), trigger.GetInputPort("prediction"))
    builder.Connect(nominal_actuation, switch.GetInputPort("nominal_actuation"))
    builder.Connect(braking.GetOutputPort("actuation"), switch.GetInputPort("braking_actuation"))
    builder.Connect(trigger.GetOutputPort("fired"), switch.GetInputPort("fired"))
    if hold.enabled:
        builder.Connect(trigger.GetOutputPort("fired"), braking.GetInputPort("fired"))
    return law, braking, predictor, trigger, switch


def add_to_builder(
    builder: DiagramBuilder,
    scenario: Scenario,
    *,
    meshcat: Meshcat | None = None,
    predictor_factory: PredictorFactory | None = None,
) -> Handles:
    """Adds the whole closed loop for `scenario` to `builder` (Meshcat only when given one), for
    a caller who adds systems of their own before building. `predictor_factory(robot, law)`
    replaces the scenario's predictor with one of the caller's."""
    scenario.validate()
    period = scenario.control_period
    model = make_model(scenario)
    world = _add_world(builder, scenario, robot_pushed=False)
    plant = world.plant
    friction = add_joint_friction(builder, scenario, plant)
    nominal = add_nominal_controller(builder, scenario, model.robot)
    state = plant.get_state_output_port()
    builder.Connect(state, nominal.GetInputPort("state"))
    loggers = {"state": LogVectorOutput(state, builder, publish_period=period)}
    law = braking = predictor = trigger = switch = None
    actuation = nominal.GetOutputPort("actuation")
    if scenario.braking_enabled:
        law, braking, predictor, trigger, switch = add_safety_layer(
            builder, scenario, model, state, actuation, predictor_factory=predictor_factory
        )
        actuation = switch.GetOutputPort("actuation")
        for name in ("predicted_distance", "fired"):
            loggers[name] = LogVectorOutput(trigger.GetOutputPort(name), builder, period)
        loggers["compute_time"] = LogVectorOutput(
            predictor.GetOutputPort("compute_time"), builder, period
        )
    builder.Connect(actuation, plant.get_actuation_input_port())
    loggers["actuation"] = LogVectorOutput(actuation, builder, publish_period=period)
    visualizer = None
    if meshcat is not None:
        params = MeshcatVisualizerParams(publish_period=scenario.visualization.publish_period)
        visualizer = MeshcatVisualizer.AddToBuilder(builder, world.scene_graph, meshcat, params)
    return Handles(
        plant=plant,
        scene_graph=world.scene_graph,
        model=model,
        nominal=nominal,
        law=law,
        braking=braking,
        predictor=predictor,
        trigger=trigger,
        switch=switch,
        loggers=loggers,
        visualizer=visualizer,
        friction=friction,
    )


def make_diagram(
    scenario: Scenario,
    *,
    meshcat: Meshcat | None = None,
    predictor_factory: PredictorFactory | None = None,
) -> tuple[Diagram, Handles]:
    """Builds the whole closed loop for `scenario`; Meshcat only when given one."""
    builder = DiagramBuilder()
    handles = add_to_builder(
        builder, scenario, meshcat=meshcat, predictor_factory=predictor_factory
    )
    diagram = builder.Build()
    diagram.set_name(f"drake_brake_{scenario.name}")
    return diagram, handles
