"""The simulated world the arm moves in (the truth), and what stands between it and the
controllers: the sensing (MeasuredState: latency, quantisation, noise) and the actuation
(ActuationDelay). The truth is a continuous plant without contact (an unguarded run shows how
deep the arm would go); it may differ from the safety model in its dynamics only (payload, mass
scale, friction, another model file: truth.py). With no latency, resolution or noise the sensing
and actuation pass their inputs through unchanged, bit for bit.
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import DiagramBuilder, OutputPort

from drake_brake.errors import DrakeBrakeError
from drake_brake.model import SafetyModel, add_scenario_world, resting_state
from drake_brake.robot import Robot
from drake_brake.scenario import Scenario
from drake_brake.systems import ActuationDelay, JointFriction, MeasuredState


def add_truth(builder: DiagramBuilder, scenario: Scenario, model: SafetyModel):
    """(the simulated world, its joint friction or None): the truth the arm moves in."""
    world = add_scenario_world(builder, scenario, robot_pushed=False)
    _check_same_arm(world, model)
    return world, add_joint_friction(builder, scenario, world.plant)


def _check_same_arm(world, model: SafetyModel) -> None:
    """The simulated arm (truth.model) may differ from the safety model in its dynamics only:
    the same moving joints in order, the same collision geometry on the same bodies, and the
    same kinematics. The run's true distances and flange path are computed on the model's
    geometry (runner.collect), so this is what makes them the truth's."""
    plant, instance, robot = world.plant, world.robot_instance, model.robot
    truth_inspector = world.scene_graph.model_inspector()
    model_inspector = model.clearance.scene_graph.model_inspector()

    def moving(p, i):
        return [
            p.get_joint(j).name() for j in p.GetJointIndices(i) if p.get_joint(j).num_positions()
        ]

    names, expected = moving(plant, instance), moving(robot.plant, robot.instance)
    if names != expected:
        raise DrakeBrakeError(
            f"truth.model: its joints {names} must be the robot model's {expected}"
        )
    for body in (robot.plant.get_body(b) for b in robot.plant.GetBodyIndices(robot.instance)):
        if not plant.HasBodyNamed(body.name(), instance):
            raise DrakeBrakeError(f"truth.model: has no body '{body.name()}' of the robot model")
        other = plant.GetBodyByName(body.name(), instance)
        if _geometry(plant, truth_inspector, other) != _geometry(
            robot.plant, model_inspector, body
        ):
            raise DrakeBrakeError(
                f"truth.model: body '{body.name()}' has other collision geometry than the robot "
                "model's (the truth may differ in its dynamics only)"
            )
    rng = np.random.default_rng(0)
    context, model_context = plant.CreateDefaultContext(), robot.plant.CreateDefaultContext()
    lo, hi = robot.limits.position_lower, robot.limits.position_upper
    for q in rng.uniform(lo, hi, (3, robot.n)):
        plant.SetPositions(context, instance, q)
        robot.plant.SetPositions(model_context, q)
        for b in robot.plant.GetBodyIndices(robot.instance):
            body = robot.plant.get_body(b)
            X_truth = plant.GetBodyByName(body.name(), instance).EvalPoseInWorld(context)
            X_model = body.EvalPoseInWorld(model_context)
            if not X_truth.IsNearlyEqualTo(X_model, 1e-9):
                raise DrakeBrakeError(
                    f"truth.model: body '{body.name()}' is elsewhere than in the robot model at "
                    f"q = {np.round(q, 3).tolist()} (the truth may differ in its dynamics only)"
                )


def _geometry(plant: MultibodyPlant, inspector, body) -> list[str]:
    """A body's collision shapes and their poses in the body frame, comparable across plants."""
    shapes = []
    for g in plant.GetCollisionGeometriesForBody(body):
        X_BG = np.round(inspector.GetPoseInFrame(g).GetAsMatrix34(), 12)
        shapes.append(f"{inspector.GetShape(g)!r} at {X_BG.tolist()}")
    return sorted(shapes)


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


def add_sensing(builder, scenario, robot, state, *, bypass: bool):
    """(MeasuredState, its output), or (None, `state`) when bypassed (perfect sensing only)."""
    if bypass:
        check_perfect_io(scenario)
        return None, state
    measured = add_measured_state(builder, scenario, robot, state)
    return measured, measured.GetOutputPort("measured_state")


def add_actuation(builder, scenario, robot, actuation, bypass: bool):
    """(ActuationDelay, its output), or (None, `actuation`) when bypassed."""
    if bypass:
        return None, actuation
    delay = add_actuation_delay(builder, scenario, robot, actuation)
    return delay, delay.GetOutputPort("delayed_actuation")


def add_measured_state(
    builder: DiagramBuilder, scenario: Scenario, robot: Robot, state: OutputPort
) -> MeasuredState:
    """The MeasuredState of scenario.sensing, its input connected to `state`."""
    sensing = scenario.sensing
    x0, _ = resting_state(scenario, robot)
    measured = builder.AddNamedSystem(
        "measured_state",
        MeasuredState(
            n=robot.n,
            period=scenario.control_period,
            latency_ticks=sensing.latency_ticks,
            position_resolution=sensing.position_resolution,
            position_noise=sensing.position_noise,
            velocity_noise=sensing.velocity_noise,
            seed=sensing.seed,
            initial_state=x0,
        ),
    )
    builder.Connect(state, measured.GetInputPort("state"))
    return measured


def add_actuation_delay(
    builder: DiagramBuilder, scenario: Scenario, robot: Robot, actuation: OutputPort
) -> ActuationDelay:
    """The ActuationDelay of scenario.actuation, its input connected to `actuation`."""
    _, g = resting_state(scenario, robot)
    delay = builder.AddNamedSystem(
        "actuation_delay",
        ActuationDelay(
            n=robot.n,
            period=scenario.control_period,
            latency_ticks=scenario.actuation.latency_ticks,
            initial=g,
        ),
    )
    builder.Connect(actuation, delay.GetInputPort("actuation"))
    return delay


def io_is_perfect(scenario: Scenario) -> bool:
    """Whether sensing and actuation do nothing: every latency, resolution and noise 0."""
    s, a = scenario.sensing, scenario.actuation
    sensing = (s.latency_ticks, s.position_resolution, s.position_noise, s.velocity_noise)
    return sensing == (0, 0, 0, 0) and a.latency_ticks == 0


def check_perfect_io(scenario: Scenario) -> None:
    """bypass_io stands for systems that do nothing: refused unless sensing and actuation are."""
    if not io_is_perfect(scenario):
        raise DrakeBrakeError(
            "bypass_io: only for perfect sensing and actuation (every latency, resolution and "
            "noise 0)"
        )
