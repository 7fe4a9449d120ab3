"""The integrated diagram (thesis fig 5.1), built by one factory from a Scenario.

    plant.state ─> MeasuredState ─┬─> NominalController ─────> TorqueSwitch.nominal_actuation ─┐
                                  └─> StateEstimator ─┬─> BrakingController ─> .braking_actuation │
                 (command: TorqueSwitch.actuation) ─┘ └─> BrakingTrajectoryPredictor          │
                                BrakingTrajectoryPredictor ─> BrakingTrigger ─> .fired        │
    plant.actuation <─ ActuationDelay <─────────────────────────────────── TorqueSwitch.actuation┘

MeasuredState (scenario.sensing) and ActuationDelay (scenario.actuation) are the world between
the arm and the controllers; the StateEstimator is the safety layer's compensation of the
latency it is told of (sensing/actuation.assumed_latency_ticks, by default the true ones). With
no latency, resolution or noise they pass their inputs through unchanged, bit for bit.

Two worlds come from one builder (scene/world.py). The simulated one is what the arm moves in:
a continuous plant (the runner integrates it with error control), without contact, so that an
unguarded run shows how deep the arm would go. The other is the safety
layer's own model of the arm and the scene (`SafetyModel`): its robot is the one the controllers,
the braking law and the predictor compute with, and its SceneGraph is where the trigger's
Clearance measures signed distances. The robot model, the law and the predictor are built once
here and handed to the systems.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence

import numpy as np
from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, SceneGraph
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import Diagram, DiagramBuilder, OutputPort
from pydrake.systems.primitives import LogVectorOutput, VectorLogSink

from drake_brake.braking import BrakingLaw, make_law
from drake_brake.braking.latch import HoldLatch
from drake_brake.distance import Clearance, DistanceBound, RowTiming
from drake_brake.dynamics import Dynamics
from drake_brake.errors import DrakeBrakeError
from drake_brake.gravity import (
    GravityCheck,
    declared_gravity_margin,
    gravity_check,
    motion_poses,
)
from drake_brake.motion import joint_names
from drake_brake.prediction import Predictor, make_predictor
from drake_brake.prediction.payload_range import PayloadRangePredictor, end_predictor
from drake_brake.robot import Robot, load_defaults
from drake_brake.safety import BrakingTrigger, NoiseMargin
from drake_brake.scenario import Scenario
from drake_brake.scene import add_world
from drake_brake.scene.world import MovingObstacles
from drake_brake.systems import (
    ActuationDelay,
    BrakingController,
    BrakingTrajectoryPredictor,
    JointFriction,
    MeasuredState,
    NominalController,
    PredictionVisualizer,
    StateEstimator,
    TorqueSwitch,
)
from drake_brake.systems.state_estimator import ObserverBounds, estimate_velocity_sigma
from drake_brake.truth import model_hook, payload_plant, truth_hook
from drake_brake.warnings import announce, at_build
from drake_brake.warnings import gravity as gravity_warnings

PredictorFactory = Callable[[Robot, BrakingLaw], Predictor]


@dataclasses.dataclass
class SafetyModel:
    """What the safety layer knows: the robot model and the scene, in a diagram of its own."""

    robot: Robot  # on the model's plant (its own FK context)
    clearance: Clearance  # signed distances robot–obstacles, on the model's SceneGraph
    diagram: Diagram  # owns the model's plant and SceneGraph
    # The obstacles that move, in the model's SceneGraph (None: all fixed; issue 11).
    moving: MovingObstacles | None = None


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
    estimator: StateEstimator | None
    loggers: dict[str, VectorLogSink]
    visualizer: MeshcatVisualizer | None
    # The predicted stop drawn in Meshcat (None without Meshcat, braking, or visualization.ghost
    # and .shell).
    prediction_visualizer: PredictionVisualizer | None = None
    # Between the plant and the controllers (None when built with bypass_io).
    measured_state: MeasuredState | None = None
    actuation_delay: ActuationDelay | None = None
    friction: JointFriction | None = None  # the truth's joint friction (None: none)
    # The arms at the corners of the declared ranges (payload_range_plants; empty: none).
    corners: list[MultibodyPlant] = dataclasses.field(default_factory=list)
    # The declared world's weight at the motion's poses, checked when built (None: no braking).
    gravity: GravityCheck | None = None

    @property
    def robot(self) -> Robot:
        return self.model.robot

    @property
    def clearance(self) -> Clearance:
        return self.model.clearance


def _add_world(builder: DiagramBuilder, scenario: Scenario, *, robot_pushed: bool):
    """The simulated world (robot_pushed=False) is the truth: scenario.truth's model file,
    payload and mass scale; the safety model (True) carries the payload it is told of (truth.py)."""
    truth_model = scenario.truth.model if not robot_pushed else ""
    # The robot model's base frame, whichever file the truth is.
    base_frame = scenario.robot.base_frame or load_defaults(scenario.robot.model).base_frame
    return add_world(
        builder,
        model=truth_model or scenario.robot.model,
        base_frame=base_frame,
        obstacles=scenario.scene.obstacles,
        directives=scenario.scene.directives,
        robot_pushed=robot_pushed,
        before_finalize=model_hook(scenario) if robot_pushed else truth_hook(scenario),
    )


def _add_truth(builder: DiagramBuilder, scenario: Scenario, model: SafetyModel):
    """(the simulated world, its joint friction or None): the truth the arm moves in."""
    world = _add_world(builder, scenario, robot_pushed=False)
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
        compiled=scenario.compiled,
    )
    if world.moving is not None:
        moving = world.moving
        clearance.pose_moving_by(list(zip(moving.obstacles, moving.geometry_ids, strict=True)))
    return SafetyModel(robot=robot, clearance=clearance, diagram=diagram, moving=world.moving)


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
    ends: Sequence[MultibodyPlant] | None = None,
) -> tuple[
    BrakingLaw,
    BrakingController,
    BrakingTrajectoryPredictor,
    BrakingTrigger,
    TorqueSwitch,
    StateEstimator,
]:
    """The state estimator, braking controller, predictor, trigger and switch, wired between
    `state` (measured) and the switch's `actuation` output (to the plant, through the actuation
    delay). The controller and the predictor share the law and read the estimator's state. The
    predictor (the scenario's, or `predictor_factory`'s) is wrapped to predict for the whole
    payload range when known.payload_mass has lo < hi (payload_range); `ends`: the range's
    corner arms if already built (payload_range_plants). The law: braking_law."""
    robot, period = model.robot, scenario.control_period
    _check_something_to_brake_for(model)
    if ends is None:
        ends = payload_range_plants(scenario)
    law = braking_law(scenario, robot)
    braking = _add_braking_controller(builder, scenario, robot, law, ends or ())
    prediction = payload_range(scenario, _predictor(scenario, robot, law, predictor_factory), ends)
    predictor = builder.AddNamedSystem(
        "predictor",
        BrakingTrajectoryPredictor(predictor=prediction, period=period),
    )
    switch = builder.AddNamedSystem("torque_switch", TorqueSwitch(n=robot.n))
    estimator = add_state_estimator(
        builder, scenario, robot, state, switch.GetOutputPort("actuation"), ends=ends
    )
    trigger = builder.AddNamedSystem(
        "trigger",
        make_trigger(
            scenario, model.clearance, state_error(scenario, estimator), moving=model.moving
        ),
    )
    _connect_safety_layer(
        builder, scenario, nominal_actuation, braking, predictor, trigger, switch, estimator
    )
    return law, braking, predictor, trigger, switch, estimator


def braking_law(scenario: Scenario, robot: Robot) -> BrakingLaw:
    """The scenario's law (make_law), its torque limit covering the weight of every declared
    arm (gravity.declared_gravity_margin, BrakingLaw.torque_limit)."""
    return make_law(
        scenario.braking,
        effort_limit=robot.limits.effort,
        control_period=scenario.control_period,
        default_damping=robot.defaults.damping or None,
        gravity_margin=declared_gravity_margin(scenario),
    )


def _connect_safety_layer(
    builder, scenario, nominal_actuation, braking, predictor, trigger, switch, estimator
) -> None:
    estimated = estimator.GetOutputPort("estimated_state")
    builder.Connect(estimated, braking.GetInputPort("state"))
    builder.Connect(estimated, predictor.GetInputPort("state"))
    builder.Connect(predictor.GetOutputPort("prediction"), trigger.GetInputPort("prediction"))
    builder.Connect(nominal_actuation, switch.GetInputPort("nominal_actuation"))
    builder.Connect(braking.GetOutputPort("actuation"), switch.GetInputPort("braking_actuation"))
    builder.Connect(trigger.GetOutputPort("fired"), switch.GetInputPort("fired"))
    if not scenario.predictor.after_trigger:
        builder.Connect(trigger.GetOutputPort("fired"), predictor.GetInputPort("fired"))
    if scenario.hold.enabled:
        builder.Connect(trigger.GetOutputPort("fired"), braking.GetInputPort("fired"))


def _check_something_to_brake_for(model: SafetyModel) -> None:
    if not model.clearance.pairs:
        raise DrakeBrakeError(
            "scene: nothing to brake for: no obstacle geometry (scene.obstacles and "
            "scene.directives are empty), or robot.monitored_bodies have no collision geometry; "
            "set braking_enabled: false to run the motion alone"
        )


def _predictor(scenario, robot, law, predictor_factory) -> Predictor:
    if predictor_factory is not None:
        return predictor_factory(robot, law)
    return make_predictor(
        scenario.predictor.name,
        robot=robot,
        law=law,
        step=scenario.predictor.step,
        compiled=scenario.compiled,
    )


def payload_range_plants(scenario: Scenario) -> list[MultibodyPlant] | None:
    """The arms at the corners of the declared ranges — known.payload_mass × known.mass_scale,
    each [lo, hi] — built once (truth.payload_plant); None when both ranges are single values
    (the model's is then the only arm declared)."""
    masses = sorted({float(m) for m in scenario.known.payload_mass})
    scales = sorted({float(k) for k in scenario.known.mass_scale})
    if len(masses) == len(scales) == 1:
        return None
    return [payload_plant(scenario, m, k) for k in scales for m in masses]


def _check_declared_weight(scenario, robot, law, corners) -> GravityCheck:
    """check_gravity at the motion's reference poses, its warnings logged (before the run)."""
    check = check_gravity(robot, law, corners, motion_poses(scenario.motion))
    announce(gravity_warnings(check.summary(), "of the motion"))
    return check


def check_gravity(
    robot: Robot, law: BrakingLaw, corners: Sequence[MultibodyPlant], poses: np.ndarray
) -> GravityCheck:
    """gravity.gravity_check of the model and the declared ranges' corners at `poses`."""
    return gravity_check(
        [robot.plant, *corners],
        poses,
        tau_limit=law.tau_limit,
        effort_limit=robot.limits.effort,
        joint_names=joint_names(robot.plant),
    )


def payload_range(
    scenario: Scenario, prediction: Predictor, ends: Sequence[MultibodyPlant] | None
) -> Predictor:
    """`prediction` (made for the model's midpoints) wrapped to predict for the whole of the
    declared ranges (prediction/payload_range.py): the stops of the arms `ends` (the corners of
    payload × mass scale, payload_range_plants) under the controller of the midpoint model are
    added to its rows. Unchanged without ends."""
    if not ends:
        return prediction
    latch = None
    if scenario.hold.enabled:
        # One speed, the least of the controller's: an end path then ends no earlier than the
        # controller, latching on the noise-free model's state, would latch.
        rest = float(np.min(latch_velocity(scenario, prediction.robot, ends)))
        latch = HoldLatch(
            law=prediction.law, rest_velocity=rest, uncertain=[Dynamics(p) for p in ends]
        )
    return PayloadRangePredictor(
        inner=prediction, ends=[end_predictor(prediction, Dynamics(p), latch=latch) for p in ends]
    )


# σ of the estimate's velocity error added to rest_velocity for the hold's latch, per joint: an
# estimate at rest passes on all 7 joints at once at 98 % of the ticks (0.9973⁷, Gaussian), and
# a joint the estimate shows within it moves at most rest_velocity + 2·3σ, but for a 3σ error.
LATCH_NOISE_SIGMAS = 3.0


def latch_velocity(
    scenario: Scenario, robot: Robot, ends: Sequence[MultibodyPlant] | None
) -> np.ndarray:
    """rad/s per joint: the speed below which the braking controller latches its hold (every
    |q̇_i| of the estimated state, or of the law's next step: HoldLatch): rest_velocity plus
    LATCH_NOISE_SIGMAS × σ of the estimate's velocity error — the filter's, carried over the
    latency (state_estimator.estimate_velocity_sigma) where it filters, the sensing's σ_v where
    it does not (the raw measurement), none without noise. The filter's σ, not the
    measurement's: the estimate the controller latches on is the filtered one, 5–8× less noisy,
    and 3σ_v of the raw noise let it latch while the arm still moved several times faster."""
    sensing, rest = scenario.sensing, scenario.rest_velocity
    bounds = observer_bounds(scenario, robot, ends)
    if bounds is not None:
        latency = scenario.assumed_latency_ticks()
        sigma = estimate_velocity_sigma(scenario.control_period, latency, bounds)
    else:
        sigma = np.full(robot.n, float(sensing.velocity_noise))
    return rest + LATCH_NOISE_SIGMAS * sigma


def _add_braking_controller(
    builder: DiagramBuilder,
    scenario: Scenario,
    robot: Robot,
    law: BrakingLaw,
    uncertain: Sequence[MultibodyPlant],
) -> BrakingController:
    hold = scenario.hold
    return builder.AddNamedSystem(
        "braking_controller",
        BrakingController(
            plant=robot.plant,
            law=law,
            rest_velocity=latch_velocity(scenario, robot, uncertain) if hold.enabled else None,
            hold_frequency=hold.frequency,
            hold_damping_ratio=hold.damping_ratio,
            uncertain=uncertain,
            compiled=scenario.compiled,
        ),
    )


def add_to_builder(
    builder: DiagramBuilder,
    scenario: Scenario,
    *,
    meshcat: Meshcat | None = None,
    predictor_factory: PredictorFactory | None = None,
    bypass_io: bool | None = None,
) -> Handles:
    """Adds the whole closed loop for `scenario` to `builder` (Meshcat only when given one), for
    a caller who adds systems of their own before building. `predictor_factory(robot, law)`
    replaces the scenario's predictor with one of the caller's. `bypass_io`: True leaves out
    MeasuredState and ActuationDelay (perfect sensing and actuation only); None (default)
    leaves them out where they do nothing (the same run to the digit, without their Python
    calls at every integrator stage); False keeps them (the reference)."""
    scenario.validate()
    if bypass_io is None:
        bypass_io = io_is_perfect(scenario)
    period, model = scenario.control_period, make_model(scenario)
    world, friction = _add_truth(builder, scenario, model)
    plant = world.plant
    nominal = add_nominal_controller(builder, scenario, model.robot)
    state = plant.get_state_output_port()
    loggers = {"state": LogVectorOutput(state, builder, publish_period=period)}  # the truth
    measured_state, state = _sensing(builder, scenario, model.robot, state, bypass=bypass_io)
    builder.Connect(state, nominal.GetInputPort("state"))
    layer, corners, gravity, actuation = _add_braking(
        builder, scenario, model, state, nominal.GetOutputPort("actuation"), predictor_factory,
        loggers,
    )  # fmt: skip
    law, braking, predictor, trigger, switch, estimator = layer
    actuation_delay, actuation = _actuation(builder, scenario, model.robot, actuation, bypass_io)
    builder.Connect(actuation, plant.get_actuation_input_port())
    # The torque at the motors (with an actuation delay, the command of L ticks before).
    loggers["actuation"] = LogVectorOutput(actuation, builder, publish_period=period)
    visualizer, prediction_visualizer = _add_meshcat(
        builder, scenario, world.scene_graph, model, meshcat, predictor, trigger
    )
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
        estimator=estimator,
        loggers=loggers,
        visualizer=visualizer,
        measured_state=measured_state,
        actuation_delay=actuation_delay,
        friction=friction,
        prediction_visualizer=prediction_visualizer,
        corners=corners,
        gravity=gravity,
    )


