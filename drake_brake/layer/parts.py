"""The parts of the safety layer, built from a scenario: the braking law, the braking
controller, the prediction (for the whole of the declared ranges), the trigger and its d̂, and
the checks made when they are built (something to brake for, the declared world's weight)."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from pydrake.multibody.plant import MultibodyPlant

from drake_brake.braking import BrakingLaw, make_law
from drake_brake.braking.latch import HoldLatch
from drake_brake.clock import Clock, system_clock
from drake_brake.distance import Clearance, DistanceBound, RowTiming
from drake_brake.dynamics import Dynamics
from drake_brake.errors import DrakeBrakeError
from drake_brake.gravity import GravityCheck, declared_gravity_margin, gravity_check, motion_poses
from drake_brake.layer.estimation import latch_velocity
from drake_brake.model import SafetyModel
from drake_brake.motion import joint_names
from drake_brake.prediction import Predictor, make_predictor
from drake_brake.prediction.payload_range import PayloadRangePredictor, end_predictor
from drake_brake.robot import Robot
from drake_brake.safety import BrakingTrigger, NoiseMargin
from drake_brake.scenario import Scenario
from drake_brake.scene.world import MovingObstacles
from drake_brake.systems import BrakingController
from drake_brake.systems.momentum_observer import MomentumObserver
from drake_brake.warnings import announce
from drake_brake.warnings import gravity as gravity_warnings

PredictorFactory = Callable[[Robot, BrakingLaw], Predictor]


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


def check_something_to_brake_for(model: SafetyModel) -> None:
    if not model.clearance.pairs:
        raise DrakeBrakeError(
            "scene: nothing to brake for: no obstacle geometry (scene.obstacles and "
            "scene.directives are empty), or robot.monitored_bodies have no collision geometry; "
            "set braking_enabled: false to run the motion alone"
        )


def make_predictor_for(scenario, robot, law, predictor_factory=None) -> Predictor:
    if predictor_factory is not None:
        return predictor_factory(robot, law)
    return make_predictor(
        scenario.predictor.name,
        robot=robot,
        law=law,
        step=scenario.predictor.step,
        compiled=scenario.compiled,
    )


def check_declared_weight(scenario, robot, law, corners) -> GravityCheck:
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


def make_braking_controller(
    scenario: Scenario, robot: Robot, law: BrakingLaw, uncertain: Sequence[MultibodyPlant]
) -> BrakingController:
    """The braking controller of `law`, with the hold at rest if hold.enabled (its latch:
    estimation.latch_velocity; `uncertain`: the declared ranges' corner arms)."""
    hold = scenario.hold
    return BrakingController(
        plant=robot.plant,
        law=law,
        rest_velocity=latch_velocity(scenario, robot, uncertain) if hold.enabled else None,
        hold_frequency=hold.frequency,
        hold_damping_ratio=hold.damping_ratio,
        uncertain=uncertain,
        compiled=scenario.compiled,
    )


def make_trigger(
    scenario: Scenario,
    clearance: Clearance,
    error,
    *,
    moving: MovingObstacles | None = None,
    clock: Clock = system_clock,
) -> BrakingTrigger:
    """The scenario's BrakingTrigger: ε, the control period, d̂'s bound on the model's scene
    (with where moving obstacles can be, row_timing), the state error's margin, the period as a
    deadline with predictor.deadline (what an overrun does: predictor.overrun), timed by
    `clock`."""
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
        clock=clock,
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


def _per_joint(values: list[float], n: int, field: str) -> np.ndarray:
    if len(values) not in (0, n):
        raise DrakeBrakeError(f"{field}: {n} values (one per joint) or [] expected, got {values}")
    return np.asarray(values, dtype=float) if values else np.zeros(n)


def make_momentum_observer(
    scenario: Scenario, robot: Robot, corners: Sequence[MultibodyPlant]
) -> MomentumObserver:
    """Collision detection on the layer's model: its threshold from the declared ranges (the
    corner arms), the declared friction, the velocity noise and the latency the layer is told
    of (detection/bounds.py)."""
    friction = scenario.known.friction
    return MomentumObserver(
        plant=robot.plant,
        gain=scenario.detection.gain,
        floor=scenario.detection.floor,
        period=scenario.control_period,
        corners=corners,
        friction_viscous=_per_joint(friction.viscous, robot.n, "known.friction.viscous"),
        friction_coulomb=_per_joint(friction.coulomb, robot.n, "known.friction.coulomb"),
        velocity_noise=scenario.sensing.velocity_noise,
        latency_ticks=scenario.assumed_latency_ticks(),
    )
