"""The safety layer's model of the arm and the scene, and the worlds a scenario declares.

Two worlds come from one builder (scene/world.py). The simulated one (truth_world.py) is what the
arm moves in. The other is the safety layer's own (`SafetyModel`): its robot is the one the
controllers, the braking law and the predictor compute with, carrying the payload it is told of
(truth.py: the midpoints of the declared ranges), and its SceneGraph is where the trigger's
Clearance measures signed distances. The arms at the corners of the declared ranges are plants
of their own (payload_range_plants).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import Diagram, DiagramBuilder

from drake_brake.distance import Clearance
from drake_brake.dynamics import Dynamics
from drake_brake.robot import Robot, load_defaults
from drake_brake.scenario import Scenario
from drake_brake.scene import add_world
from drake_brake.scene.world import MovingObstacles
from drake_brake.truth import model_hook, payload_plant, truth_hook


@dataclasses.dataclass
class SafetyModel:
    """What the safety layer knows: the robot model and the scene, in a diagram of its own."""

    robot: Robot  # on the model's plant (its own FK context)
    clearance: Clearance  # signed distances robot–obstacles, on the model's SceneGraph
    diagram: Diagram  # owns the model's plant and SceneGraph
    moving: MovingObstacles | None = None  # the obstacles that move (None: all fixed)


def add_scenario_world(builder: DiagramBuilder, scenario: Scenario, *, robot_pushed: bool):
    """The scenario's robot and scene in `builder`: the truth (robot_pushed=False: truth.model,
    its payload and mass scale) or the safety model (True: the payload it is told of)."""
    truth_model = scenario.truth.model if not robot_pushed else ""
    # The robot model's base frame, whichever file the truth is.
    paths = scenario.robot.package_paths
    base_frame = scenario.robot.base_frame or load_defaults(scenario.robot.model, paths).base_frame
    return add_world(
        builder,
        model=truth_model or scenario.robot.model,
        base_frame=base_frame,
        package_paths=paths,
        obstacles=scenario.scene.obstacles,
        directives=scenario.scene.directives,
        robot_pushed=robot_pushed,
        before_finalize=model_hook(scenario) if robot_pushed else truth_hook(scenario),
    )


def make_model(scenario: Scenario) -> SafetyModel:
    """The safety layer's model of the scenario's robot and obstacles (parsed once)."""
    builder = DiagramBuilder()
    world = add_scenario_world(builder, scenario, robot_pushed=True)
    diagram = builder.Build()
    robot = Robot(
        world.plant,
        world.robot_instance,
        ee_frame=scenario.robot.ee_frame,
        defaults=load_defaults(scenario.robot.model, scenario.robot.package_paths),
    )
    clearance = Clearance(
        diagram=diagram,
        plant=world.plant,
        scene_graph=world.scene_graph,
        robot_instance=world.robot_instance,
        bodies=scenario.robot.monitored_bodies or None,
        compiled=scenario.compiled,
    )
    if world.moving is not None:
        moving = world.moving
        clearance.pose_moving_by(list(zip(moving.obstacles, moving.geometry_ids, strict=True)))
    return SafetyModel(robot=robot, clearance=clearance, diagram=diagram, moving=world.moving)


def payload_range_plants(scenario: Scenario) -> list[MultibodyPlant] | None:
    """The arms at the corners of the declared ranges — known.payload_mass × known.mass_scale,
    each [lo, hi] — built once (truth.payload_plant); None when both ranges are single values
    (the model's is then the only arm declared)."""
    masses = sorted({float(m) for m in scenario.known.payload_mass})
    scales = sorted({float(k) for k in scenario.known.mass_scale})
    if len(masses) == len(scales) == 1:
        return None
    return [payload_plant(scenario, m, k) for k in scales for m in masses]


def resting_state(scenario: Scenario, robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    """[q0; 0] at motion.initial, and the torque g(q0) that holds the arm at rest there: what the
    sensors read and the motors ran before t = 0."""
    q0 = np.asarray(scenario.motion.initial, dtype=float)
    g = Dynamics(robot.plant).terms(q0, np.zeros(robot.n))[2]
    return np.concatenate([q0, np.zeros(robot.n)]), g