def _add_braking(builder, scenario, model, state, actuation, predictor_factory, loggers):
    """With braking enabled: (add_safety_layer's systems, the declared ranges' corner arms,
    their weight checked at the motion's poses, the switch's actuation), its loggers added to
    `loggers`; without: Nones, no corners, no check, `actuation` (the nominal's) itself."""
    if not scenario.braking_enabled:
        return (None,) * 6, [], None, actuation
    corners = payload_range_plants(scenario) or []
    layer = add_safety_layer(
        builder, scenario, model, state, actuation, predictor_factory=predictor_factory,
        ends=corners or None,
    )  # fmt: skip
    law, braking, predictor, trigger, switch, _ = layer
    gravity = _check_declared_weight(scenario, model.robot, law, corners)
    predictor.predictor.track_end_effector(False)  # Meshcat's path: at the publish rate
    loggers.update(_safety_loggers(builder, scenario, trigger, predictor, braking))
    return layer, corners, gravity, switch.GetOutputPort("actuation")


def _safety_loggers(builder, scenario, trigger, predictor, braking) -> dict[str, VectorLogSink]:
    period = scenario.control_period
    loggers = {
        name: LogVectorOutput(trigger.GetOutputPort(name), builder, period)
        for name in ("predicted_distance", "fired")
    }
    loggers["compute_time"] = LogVectorOutput(
        predictor.GetOutputPort("compute_time"), builder, period
    )
    if scenario.hold.enabled:
        loggers["holding"] = LogVectorOutput(braking.GetOutputPort("holding"), builder, period)
    return loggers


