"""The world builder: the robot and the scene in a plant + SceneGraph, from a scenario's parts.

Both the simulated world and the safety layer's own model of it are built here, so they cannot
diverge: the simulated one has no contact (the arm must pass through an obstacle when braking is
off, to show how deep it would go), the model keeps the robot–obstacle pairs to measure them.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence

from pydrake.geometry import (
    CollisionFilterDeclaration,
    FrameId,
    GeometryFrame,
    GeometryId,
    GeometryInstance,
    GeometrySet,
    MakePhongIllustrationProperties,
    ProximityProperties,
    Role,
    SceneGraph,
)
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import LoadModelDirectives, ProcessModelDirectives
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex
from pydrake.systems.framework import DiagramBuilder

from drake_brake.errors import DrakeBrakeError
from drake_brake.robot import add_robot, exclude_self_collisions, make_parser, resolve_path
from drake_brake.scene.obstacle import OBSTACLE_COLOR, Obstacle


@dataclasses.dataclass
class World:
    """A plant + SceneGraph holding the robot and the scene."""

    plant: MultibodyPlant
    scene_graph: SceneGraph
    robot_instance: ModelInstanceIndex
    obstacle_geometries: GeometrySet  # every proximity geometry not on the robot
    # The moving (or composite) obstacles' parts, posed by an ObstaclePoses system (None: none).
    moving: MovingObstacles | None = None


@dataclasses.dataclass
class MovingObstacles:
    """The obstacles registered under their own SceneGraph source (moving or several parts)."""

    obstacles: list[Obstacle]
    frame_ids: list[list[FrameId]]  # per obstacle, per part
    geometry_ids: list[list[GeometryId]]
    poses: object  # the ObstaclePoses system feeding their frames

    def speed_bounds(self) -> dict[GeometryId, float]:
        """m/s, each part's v_max as the safety layer is told it (Obstacle.speed_bound)."""
        return {
            g: o.speed_bound()
            for o, ids in zip(self.obstacles, self.geometry_ids, strict=True)
            for g in ids
        }


def _is_welded(obstacle: Obstacle) -> bool:
    """A fixed single-part obstacle is welded to the world body, with no frame of its own."""
    return not obstacle.moves() and len(obstacle.parts()) == 1


def add_moving_obstacles(
    builder: DiagramBuilder, scene_graph: SceneGraph, obstacles: Sequence[tuple[int, Obstacle]]
) -> MovingObstacles:
    """Registers each (index, obstacle)'s parts on frames of a source of their own and adds the
    ObstaclePoses system that poses them, connected to SceneGraph."""
    from drake_brake.systems.obstacle_poses import ObstaclePoses  # systems import the scene

    source = scene_graph.RegisterSource("drake_brake_obstacles")
    frames, geometries = [], []
    for i, obstacle in obstacles:
        frames.append([])
        geometries.append([])
        for suffix, shape in obstacle.parts():
            name = f"obstacle_{i}_{obstacle.name}{suffix}"
            frame = scene_graph.RegisterFrame(source, GeometryFrame(name))
            g = scene_graph.RegisterGeometry(
                source, frame, GeometryInstance(RigidTransform(), shape, name)
            )
            scene_graph.AssignRole(source, g, ProximityProperties())
            scene_graph.AssignRole(source, g, MakePhongIllustrationProperties(OBSTACLE_COLOR))
            frames[-1].append(frame)
            geometries[-1].append(g)
    moving = [o for _, o in obstacles]
    poses = builder.AddNamedSystem(
        "obstacle_poses", ObstaclePoses(obstacles=moving, frame_ids=frames)
    )
    builder.Connect(poses.get_output_port(), scene_graph.get_source_pose_port(source))
    return MovingObstacles(moving, frames, geometries, poses)


def resolve_directives(path: str):
    """The file behind scene.directives (a path or package://drake_brake_models/...)."""
    return resolve_path(
        path, field="scene.directives", suffixes=(".dmd.yaml",), kind="a .dmd.yaml file"
    )


def add_obstacle(plant: MultibodyPlant, obstacle: Obstacle, name: str) -> None:
    """Registers the obstacle's collision and visual shapes on the world body, at X_WO(0)."""
    X_WO = obstacle.X_WO(0.0)
    shape, X_OG = obstacle.collision_shape()
    plant.RegisterCollisionGeometry(
        plant.world_body(), X_WO @ X_OG, shape, name, ProximityProperties()
    )
    shape, X_OG = obstacle.visual_shape()
    plant.RegisterVisualGeometry(plant.world_body(), X_WO @ X_OG, shape, name, OBSTACLE_COLOR)


