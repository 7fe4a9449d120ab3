"""The integrated diagram (thesis fig 5.1), built by one factory from a Scenario.

    plant.state ─┬─> NominalController ───────────> TorqueSwitch.nominal_actuation ─┐
                 ├─> BrakingController ───────────> TorqueSwitch.braking_actuation  │
                 └─> BrakingTrajectoryPredictor ──> BrakingTrigger.prediction       │
    scene_graph.query ──────────────────────────> BrakingTrigger.query_object      │
                                    BrakingTrigger.fired ─> TorqueSwitch.fired      │
    plant.actuation <───────────────────────────────────────── TorqueSwitch.actuation┘

The plant is continuous (time_step 0; the runner integrates it with error-controlled RK3): a
discrete plant at 1 ms is only accurate to a millimetre or two, too coarse to judge a stop 5 cm
short of an obstacle. The robot must not be pushed by the obstacles (without braking, a run has to
show how deep the arm would go), so robot–obstacle pairs are collision-filtered in the simulated
SceneGraph. Distances come from a second, private plant + SceneGraph holding the same robot and
obstacles, built by the same function, without that filter (the Clearance skips filtered pairs).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.geometry import (
    Box as BoxShape,
)
from pydrake.geometry import (
    CollisionFilterDeclaration,
    GeometrySet,
    HalfSpace,
    Meshcat,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
    ProximityProperties,
    Role,
    SceneGraph,
)
from pydrake.geometry import (
    Sphere as SphereShape,
)
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.parsing import LoadModelDirectives, ProcessModelDirectives
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, VectorLogSink

from drake_brake.braking import LWR_DAMPING, make_law
from drake_brake.clearance import Clearance
from drake_brake.errors import DrakeBrakeError
from drake_brake.prediction import make_predictor
from drake_brake.robot import Robot, add_robot, exclude_self_collisions, make_parser
from drake_brake.scenario import Box, Plane, Scenario, Sphere, resolve_directives
from drake_brake.systems import (
    BrakingController,
    BrakingTrajectoryPredictor,
    BrakingTrigger,
    NominalController,
    TorqueSwitch,
)

OBSTACLE_COLOR = np.array([0.85, 0.1, 0.1, 0.6])  # rgba
PLANE_VISUAL_THICKNESS = 0.004  # m, the drawn slab under a plane (illustration only)


@dataclasses.dataclass
class World:
    """A plant + SceneGraph holding the robot and the scene."""

    plant: MultibodyPlant
    scene_graph: SceneGraph
    robot_instance: ModelInstanceIndex
    obstacle_geometries: GeometrySet  # every proximity geometry not on the robot


@dataclasses.dataclass
class Handles:
    """The parts of the built diagram a runner or a test needs."""

    plant: MultibodyPlant
    scene_graph: SceneGraph
    robot: Robot  # on `plant` (its own FK context)
    nominal: NominalController
    braking: BrakingController | None  # None (and the next three) when braking is disabled
    predictor: BrakingTrajectoryPredictor | None
    trigger: BrakingTrigger | None
    switch: TorqueSwitch | None
    clearance: Clearance  # on the private diagram
    clearance_diagram: Diagram
    loggers: dict[str, VectorLogSink]
    visualizer: MeshcatVisualizer | None


def add_world(builder: DiagramBuilder, scenario: Scenario, *, robot_pushed: bool) -> World:
    """Adds the robot and the scenario's obstacles to `builder`, on a continuous plant.

    robot_pushed=False filters robot–obstacle contact (the simulated world); True keeps the pairs
    (the Clearance's world). Both worlds come from here, so they cannot diverge.
    """
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=0.0)
    cfg = scenario.robot
    instance = add_robot(plant, model=cfg.model, base_frame=cfg.base_frame)
    if scenario.scene.directives:
        file = resolve_directives(scenario.scene.directives)
        try:
            ProcessModelDirectives(LoadModelDirectives(str(file)), plant, make_parser(plant))
        except RuntimeError as e:
            raise DrakeBrakeError(f"scene.directives: cannot load '{file}': {e}") from e
    world = plant.world_body()
    for i, obstacle in enumerate(scenario.scene.obstacles):
        name = f"obstacle_{i}_{obstacle.name}"
        if isinstance(obstacle, Sphere):
            X = RigidTransform(np.asarray(obstacle.center, dtype=float))
            shape = SphereShape(obstacle.radius)
            plant.RegisterCollisionGeometry(world, X, shape, name, ProximityProperties())
            plant.RegisterVisualGeometry(world, X, shape, name, OBSTACLE_COLOR)
        elif isinstance(obstacle, Box):
            X = RigidTransform(RollPitchYaw(obstacle.rpy), np.asarray(obstacle.center, float))
            shape = BoxShape(*obstacle.size)
            plant.RegisterCollisionGeometry(world, X, shape, name, ProximityProperties())
            plant.RegisterVisualGeometry(world, X, shape, name, OBSTACLE_COLOR)
        elif isinstance(obstacle, Plane):
            normal = np.asarray(obstacle.normal, dtype=float)
            X = RigidTransform(HalfSpace.MakePose(normal / np.linalg.norm(normal), obstacle.point))
            plant.RegisterCollisionGeometry(world, X, HalfSpace(), name, ProximityProperties())
            # Meshcat draws no half-space: a thin slab under the plane stands for it.
            slab = X @ RigidTransform([0.0, 0.0, -PLANE_VISUAL_THICKNESS / 2])
            shape = BoxShape(obstacle.extent, obstacle.extent, PLANE_VISUAL_THICKNESS)
            plant.RegisterVisualGeometry(world, slab, shape, name, OBSTACLE_COLOR)
    plant.Finalize()
    if plant.num_velocities() != plant.num_velocities(instance):
        free = [
            plant.GetModelInstanceName(plant.get_body(b).model_instance())
            for b in plant.GetFloatingBaseBodies()
        ]
        raise DrakeBrakeError(
            f"scene.directives: every model must be welded to the world (add_weld); free: {free}"
        )
    exclude_self_collisions(plant, scene_graph, instance)
    inspector = scene_graph.model_inspector()
    robot_bodies = [plant.get_body(b) for b in plant.GetBodyIndices(instance)]
    robot_ids = {g for b in robot_bodies for g in plant.GetCollisionGeometriesForBody(b)}
    obstacle_ids = [g for g in inspector.GetAllGeometryIds(Role.kProximity) if g not in robot_ids]
    fixed = {b.index() for b in plant.GetBodiesWeldedTo(plant.world_body())}
    for g in obstacle_ids:
        body = plant.GetBodyFromFrameId(inspector.GetFrameId(g))
        if body.index() not in fixed:
            # Welded to a robot link (a tool, a gripper): it moves with the arm, so it is no
            # obstacle, and the predictor's own plant would not know it.
            raise DrakeBrakeError(
                f"scene.directives: '{plant.GetModelInstanceName(body.model_instance())}' is "
                f"attached to the robot (body '{body.name()}'); obstacles must be welded to the "
                "world, and tools on the robot are not supported yet"
            )
    obstacles = GeometrySet(obstacle_ids)
    if not robot_pushed and obstacle_ids:
        scene_graph.collision_filter_manager().Apply(
            CollisionFilterDeclaration().ExcludeBetween(
                plant.CollectRegisteredGeometries(robot_bodies), obstacles
            )
        )
    return World(plant, scene_graph, instance, obstacles)


def make_clearance(scenario: Scenario) -> tuple[Clearance, Diagram]:
    """(Clearance, its private diagram) for the scenario's robot and obstacles."""
    builder = DiagramBuilder()
    world = add_world(builder, scenario, robot_pushed=True)
    diagram = builder.Build()
    bodies = scenario.robot.monitored_bodies or None
    clearance = Clearance(
        diagram=diagram,
        plant=world.plant,
        scene_graph=world.scene_graph,
        robot_instance=world.robot_instance,
        bodies=bodies,
    )
    return clearance, diagram


def make_diagram(scenario: Scenario, *, meshcat: Meshcat | None = None) -> tuple[Diagram, Handles]:
    """Builds the whole closed loop for `scenario` (validated here again: it is cheap)."""
    scenario.validate()
    period = scenario.control_period
    builder = DiagramBuilder()
    world = add_world(builder, scenario, robot_pushed=False)
    plant, scene_graph = world.plant, world.scene_graph
    robot = Robot(plant, world.robot_instance, ee_frame=scenario.robot.ee_frame)
    motion = scenario.motion
    nominal = builder.AddSystem(
        NominalController(
            plant=plant,
            initial=motion.initial,
            waypoints=motion.waypoints,
            durations=motion.durations,
            control_period=period,
            frequency=motion.frequency,
            damping_ratio=motion.damping_ratio,
        )
    )
    nominal.set_name("nominal_controller")
    state = plant.get_state_output_port()
    builder.Connect(state, nominal.GetInputPort("state"))
    clearance, clearance_diagram = make_clearance(scenario)
    if scenario.braking_enabled and not clearance.pairs:
        raise DrakeBrakeError(
            "scene: nothing to brake for: no obstacle geometry (scene.obstacles and "
            "scene.directives are empty), or robot.monitored_bodies have no collision geometry; "
            "set braking_enabled: false to run the motion alone"
        )
    loggers = {"state": LogVectorOutput(state, builder, publish_period=period)}
    braking = predictor = trigger = switch = None
    if scenario.braking_enabled:
        # One law object: the controller runs it and the predictor predicts it.
        law = make_law(
            scenario.braking,
            effort_limit=robot.limits.effort,
            control_period=period,
            default_damping=LWR_DAMPING,
        )
        braking = builder.AddSystem(BrakingController(plant=plant, law=law))
        braking.set_name("braking_controller")
        # The predictor gets a plant of its own: its contexts never touch the simulated one.
        predictor_robot = Robot.load(
            model=scenario.robot.model,
            base_frame=scenario.robot.base_frame,
            ee_frame=scenario.robot.ee_frame,
        )
        prediction = make_predictor(
            scenario.predictor.name,
            robot=predictor_robot,
            law=law,
            step=scenario.predictor.step,
        )
        predictor = builder.AddSystem(
            BrakingTrajectoryPredictor(predictor=prediction, period=period)
        )
        predictor.set_name("predictor")
        trigger = builder.AddSystem(
            BrakingTrigger(
                clearance=clearance,
                threshold=scenario.threshold,
                period=period,
                scene_graph=scene_graph,  # the Clearance's pairs, mapped onto this SceneGraph
            )
        )
        trigger.set_name("trigger")
        switch = builder.AddSystem(TorqueSwitch(n=plant.num_actuators()))
        switch.set_name("torque_switch")
        builder.Connect(state, braking.GetInputPort("state"))
        builder.Connect(state, predictor.GetInputPort("state"))
        builder.Connect(scene_graph.get_query_output_port(), trigger.GetInputPort("query_object"))
        builder.Connect(predictor.GetOutputPort("prediction"), trigger.GetInputPort("prediction"))
        builder.Connect(
            nominal.GetOutputPort("actuation"), switch.GetInputPort("nominal_actuation")
        )
        builder.Connect(
            braking.GetOutputPort("actuation"), switch.GetInputPort("braking_actuation")
        )
        builder.Connect(trigger.GetOutputPort("fired"), switch.GetInputPort("fired"))
        actuation = switch.GetOutputPort("actuation")
        for name in ("predicted_distance", "fired"):
            loggers[name] = LogVectorOutput(trigger.GetOutputPort(name), builder, period)
        if predictor.HasOutputPort("compute_time"):
            loggers["compute_time"] = LogVectorOutput(
                predictor.GetOutputPort("compute_time"), builder, period
            )
    else:
        actuation = nominal.GetOutputPort("actuation")
    builder.Connect(actuation, plant.get_actuation_input_port())
    loggers["actuation"] = LogVectorOutput(actuation, builder, publish_period=period)
    visualizer = None
    if meshcat is not None:
        params = MeshcatVisualizerParams(publish_period=scenario.visualization.publish_period)
        visualizer = MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, params)
    diagram = builder.Build()
    diagram.set_name(f"drake_brake_{scenario.name}")
    handles = Handles(
        plant=plant,
        scene_graph=scene_graph,
        robot=robot,
        nominal=nominal,
        braking=braking,
        predictor=predictor,
        trigger=trigger,
        switch=switch,
        clearance=clearance,
        clearance_diagram=clearance_diagram,
        loggers=loggers,
        visualizer=visualizer,
    )
    return diagram, handles