def _add_meshcat(builder, scenario, scene_graph, model, meshcat, predictor, trigger):
    """(the arm's MeshcatVisualizer, the PredictionVisualizer) when given a Meshcat; each None
    when not drawn (the prediction only with braking)."""
    if meshcat is None:
        return None, None
    params = MeshcatVisualizerParams(publish_period=scenario.visualization.publish_period)
    visualizer = MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, params)
    if trigger is None:
        return visualizer, None
    return visualizer, add_prediction_visualizer(
        builder, scenario, model, meshcat, predictor, trigger
    )


def add_prediction_visualizer(
    builder: DiagramBuilder,
    scenario: Scenario,
    model: SafetyModel,
    meshcat: Meshcat,
    predictor: BrakingTrajectoryPredictor,
    trigger: BrakingTrigger,
) -> PredictionVisualizer | None:
    """The drawing of the predictor's and trigger's outputs (scenario.visualization.ghost,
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
    builder.Connect(predictor.GetOutputPort("prediction"), system.GetInputPort("prediction"))
    builder.Connect(trigger.GetOutputPort("fired"), system.GetInputPort("fired"))
    return system


def make_diagram(
    scenario: Scenario,
    *,
    meshcat: Meshcat | None = None,
    predictor_factory: PredictorFactory | None = None,
    bypass_io: bool | None = None,
) -> tuple[Diagram, Handles]:
    """Builds the whole closed loop for `scenario`; Meshcat only when given one (`bypass_io`:
    see add_to_builder). Logs what the scenario alone shows it does not vouch for (a baseline
    pairing: warnings.at_build)."""
    announce(at_build(scenario))
    builder = DiagramBuilder()
    handles = add_to_builder(
        builder,
        scenario,
        meshcat=meshcat,
        predictor_factory=predictor_factory,
        bypass_io=bypass_io,
    )
    diagram = builder.Build()
    diagram.set_name(f"drake_brake_{scenario.name}")
    return diagram, handles


# --- between the plant and the controllers -------------------------------------------------------


def _resting_state(scenario: Scenario, robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    """[q0; 0] at motion.initial, and the torque g(q0) that holds the arm at rest there: what the
    sensors read and the motors ran before t = 0."""
    q0 = np.asarray(scenario.motion.initial, dtype=float)
    g = Dynamics(robot.plant).terms(q0, np.zeros(robot.n))[2]
    return np.concatenate([q0, np.zeros(robot.n)]), g


def _sensing(builder, scenario, robot, state, *, bypass: bool):
    """(MeasuredState, its output), or (None, `state`) when bypassed (perfect sensing only)."""
    if bypass:
        check_perfect_io(scenario)
        return None, state
    measured = add_measured_state(builder, scenario, robot, state)
    return measured, measured.GetOutputPort("measured_state")


def _actuation(builder, scenario, robot, actuation, bypass: bool):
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
    x0, _ = _resting_state(scenario, robot)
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
    _, g = _resting_state(scenario, robot)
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


def add_state_estimator(
    builder: DiagramBuilder,
    scenario: Scenario,
    robot: Robot,
    measured: OutputPort,
    command: OutputPort,
    *,
    ends: Sequence[MultibodyPlant] | None = None,
) -> StateEstimator:
    """The safety layer's StateEstimator over the latency it is told of, between `measured` and
    the controllers; `command` is the commanded torque (the switch's output). With noise
    declared (sensing.filtered()) it filters the measurement (observer_bounds; `ends`: the arms
    at the ends of known.payload_mass, payload_range_plants)."""
    x0, g = _resting_state(scenario, robot)
    estimator = builder.AddNamedSystem(
        "state_estimator",
        StateEstimator(
            plant=robot.plant,
            period=scenario.control_period,
            latency_ticks=scenario.assumed_latency_ticks(),
            initial_command=g,
            observer=observer_bounds(scenario, robot, ends),
            initial_state=x0,
            compiled=scenario.compiled,
        ),
    )
    builder.Connect(measured, estimator.GetInputPort("measured_state"))
    builder.Connect(command, estimator.GetInputPort("command"))
    return estimator


def make_trigger(
    scenario: Scenario, clearance: Clearance, error, *, moving: MovingObstacles | None = None
) -> BrakingTrigger:
    """The scenario's BrakingTrigger: ε, the control period, d̂'s bound on the model's scene
    (with where moving obstacles can be, row_timing), the state error's margin, the period as a
    deadline with predictor.deadline (what an overrun does: predictor.overrun)."""
    predictor = scenario.predictor
    bound = DistanceBound(
        clearance=clearance,
        timing=row_timing(scenario, clearance, moving),
        compiled=scenario.compiled,
    )
    return BrakingTrigger(
        bound=bound,
        threshold=scenario.threshold,
        period=scenario.control_period,
        margin=NoiseMargin(lever_arms=clearance.lever_arms, state_error=error),
        deadline=scenario.control_period if predictor.deadline else None,
        overrun=predictor.overrun,
        max_held_ticks=predictor.max_held_ticks,
        exact=predictor.exact_distance,
        audit=predictor.audit,
    )


def reaction_times(scenario: Scenario) -> tuple[float, float]:
    """(latency, reaction time), s: the latency the safety layer compensates (its prediction
    starts that far ahead), and that plus one control period (distance/rows.py)."""
    latency = scenario.assumed_latency_ticks() * scenario.control_period
    return latency, latency + scenario.control_period


def row_timing(
    scenario: Scenario, clearance: Clearance, moving: MovingObstacles | None
) -> RowTiming:
    """Where the obstacles are for each predicted row (distance/rows.py; scene.moving_mode)."""
    if moving is None:
        return RowTiming()
    latency, reaction = reaction_times(scenario)
    return RowTiming(
        mode=scenario.scene.moving_mode,
        latency=latency,
        reaction_time=reaction,
        rates=clearance.rates(moving.speed_bounds()),
    )


def state_error(scenario: Scenario, estimator: StateEstimator):
    """(σ_q, σ_v) per joint of the state the safety layer predicts from: the filter's (its
    steady-state error, StateEstimator.sigma) or, unfiltered, the declared noise; None without
    noise (the trigger then adds no margin)."""
    if estimator.observer is not None:
        return estimator.sigma[:, 0], estimator.sigma[:, 1]
    s, n = scenario.sensing, estimator.n
    if s.position_noise == s.velocity_noise == s.position_resolution == 0:
        return None
    sigma_q = float(np.hypot(s.position_noise, s.position_resolution / np.sqrt(12.0)))
    return np.full(n, sigma_q), np.full(n, float(s.velocity_noise))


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


# rad/s², the least acceleration error the observer allows for on any joint: what the model
# leaves out whatever the payload (joint friction: 0.5 rad/s² is ≈ 1.7 N·m on the drive-train
# LWR's joints 1–4, whose reflected rotor inertia alone is 3.4 kg·m²; the RK4 step's own error
# is far below it).
MIN_ACCELERATION_NOISE = 0.5
# Configurations over which the payload range's acceleration error is bounded: the motion's
# own, and this many drawn uniformly within the joint limits (seeded).
PAYLOAD_SAMPLES = 32


def observer_bounds(
    scenario: Scenario, robot: Robot, ends: Sequence[MultibodyPlant] | None
) -> ObserverBounds | None:
    """What the state estimator's observer is told (None: no observer, sensing.filtered()):
    the declared noise and sensing.filter's acceleration noise, by default
    payload_acceleration_error (at least MIN_ACCELERATION_NOISE)."""
    sensing = scenario.sensing
    if not sensing.filtered():
        return None
    a = sensing.filter.acceleration_noise
    if a > 0:
        sigma_a = np.full(robot.n, float(a))
    else:
        payload = payload_acceleration_error(scenario, robot, ends)
        sigma_a = np.maximum(payload, MIN_ACCELERATION_NOISE)
    return ObserverBounds(
        position_noise=sensing.position_noise,
        velocity_noise=sensing.velocity_noise,
        position_resolution=sensing.position_resolution,
        acceleration_noise=sigma_a,
        bias_time=sensing.filter.bias_time,
    )


def payload_acceleration_error(
    scenario: Scenario, robot: Robot, ends: Sequence[MultibodyPlant] | None
) -> np.ndarray:
    """rad/s², per joint: the largest |M⁻¹(g_end − g)| of the model (its payload the range's
    midpoint) against the arms at the range's ends, over the motion's configurations and
    PAYLOAD_SAMPLES random ones: how far the model's q̈ is off at rest for any declared payload
    (zeros without a range). ΔM q̈ is left to the observer's bias_time."""
    if not ends:
        return np.zeros(robot.n)
    model, others = Dynamics(robot.plant), [Dynamics(p) for p in ends]
    lo, hi = robot.limits.position_lower, robot.limits.position_upper
    motion = [scenario.motion.initial, *scenario.motion.waypoints]
    rng = np.random.default_rng(0)
    zero = np.zeros(robot.n)
    worst = zero.copy()
    for q in [*np.asarray(motion, dtype=float), *rng.uniform(lo, hi, (PAYLOAD_SAMPLES, robot.n))]:
        M, _, g = model.terms(q, zero)
        for other in others:
            worst = np.maximum(worst, np.abs(np.linalg.solve(M, other.terms(q, zero)[2] - g)))
    return worst