def add_world(
    builder: DiagramBuilder,
    *,
    model: str,
    base_frame: str,
    obstacles: Sequence[Obstacle],
    directives: str = "",
    robot_pushed: bool,
    before_finalize: Callable[[MultibodyPlant, ModelInstanceIndex], None] | None = None,
    package_paths: Sequence[str] = (),
) -> World:
    """Adds the robot and the obstacles (and the models of `directives`) to `builder`, on a
    continuous plant. robot_pushed=False leaves no contact at all (the simulated world); True
    keeps the robot–obstacle pairs (the safety layer's model, which measures them).
    `before_finalize`, if given, may add to the plant (e.g. geometry of its own) before it is
    finalized."""
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=0.0)
    instance = add_robot(plant, model=model, base_frame=base_frame, package_paths=package_paths)
    if directives:
        file = resolve_directives(directives)
        parser = make_parser(plant, package_paths=package_paths)
        try:
            ProcessModelDirectives(LoadModelDirectives(str(file)), plant, parser)
        except RuntimeError as e:
            raise DrakeBrakeError(f"scene.directives: cannot load '{file}': {e}") from e
    for i, obstacle in enumerate(obstacles):
        if _is_welded(obstacle):
            add_obstacle(plant, obstacle, f"obstacle_{i}_{obstacle.name}")
    others = [(i, o) for i, o in enumerate(obstacles) if not _is_welded(o)]
    moving = add_moving_obstacles(builder, scene_graph, others) if others else None
    if before_finalize is not None:
        before_finalize(plant, instance)
    plant.Finalize()
    _check_models_welded(plant, instance)
    exclude_self_collisions(plant, scene_graph, instance)
    robot_bodies = [plant.get_body(b) for b in plant.GetBodyIndices(instance)]
    robot_ids = {g for b in robot_bodies for g in plant.GetCollisionGeometriesForBody(b)}
    inspector = scene_graph.model_inspector()
    obstacle_ids = [g for g in inspector.GetAllGeometryIds(Role.kProximity) if g not in robot_ids]
    moving_ids = {g for ids in (moving.geometry_ids if moving else ()) for g in ids}
    _check_obstacles_fixed(plant, inspector, [g for g in obstacle_ids if g not in moving_ids])
    obstacles_set = GeometrySet(obstacle_ids)
    if moving_ids:
        _filter_base(plant, scene_graph, instance, moving_ids)
        # Scripted obstacles do not touch each other (a person's arm and trunk): no contact
        # the plant would have to resolve.
        scene_graph.collision_filter_manager().Apply(
            CollisionFilterDeclaration().ExcludeWithin(obstacles_set)
        )
    if not robot_pushed:
        _remove_contact(plant, scene_graph, inspector)
    return World(plant, scene_graph, instance, obstacles_set, moving)


def _remove_contact(plant: MultibodyPlant, scene_graph: SceneGraph, inspector) -> None:
    """No contact in the simulated world: every geometry loses its proximity role (it is drawn;
    distances are measured on the safety model's geometry, runner.collect). Filtering every pair
    would leave the plant updating SceneGraph's broad phase at each derivative evaluation for
    nothing."""
    sources = inspector.GetAllSourceIds()
    for g in inspector.GetAllGeometryIds(Role.kProximity):
        source = next(s for s in sources if inspector.BelongsToSource(g, s))
        scene_graph.RemoveRole(source, g, Role.kProximity)


def _filter_base(plant, scene_graph, instance, moving_ids) -> None:
    """Robot bodies welded to the world (the base) against the moving obstacles: filtered, as
    the plant filters them against anchored geometry; a fixed base cannot brake away."""
    welded = {b.index() for b in plant.GetBodiesWeldedTo(plant.world_body())}
    base = [plant.get_body(b) for b in plant.GetBodyIndices(instance) if b in welded]
    if base:
        scene_graph.collision_filter_manager().Apply(
            CollisionFilterDeclaration().ExcludeBetween(
                plant.CollectRegisteredGeometries(base), GeometrySet(list(moving_ids))
            )
        )


def _check_models_welded(plant: MultibodyPlant, instance: ModelInstanceIndex) -> None:
    if plant.num_velocities() != plant.num_velocities(instance):
        free = [
            plant.GetModelInstanceName(plant.get_body(b).model_instance())
            for b in plant.GetFloatingBaseBodies()
        ]
        raise DrakeBrakeError(
            f"scene.directives: every model must be welded to the world (add_weld); free: {free}"
        )


def _check_obstacles_fixed(plant: MultibodyPlant, inspector, obstacle_ids) -> None:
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
